"""Run the checks in order, time each, and never let one failure stop the rest.

A check that leaves the board mid-sequence would poison every later check, so
after a failure the runner sends ABORT and drains the line before moving on.
"""

from __future__ import annotations

import time
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from host.board import BoardError
from host.board.lines import ProtocolError
from host.hil.checks_protocol import CHECKS as PROTOCOL_CHECKS
from host.hil.checks_sequence import CHECKS as SEQUENCE_CHECKS
from host.hil.checks_sequence import FINAL
from host.hil.context import Check, CheckFailed, HilContext, Skip

ALL_CHECKS: list[tuple[str, Check]] = [*PROTOCOL_CHECKS, *SEQUENCE_CHECKS, *FINAL]
"""The suite in run order: the abuse checks sit before the final sanity JUMP."""


@dataclass(frozen=True)
class Result:
    """Outcome of one check: ``status`` is pass, fail, error or skip."""

    name: str
    status: str
    message: str
    seconds: float
    doc: str = ""


def _recover(ctx: HilContext) -> None:
    """Best effort back to the safe state after a failed check."""
    try:
        ctx.board.write(b"\n\x18ABORT\n")
        ctx.board.sleep(0.05)
        ctx.board.drain(0.5)
        ctx.board.forget_events()
    except BoardError:
        pass


def selected(
    checks: Sequence[tuple[str, Check]], select: str | None
) -> list[tuple[str, Check]]:
    """The checks whose name contains ``select`` (all of them without one)."""
    return [(name, check) for name, check in checks if not select or select in name]


def run_checks(
    ctx: HilContext,
    checks: Sequence[tuple[str, Check]] = ALL_CHECKS,
    select: str | None = None,
    on_result: Callable[[Result], None] | None = None,
) -> list[Result]:
    """Run ``checks`` (or those whose name contains ``select``) and return the results;
    ``on_result`` sees each one as soon as its check has finished (``host hil`` prints it)."""
    results = []
    for name, check in selected(checks, select):
        doc = (check.__doc__ or "").strip().splitlines()[0] if check.__doc__ else ""
        start = time.monotonic()
        try:
            note = check(ctx) or ""
            status = "pass"
        except Skip as exc:
            status, note = "skip", str(exc)
        except (CheckFailed, ProtocolError) as exc:
            status, note = "fail", str(exc)
        except BoardError as exc:
            status, note = "fail", f"{type(exc).__name__}: {exc}"
        except Exception as exc:  # a bug in a check must not hide the other results
            status = "error"
            note = f"{type(exc).__name__}: {exc}\n{traceback.format_exc(limit=4)}"
        if status in ("fail", "error"):
            _recover(ctx)
        results.append(Result(name, status, note, time.monotonic() - start, doc))
        if on_result is not None:
            on_result(results[-1])
    return results


def heading(target: str) -> str:
    return f"HIL conformance against {target}"


def result_line(r: Result) -> str:
    """One check's line of the report."""
    mark = {"pass": "PASS", "fail": "FAIL", "error": "ERROR", "skip": "skip"}[r.status]
    first = r.message.splitlines()[0] if r.message else ""
    return f"  {mark:5} {r.name:18} {r.seconds:6.2f} s  {first}"


def totals(results: Sequence[Result]) -> str:
    counts = {s: sum(r.status == s for r in results) for s in ("pass", "fail", "error", "skip")}
    return (
        f"{counts['pass']} passed, {counts['fail']} failed, {counts['error']} errors, "
        f"{counts['skip']} skipped"
    )


def summary(results: Sequence[Result], target: str) -> str:
    """Readable report: the heading, one line per check, then the totals."""
    return "\n".join([heading(target), *map(result_line, results), totals(results)])


def failed(results: Sequence[Result]) -> bool:
    return any(r.status in ("fail", "error") for r in results)
