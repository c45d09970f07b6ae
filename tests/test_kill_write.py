"""SIGKILL in the middle of a write never leaves an output half-written.

Two complementary attacks on every writer (``host.atomic`` itself, ``host
calibrate``, ``host codegen``, ``host report``):

* **Crash-point enumeration** (deterministic, exhaustive): a child process runs
  the writer with the file-system calls that touch the output directory wrapped;
  at the N-th such call it SIGKILLs itself *before* the call happens. A dry run
  counts the calls, then every N from 1 to that count is tried. This visits every
  boundary between write, fsync, rename and delete steps, including the rare ones
  a random kill almost never hits.
* **Random-time SIGKILL** (statistical): a child rewrites a large file (or a
  directory) in a loop; the parent kills it after a random delay, many times.

After each kill the target must hold the complete old or the complete new content.
What a kill *can* leave behind, by design, is the writer's private scratch: hidden
``.<name>.*.tmp`` files and ``.<name>.*.tmp``/``.<name>.*.old`` directories next to
the target (a killed process cannot clean up). They are documented in
docs/SAFETY.md, and ``test_readers_ignore_leftover_temp_files`` shows the readers
never mistake them for data.
"""

from __future__ import annotations

import json
import random
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from dataset_builder import build_dataset
from host.dataset import load_dataset

ROOT = Path(__file__).resolve().parent.parent
SCRATCH = ("tmp", "old")
"""Suffixes of the writers' scratch entries a kill may leave (``.<name>.XXXX.<suffix>``)."""

# The child: wraps the os calls that act on paths under WATCH, counts them, and
# SIGKILLs itself at call number KILL_AT (0 = never; then it prints the count).
CHILD = textwrap.dedent(
    """
    import json, os, shutil, signal, sys
    cfg = json.loads(sys.stdin.read())
    watch, kill_at = cfg["watch"], cfg["kill_at"]
    count = 0

    def hit():
        global count
        count += 1
        if count == kill_at:
            os.kill(os.getpid(), signal.SIGKILL)

    def wrap(name, path_args):
        real = getattr(os, name)

        def wrapper(*args, **kwargs):
            paths = [a for a in args[:path_args] if isinstance(a, (str, os.PathLike))]
            if name == "fsync" or any(str(p).startswith(watch) for p in paths):
                hit()
            return real(*args, **kwargs)

        setattr(os, name, wrapper)

    for name, n in [("open", 1), ("replace", 2), ("rename", 2), ("mkdir", 1),
                    ("unlink", 1), ("rmdir", 1), ("fsync", 0)]:
        wrap(name, n)
    _rmtree = shutil.rmtree
    def rmtree(path, *a, **k):
        if str(path).startswith(watch):
            hit()
        return _rmtree(path, *a, **k)
    shutil.rmtree = rmtree

    sys.path.insert(0, cfg["root"])
    if cfg["mode"] == "cli":
        from host.cli import main
        status = main(cfg["argv"])
    else:
        from host.atomic import directory, write_text
        if cfg["mode"] == "text":
            write_text(cfg["target"], cfg["new"])
        else:
            with directory(cfg["target"]) as stage:
                for name, text in cfg["new"].items():
                    (stage / name).write_text(text)
        status = 0
    print(json.dumps({"count": count, "status": status}), file=sys.__stdout__)
    """
)


def run_child(cfg: dict, kill_at: int) -> subprocess.CompletedProcess[str]:
    """Run the child with ``kill_at``; returns the completed process."""
    cfg = {**cfg, "kill_at": kill_at, "root": str(ROOT)}
    return subprocess.run(
        [sys.executable, "-c", CHILD],
        input=json.dumps(cfg),
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=300,
        check=False,
    )


def count_calls(cfg: dict) -> int:
    """Dry run: how many watched calls the writer makes."""
    proc = run_child(cfg, 0)
    assert proc.returncode == 0, proc.stderr
    return int(json.loads(proc.stdout.strip().splitlines()[-1])["count"])


def scratch_only(parent: Path, keep: set[str]) -> list[str]:
    """Entries of ``parent`` other than ``keep`` that are not documented scratch."""
    strays = []
    for entry in parent.iterdir():
        if entry.name in keep:
            continue
        if entry.name.startswith(".") and entry.name.rsplit(".", 1)[-1] in SCRATCH:
            continue
        strays.append(entry.name)
    return strays


