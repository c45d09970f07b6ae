"""``host report``: Markdown page + PNG plots comparing a calibration with its dataset."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

HELP = "write a Markdown report with plots of a calibration against its dataset"
DESCRIPTION = """\
Draw a calibration against the dataset it was made from.

Reads  DATASET/ (the bench dataset, docs/DATASET.md) and CALIBRATION
       (calibration.json from `host calibrate`; its dataset sha256 must match).
Writes DIR/report.md and DIR/*.png: static fit with residuals, pressure-drop
       fits and coefficient quadratics, Co vs radius, measured vs model
       contraction per setting (cf. the paper's Fig. 13), measured vs model
       launch height vs angle (cf. Fig. 14) and the Table I comparison.
       DIR is replaced as a whole, atomically.
The curves are rebuilt by re-running the calibration's model with its options
on DATASET (the fit is deterministic). Exit status 2 on bad input.
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("dataset", metavar="DATASET", help="bench dataset directory")
    parser.add_argument("calibration", metavar="CALIBRATION", help="calibration.json")
    parser.add_argument("-o", "--output", required=True, metavar="DIR", help="report directory")


def _progress(message: str) -> None:
    print(f"report: {message}", file=sys.stderr, flush=True)


def _warn_if_stale(stored: dict, fresh: dict) -> None:
    """Say so when re-fitting does not reproduce the stored predictions (other host version)."""
    old = [r.get("predicted_mm") for r in stored.get("launch_table", [])]
    new = [r.get("predicted_mm") for r in fresh["launch_table"]]
    same = len(old) == len(new) and all(
        a is not None and b is not None and abs(a - b) <= 1e-6 * max(1.0, abs(b))
        for a, b in zip(old, new, strict=False)
    )
    if not same:
        _progress(
            "warning: re-fitting does not reproduce the calibration's stored predictions "
            f"(calibration from host {stored.get('host_version')}); the report shows the re-fit"
        )


def run(args: argparse.Namespace) -> int:
    from host.atomic import directory, write_text
    from host.calibrate.document import build_document
    from host.dataset import load_dataset
    from host.errors import InputError
    from host.models.interface import fit_model
    from host.models.paper.model import build
    from host.report import page, plots
    from host.report.inputs import check_matches, options_of, read_for_report

    out = Path(args.output)
    if out.exists() and not out.is_dir():
        raise InputError("output exists and is not a directory", file=out)
    doc = read_for_report(args.calibration)
    dataset = load_dataset(args.dataset)
    check_matches(doc, dataset, args.calibration)
    options = options_of(doc, args.calibration)
    _progress(f"re-fitting model {options.model!r} (Co fit {options.co_fit!r})")
    fit = fit_model(dataset, options, _progress)
    paper = fit.details.get("paper_model") or build(dataset, options.co_fit, lambda _m: None)
    fresh = build_document(dataset, options, fit)
    _warn_if_stale(doc, fresh)
    with directory(out) as stage:
        figures = {
            "static_fit": plots.static_fit(dataset, paper, stage),
            "drop_fits": plots.drop_fits(dataset, paper, stage),
            "drop_coefficients": plots.drop_coefficients(paper, stage),
            "co_radius": plots.co_radius(paper, stage),
            "contraction_orifice": plots.contraction(dataset, fit, "orifice", stage),
            "contraction_sofd": plots.contraction(dataset, fit, "sofd", stage),
            "launch_height": plots.heights(dataset, fresh, stage),
        }
        _progress(f"drew {sum(v is not None for v in figures.values())} figures")
        text = page.render(dataset, fresh, paper, figures, Path(args.calibration).name, fit)
        write_text(stage / "report.md", text)
    _progress(f"wrote {out / 'report.md'}")
    return 0
