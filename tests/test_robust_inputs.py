"""Broken inputs never crash a command, never write anything, and are named precisely.

The dataset contract (docs/DATASET.md, "Bad input") promises: exit status 2, one
message naming file, line and column, no traceback, nothing written. Hand-written
tests (tests/test_dataset_loader.py) prove each rule once; here Hypothesis throws
*generated* damage at the real commands: truncated files, wrong types, NaN and
infinity, huge values, non-UTF-8 bytes, swapped columns, a directory where a file
should be, plus broken calibration.json files for ``host codegen``.

Swapped columns are special: two columns of the same unit swapped are numerically
valid data (a pressure read as a displacement is still a finite number). There is
no way to reject them by form, so what we assert is the weaker but still binding
property: the command either succeeds or fails with a *named* rule (exit 2, one
error line); it never crashes. The dataset's sha256 changes, so the chain of custody
(tests/test_custody*.py) still tells the two datasets apart.

Truncation at a row boundary (or inside the last number of the file) also leaves a
valid, shorter file; the contract has no length field, so such truncations can only
be caught by the dataset hash. Every truncation that leaves a *partial* row is
required to be rejected.
"""

from __future__ import annotations

import contextlib
import io
import os
import re
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dataset_builder import build_dataset
from host.cli import main
from host.dataset import load_dataset
from host.errors import InputError
from host.models.interface import DEFAULT_MODEL

ROOT = Path(__file__).resolve().parent.parent

# Per CSV file: its columns in the order dataset_builder writes them, with kind.
CSV_COLUMNS: dict[str, list[tuple[str, str]]] = {
    "static.csv": [("trial", "int"), ("pressure_kpa", "float"), ("displacement_mm", "float")],
    "orifice_drop.csv": [
        ("radius_mm", "float"),
        ("trial", "int"),
        ("supply_kpa", "float"),
        ("drop_kpa", "float"),
    ],
    "sofd_drop.csv": [
        ("angle_deg", "float"),
        ("trial", "int"),
        ("supply_kpa", "float"),
        ("drop_kpa", "float"),
    ],
    "contraction.csv": [
        ("valve", "str"),
        ("setting", "float"),
        ("trial", "int"),
        ("time_s", "float"),
        ("displacement_mm", "float"),
        ("sequence", "int"),
    ],
    "launch.csv": [
        ("angle_deg", "float"),
        ("trial", "int"),
        ("height_mm", "float"),
        ("sequence", "int"),
        ("supply_kpa", "float"),
        ("payload_g", "float"),
    ],
}
REQUIRED_FILES = ["rig.toml", "static.csv", "orifice_drop.csv", "sofd_drop.csv", "contraction.csv"]
# Columns whose every value is bounded by a contract rule, so a huge value must be rejected.
BOUNDED = {
    ("orifice_drop.csv", "radius_mm"),
    ("sofd_drop.csv", "angle_deg"),
    ("contraction.csv", "setting"),
    ("launch.csv", "angle_deg"),
}
NONFINITE = ["nan", "NaN", "-nan", "inf", "-inf", "Infinity", "-Infinity", "1e999", "-1e400"]
HUGE = ["1e308", "-1e308", "1.7976931348623157e308", "1e40", "123456789012345678901234567890"]
# Words that are not numbers: letters and punctuation, never a CSV delimiter or quote.
JUNK = st.text(alphabet="abcdfghjklmopqrstuvwxyzXYZ#$%&?@!;:/_()", min_size=1, max_size=8)


@dataclass(frozen=True)
class Damage:
    """One generated corruption and where the loader must say it is.

    ``line``/``column`` are None where the message need not name one; ``must_fail``
    is False for damage that can be numerically valid (swaps, some huge values).
    """

    describe: str
    apply: Callable[[Path], None]
    file: str
    line: int | None
    column: str | None
    must_fail: bool = True
    content: bool = True
    """Damage inside a file's text: the message must then name a line."""


_TEMPLATE: Path | None = None


