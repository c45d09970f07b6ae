"""The conformance suite against the pty fake board: it passes on a faithful
board and names the failure on a faulty one; JUnit XML and exit status."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from codegen.lookup import table_make
from host.board import Board
from host.board.fake import FakeBoard
from host.board.generated import load_generated
from host.cli import main
from host.hil.context import HilContext
from host.hil.junit import junit_xml
from host.hil.runner import failed, run_checks, summary


@pytest.fixture
def fake():
    g = load_generated()
    with FakeBoard(g.table, margin_tenths=g.margin_tenths, cal_sha=g.cal_sha, model=g.model) as fb:
        yield fb


def test_suite_passes_on_fake(fake: FakeBoard) -> None:
    with Board.open(fake.port) as board:
        results = run_checks(HilContext(board, load_generated()))
    text = summary(results, "fake")
    assert not failed(results), text
    statuses = {r.name: r.status for r in results}
    assert statuses["servo_pulses"] == "skip"  # pin checks need the rig
    assert statuses["jump_timing"] == "pass"
    root = ET.fromstring(junit_xml(results, "fake"))
    assert root.get("tests") == str(len(results))
    assert root.get("failures") == "0"


def test_wrong_table_fails_by_name() -> None:
    g = load_generated()
    other = table_make(
        list(g.table.apex), [a + (1 if i == 3 else 0) for i, a in enumerate(g.table.angle)]
    )
    with FakeBoard(other, margin_tenths=g.margin_tenths) as fb, Board.open(fb.port) as board:
        results = run_checks(HilContext(board, g), select="table")
        results += run_checks(HilContext(board, g), select="banner")
    by_name = {r.name: r for r in results}
    assert by_name["table_dump"].status == "fail"
    assert "ROW (3" in by_name["table_dump"].message
    assert by_name["banner"].status == "fail"
    root = ET.fromstring(junit_xml(results, "fake"))
    assert root.find("testcase/failure") is not None


def test_cli_exit_status_and_junit(fake: FakeBoard, tmp_path: Path, capsys) -> None:
    out = tmp_path / "hil.xml"
    assert main(["hil", "--port", fake.port, "--junit", str(out), "-k", "info"]) == 0
    assert "1 passed" in capsys.readouterr().out
    assert ET.parse(out).getroot().get("tests") == "1"


def test_cli_missing_port_is_clear(capsys) -> None:
    assert main(["hil", "--port", "/dev/nonexistent-ipam"]) == 1
    assert "vanished while opening" in capsys.readouterr().err