def is_scratch(name: str) -> bool:
    """A writer's documented scratch entry (``.<name>.XXXX.tmp`` or ``.old``)."""
    return name.startswith(".") and name.rsplit(".", 1)[-1] in SCRATCH


def tree(path: Path) -> dict[str, bytes] | None:
    """A directory's files and bytes (scratch left out), or None when it does not exist."""
    if not path.exists():
        return None
    return {
        str(p.relative_to(path)): p.read_bytes()
        for p in sorted(path.rglob("*"))
        if p.is_file() and not any(is_scratch(part) for part in p.relative_to(path).parts)
    }


def enumerate_kills(cfg: dict, reset: callable, check: callable) -> int:  # type: ignore[valid-type]
    """Kill the writer at every watched call; ``check()`` after each. Returns kills made."""
    reset()
    total = count_calls(cfg)
    assert total > 0
    for n in range(1, total + 1):
        reset()
        proc = run_child(cfg, n)
        assert proc.returncode == -signal.SIGKILL, (n, proc.returncode, proc.stderr)
        check(n)
    reset()
    check(0)
    return total


# ---- host.atomic itself -------------------------------------------------------------------


def test_write_text_every_kill_point(tmp_path: Path) -> None:
    target = tmp_path / "out" / "calibration.json"
    old, new = "old " * 50_000, "new " * 60_000

    def reset() -> None:
        shutil.rmtree(tmp_path / "out", ignore_errors=True)
        target.parent.mkdir()
        target.write_text(old)

    def check(n: int) -> None:
        assert target.read_text() in (old, new), f"kill point {n}: half-written"
        assert scratch_only(target.parent, {target.name}) == [], n

    cfg = {"mode": "text", "target": str(target), "new": new, "watch": str(tmp_path / "out")}
    assert enumerate_kills(cfg, reset, check) >= 3


def test_directory_every_kill_point(tmp_path: Path) -> None:
    """A whole output directory: after any kill, all files old or all files new."""
    target = tmp_path / "out" / "report"
    old = {f"f{i}.txt": f"old {i}\n" * 1000 for i in range(3)}
    new = {f"f{i}.txt": f"new {i}\n" * 1000 for i in range(4)}

    def reset() -> None:
        shutil.rmtree(tmp_path / "out", ignore_errors=True)
        target.mkdir(parents=True)
        for name, text in old.items():
            (target / name).write_text(text)

    def check(n: int) -> None:
        got = tree(target)
        want_old = {k: v.encode() for k, v in old.items()}
        want_new = {k: v.encode() for k, v in new.items()}
        assert got in (want_old, want_new), f"kill point {n}: report dir is {got and sorted(got)}"
        assert scratch_only(target.parent, {target.name}) == [], n

    cfg = {"mode": "dir", "target": str(target), "new": new, "watch": str(tmp_path / "out")}
    enumerate_kills(cfg, reset, check)


# ---- the real commands --------------------------------------------------------------------


