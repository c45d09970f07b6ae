"""Append imported trials to a dataset's ``contraction.csv``, atomically and once per file.

Why a separate step: every imported file becomes one trial, and the rows must
obey the same rules the loader enforces (docs/DATASET.md: monotone time, at
least 5 frames, the setting inside the rig's range), or the next ``host
calibrate`` would refuse the whole dataset. So the new rows are checked, the
complete new file is checked again with the loader's own contraction rules,
and only then are files replaced (temp file + rename, :mod:`host.atomic`).

Provenance lives in a sidecar ``imports.json`` next to the data (not a contract
file, so it does not change the dataset hash): one record per imported file
with its sha256, so importing the same export twice is refused unless
``--force``. A record whose trial is no longer in ``contraction.csv`` (the rows
were deleted by hand, or a write was interrupted) no longer blocks a re-import.
The sidecar is written first and restored if the CSV write fails.
"""

from __future__ import annotations

import csv
import datetime as dt
import io
import json
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from host import atomic
from host.dataset.csvtable import read_text
from host.dataset.load import MIN_FRAMES_PER_TRIAL, VALVES, load_contraction
from host.dataset.rigfile import MM
from host.dataset.types import ContractionData, Rig
from host.errors import InputError

SIDECAR = "imports.json"
CONTRACTION = "contraction.csv"
HEADER = ("valve", "setting", "trial", "time_s", "displacement_mm")


@dataclass(frozen=True)
class NewTrial:
    """One imported file's frames, ready to append (time zero applied, SI units)."""

    source: str
    sha256: str
    time_s: NDArray[np.float64]
    displacement_m: NDArray[np.float64]
    source_lines: NDArray[np.int64]
    provenance: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Plan:
    """The complete new ``contraction.csv`` and sidecar, and the trial number of each file."""

    contraction_path: Path
    contraction_text: str
    sidecar_path: Path
    sidecar_text: str
    trials: list[int]


def setting_text(setting: float) -> str:
    """The setting as written: shortest text that reads back as the same float."""
    text = repr(float(setting))
    return text[:-2] if text.endswith(".0") else text


def check_setting(rig: Rig, valve: str, setting: float) -> None:
    """The loader's range rules for a setting, reported against the command-line option."""
    if valve not in VALVES:
        raise InputError(f"--valve must be 'orifice' or 'sofd', got {valve!r}")
    if valve == "orifice":
        bore_mm = rig.orifice_bore_radius_m / MM
        if not 0 <= setting <= bore_mm * (1 + 1e-9):
            raise InputError(
                f"--setting {setting:g}: an orifice radius must be 0..{bore_mm:g} mm "
                "(rig.toml [orifice_meter] bore_radius_mm)"
            )
    elif not rig.servo_min_deg <= setting <= rig.servo_max_deg:
        raise InputError(
            f"--setting {setting:g}: a SOFD angle must be {rig.servo_min_deg:g}.."
            f"{rig.servo_max_deg:g} deg (rig.toml [sofd])"
        )


def _key_setting(valve: str, setting: float) -> float:
    """The setting as the loader stores it in :class:`Trial` (orifice radii in m)."""
    return float(setting_text(setting)) * MM if valve == "orifice" else float(setting_text(setting))


def _load_sidecar(path: Path) -> list[dict[str, Any]]:
    if not path.exists():
        return []
    try:
        doc = json.loads(read_text(path))
    except json.JSONDecodeError as exc:
        raise InputError(f"not valid JSON ({exc.msg})", file=path, line=exc.lineno) from None
    records = doc.get("imports") if isinstance(doc, dict) else None
    if not isinstance(records, list) or not all(isinstance(r, dict) for r in records):
        raise InputError("expected an object with an 'imports' list", file=path, line=1)
    return records


def _check_frames(trial: NewTrial) -> None:
    """At least 5 frames and strictly increasing time, named by source file and row."""
    n = trial.time_s.size
    if n < MIN_FRAMES_PER_TRIAL:
        line = int(trial.source_lines[0]) if n else None
        raise InputError(
            f"only {n} usable frames; a trial needs at least {MIN_FRAMES_PER_TRIAL}",
            file=trial.source,
            line=line,
        )
    back = np.flatnonzero(np.diff(trial.time_s) <= 0)
    if back.size:
        i = int(back[0]) + 1
        raise InputError(
            f"time {trial.time_s[i]:.6g} s does not increase after {trial.time_s[i - 1]:.6g} s; "
            "expected increasing time stamps",
            file=trial.source,
            line=int(trial.source_lines[i]),
        )
    if not (np.all(np.isfinite(trial.time_s)) and np.all(np.isfinite(trial.displacement_m))):
        raise InputError("non-finite time or displacement", file=trial.source)


def _format(value: float, digits: int) -> str:
    text = f"{value:.{digits}f}"
    return text[1:] if text.startswith("-") and float(text) == 0 else text


