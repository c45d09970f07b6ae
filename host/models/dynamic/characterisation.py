"""What the dynamic model takes from the characterisation tests, before any fit.

Two things come from the static and drop tests, with no free parameter:

* the elastic force law. At equilibrium the bore's pressure force balances the
  tube, ``p A_bore = F_el(x)``, so the static curve ``x(p)`` inverted gives
  ``F_el(x)`` directly. The curve is the static test's own per-pressure means
  joined by a monotone cubic (not the paper pipeline's quadratic, which misses
  a strain-stiffening tube by up to a millimetre), tabulated on a uniform grid
  for the kernel.
* every restriction's effective area *relative to the drop test's reference
  restriction*. In the drop test the regulator feeds a chamber through a fixed
  reference restriction and the chamber vents through the device; in steady
  state the two mass flows are equal. With the same compressible nozzle law the
  chamber model uses, each measured (supply, drop) pair fixes the ratio
  ``A_device / A_ref`` in closed form; points are pooled per device with
  inverse-variance weights. A device's ratio is then matched to the orifice
  meters' ratios to give its *equivalent meter radius* (interpolation among
  measured meters, so the flow law only matters for the ordering), and the
  dynamic model turns that radius into an area with its fitted Cd(radius).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from functools import cached_property
from pathlib import Path

import numpy as np

from host.constants import CRITICAL_PRESSURE_RATIO, GAMMA_AIR, P_ATM_PA
from host.dataset import Dataset, DropData
from host.errors import InputError
from host.models.dynamic.gate_areas import command_scatter
from host.models.static_fit import fit_static

PRIMED_WINDOW_S = 0.002
"""A contraction trial's frames before this time are its primed extension (the
valve has barely moved); the fit gives them their own residual block."""
MIN_DROP_SUPPLY_PA = 50e3
"""Drop points below this supply carry little information on the area ratio."""

ELASTIC_POINTS = 400

RESOLVED_STEP = 0.9
"""A smaller meter's ratio must be below 0.9x the next larger one's. Neighbouring
meters differ by 0.24 mm in radius, so resolved ratios differ by a factor
(r_small / r_large)^2 <= 0.62 (0.79 for the two largest); a ratio within 10 % of its
larger neighbour is the drop test's noise floor, not a hole."""


def _psi(ratio: np.ndarray) -> np.ndarray:
    """Isentropic nozzle flow function (choked below the critical ratio)."""
    g = GAMMA_AIR
    r = np.clip(ratio, CRITICAL_PRESSURE_RATIO, 1.0)
    return np.sqrt(np.maximum(2 * g / (g - 1) * (r ** (2 / g) - r ** ((g + 1) / g)), 0.0))


def _flux(p_up: np.ndarray, p_down: np.ndarray) -> np.ndarray:
    """Mass flow per unit area (isothermal upstream at ambient; constant factors dropped)."""
    return p_up * _psi(p_down / p_up)


