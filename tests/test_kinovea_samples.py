"""Sample Kinovea exports written by the tests, from a known synthetic contraction.

Every format the importer reads is produced here from the same truth: a marker
that sits primed (extended by ``STROKE_MM``), is exhausted at ``T_EXHAUST_S``
and then contracts exponentially to rest, filmed at the rig's 960 Hz. The
writers are the tests' own code, written to the layouts Kinovea's exporters
produce (read in its public source, not copied):

- numbers as .NET formats them: a float with 7 significant digits (2023.1+),
  a double with 15 (0.9.x), a JSON float as its shortest round trip;
- times as Kinovea computes them for each time code: the classic code rounds to
  whole milliseconds (and the CSV keeps one row per rounded time, so frames
  merge above 1000 fps); 2025.2 writes unrounded seconds; frames, milliseconds,
  microseconds, hundredths of minutes, ten-thousandths of hours, timestamps;
- CRLF line ends (Windows ``File.WriteAllLines``), quoted CSV cells, the list
  separator ``;`` when the decimal mark is ``,``;
- the XLSX's ``x:``-prefixed SpreadsheetML, key-image and ``Positions``
  sections above the trajectory blocks, ``Time (s)`` by default;
- Kinovea 0.9's Excel 2003 XML, XHTML and Gnuplot text from its stylesheets,
  with time codes ``0:00:00:104`` and two-decimal coordinates.

The one file Kinovea does not write, a trajectory CSV with text time codes, is
:func:`hand_edited_timecode_csv`. The tests at the end check the writers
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
CRLF = "\r\n"
TIME_SYMBOLS = {
    "classic": "s",
    "classic_2025": "s",
    "frames": "F",
    "ms": "ms",
    "us": "μs",
    "min/100": "min/100",
    "hour/10000": "hour/10000",
    "timestamps": "ts",
}
TICKS_PER_FRAME = 512  # a video stream's timestamps per frame (Timestamps time code)


@dataclass(frozen=True)
class Truth:
    """The synthetic run: frame numbers, frame times, true displacement, marker positions."""

    frames: np.ndarray
    fps: float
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
    fps: float = FPS,
    tau_s: float = TAU_S,
) -> Truth:
    """Marker positions of one contraction (seeded noise, pixels); frames from the time origin."""
    rng = np.random.default_rng(seed)
    frames = first_frame + np.arange(n_frames)
    t = frames / fps
    d = np.where(t < t_exhaust_s, STROKE_MM, STROKE_MM * np.exp(-(t - t_exhaust_s) / tau_s))
    u = np.array([math.cos(math.radians(ANGLE_DEG)), math.sin(math.radians(ANGLE_DEG))])
    x = REST_PX[0] + d / MM_PER_PX * u[0] + rng.normal(0, noise_px, t.size)
    y = REST_PX[1] + d / MM_PER_PX * u[1] + rng.normal(0, noise_px, t.size)
    return Truth(frames, fps, t, d, x, y)


# --- numbers as .NET writes them ------------------------------------------------------------


def f32(value: float) -> float:
    """The value a C# ``float`` holds."""
    return float(np.float32(value))


def g7(value: float, decimal: str = ".") -> str:
    """A C# float's ``ToString()`` on .NET Framework: 7 significant digits, shortest form."""
    return f"{f32(value):.7G}".replace(".", decimal)


def g15(value: float, decimal: str = ".") -> str:
    """A C# double's ``ToString()`` on .NET Framework: 15 significant digits."""
    return f"{value:.15G}".replace(".", decimal)


def json_float(value: float) -> str:
    """Newtonsoft's ``WriteValue(float)``: shortest round trip, always with a decimal point."""
    if math.isnan(value):
        return "NaN"
    text = str(np.float32(value))
    return text if any(c in text for c in ".eEn") else text + ".0"


# --- times as Kinovea computes them -----------------------------------------------------------


def kinovea_times(frames: np.ndarray, fps: float, code: str = "classic") -> np.ndarray:
    """The number Kinovea 2023+ exports for each frame (relative to the time origin)."""
    ms = frames * (1000.0 / fps)
    values = {
        "classic": lambda: np.round(ms) / 1000.0,  # Math.Round: half to even, as numpy
        "classic_2025": lambda: ms / 1000.0,
        "frames": lambda: frames.astype(np.float64),
        "ms": lambda: ms,
        "us": lambda: ms * 1000.0,
        "min/100": lambda: np.round(ms) / 600.0,
        "hour/10000": lambda: np.round(ms) / 360.0,
        "timestamps": lambda: (frames + 100).astype(np.float64) * TICKS_PER_FRAME,
    }[code]()
    return np.array([f32(v) for v in values])


