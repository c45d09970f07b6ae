"""Tracker-neutral import steps: a tracked point -> a checked trial in ``contraction.csv``.

A tracker's reader (e.g. :mod:`host.importers.kinovea`) turns its export into
:class:`.track.Track` values and the scale of its coordinates; the rest is here,
one module per job: :mod:`.track` (the shape every reader returns, and picking
the marker), :mod:`.framegrid` (time stamps against the rig's camera),
:mod:`.axis` (marker -> displacement), :mod:`.onset` (time zero), :mod:`.append`
(validated, atomic append with provenance) and :mod:`.pipeline` (those steps in
order, for one file and for a whole import).
"""