def template() -> Path:
    """One valid dataset built per session; each example works on a copy."""
    global _TEMPLATE
    if _TEMPLATE is None:
        _TEMPLATE = build_dataset(Path(tempfile.mkdtemp(prefix="robust-template-")) / "ds")
    return _TEMPLATE


@contextlib.contextmanager
def fresh_dataset() -> Iterator[Path]:
    """A private copy of the template (Hypothesis examples must not share state)."""
    with tempfile.TemporaryDirectory(prefix="robust-") as tmp:
        ds = Path(tmp) / "ds"
        shutil.copytree(template(), ds)
        yield ds


def _lines(file: str) -> list[str]:
    return (template() / file).read_text().split("\n")


def _set_cell(file: str, line: int, col: int, value: str) -> Callable[[Path], None]:
    def apply(ds: Path) -> None:
        lines = (ds / file).read_text().split("\n")
        cells = lines[line - 1].split(",")
        cells[col] = value
        lines[line - 1] = ",".join(cells)
        (ds / file).write_text("\n".join(lines))

    return apply


@st.composite
def cell_damage(draw: st.DrawFn) -> Damage:
    """Wrong type, NaN/infinity or a huge value in one cell of one CSV file."""
    file = draw(st.sampled_from(sorted(CSV_COLUMNS)))
    n_rows = len([x for x in _lines(file) if x]) - 1
    line = draw(st.integers(2, n_rows + 1))
    col = draw(st.integers(0, len(CSV_COLUMNS[file]) - 1))
    name, kind = CSV_COLUMNS[file][col]
    how = draw(st.sampled_from(["type", "nonfinite", "huge", "fraction"]))
    if kind == "str":
        value = draw(st.sampled_from(["0", "-1.5", "1e308", "nan", "ORIFICE_", "s0fd"]))
        return Damage(
            f"{file}:{line} {name}={value!r}", _set_cell(file, line, col, value), file, line, name
        )
    if how == "type":
        value = draw(JUNK)
    elif how == "nonfinite":
        value = draw(st.sampled_from(NONFINITE))
    elif how == "fraction" and kind == "int":
        value = draw(st.sampled_from(["1.5", "0.25", "2.000001"]))
    else:
        value = draw(st.sampled_from(HUGE))
        bounded = (file, name) in BOUNDED or (kind == "int" and value.startswith("-"))
        return Damage(
            f"{file}:{line} {name}={value}",
            _set_cell(file, line, col, value),
            file,
            None,
            None,
            must_fail=bounded,
        )
    return Damage(
        f"{file}:{line} {name}={value!r}", _set_cell(file, line, col, value), file, line, name
    )


@st.composite
def truncation(draw: st.DrawFn) -> Damage:
    """Cut a CSV file inside a data row, before that row's last cell (a partial row)."""
    file = draw(st.sampled_from(sorted(CSV_COLUMNS)))
    lines = _lines(file)
    line = draw(st.integers(2, len([x for x in lines if x])))
    offset = sum(len(x) + 1 for x in lines[: line - 1])
    row = lines[line - 1]
    cut = draw(st.integers(0, row.rfind(",")))  # keeps < all cells; 0 keeps nothing of the row

    def apply(ds: Path) -> None:
        data = (ds / file).read_bytes()
        (ds / file).write_bytes(data[: offset + cut])

    if cut == 0:  # cut at a row boundary: a valid shorter file, unless too short
        return Damage(f"{file} cut before line {line}", apply, file, None, None, must_fail=False)
    return Damage(f"{file} cut at line {line} char {cut}", apply, file, line, None)


@st.composite
def encoding_damage(draw: st.DrawFn) -> Damage:
    """Bytes that are not UTF-8 somewhere in a data row (or the TOML)."""
    file = draw(st.sampled_from([*sorted(CSV_COLUMNS), "rig.toml"]))
    data = (template() / file).read_bytes()
    at = draw(st.integers(0, len(data) - 1))
    bad = draw(st.sampled_from([b"\xff", b"\xfe\xff", b"\xc3\x28", b"\xed\xa0\x80", b"\x80"]))
    line = data[:at].count(b"\n") + 1

    def apply(ds: Path) -> None:
        raw = (ds / file).read_bytes()
        (ds / file).write_bytes(raw[:at] + bad + raw[at:])

    return Damage(f"{file} {bad!r} at byte {at}", apply, file, line, None)


