"""``host info``: what the board runs, and whether it is the generated table."""

from __future__ import annotations

import argparse
from pathlib import Path

from host.board import Board
from host.board.cliopts import add_port_arguments, with_board
from host.board.generated import FIRMWARE_DIR
from host.board.lines import format_tenths
from host.board.tablecheck import compare_table, expected_table

HELP = "show the board's firmware, table and settings; compare its CRC with the generated table"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``host info``."""
    add_port_arguments(parser)
    parser.add_argument(
        "--firmware-dir",
        type=Path,
        default=FIRMWARE_DIR,
        help="compare the board's table CRC with the table generated here (default firmware/)",
    )
    parser.add_argument(
        "--calibration",
        type=Path,
        help="instead, check that the board's table was generated from this calibration",
    )


def run(args: argparse.Namespace) -> int:
    """Print INFO?, ID? and STATUS?; exit 1 if the table CRC differs."""
    expected = expected_table(args.calibration, args.firmware_dir)

    def body(board: Board) -> int:
        if board.ready is not None:
            print(f"banner    READY {board.ready.name} {board.ready.version}")
        info = board.info()
        print(f"firmware  {info.name} {info.version}")
        print(f"table     CRC {info.crc:08x}, {info.points} points")
        print(
            f"obstacles {format_tenths(info.min_tenths)}..{format_tenths(info.max_tenths)} mm, "
            f"margin {format_tenths(info.margin_tenths)} mm"
        )
        print(
            f"rig       supply {format_tenths(info.supply_tenths)} kPa, "
            f"payload {format_tenths(info.payload_tenths)} g"
        )
        ident = board.command("ID?")
        print(f"identity  {ident.raw}")
        print(f"status    {board.command('STATUS?').raw}")
        mismatch = compare_table(board, expected)
        if mismatch is None:
            print(f"the board runs the expected table: {expected.describe()}")
            return 0
        print(f"the board DIFFERS: {mismatch.summary}")
        return 1

    return with_board(args, "info", body)
