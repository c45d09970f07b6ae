"""The bench is the world, the models are our understanding: they must not mix.

host.bench may import only host.constants, host.atomic, host.errors,
host.dataset (for the writer), host.jsonclean (truth.json) and numpy/scipy. The
foreign worlds (host.worlds) obey the same rule (plus host.cbuild, which
compiles their C kernel) and, to share no assumption with the preset bench
either, do not import host.bench. Checked two ways: by importing each package
in a fresh interpreter, and by scanning every import statement in its source.
"""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BENCH = ROOT / "host" / "bench"
WORLDS = ROOT / "host" / "worlds"
FORBIDDEN = ("host.models", "host.calibrate", "host.diagnose", "host.sim", "host.hil")
ALLOWED_HOST = (
    "host.bench",
    "host.constants",
    "host.atomic",
    "host.errors",
    "host.dataset",
    "host.jsonclean",
)
ALLOWED_WORLDS = (
    "host.worlds",
    "host.constants",
    "host.atomic",
    "host.errors",
    "host.dataset",
    "host.cbuild",  # the project's C build helper: a compiler, not a model
)
ALLOWED_THIRD_PARTY = ("numpy", "scipy")


def _loaded_after_importing(modules: str) -> list[str]:
    """The host modules a fresh interpreter has loaded after ``import <modules>``."""
    code = (
        f"import json, sys; import {modules}; "
        "print(json.dumps(sorted(m for m in sys.modules if m.startswith('host'))))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True
    )
    return json.loads(out.stdout)


def test_importing_bench_loads_no_fitted_model():
    loaded = _loaded_after_importing("host.bench, host.bench.plant, host.commands.bench")
    bad = [m for m in loaded if m.startswith(FORBIDDEN)]
    assert not bad, f"host.bench pulled in {bad}"
    unexpected = [m for m in loaded if m != "host" and not m.startswith(ALLOWED_HOST)]
    assert set(unexpected) <= {"host.commands", "host.commands.bench"}, unexpected


def _imports(path: Path) -> list[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    names = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.extend(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.append(node.module)
    return names


def _check_sources(package: Path, allowed_host: tuple[str, ...]) -> None:
    stdlib = set(sys.stdlib_module_names)
    for path in sorted(package.glob("*.py")):
        for name in _imports(path):
            top = name.split(".")[0]
            if top in stdlib or top == "__future__":
                continue
            if name.startswith("host"):
                assert name.startswith(allowed_host), f"{path.name} imports {name}"
                if name.startswith("host.dataset"):
                    assert name in ("host.dataset", "host.dataset.writer"), name
            else:
                assert top in ALLOWED_THIRD_PARTY, f"{path.name} imports {name}"


def test_bench_sources_import_only_allowed_modules():
    _check_sources(BENCH, ALLOWED_HOST)


def test_worlds_sources_import_only_allowed_modules():
    _check_sources(WORLDS, ALLOWED_WORLDS)


def test_importing_worlds_loads_neither_the_models_nor_the_bench():
    loaded = _loaded_after_importing("host.worlds, host.worlds.lab")
    bad = [m for m in loaded if m.startswith((*FORBIDDEN, "host.bench"))]
    assert not bad, f"host.worlds pulled in {bad}"
    assert all(m == "host" or m.startswith(ALLOWED_WORLDS) for m in loaded), loaded