@st.composite
def structure_damage(draw: st.DrawFn) -> Damage:
    """A file missing, empty, replaced by a directory, or the TOML cut short or mistyped."""
    file = draw(st.sampled_from(REQUIRED_FILES))
    how = draw(st.sampled_from(["directory", "missing", "empty", "toml-type", "toml-cut"]))
    if how == "toml-type" or (how == "toml-cut" and file == "rig.toml"):
        lines = _lines("rig.toml")
        keyed = [i for i, x in enumerate(lines) if "=" in x and not x.startswith("name")]
        index = draw(st.sampled_from(keyed))
        key = lines[index].split("=")[0].strip()
        if how == "toml-type":
            value = draw(
                st.sampled_from(
                    ['"fast"', "nan", "inf", "-inf", "true", "[1, 2]", "{a = 1}", "1979-05-27"]
                )
            )
            new = lines.copy()
            new[index] = f"{key} = {value}"
            text = "\n".join(new)

            def apply(ds: Path) -> None:
                (ds / "rig.toml").write_text(text)

            required_nonneg = key not in ("moving_mass_g", "deg_per_percent_open")
            return Damage(
                f"rig.toml {key}={value}",
                apply,
                "rig.toml",
                index + 1,
                None,
                must_fail=required_nonneg or value != "true",
            )
        # cut the TOML before the start of the last key line: some required key is lost
        data = (template() / "rig.toml").read_bytes()
        last = data.rstrip(b"\n").rfind(b"\n")
        cut = draw(st.integers(0, last))

        def apply(ds: Path) -> None:
            (ds / "rig.toml").write_bytes(data[:cut])

        return Damage(f"rig.toml cut at {cut}", apply, "rig.toml", None, None, content=False)
    if how == "directory":

        def apply(ds: Path) -> None:
            (ds / file).unlink()
            (ds / file).mkdir()
            (ds / file / "inner.csv").write_text("x\n")

    elif how == "missing":

        def apply(ds: Path) -> None:
            (ds / file).unlink()

    else:

        def apply(ds: Path) -> None:
            (ds / file).write_bytes(b"")

    return Damage(
        f"{file} {how}", apply, file, None, None, content=how == "empty" and file.endswith(".csv")
    )


@st.composite
def column_swap(draw: st.DrawFn) -> Damage:
    """Swap two header names: the data under them trade meaning."""
    file = draw(st.sampled_from(sorted(CSV_COLUMNS)))
    names = [n for n, _ in CSV_COLUMNS[file]]
    a, b = draw(st.lists(st.sampled_from(names), min_size=2, max_size=2, unique=True))
    return swap_damage(file, a, b)


def swap_damage(file: str, a: str, b: str) -> Damage:
    """The header names ``a`` and ``b`` of ``file`` swapped."""

    def apply(ds: Path) -> None:
        lines = (ds / file).read_text().split("\n")
        header = lines[0].split(",")
        i, j = header.index(a), header.index(b)
        header[i], header[j] = header[j], header[i]
        lines[0] = ",".join(header)
        (ds / file).write_text("\n".join(lines))

    return Damage(f"{file} swap {a}<->{b}", apply, file, None, None, must_fail=False)


ANY_DAMAGE = st.one_of(
    cell_damage(), truncation(), encoding_damage(), structure_damage(), column_swap()
)


def check_error(err: InputError, damage: Damage) -> None:
    """The error names the damaged file, and its line and column where they are known."""
    assert err.file is not None and Path(err.file).name == damage.file, (damage.describe, err)
    if damage.content or damage.line is not None:
        assert err.line is not None, (damage.describe, str(err))
    if damage.line is not None:
        assert err.line == damage.line, (damage.describe, str(err))
    if damage.column is not None:
        assert err.column == damage.column, (damage.describe, str(err))


