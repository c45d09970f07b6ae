"""Models of the iPAM rig: the source paper's quasi-static model and its building blocks.

One module, one job: :mod:`static_fit` (displacement vs pressure quadratic),
:mod:`pressure_drop` (orifice/SOFD drop lines and their area dependence),
:mod:`flow` (the paper's eq. 1), :mod:`contraction` (quasi-static contraction
curve), :mod:`band` (measured mean +- sd on a common time grid),
:mod:`discharge` (Co searches and Co(radius) fits), :mod:`sofd` (servo angle ->
effective area), :mod:`launch` (eq. 3), :mod:`paper` (the "paper" model's fit
function for ``host calibrate``). ``host.models.dynamic`` is a separate model.
"""
