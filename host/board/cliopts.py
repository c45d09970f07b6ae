"""Options and the board connection shared by the serial commands (jump, info, send, hil).

Lives with the client, not in ``host/commands``, so a command module stays one
file per command. Every serial command reaches the same three devices: a port
(``--port``: a board, or the pty ``host rig`` prints), the AVR firmware under
the simavr rig (``--sim``, ``--sim``) or the firmware core built for the host
(``--sim-host``: virtual clock, instant, no AVR tools needed).
"""

from __future__ import annotations

import argparse
import contextlib
import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

from host.board import Board, BoardError
from host.board.client import SequenceInterrupted
from host.board.generated import FIRMWARE_DIR
from host.board.lines import ProtocolError, parse_argument_tenths
from host.errors import InputError


def add_port_arguments(parser: argparse.ArgumentParser, *, timeout: bool = True) -> None:
    where = parser.add_mutually_exclusive_group(required=True)
    where.add_argument(
        "--port", help="serial port, e.g. /dev/ttyACM0 (or the pty `host rig` printed)"
    )
    where.add_argument(
        "--sim",
        action="store_const",
        const="avr",
        help="no hardware: the AVR firmware under the simavr rig",
    )
    where.add_argument(
        "--sim-host",
        dest="sim",
        action="store_const",
        const="host",
        help="no hardware: the firmware core built for the host (virtual clock, instant)",
    )
    parser.add_argument(
        "--no-reset",
        action="store_true",
        help="hold DTR low: do not reboot the board on open, skip the READY wait",
    )
    if timeout:
        parser.add_argument(
            "--timeout",
            type=float,
            default=2.0,
            help="seconds to wait for each reply (default 2)",
        )
    parser.add_argument(
        "--sim-table",
        type=Path,
        metavar="DIR",
        help="(--sim-host) flash the simulated board with the table `host codegen -o DIR` "
        "wrote (default: the shipped firmware/ table)",
    )
    parser.add_argument(
        "--elf", type=Path, help="(--sim) run this ELF instead of building firmware/"
    )
    parser.add_argument(
        "--speed", type=float, default=1.0, help="(--sim) times real time (default 1)"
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


def obstacle_tenths(text: str, what: str = "obstacle") -> int:
    """An obstacle height from the command line, validated as the firmware's JUMP reads
    it, so what the board would refuse is refused here (exit 2) and never sent."""
    try:
        return parse_argument_tenths(text)
    except ProtocolError:
        raise InputError(
            f"{what} {text!r}: a height in mm, unsigned, one decimal at most (as JUMP reads it)"
        ) from None


class DeviceUnavailable(BoardError):
    """The simulated device could not be built or started here."""


@dataclass
class Connection:
    """An open board, the simavr rig behind it (if any), and a name for reports."""

    board: Board
    rig: object | None
    target: str
    speed: float = 1.0
    """Firmware ms per wall ms on the link's clock (the rig's --speed; 1 otherwise)."""


@contextlib.contextmanager
def connect(args: argparse.Namespace) -> Iterator[Connection]:
    """Open what ``--port``/``--sim`` names; a device that cannot start is one BoardError."""
    reset = not args.no_reset
    timeout = getattr(args, "timeout", 2.0)
    if args.sim_table is not None and args.sim != "host":
        raise InputError("--sim-table flashes the simulated board of --sim-host only")
    if args.sim == "host":
        from host.sim import BuildError, FirmwareSim, SimLink

        try:
            link = SimLink(FirmwareSim(table_dir=args.sim_table))
        except BuildError as exc:
            raise DeviceUnavailable(str(exc)) from None
        with Board.connect(link, reset=reset, timeout=timeout) as board:
            yield Connection(board, None, "the firmware core built for the host")
    elif args.sim == "avr":
        from host.simavr import Rig, RigUnavailable
        from host.simavr.firmware import firmware_elf

        try:
            elf = args.elf or firmware_elf()
            rig = Rig(elf, speed=args.speed).start()
        except RigUnavailable as exc:
            raise DeviceUnavailable(f"the simavr rig is unavailable: {exc}") from None
        try:
            with Board.open(rig.port, reset=reset, timeout=timeout) as board:
                speed = args.speed if args.speed > 0 else 1.0
                target = f"simavr rig ({elf}, speed {args.speed:g})"
                yield Connection(board, rig, target, speed)
        finally:
            rig.close()
    else:
        with Board.open(args.port, reset=reset, timeout=timeout) as board:
            yield Connection(board, None, args.port)


def with_board(args: argparse.Namespace, name: str, body: Callable[[Board], int]) -> int:
    """Open the board, run ``body``; a board/port problem is one line on stderr, exit 1;
    Ctrl-C during a sequence (the client aborted it) says how it ended, exit 130."""
    try:
        with connect(args) as conn:
            try:
                return body(conn.board)
            except SequenceInterrupted:
                raise
            except KeyboardInterrupt:
                raise conn.board.interrupted(f"host {name}") from None
    except BoardError as exc:
        print(f"host {name}: {exc}", file=sys.stderr)
        return 1
    except SequenceInterrupted as exc:
        print(f"host {name}: {exc}", file=sys.stderr)
        return 130
