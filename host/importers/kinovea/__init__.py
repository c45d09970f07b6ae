"""Import tracked contractions from Kinovea exports into a dataset's ``contraction.csv``.

One module per job: :mod:`.detect` (which export is this, which locale),
:mod:`.trajectory_csv`, :mod:`.kinematics_csv`, :mod:`.xlsx` (one reader per
format, each returning :class:`.track.Track`), :mod:`.timecode` (time columns
and the frame-rate check), :mod:`.units`, :mod:`.axis` (marker -> displacement),
:mod:`.onset` (time zero), :mod:`.append` (validated, atomic append with
provenance) and :mod:`.importer` (the pipeline). See docs/KINOVEA.md.
"""

from host.importers.kinovea.importer import Options, import_kinovea

__all__ = ["Options", "import_kinovea"]
