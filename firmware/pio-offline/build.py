"""Build the PlatformIO environments offline, with the system avr-gcc.

PlatformIO normally fetches the atmelavr platform, the toolchain and its own
SCons from its registry. This script (docs/FIRMWARE.md, "Offline build"):

1. makes a PlatformIO core dir (default ``build/pio-core``) whose
   ``packages/tool-scons`` is the pip-installed SCons, registered so that
   PlatformIO accepts it as installed;
2. runs ``pio run -c firmware/pio-offline/platformio-offline.ini`` for the
   requested environments (default: uno and nano), which builds the real
   ``platformio.ini`` on the local platform in ``platform/``;
3. prints the path of each environment's ELF (the builder chooses its name).

Its output goes to ``build/pio-offline/<env>/`` (``build_dir`` in
``platformio-offline.ini``), not ``.pio/build``: an online ``pio run`` cleans
``.pio/build/<env>`` whenever the configuration differs from the one that built
it, which the offline one always does.

Upload: ``-t upload`` (``pio run``'s own option) builds, then flashes with the
system ``avrdude`` on ``--upload-port PORT``, or on the one USB serial port found
(an Uno is ``/dev/ttyACM0``; a built-in ``/dev/ttyS*`` port is never picked).

Usage: python firmware/pio-offline/build.py [-e ENV ...] [-t upload] [--upload-port PORT]
       [--core-dir DIR] [-- PIO ARGS]      (or ``tools/dev pio run ...``, the same options)
"""

from __future__ import annotations

import argparse
import configparser
import importlib.util
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
CONFIG = HERE / "platformio-offline.ini"
SCONS_VERSION = "4.41101.0"  # what PlatformIO 6.2.0 asks for: SCons 4.11.1
ENVS = ("uno", "nano")


def build_dir() -> Path:
    """Where the offline build puts each env's files: ``build_dir`` of its config."""
    config = configparser.ConfigParser(inline_comment_prefixes=(";",))
    config.read(CONFIG)
    return REPO / config["platformio"]["build_dir"]


def scons_package_prepare(core_dir: Path) -> None:
    """Install the pip SCons as PlatformIO's tool-scons package (idempotent)."""
    import SCons  # the pip package; PlatformIO would otherwise download it

    package = core_dir / "packages" / "tool-scons"
    marker = package / ".piopm"
    if marker.is_file() and (package / "SCons").is_dir():
        return
    package.mkdir(parents=True, exist_ok=True)
    shutil.rmtree(package / "SCons", ignore_errors=True)
    shutil.copytree(
        Path(SCons.__file__).parent, package / "SCons", ignore=shutil.ignore_patterns("__pycache__")
    )
    (package / "scons.py").write_text(
        "import sys\n\nfrom SCons.Script import main\n\nif __name__ == '__main__':\n"
        "    sys.exit(main())\n"
    )
    meta = {"name": "tool-scons", "version": SCONS_VERSION}
    (package / "package.json").write_text(json.dumps({**meta, "description": "SCons"}))
    marker.write_text(
        json.dumps(
            {
                "type": "tool",
                **meta,
                "spec": {"owner": "platformio", "name": "tool-scons", "requirements": "~4.41101.0"},
            }
        )
    )


def elf_find(env_name: str, build_dir: Path) -> Path:
    """The ELF the builder produced for ``env_name`` (name not hard-coded)."""
    elves = sorted((build_dir / env_name).glob("*.elf"))
    if len(elves) != 1:
        raise SystemExit(f"expected one ELF in {build_dir / env_name}, found {len(elves)}")
    return elves[0]


def _pio_run(core_dir: Path, envs: tuple[str, ...], args: list[str]) -> int:
    environ = {**os.environ, "PLATFORMIO_CORE_DIR": str(core_dir)}
    pio = [sys.executable, "-m", "platformio"]  # the PlatformIO next to this Python
    if importlib.util.find_spec("platformio") is None:
        pio = [shutil.which("pio") or "pio"]
    cmd = [*pio, "run", "-d", str(REPO), "-c", str(CONFIG)]
    cmd += [arg for env in envs for arg in ("-e", env)] + args
    return subprocess.run(cmd, cwd=REPO, env=environ).returncode


def build(envs: tuple[str, ...], core_dir: Path, pio_args: list[str]) -> dict[str, Path]:
    """Run the offline ``pio run`` and return env -> ELF path."""
    scons_package_prepare(core_dir)
    code = _pio_run(core_dir, envs, pio_args)
    if code != 0:
        raise SystemExit(f"offline PlatformIO build failed (exit {code})")
    return {env: elf_find(env, build_dir()) for env in envs}


def upload_port_find(ports: list | None = None) -> str:
    """The one USB serial port a board can be on (what ``pio``'s autodetect should pick).

    A port without a USB vendor id (the PC's own ``/dev/ttyS*``) is never a board;
    none or several USB ports is an error that says what to pass."""
    if ports is None:
        from serial.tools import list_ports

        ports = list(list_ports.comports())
    usb = sorted(p.device for p in ports if getattr(p, "vid", None) is not None)
    if len(usb) == 1:
        return usb[0]
    if not usb:
        raise SystemExit(
            "upload: no USB serial port found (an Uno shows up as /dev/ttyACM0): plug the "
            "board in, or name the port with --upload-port PORT"
        )
    raise SystemExit(f"upload: several USB serial ports ({', '.join(usb)}): pass --upload-port")


def upload(env: str, core_dir: Path, port: str) -> None:
    """Flash ``env``'s build with the system avrdude; a failure names the port."""
    if shutil.which("avrdude") is None:
        raise SystemExit("upload: avrdude not found: apt-get install avrdude (tools/dev setup)")
    code = _pio_run(core_dir, (env,), ["-t", "upload", "--upload-port", port])
    if code != 0:
        raise SystemExit(
            f"upload of {env} to {port} failed (avrdude, exit {code}; its output is above): "
            "is the board on that port, and no serial monitor holding it?"
        )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-e", "--environment", action="append", choices=ENVS)
    parser.add_argument(
        "-t", "--target", action="append", default=[], help="as pio run: upload (flash the board)"
    )
    parser.add_argument("--upload-port", help="(-t upload) the board's port, e.g. /dev/ttyACM0")
    parser.add_argument("--core-dir", type=Path, default=REPO / "build" / "pio-core")
    parser.add_argument("pio_args", nargs="*", help="passed on to pio run (after --)")
    args = parser.parse_args()
    if "-t" in args.pio_args or "--target" in args.pio_args:
        parser.error("give targets as -t TARGET before --, e.g. -e uno -t upload")
    others = [t for t in args.target if t != "upload"]
    pio_args = [*(a for t in others for a in ("-t", t)), *args.pio_args]
    envs = tuple(args.environment or ENVS)
    if "upload" in args.target and len(envs) != 1:
        parser.error("-t upload flashes one board: pick its env, e.g. -e uno")
    port = args.upload_port or (upload_port_find() if "upload" in args.target else None)
    core_dir = args.core_dir.resolve()
    elves = build(envs, core_dir, pio_args)
    for env, elf in elves.items():
        print(f"{env}: {elf}")
    if port is not None:
        upload(envs[0], core_dir, port)
        print(f"{envs[0]}: uploaded to {port}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
