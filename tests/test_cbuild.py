"""The one C build-and-cache helper: cached by content, rebuilt on change, one root
for every compiled artefact (firmware host build, simavr rig, dynamic kernel)."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

from host import cbuild


@pytest.fixture
def cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    root = tmp_path / "cache"
    monkeypatch.setenv(cbuild.CACHE_ENV, str(root))
    return root


def _program(path: Path, text: str) -> Path:
    path.write_text(f'#include <stdio.h>\nint main(void) {{ puts("{text}"); return 0; }}\n')
    return path


def test_built_once_then_cached_and_rebuilt_on_change(cache: Path, tmp_path: Path) -> None:
    src = _program(tmp_path / "hello.c", "one")
    first = cbuild.build("hello", [src], "hello")
    assert first.is_relative_to(cache / "hello")
    assert subprocess.run([first], capture_output=True, text=True).stdout == "one\n"
    mtime = first.stat().st_mtime_ns
    assert cbuild.build("hello", [src], "hello") == first
    assert first.stat().st_mtime_ns == mtime  # not compiled again
    _program(src, "two")
    second = cbuild.build("hello", [src], "hello")
    assert second != first
    assert subprocess.run([second], capture_output=True, text=True).stdout == "two\n"


def test_a_header_of_an_include_dir_is_part_of_the_key(cache: Path, tmp_path: Path) -> None:
    inc = tmp_path / "inc"
    inc.mkdir()
    (inc / "word.h").write_text('#define WORD "a"\n')
    src = tmp_path / "main.c"
    src.write_text('#include <stdio.h>\n#include "word.h"\nint main(void) { puts(WORD); }\n')
    a = cbuild.build("word", [src], "word", includes=[inc])
    (inc / "word.h").write_text('#define WORD "b"\n')
    b = cbuild.build("word", [src], "word", includes=[inc])
    assert a != b
    assert subprocess.run([b], capture_output=True, text=True).stdout == "b\n"


def test_a_compile_error_is_one_error_with_the_compilers_words(
    cache: Path, tmp_path: Path
) -> None:
    src = tmp_path / "bad.c"
    src.write_text("int main(void) { return undeclared_name; }\n")
    with pytest.raises(cbuild.CBuildError, match="compiling bad failed") as info:
        cbuild.build("bad", [src], "bad")
    assert "undeclared_name" in info.value.stderr
    assert not any(p.is_file() for p in cache.rglob("*")), "no half-written output left"


def test_every_compiled_artefact_shares_one_cache_root(cache: Path) -> None:
    from host.models.dynamic import integrate
    from host.sim import library_build

    assert library_build().is_relative_to(cache)
    integrate._LIB = None
    try:
        assert Path(integrate._library()._name).is_relative_to(cache)
    finally:
        integrate._LIB = None
    from host.simavr import RigUnavailable, rig_binary

    try:
        assert rig_binary().is_relative_to(cache)
    except RigUnavailable as exc:  # no libsimavr here: the other two still share the root
        pytest.skip(str(exc))
