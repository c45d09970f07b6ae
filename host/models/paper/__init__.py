"""The source paper's quasi-static model (``host calibrate --model paper``).

Modules: :mod:`model` (:class:`PaperModel`: section III's steps wired together,
``build``), :mod:`plugin` (the ``host calibrate`` entry point, ``fit``, and the
calibration.json blocks). The steps themselves are the modules of
:mod:`host.models` (static fit, drop lines, eq. 1, contraction curve, Co
searches, SOFD map, eq. 3). See docs/PAPER_MODEL.md.
"""
