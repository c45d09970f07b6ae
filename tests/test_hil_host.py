"""The conformance suite against the real firmware core built for the host (over
SimLink, virtual clock): it passes on the firmware, names the failure on a board
flashed with another table; JUnit XML and exit status."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from device import other_table, sim_board

from host.board.generated import load_generated
from host.cli import main
from host.hil.context import HilContext
from host.hil.junit import junit_xml
from host.hil.runner import ALL_CHECKS, failed, run_checks, summary


def test_suite_passes_on_the_firmware() -> None:
    with sim_board() as board:
        results = run_checks(HilContext(board, load_generated()))
    text = summary(results, "host build")
    assert not failed(results), text
    statuses = {r.name: r.status for r in results}
    assert statuses["servo_pulses"] == "skip"  # pin checks need the rig
    assert statuses["jump_timing"] == "pass"
    assert statuses["pressure"] == "pass"  # the host build's sensor input is set
    assert statuses["low_supply_refused"] == "skip"  # the shipped table is 1-D
    assert sum(s == "pass" for s in statuses.values()) == len(results) - 3
    root = ET.fromstring(junit_xml(results, "host"))
    assert root.get("tests") == str(len(results))
    assert root.get("failures") == "0"


def test_wrong_table_fails_by_name(tmp_path: Path) -> None:
    """A board flashed with another calibration's table: the dump and the banner fail."""
    with sim_board(other_table(tmp_path / "other")) as board:
        g = load_generated()
        results = run_checks(HilContext(board, g), select="table")
        results += run_checks(HilContext(board, g), select="banner")
    by_name = {r.name: r for r in results}
    assert by_name["table_dump"].status == "fail"
    assert "ROW (0" in by_name["table_dump"].message
    assert by_name["banner"].status == "fail"
    assert f"!= generated {g.crc:08x}" in by_name["banner"].message
    root = ET.fromstring(junit_xml(results, "host"))
    assert root.find("testcase/failure") is not None


def test_cli_exit_status_and_junit(tmp_path: Path, capsys) -> None:
    out = tmp_path / "hil.xml"
    assert main(["hil", "--sim-host", "--junit", str(out), "-k", "info"]) == 0
    assert "1 passed" in capsys.readouterr().out
    assert ET.parse(out).getroot().get("tests") == "1"


def test_cli_missing_port_is_clear(capsys) -> None:
    assert main(["hil", "--port", "/dev/nonexistent-ipam"]) == 1
    assert "vanished while opening" in capsys.readouterr().err



class _Rewrite:
    """A link that changes what the board says: ``old`` bytes become ``new``."""

    def __init__(self, link: object, old: bytes, new: bytes) -> None:
        self._link, self._old, self._new = link, old, new
        self._held = b""

    def read(self, timeout: float) -> bytes:
        data = self._held + self._link.read(timeout)  # type: ignore[attr-defined]
        cut = data.rfind(b"\n") + 1  # rewrite whole lines only
        self._held = data[cut:]
        return data[:cut].replace(self._old, self._new)

    def __getattr__(self, name: str) -> object:
        return getattr(self._link, name)


def test_an_error_with_the_right_code_and_the_wrong_detail_fails() -> None:
    """The retired fake board answered a bare JUMP with ``ERR SYNTAX JUMP <obstacle_mm>``
    and passed, because the checks compared the code only; the whole line counts now."""
    from host.board import Board
    from host.sim import SimLink

    link = _Rewrite(SimLink(), b"ERR SYNTAX ARGS", b"ERR SYNTAX JUMP <obstacle_mm>")
    with Board.connect(link) as board:  # type: ignore[arg-type]
        (result,) = run_checks(HilContext(board, load_generated()), select="errors")
    assert result.status == "fail"
    assert "'JUMP' -> 'ERR SYNTAX JUMP <obstacle_mm>', expected 'ERR SYNTAX ARGS'" in result.message


@pytest.mark.parametrize("name", [name for name, _ in ALL_CHECKS])
def test_each_check_passes_alone_on_a_fresh_board(name: str) -> None:
    """Issue 16 item 7: a check run alone (``-k NAME``, right after the reset) sets up
    its own preconditions; abort_line/abort_realtime failed so ("ABORTED 603 ms
    after PRIME; expected <= 480 ms") because the bound assumed a settled servo."""
    with sim_board() as board:
        results = run_checks(HilContext(board, load_generated()), select=name)
    assert [r.name for r in results if r.name == name] == [name]
    for r in results:
        assert r.status in ("pass", "skip"), f"{r.name}: {r.message}"


def test_a_selection_that_matches_no_check_is_an_error(capsys) -> None:
    assert main(["hil", "--sim-host", "-k", "nosuch"]) == 2
    err = capsys.readouterr().err
    assert "-k 'nosuch' selects no check" in err and "abort_line" in err


def test_each_result_is_reported_as_its_check_finishes() -> None:
    """Issue 16 item 14: ``host hil`` said nothing for ~20 s, then everything."""
    from host.hil.runner import Result

    seen: list[str] = []

    def first(ctx: HilContext) -> str:
        return "one"

    def second(ctx: HilContext) -> str:
        assert seen == ["first"], "the first result was not reported before the second ran"
        return "two"

    def report(r: Result) -> None:
        seen.append(r.name)

    with sim_board() as board:
        ctx = HilContext(board, load_generated())
        results = run_checks(ctx, [("first", first), ("second", second)], on_result=report)
    assert [r.status for r in results] == ["pass", "pass"] and seen == ["first", "second"]


def test_the_cli_prints_the_lines_in_order(capsys) -> None:
    assert main(["hil", "--sim-host", "-k", "abort"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == "HIL conformance against the firmware core built for the host"
    assert [ln.split()[1] for ln in lines[1:-1]] == ["abort_idle", "abort_line", "abort_realtime"]
    assert lines[-1].startswith("3 passed")
