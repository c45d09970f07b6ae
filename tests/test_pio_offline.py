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