def point_log_ratios(supply_pa: np.ndarray, drop_pa: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per measured point: log(A_device / A_ref) and its sensitivity to the drop reading.

    Equal mass flows through the reference restriction (supply -> chamber) and
    the device (chamber -> atmosphere) give the ratio in closed form. The
    sensitivity d(log ratio)/d(drop) says how much a drop-reading error moves
    the ratio; it is large where either restriction sees almost no pressure
    difference, and it sets each point's weight.
    """
    p_s = np.asarray(supply_pa, float) + P_ATM_PA
    p_c = np.asarray(drop_pa, float) + P_ATM_PA

    def log_ratio(pc: np.ndarray) -> np.ndarray:
        pc = np.clip(pc, P_ATM_PA + 1.0, p_s - 1.0)
        return np.log(_flux(p_s, pc)) - np.log(_flux(pc, np.full(pc.shape, P_ATM_PA)))

    h = 50.0
    lr = log_ratio(p_c)
    sens = (log_ratio(p_c + h) - log_ratio(p_c - h)) / (2 * h)
    return lr, sens


def fit_area_ratio(supply_pa: np.ndarray, drop_pa: np.ndarray) -> tuple[float, float]:
    """(ratio, sd of log ratio) of one device: inverse-variance mean of its points.

    Points must have both restrictions clearly open: supply above
    ``MIN_DROP_SUPPLY_PA`` and the drop strictly between 0 and the supply.
    """
    s = np.asarray(supply_pa, float)
    d = np.asarray(drop_pa, float)
    use = (s >= MIN_DROP_SUPPLY_PA) & (d > 0.01 * s) & (d < 0.995 * s)
    if np.count_nonzero(use) < 2:
        use = (s > 0) & (d > 0) & (d < s)
    if not np.any(use):
        return float("nan"), float("nan")
    lr, sens = point_log_ratios(s[use], d[use])
    w = 1.0 / np.maximum(sens**2, 1e-30)
    mean = float(np.sum(w * lr) / np.sum(w))
    sd = float(np.sqrt(np.sum(w * (lr - mean) ** 2) / np.sum(w) / max(lr.size - 1, 1)))
    return float(np.exp(mean)), sd


@dataclass(frozen=True)
class AreaRatios:
    """Effective area / A_ref per setting of one drop file, settings ascending."""

    setting: np.ndarray
    ratio: np.ndarray
    rel_sd: np.ndarray  # sd of the log of the pooled ratio (its points' scatter)
    command_sd: np.ndarray  # sd of log(area) of one commanded setting (gate_areas)
    n_trials: np.ndarray  # drop trials per setting

    def at(self, setting: np.ndarray | float) -> np.ndarray:
        """Ratio at any setting: monotone cubic (PCHIP) between measured settings, held outside.

        Only a rack drift puts a run between measured angles. The uncovered port
        area grows convexly just past the gate's edge; a piecewise-linear chord
        overstated the local slope there (and gave the closed gate a slope it
        does not have), which biased a fitted drift low.
        """
        x = np.asarray(setting, float)
        if self._pchip is None:
            return np.interp(x, self.setting, self.ratio)
        inside = self._pchip(x)
        return np.where(np.isfinite(inside), inside, np.interp(x, self.setting, self.ratio))

    @cached_property
    def _pchip(self) -> Callable[[np.ndarray], np.ndarray] | None:
        """Built once: ``at`` runs in every model evaluation."""
        if self.setting.size < 3:
            return None
        from scipy.interpolate import PchipInterpolator

        return PchipInterpolator(self.setting, self.ratio, extrapolate=False)


def area_ratios(drop: DropData) -> AreaRatios:
    settings = drop.settings()
    rows = [drop.select(s) for s in settings]
    out = [fit_area_ratio(r.supply_pa, r.drop_pa) for r in rows]
    rel_sd = np.array([o[1] for o in out])
    return AreaRatios(
        setting=np.array(settings, float),
        ratio=np.array([o[0] for o in out]),
        rel_sd=rel_sd,
        command_sd=command_scatter(rows, rel_sd, fit_area_ratio),
        n_trials=np.array([np.unique(r.trial).size for r in rows], float),
    )


def resolved_meters(meters: AreaRatios) -> tuple[np.ndarray, np.ndarray]:
    """(radius, ratio) of the meters whose drop-test ratio is resolved, radius ascending.

    A meter's ratio must grow with its radius (a bigger hole passes more air).
    The smallest meters break that: the reference restriction then sees a
    pressure difference of the order of the differential sensor's noise, and
    the readings that survive the drop filter are the ones noise pushed up, so
    their ratio has a floor (on the bench ~0.13-0.18 for the 0.425 and 0.668 mm
    meters, whose resolved ratios would be ~0.04 and ~0.10). Walking down from
    the largest meter, a meter is kept only while its ratio stays below a
    fraction ``RESOLVED_STEP`` of the next larger kept meter's; the first one that does not
    and every smaller one are dropped (they are below what the test resolves).
    """
    order = np.argsort(meters.setting)
    rad = meters.setting[order]
    rat = meters.ratio[order]
    keep = np.zeros(rad.size, bool)
    above = np.inf
    for i in range(rad.size - 1, -1, -1):
        ok = bool(np.isfinite(rat[i]) and rat[i] < RESOLVED_STEP * above)
        if not ok and np.isfinite(above):
            break
        if ok:
            keep[i] = True
            above = rat[i]
    return rad[keep], rat[keep]


@dataclass(frozen=True)
class ElasticLaw:
    """F_el(x) = A_bore p_static(x) on a uniform grid, from x(p = 0) upward.

    ``pressure_pa``/``extension_m``: the static curve's knots it was built from
    (per-pressure means, made non-decreasing), kept for plots and reports.
    """

    x_min_m: float
    dx_m: float
    force_n: np.ndarray
    pressure_pa: np.ndarray
    extension_m: np.ndarray

    def force(self, x_m: np.ndarray | float, buckle_n_per_m: float = 0.0) -> np.ndarray:
        x = np.asarray(x_m, float)
        grid = self.x_min_m + self.dx_m * np.arange(self.force_n.size)
        inside = np.interp(x, grid, self.force_n)
        slope = (self.force_n[-1] - self.force_n[-2]) / self.dx_m
        above = self.force_n[-1] + slope * (x - grid[-1])
        below = buckle_n_per_m * (x - self.x_min_m)
        return np.where(x < self.x_min_m, below, np.where(x > grid[-1], above, inside))

    def extension_at(self, force_n: np.ndarray | float) -> np.ndarray:
        """Inverse: the extension where the elastic force equals ``force_n`` (>= 0)."""
        f = np.asarray(force_n, float)
        grid = self.x_min_m + self.dx_m * np.arange(self.force_n.size)
        slope = (self.force_n[-1] - self.force_n[-2]) / self.dx_m
        inside = np.interp(f, self.force_n, grid)
        above = grid[-1] + (f - self.force_n[-1]) / slope
        return np.where(f > self.force_n[-1], above, inside)


def monotone_means(pressure_pa: np.ndarray, x_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean extension per held pressure, made non-decreasing by pooling neighbours.

    A tube extends further under more pressure. A mean that goes backwards
    (tracking noise, hysteresis between rising and falling sweeps) is pooled with
    its neighbour, weighted by point counts (pool-adjacent-violators), so that the
    curve can be inverted. Returns (pressure levels, pooled mean at each level).
    """
    levels = np.unique(pressure_pa)
    blocks: list[tuple[float, float, int]] = []  # (mean, weight, levels pooled)
    for p in levels:
        sel = pressure_pa == p
        blocks.append((float(np.mean(x_m[sel])), float(np.count_nonzero(sel)), 1))
        while len(blocks) > 1 and blocks[-2][0] > blocks[-1][0]:
            m2, w2, n2 = blocks.pop()
            m1, w1, n1 = blocks.pop()
            blocks.append(((m1 * w1 + m2 * w2) / (w1 + w2), w1 + w2, n1 + n2))
    x = np.concatenate([np.full(n, m) for m, _, n in blocks])
    return levels.astype(float), x


def elastic_law(dataset: Dataset) -> ElasticLaw:
    """Tabulate the static curve inverted, from p = 0 to 1.6x the highest static pressure.

    The curve is the static test itself: the mean extension at each held pressure
    of the rising sweeps (:meth:`StaticData.inflating`: a primed state is reached
    by inflating, and a deflating sweep reads the longer unloading branch of the
    latex's loop), joined by a monotone cubic (PCHIP), not the paper
    pipeline's pooled quadratic. The quadratic misses a strain-stiffening tube by
    different amounts at different pressures (docs/DYNAMIC_MODEL.md, "Equations"),
    and a force law that wrong at the primed state shifts the primed extension
    of the horizontal contraction runs and of the loaded, vertical launches by
    different amounts, which no constant offset can fix. Levels whose pooled means
    are equal are separated by a 1 nm slope so the curve stays invertible.
    Outside the tested pressures the end segments' slopes continue.
    """
    from scipy.interpolate import PchipInterpolator

    static = dataset.static
    fit_static(static)  # the contract's checks (enough distinct pressures, trials)
    a_bore = dataset.rig.bore_area_m2
    rising = static.inflating()
    p_knots, x_knots = monotone_means(static.pressure_pa[rising], static.displacement_m[rising])
    x_knots = x_knots + 1e-9 * np.arange(x_knots.size)  # strictly increasing
    curve = PchipInterpolator(p_knots, x_knots, extrapolate=False)
    p_lo, p_hi = float(p_knots[0]), float(p_knots[-1])
    p = np.linspace(min(0.0, p_lo), 1.6 * p_hi, 4000)
    x = curve(np.clip(p, p_lo, p_hi))
    slope_lo = (x_knots[1] - x_knots[0]) / (p_knots[1] - p_knots[0])
    slope_hi = (x_knots[-1] - x_knots[-2]) / (p_knots[-1] - p_knots[-2])
    x = np.where(p < p_lo, x_knots[0] + slope_lo * (p - p_lo), x)
    x = np.where(p > p_hi, x_knots[-1] + slope_hi * (p - p_hi), x)
    grid = np.linspace(x[0], x[-1], ELASTIC_POINTS)
    force = a_bore * np.interp(grid, x, p)
    return ElasticLaw(
        x_min_m=float(grid[0]),
        dx_m=float(grid[1] - grid[0]),
        force_n=force,
        pressure_pa=p_knots,
        extension_m=x_knots,
    )


@dataclass(frozen=True)
class Characterisation:
    """Everything fixed before the dynamic fit: rig constants, elastic law, area ratios."""

    dataset: Dataset
    elastic: ElasticLaw
    orifice: AreaRatios
    sofd: AreaRatios
    exhaust: AreaRatios | None = None
    """The exhaust path without the gate (exhaust_drop.csv), when the rig measured it."""

    @cached_property
    def primed_frames(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per contraction trial, the frames that read its primed extension, once.

        (index, valid, displacement): rows padded to the longest trial's count
        (index 0, valid False, displacement 0), so that the fit's primed block is
        one vectorised mean. The frames are those up to ``PRIMED_WINDOW_S`` (the
        valve has barely moved), else the first two.
        """
        rows = []
        for t in self.dataset.contraction.trials:
            idx = np.flatnonzero(t.time_s <= PRIMED_WINDOW_S)
            rows.append(idx if idx.size else np.arange(min(2, t.time_s.size)))
        k = max((r.size for r in rows), default=0)
        index = np.zeros((len(rows), k), int)
        valid = np.zeros((len(rows), k), bool)
        measured = np.zeros((len(rows), k))
        for i, (r, t) in enumerate(zip(rows, self.dataset.contraction.trials, strict=True)):
            index[i, : r.size], valid[i, : r.size] = r, True
            measured[i, : r.size] = t.displacement_m[r]
        return index, valid, measured

    def exhaust_path_area_m2(self, meter_area: Callable[[np.ndarray], np.ndarray]) -> float | None:
        """Effective area of the exhaust path without the gate (end fitting, hose, valve
        port), from its drop test via the meters like a gate angle's; None when the rig
        did not measure it. It is in series with the gate or the meter of every run."""
        if self.exhaust is None:
            return None
        return float(self.equivalent_area_m2(self.exhaust.ratio[:1], meter_area)[0])

    @cached_property
    def tracked_flat_m(self) -> np.ndarray:
        """Every contraction trial's tracked displacement, concatenated in trial order
        (the layout of :meth:`FrameSampler.values
        <host.models.dynamic.frames.FrameSampler.values>`)."""
        trials = self.dataset.contraction.trials
        return np.concatenate([t.displacement_m for t in trials]) if trials else np.zeros(0)

    @cached_property
    def frame_starts(self) -> np.ndarray:
        """Where each contraction trial's frames start in :attr:`tracked_flat_m`."""
        sizes = [t.displacement_m.size for t in self.dataset.contraction.trials]
        if not sizes:
            return np.zeros(0, int)
        return np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(int)

    def strided_frames(self, step: int) -> tuple[np.ndarray, np.ndarray]:
        """(flat index, trial) of every ``step``-th frame of every trial, in trial order:
        the fitted frames of :func:`~host.models.dynamic.residuals.residual_vector`."""
        # the instance dict, as cached_property's: the dataclass is frozen, the step
        # is the residuals' to choose (FRAME_STEP), and every evaluation asks for it
        cache = self.__dict__.setdefault("_strided", {})
        if step not in cache:
            sizes = [t.displacement_m.size for t in self.dataset.contraction.trials]
            starts = self.frame_starts
            parts = [s + np.arange(0, n, step) for s, n in zip(starts, sizes, strict=True)]
            index = np.concatenate(parts) if parts else np.zeros(0, int)
            trial = np.repeat(np.arange(len(sizes)), [p.size for p in parts])
            cache[step] = (index, trial)
        return cache[step]

    @cached_property
    def resolved_meters(self) -> tuple[np.ndarray, np.ndarray]:
        """:func:`resolved_meters` of the orifice meters, once (used in every evaluation)."""
        return resolved_meters(self.orifice)

    def equivalent_area_m2(
        self, ratio: np.ndarray, meter_area: Callable[[np.ndarray], np.ndarray]
    ) -> np.ndarray:
        """Effective area of a device from its drop-test ratio, via the orifice meters.

        Within the meters' range the device gets the area of the meter radius
        whose ratio matches (interpolation among measured meters, as the paper
        does with its drop slopes), so the flow law matters only for the
        ordering and the meters' own Cd(radius) sets the scale. Above the largest
        meter the ratio extrapolates in proportion: area = largest meter's area x
        ratio / its ratio (continuing the radius instead would carry the meters'
        falling Cd into a device that is not a bigger orifice). Below the
        smallest usable meter, likewise in proportion.

        Only meters whose ratio is resolved enter (:func:`resolved_meters`): an
        unresolved ratio is inflated by the sensor's noise floor and would land
        inside the SOFD's range, misplacing its areas there
        (docs/DYNAMIC_MODEL.md, "Effective areas from the drop tests").
        """
        r = np.asarray(ratio, float)
        rad, rat = self.resolved_meters
        inside = np.asarray(meter_area(np.interp(r, rat, rad)), float)
        above = np.asarray(meter_area(np.array(rad[-1])), float) * r / rat[-1]
        below = np.asarray(meter_area(np.array(rad[0])), float) * r / rat[0]
        return np.where(r > rat[-1], above, np.where(r < rat[0], below, inside))


UNRESOLVED_LOG_SD = 1.0
"""sd of log(area) given to a SOFD angle the drop test cannot resolve: its area is
known only to lie beyond the test's range (a factor e either way of the bound), so
its gate-area correction is left to the strokes at that angle."""


def _no_usable_point(device: str, file: Path) -> InputError:
    """The error for a drop file in which no device has a usable point."""
    return InputError(
        f"no {device} has a drop point with 0 < drop_kpa < supply_kpa, so no flow area "
        "can be measured (are the two columns swapped?)",
        file=file,
    )


def _bound_unresolved(ratios: AreaRatios, drop: DropData, file: Path) -> AreaRatios:
    """SOFD angles whose drop test has no usable point, given an area from its bound.

    A gate nearly shut passes so little air that the chamber reads the supply: with
    a gauge's offset every point then has drop >= supply, and the area is only known
    to be below what the test resolves (the ratio at drop = 0.995 x supply). A gate
    wide open likewise reads drop <= 0: above the ratio at drop = 0.01 x supply. Such
    an angle gets the bound moved a factor e inward, with log sd
    :data:`UNRESOLVED_LOG_SD`. Only when no angle at all is measured is it an error
    (then the columns are likely swapped).
    """
    bad = ~(np.isfinite(ratios.ratio) & (ratios.ratio > 0))
    if not bad.any():
        return ratios
    if bad.all():
        raise _no_usable_point("SOFD angle", file)
    ratio, rel_sd, command_sd = ratios.ratio.copy(), ratios.rel_sd.copy(), ratios.command_sd.copy()
    for i in np.flatnonzero(bad):
        sel = drop.select(float(ratios.setting[i]))
        s = float(np.max(sel.supply_pa))
        shut = bool(np.median(sel.drop_pa) >= 0.5 * np.median(sel.supply_pa))
        edge = np.array([0.995 * s if shut else 0.01 * s])
        lr, _ = point_log_ratios(np.array([s]), edge)
        ratio[i] = float(np.exp(lr[0] + (-1.0 if shut else 1.0)))
        rel_sd[i] = command_sd[i] = max(float(command_sd[i]), UNRESOLVED_LOG_SD)
    return replace(ratios, ratio=ratio, rel_sd=rel_sd, command_sd=command_sd)


def characterise(dataset: Dataset) -> Characterisation:
    """The characterisation the dynamic model needs; InputError (naming the file) when a
    drop test cannot give an area: the model would have nothing to vent through.

    An orifice meter or a SOFD angle the test cannot resolve is not an error: the
    meters that are resolved carry the scale (:func:`resolved_meters`) and an
    unresolved angle gets an area from the test's bound (:func:`_bound_unresolved`).
    """
    base = Path(dataset.path)
    orifice = area_ratios(dataset.orifice_drop)  # unresolved meters: resolved_meters
    sofd = _bound_unresolved(
        area_ratios(dataset.sofd_drop), dataset.sofd_drop, base / "sofd_drop.csv"
    )
    if not np.any(np.isfinite(orifice.ratio) & (orifice.ratio > 0)):
        raise _no_usable_point("orifice meter", base / "orifice_drop.csv")
    if resolved_meters(orifice)[0].size == 0:
        raise InputError(
            "no orifice meter's drop test resolves its area (each ratio must grow with the radius)",
            file=base / "orifice_drop.csv",
        )
    exhaust = None
    if dataset.exhaust_drop is not None:
        exhaust = area_ratios(dataset.exhaust_drop)
        if not np.all(np.isfinite(exhaust.ratio) & (exhaust.ratio > 0)):
            raise _no_usable_point("exhaust path", base / "exhaust_drop.csv")
    return Characterisation(
        dataset=dataset, elastic=elastic_law(dataset), orifice=orifice, sofd=sofd,
        exhaust=exhaust,
    )  # fmt: skip