@pytest.fixture(scope="module")
def calibrations(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, Path, Path]:
    """A dataset, two calibrations that give different tables (old, new), and its fit."""
    base = tmp_path_factory.mktemp("killcal")
    ds = build_dataset(base / "ds")
    old = ROOT / "tests" / "data" / "paper_shaped_calibration.json"
    doc = json.loads(old.read_text())
    doc["height_curve"]["height_mm"] = [h * 1.1 for h in doc["height_curve"]["height_mm"]]
    new = base / "higher.json"
    new.write_text(json.dumps(doc, indent=1))
    fitted = base / "fitted.json"
    # the paper model: what is tested is the writers' atomicity, and every kill point
    # of the report re-fits the calibration's model (the paper model's fit is fast)
    proc = subprocess.run(
        [sys.executable, "-m", "host", "calibrate", str(ds), "-o", str(fitted), "--model", "paper"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    return ds, old, new, fitted


def _codegen(cal: Path, out: Path) -> dict[str, bytes]:
    proc = subprocess.run(
        [sys.executable, "-m", "host", "codegen", str(cal), "-o", str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    got = tree(out)
    assert got is not None
    return got


def test_calibrate_every_kill_point(tmp_path: Path, calibrations: tuple[Path, ...]) -> None:
    ds, old_cal, _, new_cal = calibrations
    target = tmp_path / "out" / "calibration.json"
    old, new = old_cal.read_bytes(), new_cal.read_bytes()

    def reset() -> None:
        shutil.rmtree(tmp_path / "out", ignore_errors=True)
        target.parent.mkdir()
        target.write_bytes(old)

    def check(n: int) -> None:
        assert target.read_bytes() in (old, new), f"kill point {n}"
        assert scratch_only(target.parent, {target.name}) == [], n

    cfg = {
        "mode": "cli",
        "argv": ["calibrate", str(ds), "-o", str(target), "--model", "paper"],
        "watch": str(tmp_path / "out"),
    }
    enumerate_kills(cfg, reset, check)


def mixed_pair_refuses_to_build(out: Path) -> bool:
    """True when the (mixed) generated pair stops the C compiler with its #error guard."""
    proc = subprocess.run(
        [
            "gcc",
            "-fsyntax-only",
            f"-I{out / 'include'}",
            f"-I{ROOT / 'firmware' / 'hal' / 'host'}",
            str(out / "src" / "jump_table.c"),
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    return proc.returncode != 0 and "different host codegen runs" in proc.stderr


def test_codegen_every_kill_point(tmp_path: Path, calibrations: tuple[Path, ...]) -> None:
    """Header and source are two renames, so a kill between them leaves a mixed pair.

    No rename makes two files in two directories change together; what the table
    guarantees instead is that each file is whole and a mixed pair can never be
    compiled (the .c file's CRC guard), and ``codegen --check`` names it stale.
    """
    _, old_cal, new_cal, _ = calibrations
    old = _codegen(old_cal, tmp_path / "old")
    new = _codegen(new_cal, tmp_path / "new")
    assert old != new
    out = tmp_path / "out" / "firmware"
    mixed: list[int] = []

    def reset() -> None:
        shutil.rmtree(tmp_path / "out", ignore_errors=True)
        shutil.copytree(tmp_path / "old", out)

    def check(n: int) -> None:
        got = tree(out)
        assert got is not None
        if got in (old, new):
            return
        for rel, data in got.items():  # each file whole: one of its two versions
            assert data in (old[rel], new[rel]), f"kill point {n}: {rel} half-written"
        mixed.append(n)
        assert mixed_pair_refuses_to_build(out), f"kill point {n}: a mixed pair compiles"
        status = subprocess.run(
            [sys.executable, "-m", "host", "codegen", str(new_cal), "-o", str(out), "--check"],
            cwd=ROOT,
            capture_output=True,
            text=True,
            check=False,
        ).returncode
        assert status == 1, f"kill point {n}: --check did not flag the mixed pair"

    cfg = {
        "mode": "cli",
        "argv": ["codegen", str(new_cal), "-o", str(out)],
        "watch": str(tmp_path / "out"),
    }
    enumerate_kills(cfg, reset, check)
    assert mixed, "expected at least one kill point between the two renames"


def complete_png(data: bytes) -> bool:
    """A PNG is whole when it starts with the signature and ends with its IEND chunk."""
    return data.startswith(b"\x89PNG\r\n\x1a\n") and data.endswith(b"IEND\xaeB`\x82")


@pytest.mark.slow
def test_report_every_kill_point(tmp_path: Path, calibrations: tuple[Path, ...]) -> None:
    """The report directory is old or complete-new (a sample of kill points: each is a refit)."""
    ds, _, _, new_cal = calibrations
    out = tmp_path / "out" / "report"
    ref = tmp_path / "ref"
    proc = subprocess.run(
        [sys.executable, "-m", "host", "report", str(ds), str(new_cal), "-o", str(ref)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    new = tree(ref)
    assert new is not None

    def reset() -> None:
        shutil.rmtree(tmp_path / "out", ignore_errors=True)
        out.mkdir(parents=True)
        (out / "report.md").write_text("# old report\n")

    def check(n: int) -> None:
        got = tree(out)
        assert got is not None, f"kill point {n}: report directory gone"
        if got == {"report.md": b"# old report\n"}:
            return
        assert sorted(got) == sorted(new), f"kill point {n}: {sorted(got)}"
        assert all(complete_png(v) for k, v in got.items() if k.endswith(".png")), n
        assert got["report.md"].count(b"\n") == new["report.md"].count(b"\n"), n
        assert scratch_only(out.parent, {out.name}) == [], n

    cfg = {
        "mode": "cli",
        "argv": ["report", str(ds), str(new_cal), "-o", str(out)],
        "watch": str(tmp_path / "out"),
    }
    reset()
    total = count_calls(cfg)
    points = sorted(
        {
            *range(max(1, total - 5), total + 1),
            *random.Random(3).sample(range(1, total + 1), min(6, total)),
        }
    )
    for n in points:
        reset()
        assert run_child({**cfg}, n).returncode == -signal.SIGKILL, n
        check(n)


# ---- random-time SIGKILL, many iterations --------------------------------------------------

LOOP = textwrap.dedent(
    """
    import sys
    sys.path.insert(0, sys.argv[1])
    from host.atomic import write_text
    target, size = sys.argv[2], int(sys.argv[3])
    k = 0
    print("ready", flush=True)
    while True:
        k += 1
        body = (f"{k:08d}" * (size // 8))
        write_text(target, f"version {k}\\n{body}\\nend {k}\\n")
    """
)


def complete_version(text: str) -> bool:
    """True when ``text`` is one whole version as the loop writes it."""
    lines = text.split("\n")
    if len(lines) != 4 or not lines[0].startswith("version "):
        return False
    k = int(lines[0].split()[1])
    return (
        lines[2] == f"end {k}" and lines[1] == f"{k:08d}" * (len(lines[1]) // 8) and lines[3] == ""
    )


def kill_loop(tmp_path: Path, iterations: int, size: int, seed: int) -> dict[str, int]:
    """Kill a rewrite loop ``iterations`` times at random moments; returns the tallies."""
    rng = random.Random(seed)
    target = tmp_path / "big.txt"
    target.write_text("version 0\n\nend 0\n")
    tally = {"kills": 0, "old_or_new": 0, "scratch_left": 0}
    for _ in range(iterations):
        child = subprocess.Popen(
            [sys.executable, "-c", LOOP, str(ROOT), str(target), str(size)],
            stdout=subprocess.PIPE,
            text=True,
        )
        assert child.stdout is not None and child.stdout.readline() == "ready\n"
        time.sleep(rng.uniform(0.0, 0.05))
        child.send_signal(signal.SIGKILL)
        child.wait()
        child.stdout.close()
        tally["kills"] += 1
        assert complete_version(target.read_text()), "half-written file after SIGKILL"
        tally["old_or_new"] += 1
        left = [p for p in tmp_path.iterdir() if p.name != target.name]
        assert all(p.name.startswith(".big.txt.") and p.name.endswith(".tmp") for p in left)
        tally["scratch_left"] += len(left)
        for p in left:
            p.unlink()
    return tally


def test_random_sigkill_write_text(tmp_path: Path) -> None:
    tally = kill_loop(tmp_path, iterations=40, size=1 << 20, seed=1)
    assert tally["old_or_new"] == tally["kills"] == 40


@pytest.mark.slow
def test_random_sigkill_write_text_many(tmp_path: Path) -> None:
    tally = kill_loop(tmp_path, iterations=300, size=4 << 20, seed=2)
    assert tally["old_or_new"] == tally["kills"] == 300


# ---- what a kill leaves behind is never read as data ---------------------------------------


def test_readers_ignore_leftover_temp_files(tmp_path: Path) -> None:
    """Scratch left by a killed writer does not change what the loader reads or hashes."""
    ds = build_dataset(tmp_path / "ds")
    before = load_dataset(ds)
    (ds / ".static.csv.k3j2.tmp").write_text("trial,pressure_kpa,displacement_mm\n1,nan,")
    (ds / ".contraction.csv.x9.tmp").write_bytes(b"\xff\xfe garbage")
    (tmp_path / ".ds.abcd.tmp").mkdir()
    (tmp_path / ".ds.abcd.tmp" / "static.csv").write_text("garbage")
    after = load_dataset(ds)
    assert after.sha256 == before.sha256
    assert after.file_sha256 == before.file_sha256


def test_kill_leaves_only_documented_scratch(tmp_path: Path) -> None:
    """At most one hidden ``.<name>.*.tmp`` file is left, whichever step the kill hits."""
    target = tmp_path / "out" / "x.json"
    cfg = {"mode": "text", "target": str(target), "new": "new", "watch": str(target.parent)}
    total = count_calls(cfg)
    left_behind = 0
    for n in range(1, total + 1):
        shutil.rmtree(target.parent, ignore_errors=True)
        target.parent.mkdir()
        assert run_child(cfg, n).returncode == -signal.SIGKILL
        left = sorted(p.name for p in target.parent.iterdir() if p.name != target.name)
        assert len(left) <= 1, left
        assert all(x.startswith(".x.json.") and x.endswith(".tmp") for x in left), left
        left_behind += len(left)
    assert left_behind >= 1  # the scratch file is real: a kill between create and rename
