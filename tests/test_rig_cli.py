"""No hardware, every serial command (issue 16 item 9): `host rig` serves the AVR
firmware under simavr on a pty (and a stable link) until Ctrl-C; `--sim` runs a
serial command against a rig of its own."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from device import shipped_elf

from host.cli import main

pytestmark = [pytest.mark.avr, pytest.mark.slow]
ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def elf() -> Path:
    return shipped_elf()


def test_host_rig_serves_the_firmware_until_ctrl_c(elf: Path, tmp_path: Path, capsys) -> None:
    link = tmp_path / "rig.tty"
    proc = subprocess.Popen(
        [sys.executable, "-m", "host", "rig", "--elf", str(elf), "--link", str(link)],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert proc.stdout is not None
        lines = [proc.stdout.readline() for _ in range(4)]
        assert lines[1].startswith("port /dev/pts/") and str(link) in lines[1], lines
        assert link.is_symlink() and os.readlink(link) == lines[1].split()[1].rstrip(",")
        assert main(["info", "--port", str(link)]) == 0
        assert "the board runs the expected table" in capsys.readouterr().out
        time.sleep(0.2)  # a pty has no DTR: let the rig see the close before the reopen
        assert main(["send", "--port", str(link), "JUMP 80"]) == 0
        assert "EVT" in capsys.readouterr().out.splitlines()[-1]
        proc.send_signal(signal.SIGINT)
        # a hang guard, not a timing check: the rig's stop may wait 5 s for simavr and
        # 5 more after a kill, and on a loaded 2-core machine 20 s was once too few
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    assert "stopping the rig" in out
    assert not link.is_symlink(), "the link is removed on the way out"


def test_a_second_rig_does_not_take_a_live_link(elf: Path, tmp_path: Path) -> None:
    from host.simavr import Rig, RigUnavailable

    link = tmp_path / "rig.tty"
    with Rig(elf, link=link) as first:
        with pytest.raises(RigUnavailable, match="already points at a running rig"):
            Rig(elf, link=link).start()
        assert os.readlink(link) == first.port


def test_sim_flag_on_the_serial_commands(elf: Path, capsys) -> None:
    assert main(["info", "--sim", "--elf", str(elf)]) == 0
    assert "the board runs the expected table" in capsys.readouterr().out
    assert main(["jump", "80", "--sim", "--elf", str(elf)]) == 0
    assert "DONE" in capsys.readouterr().out


def test_the_documented_offline_monitor_talks_to_the_board(elf: Path) -> None:
    """Issue 16 item 12: `python -m serial.tools.miniterm PORT 115200` (the README's
    offline monitor) shows the banner and answers a typed INFO?, against the AVR build."""
    import pty
    import select

    from host.simavr import Rig

    readme = (ROOT / "README.md").read_text()
    assert "python -m serial.tools.miniterm /dev/ttyACM0 115200" in readme
    assert "picocom -b 115200 --imap lfcrlf" in readme
    assert "monitor_speed = 115200" in (ROOT / "platformio.ini").read_text()
    with Rig(elf) as rig:
        pid, fd = pty.fork()
        if pid == 0:  # the child: miniterm on a terminal, as a user runs it
            argv = [sys.executable, "-m", "serial.tools.miniterm", rig.port, "115200"]
            os.execv(sys.executable, argv)
        out = b""

        def pump(seconds: float) -> None:
            nonlocal out
            end = time.monotonic() + seconds
            while time.monotonic() < end:
                if select.select([fd], [], [], 0.1)[0]:
                    try:
                        out += os.read(fd, 4096)
                    except OSError:
                        return

        try:
            pump(2.0)
            os.write(fd, b"INFO?\r")
            pump(1.5)
            os.write(fd, b"\x1d")  # Ctrl-]: miniterm quits
            pump(0.5)
        finally:
            os.close(fd)
            os.waitpid(pid, 0)
    text = out.decode(errors="replace")
    assert "READY ipam-sofd" in text, text
    assert "OK INFO ipam-sofd 0.1.0 TABLE" in text, text
