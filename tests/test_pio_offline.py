"""The offline PlatformIO route (issue 16 item 8): its output is out of reach of an
online `pio run`, and the README and platformio.ini say how to take it."""

from __future__ import annotations

import runpy
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
OFFLINE = REPO / "firmware" / "pio-offline"


def test_online_pio_run_cannot_clean_the_offline_build(monkeypatch: pytest.MonkeyPatch) -> None:
    """An online `pio run` cleans <its build_dir>/<env> when the configuration changed
    (and the offline one always differs): the offline ELFs must live elsewhere. Both
    build dirs as PlatformIO itself resolves them."""
    config = pytest.importorskip("platformio.project.config")
    monkeypatch.chdir(REPO)
    online = Path(config.ProjectConfig(str(REPO / "platformio.ini")).get("platformio", "build_dir"))
    offline_config = config.ProjectConfig(str(OFFLINE / "platformio-offline.ini"))
    offline = Path(offline_config.get("platformio", "build_dir"))
    assert not offline.is_relative_to(online) and not online.is_relative_to(offline)
    builder = runpy.run_path(str(OFFLINE / "build.py"))
    assert builder["build_dir"]() == offline  # where the script looks for the ELFs
    assert offline_config.get("env:uno", "platform").startswith("file://")


def test_readme_and_platformio_ini_name_the_offline_route() -> None:
    header = "\n".join(
        line for line in (REPO / "platformio.ini").read_text().splitlines() if line.startswith(";")
    )
    readme = (REPO / "README.md").read_text()
    for text in (header, readme):
        assert "python firmware/pio-offline/build.py" in text
        assert "tools/dev pio run" in text
        assert "HTTPClientError" in text  # what an offline `pio run` ends with


def test_tools_dev_pio_is_pio_run_only() -> None:
    done = subprocess.run(
        [str(REPO / "tools" / "dev"), "pio", "build"], capture_output=True, text=True
    )
    assert done.returncode == 2
    assert "tools/dev pio run" in done.stderr


class _Port:
    def __init__(self, device: str, vid: int | None) -> None:
        self.device, self.vid = device, vid


def test_upload_port_is_the_usb_one_never_a_built_in_serial_port() -> None:
    """Issue 16 item 11: PlatformIO's autodetect picked /dev/ttyS0, the PC's own UART."""
    find = runpy.run_path(str(OFFLINE / "build.py"))["upload_port_find"]
    assert find([_Port("/dev/ttyS0", None), _Port("/dev/ttyACM0", 0x2341)]) == "/dev/ttyACM0"
    with pytest.raises(SystemExit, match=r"no USB serial port found.*--upload-port"):
        find([_Port("/dev/ttyS0", None), _Port("/dev/ttyS1", None)])
    with pytest.raises(SystemExit, match=r"several USB serial ports.*ttyACM0, /dev/ttyUSB0"):
        find([_Port("/dev/ttyUSB0", 0x0403), _Port("/dev/ttyACM0", 0x2341)])


@pytest.mark.avr
def test_an_upload_failure_names_the_port(tmp_path: Path) -> None:
    """It was reported as "offline PlatformIO build failed"; the build had worked."""
    import shutil
    import sys

    for tool in ("avr-gcc", "avrdude"):
        if shutil.which(tool) is None:
            pytest.skip(f"{tool} not installed (tools/dev setup installs it)")
    pytest.importorskip("platformio")
    port = str(tmp_path / "no-board-here")
    command = [sys.executable, str(OFFLINE / "build.py"), "-e", "uno", "-t", "upload"]
    done = subprocess.run(
        [*command, "--upload-port", port],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode != 0
    last = done.stderr.strip().splitlines()[-1]
    assert last.startswith(f"upload of uno to {port} failed"), last
    assert "build failed" not in done.stderr
    assert "uno: " in done.stdout  # the build itself went through and said where


def test_tools_dev_installs_avrdude() -> None:
    text = (REPO / "tools" / "dev").read_text()
    packages = text.split("test_packages=(", 1)[1].split(")", 1)[0].split()
    assert "avrdude" in packages
