"""``host calibrate``: fit a model to a bench dataset, write calibration.json."""

from __future__ import annotations

import argparse
import sys

HELP = "fit a model (default: dynamic) to a bench dataset and write calibration.json"
DESCRIPTION = """\
Fit a model of the rig to a bench dataset and write calibration.json.

Reads  DATASET/ (rig.toml, static.csv, orifice_drop.csv, sofd_drop.csv,
       contraction.csv, and launch.csv if present; see docs/DATASET.md).
Writes OUTPUT (calibration.json, docs/CALIBRATION.md), atomically and only
       when everything succeeded; same dataset + options -> identical bytes.
Prints progress (one line per stage) on stderr and the paper's Table I layout
(each launch setting's measured mean +- sd, model height, % error) on stdout.

--model dynamic our coupled pneumatic-mechanical model, fitted to the
                contractions and the launches (the default: it predicts the
                launches best; docs/DYNAMIC_MODEL.md)
--model paper   the source paper's quasi-static model (docs/PAPER_MODEL.md);
                it predicts from the characterisation alone, and where eq. 3
                goes negative (no flight) the prediction is 0 mm
--co-fit paper  (paper model) Co by the paper's two-pass band-count search (default)
--co-fit lsq    (paper model) Co by least squares; both are reported, this picks
                which one drives the predictions.
Exit status 2 on bad input (message names the file and what is wrong).
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from host.models.interface import CO_FITS, DEFAULT_MODEL, MODELS

    parser.add_argument("dataset", metavar="DATASET", help="bench dataset directory")
    parser.add_argument(
        "-o", "--output", required=True, metavar="OUTPUT", help="calibration.json to write"
    )
    parser.add_argument(
        "--model",
        default=DEFAULT_MODEL,
        choices=sorted(MODELS),
        help=f"model to fit (default: {DEFAULT_MODEL})",
    )
    parser.add_argument(
        "--co-fit",
        default="paper",
        choices=CO_FITS,
        help="paper model: discharge-coefficient fit (default: paper)",
    )


def _progress(message: str) -> None:
    print(f"calibrate: {message}", file=sys.stderr, flush=True)


def run(args: argparse.Namespace) -> int:
    from host.calibrate.run import calibrate
    from host.calibrate.table import format_table, no_flight_note
    from host.models.interface import CalibrateOptions

    options = CalibrateOptions(model=args.model, co_fit=args.co_fit)
    document = calibrate(args.dataset, args.output, options, _progress)
    sys.stdout.write(format_table(document["launch_table"]))
    note = no_flight_note(document)
    if note:
        print(note)
    return 0
