"""The paper's Table I layout: each launch setting's measured height, model, % error.

Shared by ``host calibrate`` (stdout), ``host report`` (Markdown) and any
other model's tools, so every model is compared in the same layout.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from host.models.interface import negative_spans, spans_text

HEADER = ("% open", "angle deg", "n", "measured mm", "model mm", "error %")


def _fmt(value: float | None, spec: str) -> str:
    return "-" if value is None else format(value, spec)


SUPPLY = "supply kPa"
"""The extra first column of a launch table over several supply levels."""


def header(launch_table: list[dict[str, Any]]) -> tuple[str, ...]:
    """The columns: Table I's, led by the supply when the rows name one."""
    return (SUPPLY, *HEADER) if _by_supply(launch_table) else HEADER


def _by_supply(launch_table: list[dict[str, Any]]) -> bool:
    return any(r.get("supply_kpa") is not None for r in launch_table)


def table_rows(launch_table: list[dict[str, Any]]) -> list[tuple[str, ...]]:
    """Formatted cells of each ``launch_table`` row (see calibration.json)."""
    rows = []
    lead = _by_supply(launch_table)
    for r in launch_table:
        mean, sd = r.get("measured_mean_mm"), r.get("measured_sd_mm")
        measured = "-" if mean is None else f"{mean:.1f} +- {_fmt(sd, '.1f')}"
        rows.append(
            (
                *((_fmt(r.get("supply_kpa"), ".1f"),) if lead else ()),
                _fmt(r.get("percent_open"), ".0f"),
                f"{r['angle_deg']:g}",
                str(r.get("n", 0)),
                measured,
                _fmt(r.get("predicted_mm"), ".1f"),
                _fmt(r.get("error_percent"), "+.1f"),
            )
        )
    return rows


def no_flight_note(document: dict[str, Any]) -> str | None:
    """One line saying where the model's height formula went negative (no flight)."""
    curve = document["height_curve"]
    raw = curve.get("height_raw_mm")
    if raw is None:
        return None
    spans = negative_spans(np.asarray(curve["angle_deg"]), np.asarray(raw))
    formula = "eq. 3" if document.get("model") == "paper" else "the model's height formula"
    return (
        f"note: {formula} is negative (the payload never leaves the plate) at "
        f"{spans_text(spans)}; predicted as 0 mm (no flight), raw values in "
        "height_curve.height_raw_mm"
    )


def format_table(launch_table: list[dict[str, Any]]) -> str:
    """Plain-text, column-aligned Table I (error % = (model - measured) / measured)."""
    rows = [header(launch_table), *table_rows(launch_table)]
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
    lines = ["  ".join(cell.rjust(w) for cell, w in zip(row, widths, strict=True)) for row in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines) + "\n"


def markdown_table(launch_table: list[dict[str, Any]]) -> str:
    """The same table as GitHub-flavoured Markdown."""
    cols = header(launch_table)
    out = ["| " + " | ".join(cols) + " |", "|" + "---:|" * len(cols)]
    out += ["| " + " | ".join(row) + " |" for row in table_rows(launch_table)]
    return "\n".join(out) + "\n"
