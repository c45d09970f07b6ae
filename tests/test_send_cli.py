"""host send prints every line the board sends, in arrival order, and waits for a
sequence to end; Ctrl-C while it waits aborts the sequence and says so (issue 16
item 10). Against the real firmware, built for the host (--sim-host)."""

from __future__ import annotations

import pytest

from host.cli import main


def test_table_rows_are_printed(capsys) -> None:
    """TABLE? used to print only its OK line: the ROW lines were dropped."""
    assert main(["send", "--sim-host", "TABLE?"]) == 0
    lines = capsys.readouterr().out.splitlines()
    rows = [ln for ln in lines if ln.startswith("ROW ")]
    assert len(rows) == 8 and rows[0] == "ROW 0 50.4 19.9"
    assert lines[lines.index(rows[-1]) + 1] == "OK TABLE 8 336d81a6"


def test_a_jump_is_followed_to_its_end_in_arrival_order(capsys) -> None:
    """JUMP used to return while the board still primed, events printed after all replies."""
    assert main(["send", "--sim-host", "JUMP 80", "STATUS?"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("READY ipam-sofd")
    start = next(i for i, ln in enumerate(lines) if ln.startswith("OK JUMP"))
    names = [ln.split()[2] for ln in lines[start + 1 : start + 5]]
    assert names == ["PRIME", "SERVO", "EXHAUST", "DONE"]
    assert lines[start + 5] == "OK STATUS IDLE ANGLE 51.8 VALVE EXHAUST"


def test_an_open_manual_prime_is_waited_for(capsys) -> None:
    assert main(["send", "--sim-host", "PRIME"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [ln.split()[2] for ln in lines if ln.startswith("EVT") and "SETTINGS" not in ln] == [
        "PRIME",
        "TIMEOUT",
        "ABORTED",
    ]


def test_ctrl_c_during_a_jump_aborts_it_and_says_so(
    monkeypatch: pytest.MonkeyPatch, capsys
) -> None:
    from host.sim import SimLink

    read = SimLink.read
    sims = []

    def read_then_interrupt(self: SimLink, timeout: float) -> bytes:
        data = read(self, timeout)
        sims.append(self.sim)
        if b" SERVO " in data and not getattr(self, "interrupted", False):
            self.interrupted = True  # type: ignore[attr-defined]
            self._held = data  # type: ignore[attr-defined]
            raise KeyboardInterrupt
        held, self._held = getattr(self, "_held", b""), b""  # type: ignore[attr-defined]
        return held + data

    monkeypatch.setattr(SimLink, "read", read_then_interrupt)
    assert main(["send", "--sim-host", "JUMP 100", "STATUS?"]) == 130
    captured = capsys.readouterr()
    assert "interrupted during 'JUMP 100': sent the realtime abort (0x18); the board answered" in (
        captured.err
    )
    assert "ABORTED" in captured.err and "DONE" not in captured.out
    assert "OK STATUS" not in captured.out  # nothing more is sent after the abort
    timeline = sims[-1].timeline
    assert not timeline[-1].supply  # vented


def test_the_jump_example_in_docs_protocol_is_what_the_firmware_prints(capsys) -> None:
    """Issue 16 item 15: the example showed a table that was not the shipped one."""
    import re
    from pathlib import Path

    doc = (Path(__file__).resolve().parents[1] / "docs" / "PROTOCOL.md").read_text()
    block = doc.split("### JUMP events", 1)[1].split("\n\n    ", 1)[1].split("\n\n", 1)[0]
    shown = [re.split(r"\s{2,}", line.strip())[0] for line in block.splitlines()]
    assert 'host send --sim-host "JUMP 120"' in doc.split("### JUMP events", 1)[1][:300]
    assert main(["send", "--sim-host", "JUMP 120"]) == 0
    printed = capsys.readouterr().out.splitlines()
    start = next(i for i, line in enumerate(printed) if line.startswith("OK JUMP"))
    assert shown == printed[start:], (shown, printed)
