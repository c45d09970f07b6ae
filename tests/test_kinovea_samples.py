"""Sample Kinovea exports written by the tests, from a known synthetic contraction.

Every format the importer reads is produced here from the same truth: a marker
that sits primed (extended by ``STROKE_MM``), is exhausted at ``T_EXHAUST_S``
and then contracts exponentially to rest, filmed at the rig's 960 Hz. The
writers follow the layouts Kinovea uses (quoted cells, locale separators, the
kinematics dialog's millisecond column, stacked XLSX blocks); they are the
tests' own code, not Kinovea's. The tests in this file check the writers
themselves, so a broken fixture fails loudly here instead of obscurely elsewhere.
"""

from __future__ import annotations

import math
import zipfile
from dataclasses import dataclass
from pathlib import Path
from xml.sax.saxutils import escape

import numpy as np

FPS = 960.0
STROKE_MM = 42.5
TAU_S = 0.05
T_EXHAUST_S = 0.1  # on the file's time axis
N_FRAMES = 480  # 0.5 s: long enough for the tube to settle
MM_PER_PX = 0.25
REST_PX = (412.0, 300.0)
ANGLE_DEG = -97.0  # direction of extension in image coordinates (mostly up the image)


@dataclass(frozen=True)
class Truth:
    """The synthetic run: frame times, true displacement, marker positions."""

    time_s: np.ndarray
    displacement_mm: np.ndarray
    x_px: np.ndarray
    y_px: np.ndarray

    def x_mm(self) -> np.ndarray:
        return self.x_px * MM_PER_PX

    def y_mm(self) -> np.ndarray:
        return self.y_px * MM_PER_PX


def truth(
    *,
    noise_px: float = 0.05,
    seed: int = 1,
    t_exhaust_s: float = T_EXHAUST_S,
    n_frames: int = N_FRAMES,
    first_frame: int = 0,
) -> Truth:
    """Marker positions of one contraction (seeded noise, pixels)."""
    rng = np.random.default_rng(seed)
    t = (first_frame + np.arange(n_frames)) / FPS
    d = np.where(t < t_exhaust_s, STROKE_MM, STROKE_MM * np.exp(-(t - t_exhaust_s) / TAU_S))
    u = np.array([math.cos(math.radians(ANGLE_DEG)), math.sin(math.radians(ANGLE_DEG))])
    x = REST_PX[0] + d / MM_PER_PX * u[0] + rng.normal(0, noise_px, t.size)
    y = REST_PX[1] + d / MM_PER_PX * u[1] + rng.normal(0, noise_px, t.size)
    return Truth(t, d, x, y)


def _num(value: float, decimal: str) -> str:
    text = repr(float(value))
    return text.replace(".", decimal)


def _row(cells: list[str], sep: str, quote: bool) -> str:
    if quote:
        cells = ['"' + c.replace('"', '""') + '"' if c != "" else "" for c in cells]
    return sep.join(cells)


def trajectory_csv(
    path: Path,
    tracks: dict[str, tuple[np.ndarray, np.ndarray]],
    time_s: np.ndarray,
    *,
    decimal: str = ".",
    sep: str = ",",
    quote: bool = True,
    time_format: str = "seconds",
    drop: dict[str, list[int]] | None = None,
    newline: str = "\r\n",
) -> Path:
    """Kinovea's trajectory CSV: ``Time`` then ``<object>/<point>/X``/``Y``; empty = missing."""
    header = ["Time"]
    for name in tracks:
        header += [f"{name}/X", f"{name}/Y"]
    lines = [_row(header, sep, quote)]
    drop = drop or {}
    for i, t in enumerate(time_s):
        if time_format == "seconds":
            # Kinovea's classic time code: seconds rounded to whole milliseconds.
            cells = [_num(round(t * 1e3) / 1e3, decimal)]
        elif time_format == "exact":
            cells = [_num(t, decimal)]
        elif time_format == "ms":
            cells = [_num(t * 1e3, decimal)]
        elif time_format == "timecode":
            cells = [timecode(t, decimal)]
        elif time_format == "frames":
            cells = [str(round(t * FPS))]
        else:
            raise ValueError(time_format)
        for name, (x, y) in tracks.items():
            if i in drop.get(name, []):
                cells += ["", ""]
            else:
                cells += [_num(x[i], decimal), _num(y[i], decimal)]
        lines.append(_row(cells, sep, quote))
    path.write_bytes((newline.join(lines) + newline).encode("utf-8"))
    return path


def timecode(t: float, decimal: str = ".") -> str:
    """``h:mm:ss.xxxxx`` as Kinovea's classic time code shows it (extra digits kept)."""
    sign = "-" if t < 0 else ""
    t = abs(t)
    h, rem = divmod(t, 3600.0)
    m, s = divmod(rem, 60.0)
    return f"{sign}{int(h)}:{int(m):02d}:{s:09.6f}".replace(".", decimal)


def kinematics_csv(
    path: Path,
    series: dict[str, np.ndarray],
    time_s: np.ndarray,
    *,
    decimal: str = ".",
    sep: str = ",",
    quote: bool = True,
    title: str = "Time (ms)",
) -> Path:
    """The kinematics dialog's CSV: time in whole ms, one column per trajectory."""
    lines = [_row([title, *series], sep, quote)]
    for i, t in enumerate(time_s):
        cells = [str(round(t * 1e3))] + [_num(v[i], decimal) for v in series.values()]
        lines.append(_row(cells, sep, quote))
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def _col(index: int) -> str:
    out = ""
    while index:
        index, rem = divmod(index - 1, 26)
        out = chr(65 + rem) + out
    return out


