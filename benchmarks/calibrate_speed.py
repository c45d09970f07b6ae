"""Wall time of ``host calibrate`` on the reference dataset, for both Co searches.

Not a test: it prints figures (target: paper search under 5 s on the 2-core
machine). Each run is a fresh ``python -m host calibrate`` process, so the
times include interpreter start-up and imports, as a user sees them.

    python benchmarks/calibrate_speed.py [DATASET] [--repeat N]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dataset", nargs="?", default=str(ROOT / "data" / "reference"))
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    if not Path(args.dataset).is_dir():
        print(f"no dataset at {args.dataset}; run `host bench --preset paper` first")
        return 2
    with tempfile.TemporaryDirectory() as tmp:
        for co_fit in ("paper", "lsq"):
            times = []
            for _ in range(args.repeat):
                out = Path(tmp) / f"{co_fit}.json"
                start = time.perf_counter()
                proc = subprocess.run(
                    [
                        sys.executable,
                        "-m",
                        "host",
                        "calibrate",
                        args.dataset,
                        "-o",
                        str(out),
                        "--co-fit",
                        co_fit,
                    ],
                    cwd=ROOT,
                    capture_output=True,
                    text=True,
                )
                times.append(time.perf_counter() - start)
                if proc.returncode != 0:
                    print(proc.stderr, file=sys.stderr)
                    return proc.returncode
            print(
                f"host calibrate --co-fit {co_fit:5s}: best {min(times):.2f} s, "
                f"median {sorted(times)[len(times) // 2]:.2f} s over {len(times)} runs"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
