"""Wall time of a full ``host bench --preset paper`` generation (target: < 10 s).

Run from the repository root: ``python benchmarks/bench_speed.py [REPEATS]``.
Prints one line per repeat and the best time; no assertion (machines differ).
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from host.bench import generate


def main() -> int:
    repeats = int(sys.argv[1]) if len(sys.argv) > 1 else 3
    times = []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(repeats):
            start = time.perf_counter()
            generate(Path(tmp) / f"ds{i}", preset="paper", seed=i)
            times.append(time.perf_counter() - start)
            print(f"run {i + 1}: {times[-1]:.2f} s")
    print(f"best of {repeats}: {min(times):.2f} s (target < 10 s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
