"""Import tracked contractions from Kinovea exports into a dataset's ``contraction.csv``.

One module per job: :mod:`.detect` (which export is this, which locale), one
reader per format, each returning :class:`host.importers.tracking.track.Track`
values (2023.1+: :mod:`.trajectory_csv`, :mod:`.xlsx`, :mod:`.json_export`,
:mod:`.gnuplot`; 0.9: :mod:`.msxml` and :mod:`.xhtml` over :mod:`.tables09`,
and :mod:`.gnuplot`; both: :mod:`.kinematics_csv`),
:mod:`.cells`, :mod:`.numbers` and :mod:`.timecode` (Kinovea's locale numbers
and time codes), :mod:`.units` (Kinovea's unit strings) and :mod:`.importer`
(the Kinovea side of the pipeline, :func:`.importer.import_kinovea`), and
:mod:`.choices` (what the command line may name). Everything after reading
(frame grid, shape checks, axis, time zero, append) is tracker-neutral and
lives in :mod:`host.importers.tracking`. See docs/KINOVEA.md.

Nothing is imported here, so the command line can read :mod:`.choices`
without loading the readers.
"""
