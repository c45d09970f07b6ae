"""The bench dataset: the contract's files, read into typed SI objects.

``load_dataset(path)`` is the only way the rest of the toolchain reads measured
data; it enforces docs/DATASET.md and raises :class:`host.errors.InputError` on
anything wrong.
"""

from host.dataset.load import dataset_sha256, load_dataset
from host.dataset.types import (
    DATASET_FILES,
    ContractionData,
    Dataset,
    DropData,
    LaunchData,
    Rig,
    StaticData,
    Trial,
)

__all__ = [
    "DATASET_FILES",
    "ContractionData",
    "Dataset",
    "DropData",
    "LaunchData",
    "Rig",
    "StaticData",
    "Trial",
    "dataset_sha256",
    "load_dataset",
]
