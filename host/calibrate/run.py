"""``calibrate``: the pipeline step dataset -> calibration.json, as a library function.

``host calibrate`` and the software-in-the-loop chain (:mod:`host.hil.sil`) both
run it, so a calibration made either way is the same file.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from host.calibrate.document import build_document, write
from host.dataset import load_dataset
from host.errors import InputError
from host.models.interface import CalibrateOptions, Progress, fit_model


def calibrate(
    dataset: str | Path,
    output: str | Path,
    options: CalibrateOptions | None = None,
    progress: Progress | None = None,
) -> dict[str, Any]:
    """Fit ``options.model`` to the dataset at ``dataset`` and write calibration.json to
    ``output`` (atomically, only when everything succeeded); returns the document.

    InputError (nothing written) when the dataset is bad or ``output`` is a directory.
    """
    options = options or CalibrateOptions()
    say = progress or (lambda _m: None)
    output = Path(output)
    if output.is_dir():
        raise InputError("output is a directory; expected a file path", file=output)
    say(f"loading {dataset}")
    data = load_dataset(dataset)
    fit = fit_model(data, options, say)
    say("predicting launch heights on a 1-degree grid")
    document = build_document(data, options, fit)
    write(output, document)
    say(f"wrote {output}")
    return document
