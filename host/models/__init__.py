"""Models of the iPAM rig: the foundation the calibration, the report and the diagnosis build on.

:mod:`interface` is what every model offers (``ModelFit``, ``CalibrateOptions``,
the registry). Two models: :mod:`paper` (the source paper's quasi-static model)
and :mod:`dynamic` (our coupled ODE), with :mod:`causes`, one small module per
physical extension of the dynamic model. The paper model's steps, one module
each: :mod:`static_fit` (displacement vs pressure quadratic),
:mod:`pressure_drop` (orifice/SOFD drop lines and their area dependence),
:mod:`flow` (the paper's eq. 1), :mod:`contraction` (quasi-static contraction
curve), :mod:`band` (measured mean +- sd on a common time grid),
:mod:`discharge` (Co searches and Co(radius) fits), :mod:`sofd` (servo angle ->
effective area), :mod:`launch` (eq. 3), :mod:`polyfit` (the polynomial fits).
"""