def timecode09(seconds: float, fps: float) -> str:
    """Kinovea 0.9's classic time code: h:mm:ss:cc, or :ccc at 100 fps and more (rounded)."""
    thousandths = fps >= 100
    sign = "- " if seconds < 0 else ""
    ms = round(abs(seconds) * 1000.0)
    h, rest = divmod(ms, 3_600_000)
    m, rest = divmod(rest, 60_000)
    s, frac = divmod(rest, 1000)
    fraction = f"{frac:03d}" if thousandths else f"{frac // 10:02d}"
    return f"{sign}{h}:{m:02d}:{s:02d}:{fraction}"


def display_time(seconds: float) -> str:
    """The time Kinovea 2023+ shows (and names an untitled key image by): h:mm:ss.cc."""
    h, rest = divmod(seconds, 3600.0)
    m, s = divmod(rest, 60.0)
    return f"{int(h)}:{int(m):02d}:{s:05.2f}"


def timecode(t: float, decimal: str = ".") -> str:
    """``h:mm:ss.xxxxxx``: a time code as a person types it (not written by Kinovea)."""
    sign = "-" if t < 0 else ""
    t = abs(t)
    h, rem = divmod(t, 3600.0)
    m, s = divmod(rem, 60.0)
    return f"{sign}{int(h)}:{int(m):02d}:{s:09.6f}".replace(".", decimal)


# --- Kinovea 2023+ writers ----------------------------------------------------------------


def _quoted(cells: list[str], sep: str) -> str:
    return sep.join('"' + c.replace('"', '""') + '"' if c != "" else "" for c in cells)


def _separator(decimal: str) -> str:
    """Kinovea's CSV list separator: the locale's (',' here), ';' when the decimal mark is ','."""
    return ";" if decimal == "," else ","


def trajectory_csv(
    path: Path,
    tracks: dict[str, tuple[np.ndarray, np.ndarray]],
    tr: Truth,
    *,
    code: str = "classic",
    decimal: str = ".",
    drop: dict[str, list[int]] | None = None,
    bom: bool = True,
) -> Path:
    """*Export to spreadsheet > CSV*: one table keyed by time, the last frame kept per key."""
    sep = _separator(decimal)
    times = kinovea_times(tr.frames, tr.fps, code)
    header = ["Time"]
    for name in tracks:
        header += [f"{name}/X", f"{name}/Y"]
    table: dict[float, list[float]] = {}
    for col, (name, (x, y)) in enumerate(tracks.items()):
        for i, t in enumerate(times):
            row = table.setdefault(t, [t] + [math.nan] * (2 * len(tracks)))
            if i in (drop or {}).get(name, []):
                continue
            row[1 + 2 * col], row[2 + 2 * col] = f32(x[i]), f32(y[i])
    lines = [_quoted(header, sep)]
    for t in sorted(table):
        lines.append(_quoted(["" if math.isnan(v) else g7(v, decimal) for v in table[t]], sep))
    text = CRLF.join(lines) + CRLF
    path.write_bytes((b"\xef\xbb\xbf" if bom else b"") + text.encode("utf-8"))
    return path


def kinematics_csv(
    path: Path,
    series: dict[str, np.ndarray],
    tr: Truth,
    *,
    version: str = "2023",
    decimal: str = ".",
    title: str = "Time (ms)",
) -> Path:
    """The kinematics dialog's *Export data*: whole ms, one row per rounded ms (last kept).

    2023+: quoted cells, floats with 7 digits. 0.9.x: plain cells, doubles with 15 digits.
    """
    ms = np.round(tr.frames * (1000.0 / tr.fps))
    table: dict[float, list[float]] = {}
    for col, values in enumerate(series.values()):
        for t, v in zip(ms, values, strict=True):
            table.setdefault(float(t), [float(t)] + [math.nan] * len(series))[1 + col] = v
    if version == "0.9":
        lines = [",".join([title, *series])]
        lines += [",".join([str(int(t))] + [g15(v) for v in table[t][1:]]) for t in sorted(table)]
    else:
        sep = _separator(decimal)
        lines = [_quoted([title, *series], sep)]
        lines += [_quoted([g7(v, decimal) for v in table[t]], sep) for t in sorted(table)]
    path.write_text(CRLF.join(lines) + CRLF, encoding="utf-8", newline="")
    return path


