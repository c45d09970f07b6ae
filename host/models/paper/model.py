"""The source paper's model (section III), fitted to a dataset: :class:`PaperModel`.

This module only wires the steps together; each step lives in its own module
under :mod:`host.models`:
static quadratic (:mod:`static_fit`), drop lines and their area quadratics
(:mod:`pressure_drop`), eq. 1 (:mod:`flow`), the quasi-static contraction
curve (:mod:`contraction`), the measured band (:mod:`band`), the Co searches
and the Co(radius) fit (:mod:`discharge`), the SOFD effective area
(:mod:`sofd`) and eq. 3 (:mod:`launch`). docs/PAPER_MODEL.md explains the
choices made where the paper is silent.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from host.constants import G_M_PER_S2
from host.dataset import Dataset, Rig
from host.errors import InputError
from host.models.band import Band, measured_band
from host.models.contraction import QuasiStaticCurve, unit_curve
from host.models.discharge import (
    CoLsq,
    CoSearch,
    co_at_radius,
    fit_co_vs_radius,
    lsq_search,
    paper_search,
)
from host.models.interface import Progress, no_flight
from host.models.launch import launch_height_m
from host.models.polyfit import PolyFit
from host.models.pressure_drop import AreaDropModel, DropFit, fit_area_model, fit_drops
from host.models.sofd import SofdMap, sofd_map
from host.models.static_fit import fit_static

MAX_CACHED_CURVES = 512


@dataclass
class PaperModel:
    """Every fitted piece of the paper model, plus the predictions built from them."""

    rig: Rig
    static: PolyFit
    orifice_drops: list[DropFit]
    area_model: AreaDropModel
    sofd_drops: list[DropFit]
    sofd: SofdMap
    bands: dict[float, Band]
    co_paper: dict[float, CoSearch]
    co_lsq: dict[float, CoLsq]
    co_fit_paper: PolyFit
    co_fit_lsq: PolyFit
    co_fit: str
    _curves: dict[tuple[str, float], QuasiStaticCurve] = field(default_factory=dict)

    # --- derived quantities -------------------------------------------------------
    @property
    def radii_m(self) -> np.ndarray:
        return np.array(sorted(self.bands))

    @property
    def co_curve(self) -> PolyFit:
        """The Co(radius) fit that drives the predictions (``--co-fit``)."""
        return self.co_fit_paper if self.co_fit == "paper" else self.co_fit_lsq

    def co_of_radius(self, radius_m: np.ndarray | float) -> np.ndarray:
        r = self.radii_m
        return co_at_radius(self.co_curve, radius_m, float(r.min()), float(r.max()))

    def co_measured(self, radius_m: float) -> float:
        """The orifice meter's own fitted Co (from the chosen search)."""
        if self.co_fit == "paper":
            return self.co_paper[radius_m].co
        return self.co_lsq[radius_m].co

    def stroke_m(self) -> float:
        """Primed displacement at the supply pressure minus the final (0 gauge) one."""
        return float(self.static(self.rig.supply_pressure_pa) - self.static(0.0))

    def orifice_curve(self, radius_m: float) -> QuasiStaticCurve:
        """Co = 1 curve of an orifice meter (:func:`orifice_unit_curve`), cached."""
        key = ("orifice", radius_m)
        if key not in self._curves:
            self._curves[key] = orifice_unit_curve(
                self.rig, self.static, self.orifice_drops, self.area_model, radius_m
            )
        return self._curves[key]

    def orifice_peak_speed_m_s(self, radius_m: float) -> float:
        """v_max of a meter's quasi-static curve at the Co that drives its contraction."""
        return self.orifice_curve(radius_m).v_max_m_s(self._orifice_co(radius_m))

    def _orifice_co(self, radius_m: float) -> float:
        """A meter's own fitted Co if it was tracked, else Co(radius)."""
        if radius_m in self.bands:
            return self.co_measured(radius_m)
        return float(self.co_of_radius(radius_m))

    def sofd_curve(self, angle_deg: float) -> QuasiStaticCurve:
        """Co = 1 curve through the SOFD at any angle: effective area, SOFD's drop line."""
        key = ("sofd", float(angle_deg))
        if key not in self._curves:
            if len(self._curves) > MAX_CACHED_CURVES:
                self._curves.clear()  # callers may sweep fine angle grids; stay bounded
            self._curves[key] = unit_curve(
                self.static,
                self.sofd.line_at(angle_deg),
                float(self.sofd.area_at(angle_deg)),
                self.rig.bore_area_m2,
                self.rig.supply_pressure_pa,
            )
        return self._curves[key]

    def sofd_co(self, angle_deg: np.ndarray | float) -> np.ndarray:
        return self.co_of_radius(self.sofd.radius_at(angle_deg))

    def sofd_v1(self, angle_deg: np.ndarray) -> np.ndarray:
        """Peak speed for Co = 1 at each angle (v_max is exactly linear in Co)."""
        angles = np.atleast_1d(np.asarray(angle_deg, float))
        return np.array([self.sofd_curve(float(a)).v_max_m_s(1.0) for a in angles])

    # --- the ModelFit callables ----------------------------------------------------
    def contraction_m(self, valve: str, setting: float, time_s: np.ndarray) -> np.ndarray:
        if valve == "orifice":
            return self.orifice_curve(setting).at(self._orifice_co(setting), time_s)
        if valve == "sofd":
            return self.sofd_curve(setting).at(float(self.sofd_co(setting)), time_s)
        raise ValueError(f"unknown valve {valve!r}")

    def height_eq3_m(self, angle_deg: np.ndarray) -> np.ndarray:
        """Eq. 3 as published: negative where the plate cannot lift the payload off."""
        angle = np.atleast_1d(np.asarray(angle_deg, float))
        v_max = self.sofd_co(angle) * self.sofd_v1(angle)
        return launch_height_m(v_max, self.stroke_m(), self.rig.plate_travel_per_stroke)

    def height_m(self, angle_deg: np.ndarray) -> np.ndarray:
        """The physical launch height: eq. 3, and 0 (no flight) where eq. 3 is negative."""
        return no_flight(self.height_eq3_m(angle_deg))

    def co_sd(self) -> float:
        """1-sd uncertainty of Co(radius): see docs/PAPER_MODEL.md ("height_sd")."""
        fit = self.co_curve
        dof = fit.n - (fit.degree + 1)
        resid_se = fit.rmse * np.sqrt(fit.n / dof) if dof > 0 else 0.0
        diffs = [self.co_paper[r].co - self.co_lsq[r].co for r in self.bands]
        method = float(np.sqrt(np.mean(np.square(diffs)))) if diffs else 0.0
        return float(np.hypot(resid_se, method))

    def height_sd_m(self, angle_deg: np.ndarray) -> np.ndarray:
        """|dh/dCo| * sd(Co); dh/dCo = r^2 v1^2 Co / g because v_max = Co v1."""
        angle = np.atleast_1d(np.asarray(angle_deg, float))
        ratio = self.rig.plate_travel_per_stroke
        v1 = self.sofd_v1(angle)
        return np.abs(ratio**2 * v1**2 * self.sofd_co(angle) / G_M_PER_S2) * self.co_sd()


