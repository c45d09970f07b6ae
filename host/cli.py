"""The ``host`` command line: one subcommand per module in :mod:`host.commands`.

Each subcommand lives in its own module ``host.commands.<name>`` exposing
``HELP`` (one line), ``add_arguments(parser)`` and ``run(args) -> int``. Modules
are imported only when their command runs, so ``host --help`` stays instant and a
heavy dependency of one command never slows another.

Exit status: 0 success, 1 a check failed (``codegen --check``, ``hil``), 2 bad
input (an :class:`~host.errors.InputError`, or a bad command line).
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import os
import signal
import sys
import types
from collections.abc import Sequence

from host import __version__
from host.errors import InputError

# name -> module under host.commands. Order is the order shown in --help.
COMMANDS: dict[str, str] = {
    "demo": "demo",
    "bench": "bench",
    "calibrate": "calibrate",
    "report": "report",
    "diagnose": "diagnose",
    "codegen": "codegen",
    "simulate": "simulate",
    "import": "import_",
    "jump": "jump",
    "info": "info",
    "send": "send",
    "hil": "hil",
    "rig": "rig",
}


def _load(name: str) -> types.ModuleType:
    return importlib.import_module(f"host.commands.{COMMANDS[name]}")


def _available() -> dict[str, object]:
    """The commands whose module is present in this installation."""
    found = {}
    for name, module in COMMANDS.items():
        if importlib.util.find_spec(f"host.commands.{module}") is not None:
            found[name] = module
    return found


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """Top-level parser; with ``command`` given, only that subcommand is configured."""
    parser = argparse.ArgumentParser(
        prog="host",
        description=(
            "Toolchain for an iPAM jumping rig: bench dataset -> calibration -> "
            "C lookup table -> firmware -> rig."
        ),
    )
    parser.add_argument("--version", action="version", version=f"host {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in _available():
        if command is None or name == command:
            module = _load(name)
            p = sub.add_parser(
                name,
                help=module.HELP,
                description=getattr(module, "DESCRIPTION", module.HELP),
                formatter_class=argparse.RawDescriptionHelpFormatter,
            )
            module.add_arguments(p)
            p.set_defaults(_run=module.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``host`` console script; returns the exit status.

    A reader that goes away early (``host ... | head``) ends the command quietly
    with the shell's SIGPIPE status instead of a BrokenPipeError traceback.
    """
    try:
        return _main(argv)
    except BrokenPipeError:
        # Later flushes (at interpreter exit) must not hit the closed pipe again.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 128 + signal.SIGPIPE


def _main(argv: Sequence[str] | None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    command = next((a for a in argv if not a.startswith("-")), None)
    parser = build_parser(command if command in COMMANDS else None)
    args = parser.parse_args(argv)
    if getattr(args, "_run", None) is None:
        parser.print_help()
        return 2
    try:
        return int(args._run(args) or 0)
    except InputError as exc:
        print(f"host {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"host {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