def hand_edited_timecode_csv(
    path: Path, tracks: dict[str, tuple[np.ndarray, np.ndarray]], tr: Truth, *, decimal: str = "."
) -> Path:
    """A trajectory CSV whose times someone retyped as time codes: Kinovea never writes this."""
    sep = _separator(decimal)
    lines = [_quoted(["Time"] + [f"{n}/{a}" for n in tracks for a in "XY"], sep)]
    for i, t in enumerate(tr.time_s):
        cells = [timecode(t, decimal)]
        for x, y in tracks.values():
            cells += [g7(x[i], decimal), g7(y[i], decimal)]
        lines.append(_quoted(cells, sep))
    path.write_text(CRLF.join(lines) + CRLF, encoding="utf-8", newline="")
    return path


def _col(index: int) -> str:
    out = ""
    while index:
        index, rem = divmod(index - 1, 26)
        out = chr(65 + rem) + out
    return out


Block = tuple[str, Truth, dict[str, tuple[np.ndarray, np.ndarray]]]


def xlsx(
    path: Path,
    blocks: list[Block],
    *,
    length_unit: str = "mm",
    code: str = "classic",
    key_images: bool = True,
    positions: bool = True,
    shared_strings: bool = True,
) -> Path:
    """*Export to spreadsheet > XLSX*: sections from row 2, two blank rows after each.

    Key images (named by their time code, as Kinovea names an untitled key image)
    and a ``Positions`` section come first; then per trajectory: its name, its
    point names, ``Time (s)`` / ``X (mm)`` / ``Y (mm)``, one row per frame. NaN
    coordinates are left as empty cells.
    """
    symbol = TIME_SYMBOLS[code]
    rows: dict[int, dict[int, str | float]] = {}
    r = 2
    first = blocks[0][1]
    exhaust_frame = round(T_EXHAUST_S * first.fps)
    if key_images:
        rows[r] = {1: "Key images"}
        rows[r + 1] = {1: "Name", 2: f"Time ({symbol})"}
        t_key = kinovea_times(np.array([exhaust_frame]), first.fps, code)[0]
        rows[r + 2] = {1: display_time(exhaust_frame / first.fps), 2: t_key}
        r += 1 + 2 + 2
    if positions:
        rows[r] = {1: "Positions"}
        rows[r + 1] = {
            1: "Name",
            2: f"Time ({symbol})",
            3: f"X ({length_unit})",
            4: f"Y ({length_unit})",
        }
        rows[r + 2] = {1: "Marker 1", 2: kinovea_times(np.array([0]), first.fps, code)[0]}
        rows[r + 2].update({3: 10.5, 4: 20.25})
        r += 1 + 2 + 2
    for name, tr, points in blocks:
        times = kinovea_times(tr.frames, tr.fps, code)
        rows[r] = {1: name}
        rows[r + 1] = {}
        rows[r + 2] = {1: f"Time ({symbol})"}
        col = 2
        for point in points:
            rows[r + 1][col] = point
            rows[r + 2][col] = f"X ({length_unit})"
            rows[r + 2][col + 1] = f"Y ({length_unit})"
            col += 2
        for i, t in enumerate(times):
            row: dict[int, str | float] = {1: float(t)}
            col = 2
            for x, y in points.values():
                if np.isfinite(x[i]):
                    row[col] = f32(x[i])
                if np.isfinite(y[i]):
                    row[col + 1] = f32(y[i])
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
                return f'<x:c r="{ref}" t="s"><x:v>{index[value]}</x:v></x:c>'
            return f'<x:c r="{ref}" t="inlineStr"><x:is><x:t>{escape(value)}</x:t></x:is></x:c>'
        return f'<x:c r="{ref}" s="7"><x:v>{g7(value)}</x:v></x:c>'

    body = []
    for number in sorted(rows):
        cells = "".join(cell(f"{_col(c)}{number}", v) for c, v in sorted(rows[number].items()))
        body.append(f'<x:row r="{number}">{cells}</x:row>')
    ns = 'xmlns:x="http://schemas.openxmlformats.org/spreadsheetml/2006/main"'
    rel_ns = 'xmlns:r="http://schemas.openxmlformats.org/officeDocument/2006/relationships"'
    sheet = (
        f'<?xml version="1.0" encoding="utf-8"?><x:worksheet {ns}><x:sheetData>'
        f"{''.join(body)}</x:sheetData></x:worksheet>"
    )
    workbook = (
        f'<?xml version="1.0" encoding="utf-8"?><x:workbook {ns} {rel_ns}><x:sheets>'
        '<x:sheet name="Sheet1" sheetId="1" r:id="rId1"/></x:sheets></x:workbook>'
    )
    pkg = "http://schemas.openxmlformats.org/package/2006/relationships"
    office = "http://schemas.openxmlformats.org/officeDocument/2006/relationships"
    rels = (
        f'<?xml version="1.0" encoding="utf-8"?><Relationships xmlns="{pkg}">'
        f'<Relationship Id="rId1" Type="{office}/worksheet" Target="/xl/worksheets/sheet1.xml"/>'
        f'<Relationship Id="rId2" Type="{office}/sharedStrings" Target="/xl/sharedStrings.xml"/>'
        "</Relationships>"
    )
    sst = "".join(f"<x:si><x:t>{escape(s)}</x:t></x:si>" for s in strings)
    shared = (
        f'<?xml version="1.0" encoding="utf-8"?><x:sst {ns} count="{len(strings)}">{sst}</x:sst>'
    )
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("[Content_Types].xml", '<?xml version="1.0"?><Types/>')
        zf.writestr("xl/workbook.xml", workbook)
        zf.writestr("xl/_rels/workbook.xml.rels", rels)
        zf.writestr("xl/worksheets/sheet1.xml", sheet)
        if shared_strings:
            zf.writestr("xl/sharedStrings.xml", shared)
    return path


