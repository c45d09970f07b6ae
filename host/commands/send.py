"""``host send``: one or more raw protocol lines, with their replies and events."""

from __future__ import annotations

import argparse
import time

from host.board import Board
from host.board.cliopts import add_port_arguments, add_table_arguments, with_board
from host.board.lines import Evt
from host.board.tablecheck import check_table, expected_table

HELP = "send protocol lines to the board and print each reply (and events)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``host send``."""
    parser.add_argument("lines", nargs="+", metavar="LINE", help='e.g. "STATUS?"')
    add_port_arguments(parser)
    add_table_arguments(parser)
    parser.add_argument(
        "--events", type=float, default=0.0, help="after the last reply, print events for N s"
    )


def run(args: argparse.Namespace) -> int:
    """Send each line; exit 1 if any reply is an ERR."""

    def body(board: Board) -> int:
        status = 0
        for line in args.lines:
            if line.strip().upper().startswith("JUMP"):
                expected = expected_table(args.calibration, args.firmware_dir)
                warning = check_table(board, expected, args.force)
                if warning:
                    print(warning)
            reply = board.command(line)
            print(reply.raw)
            status |= int(reply.raw.startswith("ERR"))
        deadline = time.monotonic() + args.events
        seen = 0
        while True:
            for evt in board.events[seen:]:
                print(evt.raw)
            seen = len(board.events)
            if time.monotonic() >= deadline:
                break
            for line in board.drain(min(0.2, max(0.01, deadline - time.monotonic()))):
                if not isinstance(line, Evt):
                    print(getattr(line, "raw", line))
        return status

    return with_board(args, "send", body)
