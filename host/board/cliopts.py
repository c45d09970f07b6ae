"""Options and error handling shared by the serial commands (jump, info, send).

Lives with the client, not in ``host/commands``, so a command module stays one
file per command."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path

from host.board import Board, BoardError
from host.board.generated import FIRMWARE_DIR


def add_port_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--port", required=True, help="serial port, e.g. /dev/ttyACM0")
    parser.add_argument(
        "--no-reset",
        action="store_true",
        help="hold DTR low: do not reboot the board on open, skip the READY wait",
    )
    parser.add_argument(
        "--timeout", type=float, default=2.0, help="seconds to wait for each reply (default 2)"
    )


def add_table_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--firmware-dir", type=Path, default=FIRMWARE_DIR, help="where the generated table is"
    )
    parser.add_argument(
        "--calibration", type=Path, help="check the board against this calibration's table"
    )
    parser.add_argument(
        "--force", action="store_true", help="JUMP even if the board's table CRC differs"
    )


def with_board(args: argparse.Namespace, name: str, body: Callable[[Board], int]) -> int:
    """Open the port, run ``body``; a board/port problem is one line on stderr, exit 1."""
    try:
        with Board.open(args.port, reset=not args.no_reset, timeout=args.timeout) as board:
            return body(board)
    except BoardError as exc:
        print(f"host {name}: {exc}", file=sys.stderr)
        return 1
