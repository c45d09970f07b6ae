"""``host diagnose``: find what the paper model gets wrong, name the cause, measure the gain."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

HELP = "find what the paper model gets wrong, name the cause(s), measure the gain"
DESCRIPTION = """\
Fit the paper model and the dynamic model to a bench dataset, break their
residuals down by setting and phase, try every catalogued cause as an
extension of the dynamic model (forward selection: a cause is accepted only if
it lowers both the held-out error and the BIC and the data show its own
signature against placebos), and report the accepted causes with magnitudes,
95 % intervals and evidence, any unexplained discrepancy (misfit beyond the
data's own noise that no cause explains), plus the held-out launch error and
contraction RMSE of the paper, dynamic and extended models.

Writes DIR/report.md, PNG figures and DIR/diagnosis.json (schema:
docs/DIAGNOSE.md) atomically. --json prints diagnosis.json on stdout.
--table1 instead runs the leave-one-out test of the dynamic model against the
paper's Table I (docs/TABLE1.md); DATASET is then the stand-in dataset for
the characterisation (default data/reference) and -o names a JSON file.
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("dataset", nargs="?", help="dataset directory (docs/DATASET.md)")
    parser.add_argument("-o", "--output", help="output directory (default: DATASET/diagnosis)")
    parser.add_argument("--json", action="store_true", help="print diagnosis.json on stdout")
    parser.add_argument(
        "--table1",
        action="store_true",
        help="leave-one-out of the dynamic model on Table I (no dataset)",
    )
    parser.add_argument(
        "--table", help="Table I CSV for --table1 (default: data/paper/table1_launch_heights.csv)"
    )
    parser.add_argument("--quiet", action="store_true", help="no progress on stderr")
    parser.add_argument(
        "--jobs",
        type=int,
        default=None,
        metavar="N",
        help="worker processes for the independent fits (default: one per CPU); "
        "the result does not depend on N",
    )


def run(args: argparse.Namespace) -> int:
    from host.errors import InputError

    def say(msg: str) -> None:
        if not args.quiet:
            print(msg, file=sys.stderr, flush=True)

    if args.table1:
        from host.atomic import write_text
        from host.diagnose.table1 import format_text, table1, to_json

        result = table1(
            Path(args.table) if args.table else None,
            Path(args.dataset) if args.dataset else None,
            say,
        )
        text = to_json(result)
        if args.output:
            write_text(Path(args.output), text)
        sys.stdout.write(text if args.json else format_text(result))
        return 0
    if not args.dataset:
        raise InputError("a DATASET directory is required (or --table1)", column="DATASET")
    from host.diagnose import report
    from host.diagnose.run import diagnose_dataset
    from host.jobs import default_jobs

    if args.jobs is not None and args.jobs < 1:
        raise InputError("--jobs must be at least 1", column="--jobs")
    jobs = default_jobs() if args.jobs is None else args.jobs
    diag = diagnose_dataset(args.dataset, args.output, progress=say, jobs=jobs)
    if args.json:
        sys.stdout.write(report.to_json(diag))
    else:
        print(report.summary_line(diag.doc))
        print(
            f"  took {diag.doc['wall_time_s']:.1f} s wall, {diag.doc['cpu_time_s']:.1f} s CPU "
            f"({jobs} job{'s' if jobs > 1 else ''})"
        )
        for key in ("paper", "dynamic", "dynamic_with_causes"):
            g = diag.doc["gain"].get(key, {}).get("launch")
            if g:
                print(
                    f"  {key:20s} held-out launch error mean {g['mean_abs_percent']:.1f} %, "
                    f"max {g['max_abs_percent']:.1f} %"
                )
    return 0