def _json(value: object, indent: int = 0) -> str:
    """Newtonsoft's indented layout (two spaces, one value per line), floats as C# floats."""
    pad, inner = "  " * indent, "  " * (indent + 1)
    if isinstance(value, dict):
        if not value:
            return "{}"
        items = [f'{inner}"{k}": {_json(v, indent + 1)}' for k, v in value.items()]
        return "{" + CRLF + ("," + CRLF).join(items) + CRLF + pad + "}"
    if isinstance(value, list):
        if not value:
            return "[]"
        items = [inner + _json(v, indent + 1) for v in value]
        return "[" + CRLF + ("," + CRLF).join(items) + CRLF + pad + "]"
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, bool) or value is None:
        return {True: "true", False: "false", None: "null"}[value]
    if isinstance(value, int):
        return str(value)
    return json_float(float(value))  # type: ignore[arg-type]


def json_export(
    path: Path,
    blocks: list[Block],
    *,
    capture_fps: float = FPS,
    video_fps: float = 30.0,
    code: str = "classic",
    length_unit: str = "mm",
) -> Path:
    """*Export to spreadsheet > JSON* (2023.1+): metadata, then data with time series."""
    symbol = TIME_SYMBOLS[code]
    series = []
    for name, tr, points in blocks:
        series.append(
            {
                "name": name,
                "timeUnit": symbol,
                "dataUnit": length_unit,
                "time": [float(t) for t in kinovea_times(tr.frames, tr.fps, code)],
                "data": {
                    p: [[float(a), float(b)] for a, b in zip(x, y, strict=True)]
                    for p, (x, y) in points.items()
                },
            }
        )
    doc = {
        "metadata": {
            "producer": "Kinovea 2023.1.2",
            "fullPath": "C:\\Users\\lab\\Videos\\run.mp4",
            "originalFilename": "run",
            "imageSize": {"width": 1280, "height": 1024},
            "captureFramerate": capture_fps,
            "videoFramerate": video_fps,
        },
        "data": {
            "keyframes": [
                {"name": display_time(T_EXHAUST_S), "timeUnit": symbol, "time": 0.1, "comment": ""}
            ],
            "positions": [],
            "distances": [],
            "angles": [],
            "times": [],
            "timeseries": series,
        },
    }
    path.write_text(_json(doc), encoding="utf-8", newline="")
    return path


def gnuplot(
    path: Path,
    blocks: list[Block],
    *,
    version: str = "2025",
    code: str = "classic",
    decimal: str = ".",
) -> Path:
    """The Gnuplot text export: 2025.1+ (named blocks, numeric times) or 0.9.x (time codes)."""
    if version == "0.9":
        out = "#Kinovea Trajectory data export\n#T X Y\n"
        for _, tr, points in blocks:
            (x, y), *_ = points.values()
            for i, t in enumerate(tr.time_s):
                xs, ys = (f"{v:.2f}".replace(".", decimal) for v in (x[i], y[i]))
                out += f"{timecode09(t, tr.fps)} {xs} {ys} \n"
            out += "\n\n"
        path.write_bytes(out.encode("latin-1"))
        return path
    lines = ["#Kinovea Trajectory data export", "#T X Y", ""]
    for name, tr, points in blocks:
        lines.append(f"# {name}")
        for i, t in enumerate(kinovea_times(tr.frames, tr.fps, code)):
            cells = [g7(t, decimal)]
            for x, y in points.values():
                cells += ["NaN" if math.isnan(v) else g7(v, decimal) for v in (x[i], y[i])]
            lines.append(" ".join(cells))
        lines.append("")
    path.write_text(CRLF.join(lines) + CRLF, encoding="utf-8", newline="")
    return path


