"""Calibration -> firmware lookup table: builder, integer reference lookup, renderer.

``calibration`` validates ``calibration.json``; ``table`` places the table points
and measures the interpolation error; ``lookup`` is the bit-exact Python twin of
the firmware's run-time lookup and the table's byte serialisation (CRC32);
``render`` fills the jinja2 templates in ``templates/``; ``generate`` is the
pipeline step (render, write, check) the command and the software-in-the-loop
chain call.
"""
