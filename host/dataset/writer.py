"""Write a dataset directory in the contract format, with deterministic bytes.

Used by the virtual bench and by importers. Deterministic output matters: the
same inputs must give byte-identical files (so a dataset's hash identifies it and
the bench's seed reproduces it), hence fixed float formats per column, ``\\n``
line endings, no timestamps, and TOML keys in the order given. The whole
directory is staged and swapped in at once (:func:`host.atomic.directory`), so a
reader never sees a half-written dataset.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from host import atomic

TomlValue = str | int | float | bool
Column = tuple[str, Sequence[float] | np.ndarray, str]
"""(header name, values, printf format such as ``"%.3f"`` or ``"%d"``)."""


def _toml_value(value: TomlValue) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"non-finite value {value!r} cannot go into rig.toml")
        return repr(value)
    if isinstance(value, str):
        escaped = value.replace("\\", "\\\\").replace('"', '\\"')
        return f'"{escaped}"'
    raise TypeError(f"unsupported TOML value {value!r}")


def format_rig_toml(rig: Mapping[str, TomlValue | Mapping[str, TomlValue]]) -> str:
    """rig.toml text: top-level scalars first, then one ``[section]`` per mapping."""
    lines: list[str] = []
    for key, value in rig.items():
        if not isinstance(value, Mapping):
            lines.append(f"{key} = {_toml_value(value)}")
    for key, value in rig.items():
        if isinstance(value, Mapping):
            lines.append(f"[{key}]")
            lines.extend(f"{k} = {_toml_value(v)}" for k, v in value.items())
    return "\n".join(lines) + "\n"


def format_csv(columns: Sequence[Column]) -> str:
    """CSV text from equal-length columns, each with its own fixed format."""
    if not columns:
        raise ValueError("a CSV needs at least one column")
    n = len(columns[0][1])
    for name, values, _ in columns:
        if len(values) != n:
            raise ValueError(f"column {name!r} has {len(values)} rows, expected {n}")
    if n == 0:
        return ",".join(name for name, _, _ in columns) + "\n"
    arrays = []
    for name, values, fmt in columns:
        arr = np.asarray(values)
        if fmt.endswith("d"):
            arr = arr.astype(np.int64)
        is_float = fmt[-1] in "fge"
        if is_float and not np.all(np.isfinite(arr.astype(float))):
            raise ValueError(f"column {name!r} holds NaN or infinity")
        formatted = np.char.mod(fmt, arr)
        if is_float:
            # "-0.000" and "0.000" must not both appear for the same value.
            zero = fmt % 0.0
            formatted = np.where(formatted == "-" + zero, zero, formatted)
        arrays.append(formatted)
    body = arrays[0]
    for arr in arrays[1:]:
        body = np.char.add(np.char.add(body, ","), arr)
    header = ",".join(name for name, _, _ in columns)
    return header + "\n" + "\n".join(body.tolist()) + "\n"


def write_dataset(
    out_dir: str | Path,
    *,
    rig: Mapping[str, TomlValue | Mapping[str, TomlValue]],
    tables: Mapping[str, Sequence[Column]],
    extra_files: Mapping[str, str] | None = None,
) -> Path:
    """Write rig.toml, each ``tables[name]`` CSV and any extra text files, atomically.

    ``out_dir`` is replaced as a whole: either the old directory or the complete
    new one exists at any moment.
    """
    out = Path(out_dir)
    with atomic.directory(out) as staging:
        staging.chmod(0o755)  # mkdtemp makes it private; a dataset is for everyone to read
        (staging / "rig.toml").write_bytes(format_rig_toml(rig).encode("utf-8"))
        for name, columns in tables.items():
            (staging / name).write_bytes(format_csv(columns).encode("utf-8"))
        for name, text in (extra_files or {}).items():
            (staging / name).write_bytes(text.encode("utf-8"))
    return out