# ---- the loader: every damage is an InputError at the right place, or loads ---------------


@given(ANY_DAMAGE)
@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_loader_names_every_damage(damage: Damage) -> None:
    with fresh_dataset() as ds:
        damage.apply(ds)
        try:
            load_dataset(ds)
        except InputError as err:
            check_error(err, damage)
            assert "\n" not in str(err), "the message must stay on one line"
        else:
            assert not damage.must_fail, f"{damage.describe}: loaded without an error"


# ---- the CLI: exit 2, one error line, no traceback, nothing written -----------------------


def run_cli(argv: list[str]) -> tuple[int, str, str]:
    """Run ``host`` in-process, capturing stdout/stderr (like the console script)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            status = main(argv)
        except SystemExit as exc:  # argparse
            status = int(exc.code or 0)
    return status, out.getvalue(), err.getvalue()


ERROR_LINE = re.compile(r"^host (?P<cmd>\w+): error: (?P<where>.+?): (?P<message>.+)$")


def error_lines(command: str, stderr: str) -> list[str]:
    """The error lines; every other stderr line must be the command's progress output."""
    lines = stderr.splitlines()
    assert not any("Traceback" in x for x in lines), stderr
    errors = [x for x in lines if x.startswith(f"host {command}: error:")]
    others = [x for x in lines if x not in errors]
    assert all(x.startswith(f"{command}: ") for x in others), stderr
    return errors


def snapshot(directory: Path) -> dict[str, bytes]:
    """Every file under ``directory`` with its bytes (hidden temp files included)."""
    return {
        str(p.relative_to(directory)): p.read_bytes()
        for p in sorted(directory.rglob("*"))
        if p.is_file()
    }


def calibrate_rejects(damage: Damage, model: str) -> None:
    """``host calibrate --model MODEL`` on damaged data: success, or exit 2 with one line
    naming the damaged file, and the previous output untouched."""
    with fresh_dataset() as ds:
        damage.apply(ds)
        out_dir = ds.parent / "out"
        out_dir.mkdir()
        old = b'{"previous": "calibration, must survive"}\n'
        (out_dir / "calibration.json").write_bytes(old)
        target = str(out_dir / "calibration.json")
        status, _, stderr = run_cli(["calibrate", str(ds), "-o", target, "--model", model])
        if status == 0:
            assert not damage.must_fail, f"{damage.describe}: calibrate succeeded"
            return
        assert status == 2, (damage.describe, status, stderr)
        errors = error_lines("calibrate", stderr)
        assert len(errors) == 1, stderr
        where = ERROR_LINE.match(errors[0])
        assert where, errors[0]
        assert damage.file in where["where"], (damage.describe, errors[0])
        if damage.line is not None:
            assert f"{damage.file}:{damage.line}" in errors[0], (damage.describe, errors[0])
        if damage.column is not None:
            assert f"column '{damage.column}'" in errors[0], (damage.describe, errors[0])
        assert snapshot(out_dir) == {"calibration.json": old}, "nothing may be written"


@given(ANY_DAMAGE)
@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_calibrate_rejects_damage_with_one_named_line(damage: Damage) -> None:
    calibrate_rejects(damage, "paper")


@pytest.mark.slow
@given(ANY_DAMAGE)
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_default_model_rejects_damage_with_one_named_line(damage: Damage) -> None:
    """The default model (dynamic) fits what the loader lets through: it must fail as
    cleanly (40 examples: each that loads costs a fit of a few seconds)."""
    calibrate_rejects(damage, DEFAULT_MODEL)


