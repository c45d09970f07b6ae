"""Import tracked contractions from Kinovea exports into a dataset's ``contraction.csv``.

One module per job: :mod:`.detect` (which export is this, which locale),
:mod:`.trajectory_csv`, :mod:`.kinematics_csv`, :mod:`.xlsx` (one reader per
format, each returning :class:`host.importers.tracking.track.Track`),
:mod:`.cells`, :mod:`.numbers` and :mod:`.timecode` (Kinovea's locale numbers
and time codes), :mod:`.units` (Kinovea's unit strings) and :mod:`.importer`
(the Kinovea side of the pipeline). Everything after reading (frame grid,
axis, time zero, append) is tracker-neutral and lives in
:mod:`host.importers.tracking`. See docs/KINOVEA.md.
"""

from host.importers.kinovea.importer import Options, import_kinovea

__all__ = ["Options", "import_kinovea"]
