"""How the bench's dead volume shapes the paper model's error pattern.

Usage: python benchmarks/paper_model_vs_dead_volume.py [--volumes-ml 32.09,16,5] [--seed 0]

For each dead volume (valve body + tubing gas volume of the virtual bench; the
paper preset's tuned figure is 32.09 mL) the bench writes a dataset with the
paper preset otherwise unchanged, and ``host calibrate`` (paper model) fits it.
It prints measured vs paper-model launch heights per opening. This is a
measurement, not a test: it shows why the paper model's pattern on bench data
is not the paper's (over-prediction at low openings, under-prediction at high):
the quasi-static model has no gas volume besides the bore, so its Co search
absorbs the dead volume, and the quintic Co(radius) then swings between the
orifice meters. The bench is imported only to make data; the model runs in a
separate process through the CLI.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from paper_pattern_worlds import paper_model_errors, with_volume  # same folder

from host.bench import get_preset


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--volumes-ml", default="32.09,16,5", help="comma-separated, mL")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    preset = get_preset("paper")
    with tempfile.TemporaryDirectory() as tmp:
        for i, text in enumerate(args.volumes_ml.split(",")):
            world = with_volume(preset, float(text) * 1e-6)
            rows = paper_model_errors(world, args.seed, Path(tmp), f"dv{i}")
            print(f"dead volume {float(text):g} mL")
            print("  % open  measured mm  paper model mm  (model - measured) / measured")
            for row in rows:
                measured, model = row["measured_mean_mm"], row["predicted_mm"]
                rel = (model - measured) / measured * 100
                pct = row["percent_open"]
                print(f"  {pct:6.0f}  {measured:11.1f}  {model:14.1f}  {rel:+8.1f} %")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
