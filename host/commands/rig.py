"""``host rig``: the AVR firmware under the simavr rig, on a serial port for any client."""

from __future__ import annotations

import argparse
import signal
import sys
import tempfile
import time
from pathlib import Path

HELP = "run the AVR firmware under simavr on a pty, for host info/jump/send or miniterm"
DESCRIPTION = """\
Builds the firmware's AVR ELF (the offline PlatformIO build) unless --elf is given,
starts the simavr rig and prints its pseudo-terminal and a stable link to it
(--link, default LINK below). Any serial client can then talk to the simulated
board as to a real one, e.g. `host info --port LINK`, `host send --port LINK
"JUMP 80"` or `python -m serial.tools.miniterm LINK 115200`; every open resets
the AVR, as a DTR reset does. Runs until Ctrl-C, then stops the rig and removes
the link. (For a one-off command, `host info --sim` starts and stops a rig itself.)
"""
DEFAULT_LINK = Path(tempfile.gettempdir()) / "ipam-sofd-rig"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``host rig``."""
    parser.add_argument("--elf", type=Path, help="run this ELF instead of building firmware/")
    parser.add_argument("--speed", type=float, default=1.0, help="times real time (default 1)")
    parser.add_argument(
        "--link", type=Path, default=DEFAULT_LINK, help=f"stable path to the pty ({DEFAULT_LINK})"
    )
    parser.add_argument("--log", type=Path, help="keep the rig's pin log here")


def _stop_on_term(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def run(args: argparse.Namespace) -> int:
    """Start the rig, print where it is, wait for Ctrl-C; 1 when it cannot start or dies."""
    from host.simavr import Rig, RigUnavailable
    from host.simavr.firmware import firmware_elf

    try:
        elf = args.elf or firmware_elf()
        rig = Rig(elf, speed=args.speed, log=args.log, link=args.link).start()
    except RigUnavailable as exc:
        print(f"host rig: the simavr rig is unavailable: {exc}", file=sys.stderr)
        return 1
    previous = signal.signal(signal.SIGTERM, _stop_on_term)
    try:
        print(f"simavr rig running {elf} (speed {args.speed:g})")
        print(f"port {rig.port}, also at {args.link}")
        print(f"try: host info --port {args.link}")
        print("Ctrl-C stops the rig", flush=True)
        while rig.proc is not None and rig.proc.poll() is None:
            time.sleep(0.2)
        code = rig.proc.returncode if rig.proc is not None else "?"
        print(f"host rig: the rig exited by itself (status {code})", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("stopping the rig", flush=True)
        return 0
    finally:
        rig.close()
        signal.signal(signal.SIGTERM, previous)
