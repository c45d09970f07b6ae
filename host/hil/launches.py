"""Measured launch heights from a real rig, appended to a dataset's launch.csv.

This is how measurements flow back into ``host calibrate``: the harness fires a
JUMP, asks the operator (or any callable standing in for a sensor) for the
height the payload reached, and appends ``angle_deg, trial, height_mm,
sequence, supply_kpa, payload_g`` rows, in the existing file's column order
(columns it does not measure are left empty). The file is rewritten atomically
so an interrupted session never leaves half a row.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Callable, Sequence
from pathlib import Path

from host.atomic import write_text
from host.board import Board
from host.board.lines import format_tenths, parse_info
from host.errors import InputError

HEADER = ("angle_deg", "trial", "height_mm", "sequence", "supply_kpa", "payload_g")
Ask = Callable[[str], str]


def _existing(path: Path) -> tuple[str, list[str], list[dict[str, str]]]:
    """(text, column names, rows) of the current launch.csv; empty for a new file.

    Parsed once, BOM dropped and names stripped, as the dataset loader reads them."""
    if not path.is_file():
        return "", [], []
    text = path.read_text()
    reader = csv.DictReader(io.StringIO(text.lstrip("\ufeff")))
    names = [name.strip() for name in reader.fieldnames or []]
    reader.fieldnames = names
    return text, names, list(reader)


def record_launches(
    board: Board, dataset: Path, obstacles_tenths: Sequence[int], trials: int, ask: Ask
) -> int:
    """Run ``trials`` JUMPs per obstacle, ask for each height, append; returns rows added."""
    if not dataset.is_dir():
        raise InputError("not a dataset directory", file=dataset)
    path = dataset / "launch.csv"
    text, header, rows = _existing(path)
    if header and not set(HEADER[:3]) <= set(header):
        raise InputError(f"launch.csv lacks the columns {HEADER[:3]}", file=path)
    header = header or list(HEADER)
    info = parse_info(board.require("INFO?"))
    sequence = max((int(r.get("sequence") or 0) for r in rows), default=0)
    trial_of: dict[str, int] = {}
    for r in rows:
        trial_of[r["angle_deg"]] = max(trial_of.get(r["angle_deg"], 0), int(r["trial"] or 0))
    added: list[str] = []
    for obstacle in obstacles_tenths:
        for _ in range(trials):
            result = board.jump(format_tenths(obstacle))
            if not result.ok or result.chosen is None:
                raise InputError(f"JUMP {format_tenths(obstacle)} -> {result.reply.raw}")
            angle = format_tenths(result.chosen.angle_tenths)
            answer = ask(f"JUMP {format_tenths(obstacle)} mm at {angle} deg: height mm? ").strip()
            if not answer:
                continue
            try:
                height = float(answer)
            except ValueError:
                raise InputError(f"not a height in mm: {answer!r}") from None
            sequence += 1
            trial_of[angle] = trial_of.get(angle, 0) + 1
            cells = {
                "angle_deg": angle,
                "trial": str(trial_of[angle]),
                "height_mm": f"{height:.1f}",
                "sequence": str(sequence),
                "supply_kpa": format_tenths(info.supply_tenths),
                "payload_g": format_tenths(info.payload_tenths),
            }
            # in the file's own column order; a column the recorder does not
            # measure (primed_displacement_mm, a user's extra column) stays empty
            added.append(",".join(cells.get(name, "") for name in header))
    if added:
        if not text:
            text = ",".join(HEADER) + "\n"
        elif not text.endswith("\n"):
            text += "\n"
        write_text(path, text + "\n".join(added) + "\n")
    return len(added)