# --- Kinovea 0.9 writers (its XSLT stylesheets' layouts) -----------------------------------


def _msxml_cell(value: str, kind: str = "String", merge: int = 0, style: str = "data") -> str:
    merged = f' ss:MergeAcross="{merge}"' if merge else ""
    data = (
        f'<Data ss:Type="{kind}">{escape(value)}</Data>' if value else f'<Data ss:Type="{kind}" />'
    )
    return f'        <Cell{merged} ss:StyleID="{style}">\n          {data}\n        </Cell>\n'


def _msxml_row(*cells: str) -> str:
    return "      <Row>\n" + "".join(cells) + "      </Row>\n"


def msxml(
    path: Path,
    blocks: list[Block],
    *,
    length_unit: str = "px",
    time: str = "classic",
    key_images: bool = True,
) -> Path:
    """Kinovea 0.9 *Export to spreadsheet > Microsoft Excel (MS-XML)*.

    ``time``: ``classic`` (0:00:00:104), ``frames`` (1-based frame numbers) or
    ``tth`` (ten-thousandths of hours, N:dd) for the t column.
    """
    empty = _msxml_row('        <Cell>\n          <Data ss:Type="String" />\n        </Cell>\n')
    table = ""
    fps = blocks[0][1].fps
    if key_images:
        frame = round(T_EXHAUST_S * fps)
        code = timecode09(frame / fps, fps)
        table += empty + _msxml_row(_msxml_cell("Key Images", merge=1, style="keyimages-title"))
        table += _msxml_row(
            _msxml_cell("Title", style="header"), _msxml_cell("Time", style="header")
        )
        table += _msxml_row(_msxml_cell(f"{code} ({frame + 1})"), _msxml_cell(code))
    for name, tr, points in blocks:
        (x, y), *_ = points.values()
        table += empty + _msxml_row(_msxml_cell("Track", merge=2, style="track-title"))
        table += _msxml_row(_msxml_cell("Label :", style="header"), _msxml_cell(name, merge=1))
        table += _msxml_row(
            _msxml_cell(f"Coords (x,y:{length_unit}; t:time)", merge=2, style="header")
        )
        table += _msxml_row(*(_msxml_cell(c, style="header") for c in "xyt"))
        for i, t in enumerate(tr.time_s):
            if time == "frames":
                stamp = str(int(tr.frames[i]) + 1)
            elif time == "tth":
                units = t * 1000.0 / 360.0
                stamp = f"{int(units)}:{int((units - int(units)) * 100):02d}"
            else:
                stamp = timecode09(t, tr.fps)
            table += _msxml_row(
                _msxml_cell(f"{x[i]:.2f}", "Number"),
                _msxml_cell(f"{y[i]:.2f}", "Number"),
                _msxml_cell(stamp),
            )
    ns = (
        'xmlns="urn:schemas-microsoft-com:office:spreadsheet" '
        'xmlns:o="urn:schemas-microsoft-com:office:office" '
        'xmlns:x="urn:schemas-microsoft-com:office:excel" '
        'xmlns:ss="urn:schemas-microsoft-com:office:spreadsheet" '
        'xmlns:html="http://www.w3.org/TR/REC-html40"'
    )
    text = (
        '<?xml version="1.0" encoding="utf-8"?><?mso-application progid="Excel.Sheet"?>'
        f"<Workbook {ns}>\n"
        '  <DocumentProperties xmlns="urn:schemas-microsoft-com:office:office">\n'
        "    <Title>run</Title>\n  </DocumentProperties>\n"
        '  <Styles>\n    <Style ss:ID="data" />\n    <Style ss:ID="header" />\n  </Styles>\n'
        '  <Worksheet ss:Name="run">\n'
        '    <Table x:FullColumns="1" x:FullRows="1" ss:DefaultColumnWidth="60">\n'
        f"{table}    </Table>\n  </Worksheet>\n</Workbook>"
    )
    path.write_text(text, encoding="utf-8", newline="")
    return path