def plan(
    dataset: Path,
    rig: Rig,
    valve: str,
    setting: float,
    new: list[NewTrial],
    *,
    trial: int | None = None,
    force: bool = False,
    now: dt.datetime | None = None,
) -> Plan:
    """Check everything and build the new files' text; writes nothing."""
    check_setting(rig, valve, setting)
    path = dataset / CONTRACTION
    existing_text = read_text(path) if path.exists() else ""
    existing = load_contraction(path, rig) if path.exists() else ContractionData(())
    key = _key_setting(valve, setting)
    present = {t.key for t in existing.trials}
    taken = sorted(t.trial for t in existing.select(valve, key))
    label = f"{valve} setting {setting_text(setting)}"

    if trial is not None:
        if trial < 1:
            raise InputError(f"--trial must be a whole number >= 1, got {trial}")
        numbers = list(range(trial, trial + len(new)))
        clash = [n for n in numbers if n in taken]
        if clash:
            free = max(taken) + 1
            raise InputError(
                f"--trial {clash[0]} is taken for {label} in {path} (trials "
                f"{', '.join(map(str, taken))}); the next free trial is {free}"
            )
    else:
        start = max(taken) + 1 if taken else 1
        numbers = list(range(start, start + len(new)))

    sidecar = dataset / SIDECAR
    records = _load_sidecar(sidecar)
    live = {}
    for record in records:
        k = (record.get("valve"), record.get("setting_key"), record.get("trial"))
        if k in present and isinstance(record.get("sha256"), str):
            live.setdefault(record["sha256"], record)
    seen: dict[str, str] = {}
    for item in new:
        if not force and item.sha256 in live:
            old = live[item.sha256]
            raise InputError(
                f"already imported into {dataset} as trial {old.get('trial')} "
                f"({old.get('valve')} setting {old.get('setting')}, {old.get('imported_at')}; "
                f"sha256 {item.sha256[:12]}...); pass --force to import it again",
                file=item.source,
            )
        if not force and item.sha256 in seen:
            raise InputError(
                f"same content as {seen[item.sha256]} in this command; pass --force to import both",
                file=item.source,
            )
        seen[item.sha256] = item.source
        _check_frames(item)

    if "\r\n" in existing_text:
        newline = "\r\n"
    elif "\r" in existing_text and "\n" not in existing_text:
        newline = "\r"
    else:
        newline = "\n"
    if existing_text.strip():
        header_line = next(line for line in existing_text.splitlines() if line.strip())
        columns = [c.strip().lower() for c in next(csv.reader([header_line]))]
        text = existing_text if existing_text.endswith(("\n", "\r")) else existing_text + newline
    else:
        columns = list(HEADER)
        text = ",".join(HEADER) + newline
    first_new_line = text.count(newline) + 1
    buffer = io.StringIO()
    mapping: list[tuple[str, int]] = []
    for number, item in zip(numbers, new, strict=True):
        cells = {"valve": valve, "setting": setting_text(setting), "trial": str(number)}
        for t, d, line in zip(item.time_s, item.displacement_m, item.source_lines, strict=True):
            cells["time_s"] = _format(float(t), 6)
            cells["displacement_mm"] = _format(float(d) / MM, 4)
            buffer.write(",".join(cells.get(c, "") for c in columns) + newline)
            mapping.append((item.source, int(line)))
    text += buffer.getvalue()
    if path.exists() and path.read_bytes().startswith(b"\xef\xbb\xbf"):
        text = "\ufeff" + text  # keep the user's byte-order mark; the loader accepts it

    _check_combined(text, rig, first_new_line, mapping, path)

    stamp = (now or dt.datetime.now(dt.UTC)).replace(microsecond=0).isoformat()
    for number, item in zip(numbers, new, strict=True):
        records.append(
            {
                "sha256": item.sha256,
                "file": Path(item.source).name,
                "valve": valve,
                "setting": setting_text(setting),
                "setting_key": key,
                "trial": number,
                "rows": int(item.time_s.size),
                "imported_at": stamp,
                **item.provenance,
            }
        )
    sidecar_text = json.dumps({"version": 1, "imports": records}, indent=2) + "\n"
    return Plan(path, text, sidecar, sidecar_text, numbers)


def _check_combined(
    text: str, rig: Rig, first_new_line: int, mapping: list[tuple[str, int]], path: Path
) -> None:
    """Run the loader's contraction rules on the text we are about to write.

    An error in the new rows is reported against the tracker's file and row it came
    from; one in the old rows against the dataset's own file.
    """
    with tempfile.TemporaryDirectory(prefix="tracking-import-") as tmp:
        candidate = Path(tmp) / CONTRACTION
        candidate.write_text(text, encoding="utf-8", newline="")
        try:
            load_contraction(candidate, rig)
        except InputError as exc:
            if exc.line is not None and exc.line >= first_new_line:
                index = exc.line - first_new_line
                if 0 <= index < len(mapping):
                    source, line = mapping[index]
                    raise InputError(
                        f"the imported row would break contraction.csv: {exc.message}",
                        file=source,
                        line=line,
                    ) from None
            raise InputError(exc.message, file=path, line=exc.line, column=exc.column) from None


def commit(plan: Plan) -> None:
    """Write the sidecar, then the CSV (both atomically); undo the sidecar if the CSV fails."""
    old = plan.sidecar_path.read_bytes() if plan.sidecar_path.exists() else None
    atomic.write_text(plan.sidecar_path, plan.sidecar_text)
    try:
        atomic.write_text(plan.contraction_path, plan.contraction_text)
    except BaseException:
        if old is None:
            plan.sidecar_path.unlink(missing_ok=True)
        else:
            atomic.write_bytes(plan.sidecar_path, old)
        raise
