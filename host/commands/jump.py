"""``host jump``: fire one jump over an obstacle on a real board (or the rig)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from host.board import Board
from host.board.cliopts import (
    add_port_arguments,
    add_table_arguments,
    obstacle_tenths,
    with_board,
)
from host.board.errors import DatasetMismatch
from host.board.lines import format_tenths
from host.board.tablecheck import check_dataset, check_table, expected_table
from host.errors import InputError

HELP = "JUMP over an obstacle on the board: CRC check, then the event timeline"
DESCRIPTION = """\
Opens PORT (pulsing DTR to reset the board unless --no-reset), checks that the
board's table CRC (INFO?) is the generated table's (firmware/include/jump_table.h,
or --calibration's), sends JUMP OBSTACLE once and prints the reply and the
PRIME/SERVO/EXHAUST/DONE timeline. Never re-sends: after a timeout, ask the
board with `host send --no-reset --port PORT STATUS?`. Exit 1 on an ERR reply,
an ABORTED sequence or a port problem.

With --dataset DIR (needs --calibration), the chain is checked from the data
on: the calibration must record DIR's sha256 (the contract files' hash that
`host calibrate` stores), else the jump is refused before the port is opened,
naming both hashes. --force overrides either refusal and says so.
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``host jump``."""
    parser.add_argument("obstacle", metavar="OBSTACLE_MM", help="obstacle height in mm")
    add_port_arguments(parser)
    add_table_arguments(parser)
    parser.add_argument(
        "--dataset",
        type=Path,
        help="also check that --calibration was fitted to this dataset (sha256)",
    )
    parser.add_argument(
        "--sequence-timeout", type=float, default=15.0, help="seconds to wait for DONE"
    )


def run(args: argparse.Namespace) -> int:
    """Check the table, jump, print the timeline."""
    obstacle = obstacle_tenths(args.obstacle)
    dataset_warning = None
    if args.dataset is not None:
        if args.calibration is None:
            raise InputError("--dataset needs --calibration: the calibration links data to table")
        try:
            dataset_warning = check_dataset(args.calibration, args.dataset, args.force)
        except DatasetMismatch as exc:
            print(f"host jump: {exc}", file=sys.stderr)
            return 1
    expected = expected_table(args.calibration, args.firmware_dir)

    def body(board: Board) -> int:
        if dataset_warning:
            print(dataset_warning)
        warning = check_table(board, expected, args.force)
        if warning:
            print(warning)
        result = board.jump(format_tenths(obstacle), timeout=args.sequence_timeout)
        print(result.reply.raw)
        if not result.ok:
            return 1
        t0 = result.events[0].ms if result.events else 0
        for evt in result.events:
            args_text = " ".join(evt.args)
            print(f"  {evt.ms:>8} ms  (+{evt.ms - t0:>5} ms)  {evt.name} {args_text}".rstrip())
        return 0 if result.events and result.events[-1].name == "DONE" else 1

    return with_board(args, "jump", body)
