"""JUnit XML for the harness, the format every CI server already displays."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence
from pathlib import Path

from host.atomic import write_text
from host.hil.runner import Result


def junit_xml(results: Sequence[Result], suite: str) -> str:
    """One <testsuite>; failures carry the check's message, skips their reason."""
    root = ET.Element(
        "testsuite",
        name=suite,
        tests=str(len(results)),
        failures=str(sum(r.status == "fail" for r in results)),
        errors=str(sum(r.status == "error" for r in results)),
        skipped=str(sum(r.status == "skip" for r in results)),
        time=f"{sum(r.seconds for r in results):.3f}",
    )
    for r in results:
        case = ET.SubElement(
            root, "testcase", classname=f"hil.{suite}", name=r.name, time=f"{r.seconds:.3f}"
        )
        if r.status == "fail":
            ET.SubElement(case, "failure", message=r.message.splitlines()[0]).text = r.message
        elif r.status == "error":
            ET.SubElement(case, "error", message=r.message.splitlines()[0]).text = r.message
        elif r.status == "skip":
            ET.SubElement(case, "skipped", message=r.message)
        elif r.message:
            ET.SubElement(case, "system-out").text = r.message
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def write_junit(path: Path, results: Sequence[Result], suite: str) -> None:
    write_text(path, junit_xml(results, suite))