@pytest.mark.parametrize("file", ["orifice_drop.csv", "sofd_drop.csv"])
def test_swapped_drop_columns_are_named_by_the_dynamic_model(file: str) -> None:
    """Found by the property test above: a drop file with supply and drop swapped loads
    (both are pressures) but gives no area; the dynamic model crashed in SciPy."""
    with fresh_dataset() as ds:
        swap_damage(file, "supply_kpa", "drop_kpa").apply(ds)
        status, _, stderr = run_cli(["calibrate", str(ds), "-o", str(ds.parent / "c.json")])
        assert status == 2, stderr
        (line,) = error_lines("calibrate", stderr)
        assert file in line and "0 < drop_kpa < supply_kpa" in line
        assert not (ds.parent / "c.json").exists()


def test_calibrate_does_not_create_output_on_bad_input(tmp_path: Path) -> None:
    ds = build_dataset(tmp_path / "ds")
    (ds / "static.csv").write_text("trial,pressure_kpa,displacement_mm\n1,nan,0\n")
    target = tmp_path / "new" / "calibration.json"
    status, _, stderr = run_cli(["calibrate", str(ds), "-o", str(target)])
    assert status == 2
    assert error_lines("calibrate", stderr) == [
        "host calibrate: error: static.csv:2: column 'pressure_kpa': expected a finite number, "
        "got 'nan' (NaN and infinity are not allowed)"
    ]
    assert not target.exists()
    assert not target.parent.exists() or not any(target.parent.iterdir())


# Damage found by these tests that crashed the loader before its fix (kept as regressions).
REGRESSIONS = [
    ("static.csv", 3, "1e40,25,3.1", "trial"),  # OverflowError converting to int64
    ("static.csv", 3, "1,1e308,3.1", "pressure_kpa"),  # inf after the kPa -> Pa scaling
]


@pytest.mark.parametrize(("file", "line", "text", "column"), REGRESSIONS)
def test_found_damage_is_named(
    tmp_path: Path, file: str, line: int, text: str, column: str | None
) -> None:
    ds = build_dataset(tmp_path / "ds")
    rows = (ds / file).read_text().split("\n")
    rows[line - 1] = text
    (ds / file).write_text("\n".join(rows))
    with pytest.raises(InputError) as info:
        load_dataset(ds)
    assert info.value.file == file and info.value.line == line, str(info.value)
    if column is not None:
        assert info.value.column == column, str(info.value)


def test_file_cut_inside_its_last_row_is_named(tmp_path: Path) -> None:
    """A cut that loses only the optional last cell used to load silently."""
    ds = build_dataset(tmp_path / "ds")
    path = ds / "contraction.csv"
    data = path.read_bytes()
    lines = data.split(b"\n")
    path.write_bytes(b"\n".join(lines[:3]) + b"\n" + lines[3].rsplit(b",", 1)[0])
    with pytest.raises(InputError) as info:
        load_dataset(ds)
    assert (info.value.file, info.value.line) == ("contraction.csv", 4), str(info.value)
    assert "truncated" in str(info.value)


def test_deeply_nested_toml_is_an_input_error(tmp_path: Path) -> None:
    """A pathological TOML must not blow the parser's recursion into a traceback."""
    ds = build_dataset(tmp_path / "ds")
    (ds / "rig.toml").write_text("a = " + "[" * 100_000)
    with pytest.raises(InputError) as info:
        load_dataset(ds)
    assert info.value.file is not None and info.value.file.endswith("rig.toml")


def test_swapped_pressure_and_displacement_loads_with_a_new_hash(tmp_path: Path) -> None:
    """Documented behaviour for the numerically valid swap: it loads, hash differs."""
    ds = build_dataset(tmp_path / "ds")
    before = load_dataset(ds).sha256
    path = ds / "static.csv"
    path.write_text(
        path.read_text().replace("pressure_kpa,displacement_mm", "displacement_mm,pressure_kpa", 1)
    )
    after = load_dataset(ds)
    assert after.sha256 != before
    assert after.static.pressure_pa.max() < 100e3  # the displacement column, read as kPa


# ---- broken calibration.json into host codegen ------------------------------------------


def _calibration_text() -> str:
    return (ROOT / "tests" / "data" / "paper_shaped_calibration.json").read_text()


