"""Physical constants, the only thing the models and the virtual bench share.

The virtual bench (``host.bench``) is "the world" and the fitted models
(``host.models``) are our understanding of it; they are separate implementations
and may not import each other. Both may import this module. SI units throughout.
"""

P_ATM_PA = 101_325.0
"""Standard atmosphere, the exhaust's downstream pressure [Pa]."""

R_AIR_J_PER_KG_K = 287.058
"""Specific gas constant of dry air [J/(kg K)]."""

GAMMA_AIR = 1.4
"""Ratio of specific heats of air, cp/cv [-]."""

T_AMBIENT_K = 293.15
"""Ambient (and supply) air temperature [K]."""

G_M_PER_S2 = 9.80665
"""Standard gravity [m/s^2]."""

CRITICAL_PRESSURE_RATIO = 0.528
"""Downstream/upstream absolute pressure ratio at which orifice flow chokes [-]."""