def xhtml(
    path: Path,
    blocks: list[Block],
    *,
    length_unit: str = "px",
    decimal: str = ",",
) -> Path:
    """Kinovea 0.9 *Export to spreadsheet > XHTML*: an HTML page, one table per track."""
    body = '<br>\n<table>\n<tr><td class="keyimages-title" colspan="2">Key Images</td></tr>\n'
    body += '<tr><td class="header">Title</td><td class="header">Time</td></tr>\n</table>\n'
    for name, tr, points in blocks:
        (x, y), *_ = points.values()
        body += "<br>\n<table>\n"
        body += '<tr><td class="track-title" colspan="3">Track</td></tr>\n'
        body += '<tr><td class="header">Label:</td>'
        body += f'<td class="data left" colspan="2">{name}</td></tr>\n'
        body += (
            f'<tr><td class="header" colspan="3">Coordinates (x,y: {length_unit}; t: time)</td>'
            "</tr>\n"
        )
        body += '<tr><td class="header">x</td><td class="header">y</td>\n'
        body += '<td class="header">t</td></tr>\n'
        for i, t in enumerate(tr.time_s):
            xs, ys = (f"{v:.2f}".replace(".", decimal) for v in (x[i], y[i]))
            body += (
                f'<tr><td class="data right">{xs}</td><td class="data right">{ys}</td>'
                f'<td class="data right">{timecode09(t, tr.fps)}</td></tr>\n'
            )
        body += "</table>\n"
    page = (
        '<html><head><META http-equiv="Content-Type" content="text/html; '
        'charset=ISO-8859-1"><title>run</title><style type="text/css">td { padding:5px; }'
        f"</style></head><body><h2>run</h2>\n{body}</body></html>"
    )
    path.write_bytes(page.encode("latin-1", errors="xmlcharrefreplace"))  # as XSLT html output
    return path


# --- the writers' own checks -------------------------------------------------------------


def test_truth_is_primed_then_settles():
    tr = truth(noise_px=0.0)
    assert tr.displacement_mm[0] == STROKE_MM
    assert tr.displacement_mm[-1] < 0.01 * STROKE_MM
    assert np.all(np.diff(tr.time_s) > 0)


def test_net_number_formatting():
    assert g7(1 / 960) == "0.001041667" and g7(10.4166666) == "10.41667"
    assert g7(0.000012) == "1.2E-05" and g7(2.5, ",") == "2,5"
    assert g15(65.10523986816406) == "65.1052398681641"
    assert json_float(0.1) == "0.1" and json_float(2.0) == "2.0"


def test_kinovea_times_per_time_code():
    frames = np.arange(5)
    assert list(kinovea_times(frames, 960.0)) == [f32(v) for v in (0, 0.001, 0.002, 0.003, 0.004)]
    assert kinovea_times(frames, 960.0, "frames")[3] == 3.0
    assert kinovea_times(np.array([96]), 960.0, "min/100")[0] == f32(100 / 600)
    assert timecode09(5.6, 25.0) == "0:00:05:60" and timecode09(0.1041, 960.0) == "0:00:00:104"


def test_european_csv_uses_semicolons_and_commas(tmp_path):
    tr = truth()
    path = trajectory_csv(tmp_path / "eu.csv", {"m/p": (tr.x_px, tr.y_px)}, tr, decimal=",")
    text = path.read_bytes().decode("utf-8-sig")
    second = text.split(CRLF)[1]
    assert text.startswith('"Time";"m/p/X";"m/p/Y"')
    assert second.count(";") == 2 and "," in second and "." not in second


def test_classic_csv_merges_frames_above_1000_fps(tmp_path):
    tr = truth(fps=2000.0, n_frames=1000)
    path = trajectory_csv(tmp_path / "fast.csv", {"m/p": (tr.x_mm(), tr.y_mm())}, tr)
    assert len(path.read_bytes().decode("utf-8-sig").split(CRLF)) - 2 == 501  # 1000 frames


def test_xlsx_is_a_zip_with_a_prefixed_sheet(tmp_path):
    tr = truth()
    path = xlsx(tmp_path / "k.xlsx", [("Track", tr, {"p": (tr.x_mm(), tr.y_mm())})])
    with zipfile.ZipFile(path) as zf:
        sheet = zf.read("xl/worksheets/sheet1.xml").decode()
    assert sheet.count("<x:row ") == 3 + 3 + 3 + N_FRAMES
