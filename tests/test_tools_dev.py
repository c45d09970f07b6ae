"""tools/dev setup against a busy apt (issue 16 item 13): it waits for another apt's
lock instead of failing at once, and asks apt itself to wait (DPkg::Lock::Timeout).

Run hermetically: tools/dev is copied into a scratch tree whose .venv is a stub, and
apt-get, dpkg-query and sudo on PATH are stubs that play a machine where another apt
holds its locks for a while (apt's own messages, exit 100, as checked against the
real apt-get with a lock held). Nothing is installed."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

APT_GET = """#!/usr/bin/env bash
# A second apt holds the lists lock for the first two updates, and the dpkg lock
# for an install that does not ask to wait for it.
echo "$*" >> "$LOG"
n=$(grep -c " update" "$LOG" || true)
case " $* " in
  *" update "*)
    if [ "$n" -le 2 ]; then
      echo "E: Could not get lock /var/lib/apt/lists/lock. It is held by process 42" >&2
      exit 100
    fi ;;
  *" install "*)
    if [[ "$*" != *"DPkg::Lock::Timeout="* ]]; then
      echo "E: Could not get lock /var/lib/dpkg/lock-frontend. It is held by process 42" >&2
      exit 100
    fi ;;
esac
exit 0
"""
DPKG_QUERY = """#!/usr/bin/env bash
# every package is installed but avrdude
[ "${@: -1}" = avrdude ] && exit 1
printf 'install ok installed'
"""
SUDO = '#!/usr/bin/env bash\nexec "$@"\n'
VENV_PYTHON = "#!/usr/bin/env bash\nexit 0\n"


def _stub(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    path.chmod(0o755)


def _setup(tmp_path: Path, apt_get: str, **env_extra: str) -> subprocess.CompletedProcess:
    """``tools/dev setup`` in a scratch clone, with the stubs first on PATH."""
    tree = tmp_path / "clone"
    (tree / "tools").mkdir(parents=True)
    shutil.copy(REPO / "tools" / "dev", tree / "tools" / "dev")
    _stub(tree / ".venv" / "bin" / "python", VENV_PYTHON)
    stubs = tmp_path / "stubs"
    _stub(stubs / "apt-get", apt_get)
    _stub(stubs / "dpkg-query", DPKG_QUERY)
    _stub(stubs / "sudo", SUDO)
    env = {**os.environ, "PATH": f"{stubs}:{os.environ['PATH']}", "LOG": str(tmp_path / "apt.log")}
    return subprocess.run(
        [str(tree / "tools" / "dev"), "setup"],
        env={**env, **env_extra},
        capture_output=True,
        text=True,
        timeout=60,
    )


def test_setup_waits_for_another_apts_lock(tmp_path: Path) -> None:
    done = _setup(tmp_path, APT_GET)
    assert done.returncode == 0, done.stderr
    assert "another apt holds its lock; waiting" in done.stderr
    calls = (tmp_path / "apt.log").read_text().splitlines()
    updates = [c for c in calls if " update" in c]
    installs = [c for c in calls if " install " in c]
    assert len(updates) == 3  # two refusals, then through
    assert len(installs) == 1 and installs[0].endswith("install -y -qq avrdude")
    assert all("-o DPkg::Lock::Timeout=600" in c for c in calls)  # apt waits too


def test_setup_gives_up_with_apts_own_words(tmp_path: Path) -> None:
    """A lock that stays held past IPAM_APT_WAIT ends setup with apt's message."""
    done = _setup(tmp_path, APT_GET.replace('"$n" -le 2', '"$n" -le 99'), IPAM_APT_WAIT="2")
    assert done.returncode != 0
    assert "Could not get lock /var/lib/apt/lists/lock" in done.stderr
