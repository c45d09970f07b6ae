"""The dynamic model (``host calibrate --model dynamic``): our own coupled formulation.

Chamber pressure from a polytropic energy equation with the actuator's volume,
exhaust through the effective orifice (compressible nozzle law), elastic force
from the static characterisation (``p A_bore = F_el(x)`` at equilibrium), a
buckled stiffness and a fold limit past rest length, moving mass, viscous and
Coulomb friction; launches integrate the plate with the payload until the
contact force vanishes. Fitted by bounded least squares on the contraction
trajectories and launch heights, pooled over trials. See docs/DYNAMIC_MODEL.md.

Modules: :mod:`characterisation` (what the characterisation tests fix), :mod:`runs` (the
runs to simulate, one typed table), :mod:`integrate` (the compiled RK4 kernel),
:mod:`model` (parameters, causes composed, predictions), :mod:`residuals` (the
residual vector, its layout and weights, the BIC), :mod:`fitting` (least squares,
covariance, multistart), :mod:`profile` (profile intervals), :mod:`plugin` (the
``host calibrate`` entry point, ``fit``).
"""
