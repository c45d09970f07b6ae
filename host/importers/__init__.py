"""Importers: turn other tools' exports into dataset files (docs/DATASET.md).

Each importer lives in its own subpackage and writes through the dataset
contract, so every file it produces loads with :func:`host.dataset.load_dataset`.
"""
