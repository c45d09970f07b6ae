"""The CLI and a reader that goes away early (`host ... | head`): no traceback."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_closed_stdout_ends_quietly_with_the_sigpipe_status(tmp_path: Path) -> None:
    cal = ROOT / "data" / "reference_calibration.json"
    host = f"{sys.executable} -m host codegen {cal} -o {tmp_path / 'fw'}"
    # the reader closes its end at once, so the command's first write meets EPIPE
    proc = subprocess.run(
        ["bash", "-c", f"{host} | (exec 0<&-; sleep 0.5); echo ${{PIPESTATUS[0]}} >&2"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert "Traceback" not in proc.stderr and "BrokenPipeError" not in proc.stderr, proc.stderr
    assert proc.stderr.strip().splitlines()[-1] == "141"
    assert (tmp_path / "fw" / "include" / "jump_table.h").exists()  # the work was done