def xlsx(
    path: Path,
    blocks: list[tuple[str, np.ndarray, dict[str, tuple[np.ndarray, np.ndarray]]]],
    *,
    length_unit: str = "mm",
    time_unit: str = "ms",
    preamble: bool = True,
    shared_strings: bool = True,
) -> Path:
    """An XLSX with Kinovea's layout: optional key-image section, then stacked trajectory blocks.

    ``blocks`` is [(object name, times in s, {point: (x, y)})]; NaN coordinates are
    left as empty cells. Times are written in ``time_unit``.
    """
    rows: dict[int, dict[int, str | float]] = {}
    r = 2
    if preamble:
        rows[r] = {1: "Key images"}
        rows[r + 1] = {1: "Name", 2: f"Time ({time_unit})"}
        rows[r + 2] = {1: "exhaust?", 2: 100.0}
        r += 3 + 2
    scale = {"ms": 1e3, "s": 1.0}[time_unit]
    for name, times, points in blocks:
        rows[r] = {1: name}
        rows[r + 1] = {}
        rows[r + 2] = {1: f"Time ({time_unit})"}
        col = 2
        for point in points:
            rows[r + 1][col] = point
            rows[r + 2][col] = f"X ({length_unit})"
            rows[r + 2][col + 1] = f"Y ({length_unit})"
            col += 2
        for i, t in enumerate(times):
            row: dict[int, str | float] = {1: float(t * scale)}
            col = 2
            for x, y in points.values():
                if np.isfinite(x[i]):
                    row[col] = float(x[i])
                if np.isfinite(y[i]):
                    row[col + 1] = float(y[i])
                col += 2
            rows[r + 3 + i] = row
        r += len(times) + 3 + 2

    strings: list[str] = []
    index: dict[str, int] = {}

    def cell(ref: str, value: str | float) -> str:
        if isinstance(value, str):
            if shared_strings:
                if value not in index:
                    index[value] = len(strings)
                    strings.append(value)
                return f'<c r="{ref}" t="s"><v>{index[value]}</v></c>'
            return f'<c r="{ref}" t="inlineStr"><is><t>{escape(value)}</t></is></c>'
        return f'<c r="{ref}"><v>{value!r}</v></c>'

    body = []
    for number in sorted(rows):
        cells = "".join(cell(f"{_col(c)}{number}", v) for c, v in sorted(rows[number].items()))
        body.append(f'<row r="{number}">{cells}</row>')
    ns = 'xmlns="http://schemas.openxmlformats.org/spreadsheetml/2006/main"'
    rel_ns = 'xmlns:r="http://schemas.openxmlformats.org/officeDocument/2006/relationships"'
    sheet = (
        f'<?xml version="1.0" encoding="UTF-8"?><worksheet {ns}><sheetData>'
        f"{''.join(body)}</sheetData></worksheet>"
    )
    workbook = (
        f'<?xml version="1.0" encoding="UTF-8"?><workbook {ns} {rel_ns}><sheets>'
        '<sheet name="Kinovea" sheetId="1" r:id="rId1"/></sheets></workbook>'
    )
    pkg = "http://schemas.openxmlformats.org/package/2006/relationships"
    office = "http://schemas.openxmlformats.org/officeDocument/2006/relationships"
    rels = (
        f'<?xml version="1.0" encoding="UTF-8"?><Relationships xmlns="{pkg}">'
        f'<Relationship Id="rId1" Type="{office}/worksheet" Target="worksheets/sheet1.xml"/>'
        f'<Relationship Id="rId2" Type="{office}/sharedStrings" Target="sharedStrings.xml"/>'
        "</Relationships>"
    )
    sst = "".join(f"<si><t>{escape(s)}</t></si>" for s in strings)
    shared = f'<?xml version="1.0" encoding="UTF-8"?><sst {ns} count="{len(strings)}">{sst}</sst>'
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("[Content_Types].xml", '<?xml version="1.0"?><Types/>')
        zf.writestr("xl/workbook.xml", workbook)
        zf.writestr("xl/_rels/workbook.xml.rels", rels)
        zf.writestr("xl/worksheets/sheet1.xml", sheet)
        if shared_strings:
            zf.writestr("xl/sharedStrings.xml", shared)
    return path


# --- the writers' own checks -------------------------------------------------------------


def test_truth_is_primed_then_settles():
    tr = truth(noise_px=0.0)
    assert tr.displacement_mm[0] == STROKE_MM
    assert tr.displacement_mm[-1] < 0.01 * STROKE_MM
    assert np.all(np.diff(tr.time_s) > 0)


def test_european_csv_uses_semicolons_and_commas(tmp_path):
    tr = truth()
    path = trajectory_csv(
        tmp_path / "eu.csv", {"m/p": (tr.x_px, tr.y_px)}, tr.time_s, decimal=",", sep=";"
    )
    second = path.read_text().splitlines()[1]
    assert second.count(";") == 2 and "," in second and "." not in second


def test_xlsx_is_a_zip_with_a_sheet(tmp_path):
    tr = truth()
    path = xlsx(tmp_path / "k.xlsx", [("Track", tr.time_s, {"p": (tr.x_mm(), tr.y_mm())})])
    with zipfile.ZipFile(path) as zf:
        assert "xl/worksheets/sheet1.xml" in zf.namelist()
