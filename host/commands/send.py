"""``host send``: raw protocol lines, and every line the board sends, in arrival order."""

from __future__ import annotations

import argparse

from host.board import Board
from host.board.client import SequenceInterrupted
from host.board.cliopts import add_port_arguments, add_table_arguments, with_board
from host.board.lines import SEQUENCE_ENDS, Err, Evt, Line, Ok
from host.board.tablecheck import check_table, expected_table

HELP = "send protocol lines to the board and print everything it answers, as it arrives"
DESCRIPTION = """\
Sends each LINE and prints every line the board sends, in the order it arrives:
the reply, TABLE?'s ROW lines, the EVT events of a sequence. After a JUMP (or
ABORT) it waits for the sequence to end (DONE, ABORTED or TIMEOUT) before the
next LINE; a manual PRIME still open after the last LINE is waited for too (the
firmware ends it by prime_timeout_ms at the latest). Ctrl-C while waiting sends
the realtime abort (0x18), prints how the board ended and exits 130. A JUMP is
first checked against the generated table (as `host jump`). Exit 1 if any reply
is an ERR.
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``host send``."""
    parser.add_argument("lines", nargs="+", metavar="LINE", help='e.g. "STATUS?"')
    add_port_arguments(parser)
    add_table_arguments(parser)
    parser.add_argument(
        "--events", type=float, default=0.0, help="after the last line, print events for N s"
    )


def run(args: argparse.Namespace) -> int:
    """Send each line, print all that comes back in order; exit 1 if any reply is an ERR."""

    def body(board: Board) -> int:
        status = 0
        prime_open = False
        if board.ready is not None:
            print_line(board.ready)  # the banner the open waited for: the first line
        for text in args.lines:
            try:
                reply, word = _send_line(board, text, args)
            except SequenceInterrupted:
                raise
            except KeyboardInterrupt:
                raise board.interrupted(repr(text)) from None
            status |= int(isinstance(reply, Err))
            if isinstance(reply, Ok) and word in SEQUENCE_ENDS:
                prime_open = word == "PRIME"
        if prime_open:
            # events since the OK PRIME are still pending, in order: an EXHAUST or
            # ABORTED among them ended it already
            board.follow("PRIME", timeout=_prime_limit_s(), on_line=print_line)
        if args.events > 0:
            board.drain(args.events, on_line=print_line)
        return status

    return with_board(args, "send", body)


def _send_line(board: Board, text: str, args: argparse.Namespace) -> tuple[Ok | Err, str]:
    """One line: the table check before a JUMP, the reply, and a JUMP or ABORT followed
    to its end. Returns the reply and the command word."""
    word = (text.split() or [""])[0].upper()
    if word == "JUMP":
        expected = expected_table(args.calibration, args.firmware_dir)
        warning = check_table(board, expected, args.force, on_line=print_event)
        if warning:
            print(warning)
    reply = board.command(text, on_line=print_line)
    if isinstance(reply, Ok) and word in SEQUENCE_ENDS:
        board.forget_events()  # anything older belongs to no sequence of this line
        if word != "PRIME":
            board.follow(word, on_line=print_line)
    return reply, word


def print_line(line: Line) -> None:
    """Every received line as the board sent it, at once."""
    if line.raw:
        print(line.raw, flush=True)


def print_event(line: Line) -> None:
    """What arrives while the host asks something itself: events only, not its replies."""
    if isinstance(line, Evt):
        print_line(line)


def _prime_limit_s() -> float:
    """The longest a manual prime can last: the largest prime_timeout_ms the firmware
    accepts (its declared bound), with slack."""
    from host.board.dictionary import read_dictionary

    bound = next(s.hi for s in read_dictionary().settings if s.key == "prime_timeout_ms")
    return bound / 1000 + 2.0