@st.composite
def calibration_damage(draw: st.DrawFn) -> tuple[str, bytes]:
    """Truncated, non-UTF-8, mistyped, NaN, huge or absurdly nested calibration files."""
    text = _calibration_text()
    data = text.encode()
    how = draw(st.sampled_from(["truncate", "bytes", "nan", "type", "huge", "nest", "digits"]))
    if how == "truncate":
        return how, data[: draw(st.integers(0, len(data) - 2))]
    if how == "bytes":
        at = draw(st.integers(0, len(data)))
        return how, data[:at] + draw(st.sampled_from([b"\xff", b"\xc3\x28", b"\x80"])) + data[at:]
    # JSON numbers only: a run of digits inside a string (the all-zero dataset sha256
    # of the hand-written file) is text, and a longer text there is still valid
    numbers = [m.span() for m in re.finditer(r'(?<![\w."])-?\d+(\.\d+)?(?![\w."])', text)]
    start, end = draw(st.sampled_from(numbers))
    if how == "nan":
        value = draw(st.sampled_from(["NaN", "Infinity", "-Infinity", "1e999"]))
    elif how == "type":
        value = draw(st.sampled_from(['"12"', "true", "null", "[]", "{}"]))
    elif how == "huge":
        value = draw(st.sampled_from(["1e308", "-1e308", "1" * 400]))
    elif how == "digits":
        value = "9" * 5000
    else:
        value = "[" * 50_000 + "]" * 50_000
    return how, (text[:start] + value + text[end:]).encode()


@given(calibration_damage())
@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_codegen_rejects_broken_calibration_and_keeps_old_table(damage: tuple[str, bytes]) -> None:
    how, data = damage
    with tempfile.TemporaryDirectory(prefix="robust-cg-") as tmp:
        root = Path(tmp)
        cal = root / "calibration.json"
        cal.write_bytes(data)
        fw = root / "firmware"
        (fw / "include").mkdir(parents=True)
        (fw / "src").mkdir()
        (fw / "include" / "jump_table.h").write_text("/* old header */\n")
        (fw / "src" / "jump_table.c").write_text("/* old table */\n")
        before = snapshot(fw)
        status, _, stderr = run_cli(["codegen", str(cal), "-o", str(fw)])
        if status == 0:
            # Only a numerically valid change may pass (e.g. a huge margin sd is still a number).
            assert how in ("huge", "type", "nan", "nest"), (how, stderr)
            return
        assert status == 2, (how, status, stderr)
        errors = error_lines("codegen", stderr)
        assert len(errors) == 1 and str(cal) in errors[0], stderr
        assert snapshot(fw) == before, "an existing table was touched"


# ---- a few through a real subprocess: no traceback reaches the terminal --------------------


@pytest.mark.parametrize(
    "breakage",
    ["nan", "directory", "nonutf8", "huge-trial"],
)
def test_subprocess_prints_one_line_and_exits_2(tmp_path: Path, breakage: str) -> None:
    ds = build_dataset(tmp_path / "ds")
    if breakage == "nan":
        _set_cell("static.csv", 4, 1, "NaN")(ds)
    elif breakage == "directory":
        (ds / "contraction.csv").unlink()
        (ds / "contraction.csv").mkdir()
    elif breakage == "nonutf8":
        (ds / "sofd_drop.csv").write_bytes(b"angle_deg,trial,supply_kpa,drop_kpa\n0,1,\xff,0\n")
    else:
        _set_cell("orifice_drop.csv", 5, 1, "1e40")(ds)
    target = tmp_path / "calibration.json"
    proc = subprocess.run(
        [sys.executable, "-m", "host", "calibrate", str(ds), "-o", str(target)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
        timeout=120,
        check=False,
    )
    assert proc.returncode == 2, proc.stderr
    errors = error_lines("calibrate", proc.stderr)
    assert len(errors) == 1, proc.stderr
    assert ERROR_LINE.match(errors[0])
    assert not target.exists()