def orifice_unit_curve(
    rig: Rig,
    static: PolyFit,
    orifice_drops: list[DropFit],
    area_model: AreaDropModel,
    radius_m: float,
) -> QuasiStaticCurve:
    """Co = 1 curve of an orifice meter: its own drop line if it was measured.

    It needs only the static and drop-test fits, so the Co searches run on it
    before the model they complete exists.
    """
    line = next((f.line for f in orifice_drops if f.setting == radius_m), None)
    area = float(np.pi * radius_m**2)
    if line is None:
        line = area_model.line(area)
    return unit_curve(static, line, area, rig.bore_area_m2, rig.supply_pressure_pa)


def _orifice_trials(dataset: Dataset) -> dict[float, list]:
    radii = dataset.contraction.settings("orifice")
    if not radii:
        raise InputError(
            "no orifice-meter contractions (valve 'orifice'): the discharge coefficients "
            "cannot be fitted",
            file=Path(dataset.path) / "contraction.csv",
        )
    return {r: dataset.contraction.select("orifice", r) for r in radii}


def build(dataset: Dataset, co_fit: str, progress: Progress) -> PaperModel:
    """Fit every step of the paper model to ``dataset``."""
    base = Path(dataset.path)
    rig = dataset.rig
    static = fit_static(dataset.static, base / "static.csv")
    progress(f"static fit: quadratic over {static.n} points, rmse {static.rmse * 1e3:.3g} mm")
    orifice_drops = fit_drops(
        dataset.orifice_drop, file=base / "orifice_drop.csv", label="orifice meter"
    )
    area_model = fit_area_model(orifice_drops, file=base / "orifice_drop.csv")
    sofd_drops = fit_drops(dataset.sofd_drop, file=base / "sofd_drop.csv", label="SOFD angle")
    if not sofd_drops:
        raise InputError("no SOFD pressure-drop data", file=base / "sofd_drop.csv")
    progress(
        f"pressure-drop fits: {len(orifice_drops)} orifice meters, {len(sofd_drops)} SOFD angles"
    )
    trials = _orifice_trials(dataset)
    bands = {r: measured_band(ts, rig.frame_rate_hz) for r, ts in trials.items()}
    curves = {
        ("orifice", r): orifice_unit_curve(rig, static, orifice_drops, area_model, r) for r in bands
    }
    co_paper = {r: paper_search(curves[("orifice", r)], band) for r, band in bands.items()}
    co_lsq = {r: lsq_search(curves[("orifice", r)], band) for r, band in bands.items()}
    radii = np.array(sorted(bands))
    model = PaperModel(
        rig=rig,
        static=static,
        orifice_drops=orifice_drops,
        area_model=area_model,
        sofd_drops=sofd_drops,
        sofd=sofd_map(sofd_drops, area_model),
        bands=bands,
        co_paper=co_paper,
        co_lsq=co_lsq,
        co_fit_paper=fit_co_vs_radius(radii, np.array([co_paper[r].co for r in radii])),
        co_fit_lsq=fit_co_vs_radius(radii, np.array([co_lsq[r].co for r in radii])),
        co_fit=co_fit,
        _curves=curves,
    )
    progress(
        f"discharge coefficients: {len(radii)} orifice meters, Co(radius) degree "
        f"{model.co_fit_paper.degree} (paper search and least squares)"
    )
    progress(
        "SOFD effective areas: "
        + ", ".join(
            f"{a:g} deg {s * 1e6:.3g} mm2"
            for a, s in zip(model.sofd.angle_deg, model.sofd.area_m2, strict=True)
        )
    )
    return model
