"""The dynamic model: chamber + tube + plate, composed with a set of causes.

Our own formulation (see kernel.c and docs/DYNAMIC_MODEL.md). The base
parameters below are what every dataset needs; the inherent dynamics
(``air_spring``, ``overshoot``) and any accepted extension come from
:mod:`host.models.causes`. A parameter vector ``theta`` (SI) lists the base
parameters, then each active cause's, in order; :class:`DynamicModel` turns it
into simulated contractions and launch heights for the dataset's runs.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from host.constants import G_M_PER_S2, P_ATM_PA, R_AIR_J_PER_KG_K, T_AMBIENT_K
from host.models.causes import CATALOGUE, INHERENT, Param, RunInputs
from host.models.causes.base import SharedInputs
from host.models.dynamic import integrate
from host.models.dynamic.characterisation import Characterisation
from host.models.dynamic.frames import FrameSampler
from host.models.dynamic.gate_areas import GateAreas
from host.models.dynamic.runs import RunTable, dataset_runs, fresh_runs

DT_S = 5e-4
"""Fixed RK4 step. Fastest dynamics: the exhaust empties the chamber in ~4 ms at
full opening, the tube's free oscillation has a period of ~40 ms and the fold
contact ~5 ms. Halving the step changes the fitted trajectories by < 0.15 mm
(max) and launch heights by < 0.05 mm (checked in tests/test_dynamic_model.py)."""
STRIDE = 1
"""Output every step (0.5 ms), finer than the 960 Hz frames."""

BASE_PARAMS: tuple[Param, ...] = (
    Param("cd_small", "-", 0.3, 1.0, 0.0, 0.7, 1.0, "-"),
    Param("cd_large", "-", 0.3, 1.0, 0.0, 0.65, 1.0, "-"),
    Param("moving_mass_kg", "g", 0.004, 0.3, 0.0, 0.03, 1e3, "kg"),
    Param("viscous_n_s_per_m", "N s/m", 0.0, 30.0, 0.0, 0.5, 1.0, "N s/m"),
    Param("coulomb_n", "N", 0.0, 3.0, 0.0, 0.1, 1.0, "N"),
    Param("valve_open_s", "ms", 0.0, 0.005, 0.0, 0.002, 1e3, "s"),
    Param("plate_mass_kg", "g", 0.0, 0.4, 0.0, 0.05, 1e3, "kg"),
    Param("plate_viscous_n_s_per_m", "N s/m", 0.0, 30.0, 0.0, 0.5, 1.0, "N s/m"),
    Param("plate_coulomb_n", "N", 0.0, 10.0, 0.0, 0.2, 1.0, "N"),
    Param("primed_offset_m", "mm", -0.003, 0.003, 0.0, 0.0, 1e3, "m"),
    Param("fold_damping_n_s_per_m", "N s/m", 0.0, 100.0, 0.0, 5.0, 1.0, "N s/m"),
    Param("tracking_offset_m", "mm", -0.003, 0.003, 0.0, 0.0, 1e3, "m"),
)
"""Base parameters of the dynamic model (beyond the causes).

``cd_small``/``cd_large`` are the orifice meters' discharge coefficients at the
smallest radius and at the bore radius, linear in radius between; every device's
effective area is Cd x pi r_eq^2 of its equivalent meter radius from the drop
tests (:meth:`Characterisation.equivalent_area_m2`). The 3/2 valve's own exhaust port
is not a separate parameter: at the rig's openings its series effect is a few
per cent and the linear Cd(radius) absorbs it (a separate port area is
inseparable from Cd and from an uncharacterised restriction). Launch-only: the
plate's mass (plate and linkage, which no contraction run sees) and its guide
friction, dry (``plate_coulomb_n``, reflected through the linkage as ratio) and
viscous (``plate_viscous_n_s_per_m``, as ratio^2). From six launch angles mass
and friction are inseparable (|r| > 0.97), so which is fitted depends on the
rig: with a weighed plate (rig.toml ``[catapult] plate_mass_g``) the mass is
held and the friction fitted; without one the friction is held at 0 and the
fitted mass is an effective one that carries both (:meth:`DynamicModel.held`).
Both kinds of plate friction, because a viscous one alone takes its loss
mostly from the fast strokes and leaves the slow, low-opening launches
over-predicted, a deficit a cause that raises those heights (a rack drift)
would absorb (docs/DYNAMIC_MODEL.md, "Parameters").
``primed_offset_m``: the primed extension of every run sits a constant amount
off the static curve (friction holds the cap short or long depending on how the
pressure was reached); without it the
primed-extension residuals carry a constant bias that a drift-type cause
(softening) would absorb on a dataset that has no drift.
``fold_damping_n_s_per_m``: the loss of the fold contact that ends a stroke
past rest length (``overshoot``): the folded latex stack has hysteresis and its
layers rub. It acts only while the cap is past the fold limit, ramping in over
the first 0.3 mm of penetration. A lossless contact returns a hard stroke's
energy as a bounce, which the fit would tame with any cause that slows the
hardest strokes (a series restriction; docs/DYNAMIC_MODEL.md).
``tracking_offset_m``: the tracked point's constant offset from the origin the
static test measures extension from. Video tracking places its origin by hand on
a marker that sits off the end cap, while the static test reads the cap itself;
the offset moves every tracked frame and every tracked launch primed displacement
alike, the rest position at the end of a stroke included, which the primed offset
(a shift of the primed start only) cannot do. Without it a rig whose origin is a
millimetre off fits its stroke ends with the tube's stiffness and mass, and hands
the rest to a cause that shifts primed extensions (a pre-stretch, a softening).
"""
_TRACKING_INDEX = [p.name for p in BASE_PARAMS].index("tracking_offset_m")
"""Where ``tracking_offset_m`` sits in every ``theta`` (the base parameters lead)."""


def _distinct_rows(mat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(distinct rows in order of first appearance, each row's index among them).

    Exact (bitwise) equality, like ``np.unique(axis=0)``, without its sort: a fit
    dedupes a few dozen rows ~500 times, and each run is integrated on its own,
    so the order of the distinct rows changes nothing but the column they land in.
    """
    first: dict[bytes, int] = {}
    inverse = np.empty(mat.shape[0], int)
    rows = np.ascontiguousarray(mat)
    for i in range(rows.shape[0]):
        inverse[i] = first.setdefault(rows[i].tobytes(), len(first))
    keep = np.zeros(len(first), int)
    keep[inverse[::-1]] = np.arange(rows.shape[0])[::-1]  # each distinct row's first index
    return rows[keep], inverse


@dataclass
class Prediction:
    """Simulated data for the dataset's runs."""

    contraction_m: list[np.ndarray]  # per trial, at its own frame times
    height_m: np.ndarray  # per launch
    ok: bool
    sim: integrate.SimResult | None = None
    run_index: np.ndarray | None = None
    theta: np.ndarray | None = None  # the parameters it was simulated with
    launch_x0_m: np.ndarray | None = None  # per launch: the primed extension simulated
    contraction_flat_m: np.ndarray | None = None
    """``contraction_m`` concatenated (its arrays are views of it), when every trial was
    simulated: the residuals then take whole-array operations instead of one per trial."""


@dataclass
class DynamicModel:
    """The dynamic model on one dataset, with a chosen set of causes."""

    characterisation: Characterisation
    causes: tuple[str, ...] = INHERENT
    t_end_s: float = 0.0
    pinned: tuple[tuple[str, float], ...] = ()
    """Parameters held at a value for one fit (a profile's point), beside ``held()``'s."""
    runs: RunTable = field(init=False)
    """The dataset's runs (:func:`~host.models.dynamic.runs.dataset_runs`)."""
    gates: GateAreas = field(init=False)
    _frame_sampler: FrameSampler | None = field(default=None, init=False, repr=False)

    def __post_init__(self) -> None:
        self.runs = dataset_runs(self.characterisation.dataset)
        runs = self.runs
        sofd = self.characterisation.sofd
        self.gates = GateAreas.of(
            runs.setting[runs.valve == "sofd"], sofd.setting, sofd.command_sd, sofd.n_trials
        )
        if self.t_end_s <= 0:
            tmax = max(
                float(t.time_s.max()) for t in self.characterisation.dataset.contraction.trials
            )
            self.t_end_s = max(tmax + 0.005, 0.3)

    # --- parameters ----------------------------------------------------------------
    @property
    def params(self) -> tuple[Param, ...]:
        out = [*BASE_PARAMS, *self.gates.params]
        for name in self.causes:
            out.extend(CATALOGUE[name].params)
        return tuple(out)

    @property
    def names(self) -> list[str]:
        return [p.name for p in self.params]

    def start(self) -> np.ndarray:
        """Start values; two come from the data, so the optimiser starts in the right basin.

        The fold limit starts at the deepest tracked points (:meth:`fold_from_data`),
        and the moving mass at rig.toml's value when it is given.
        """
        th = np.array([p.start for p in self.params])
        names = self.names
        ds = self.characterisation.dataset
        if "fold_limit_m" in names:
            fold = self.fold_from_data()
            if fold is not None:
                th[names.index("fold_limit_m")] = fold[0]
        if ds.rig.moving_mass_kg:
            th[names.index("moving_mass_kg")] = ds.rig.moving_mass_kg
        for name, value in self.held().items():
            th[names.index(name)] = value
        return th

    def held(self) -> dict[str, float]:
        """Parameters held at a value instead of fitted (their two bounds are equal).

        The plate's mass when rig.toml gives it (``[catapult] plate_mass_g``): from
        the launch heights alone a heavier plate, a stickier plate guide and a
        pre-stretched tube are near-interchangeable, and a kitchen scale settles
        the one that can be weighed. With the mass held, the plate's guide
        friction is fitted; without a weighed plate the friction is held at 0
        and the fitted mass is an effective one that carries both
        (docs/DYNAMIC_MODEL.md, "Held parameters").
        """
        rig = self.characterisation.dataset.rig
        if rig.plate_mass_kg is not None:
            out = {"plate_mass_kg": float(rig.plate_mass_kg)}
        else:
            out = {"plate_viscous_n_s_per_m": 0.0, "plate_coulomb_n": 0.0}
        return {**out, **dict(self.pinned)}

    def pinned_at(self, name: str, value: float) -> DynamicModel:
        """This model with ``name`` held at ``value`` (for a profile of that parameter)."""
        return replace(self, pinned=(*self.pinned, (name, float(value))))

    def launch_only_names(self) -> set[str]:
        """Parameters only the launch runs see: the plate and launch-only causes."""
        names = {"plate_mass_kg", "plate_viscous_n_s_per_m", "plate_coulomb_n"}
        for cause in self.causes:
            if CATALOGUE[cause].acts_on == "launch":
                names.update(p.name for p in CATALOGUE[cause].params)
        return names

    def fold_from_data(self) -> tuple[float, float, float] | None:
        """(start, lower, upper) of the fold limit read off the deepest tracked points.

        When strokes reach well past rest length, the fastest of them end on the
        housing: the lowest per-trial minima (their 20 % quantile among trials
        deeper than 5 mm) mark the contact (stiff: the cap penetrates it by ~1
        mm). The fold limit is then searched within -2/+3 mm of that quantile.
        Without this the bounce at the contact makes the least squares surface
        multi-modal and the optimiser can settle with the fold limit at
        a few mm, tracking the bounce with damping instead.
        """
        minima = np.array(
            [
                float(t.displacement_m.min())
                for t in self.characterisation.dataset.contraction.trials
            ]
        )
        deep = minima[minima < -0.005]
        if deep.size < 3:
            return None
        q = float(np.quantile(deep, 0.2))
        p = next(q for q in self.params if q.name == "fold_limit_m")
        lo = max(p.lower, q - 0.002)
        hi = min(p.upper, q + 0.003)
        return float(np.clip(q + 0.0005, lo, hi)), lo, hi

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Bounds of every parameter; a held parameter's two bounds are its value."""
        lo = np.array([p.lower for p in self.params])
        hi = np.array([p.upper for p in self.params])
        names = self.names
        for name, value in self.held().items():
            lo[names.index(name)] = hi[names.index(name)] = value
        if "fold_limit_m" in names:
            fold = self.fold_from_data()
            if fold is not None:
                i = names.index("fold_limit_m")
                lo[i], hi[i] = fold[1], fold[2]
        return lo, hi

    def gate_deltas(self, theta: np.ndarray) -> np.ndarray:
        """The per-angle area corrections (log) of ``theta``, in ``gates.angles_deg`` order."""
        n = len(BASE_PARAMS)
        return np.asarray(theta[n : n + self.gates.angles_deg.size], float)

    def prior_residuals(self, theta: np.ndarray) -> np.ndarray:
        """Pseudo-residuals of the parameters' priors (the gate-area corrections)."""
        return self.gates.prior_residuals(self.gate_deltas(theta))

    def with_causes(self, causes: tuple[str, ...]) -> DynamicModel:
        """The model with ``causes``. Pins stay, but for the parameters of causes it
        drops: a candidate keeps the base's structure (the folded wall's loss pinned
        at 0, :func:`~host.models.dynamic.fitting.fit_multistart`)."""
        dropped = {p.name for c in self.causes if c not in causes for p in CATALOGUE[c].params}
        pins = tuple((n, v) for n, v in self.pinned if n not in dropped)
        return DynamicModel(self.characterisation, causes, self.t_end_s, pins)

    # --- simulation ----------------------------------------------------------------
    def simulate_runs(
        self, theta: np.ndarray, runs: RunTable
    ) -> tuple[integrate.SimResult, np.ndarray, np.ndarray]:
        """Simulate distinct runs; returns (result, index of each run's column, x0)."""
        rig = self.characterisation.dataset.rig
        values = dict(zip(self.names, theta, strict=True))
        inp = RunInputs.of(runs, rig.bore_area_m2)
        for name in self.causes:
            cause = CATALOGUE[name]
            cause.apply(inp, {p.name: values[p.name] for p in cause.params})
        a_bore = rig.bore_area_m2
        ratio = rig.plate_travel_per_stroke
        is_l = runs.is_launch
        payload_kg = runs.payload_kg
        # effective device areas from the drop-test ratios
        sofd = runs.valve == "sofd"
        angle = np.clip(runs.setting + inp.angle_offset_deg, rig.servo_min_deg, rig.servo_max_deg)

        def meter_area(radius_m: np.ndarray) -> np.ndarray:
            return self.meter_area_m2(values, radius_m)

        # the gate's correction goes with the commanded angle (a drifted run keeps
        # its block's), interpolated between corrected angles for the jump table
        gate = self.gates.scale(self.gate_deltas(theta), runs.setting)
        area = np.where(
            sofd,
            self.characterisation.equivalent_area_m2(
                self.characterisation.sofd.at(angle), meter_area
            )
            * gate,
            meter_area(runs.setting),
        )
        inv2 = inp.inv_series_area2
        path_m2 = self.characterisation.exhaust_path_area_m2(meter_area)
        if path_m2 is not None:  # the measured plumbing, in series with every device
            inv2 = inv2 + 1.0 / path_m2**2
        series = np.where(inv2 > 0, 1.0 / np.sqrt(np.maximum(inv2, 1e-300)), 0.0)
        m_tube = values["moving_mass_kg"]
        m_plate = values["plate_mass_kg"]
        m_att = np.where(is_l, m_tube + ratio**2 * (m_plate + payload_kg), m_tube)
        m_free = np.where(is_l, m_tube + ratio**2 * m_plate, m_tube)
        # launches: the actuator stands vertical, so the end cap, the plate and the
        # payload weigh on it (contraction runs lie horizontal on the guide)
        load_att = np.where(is_l, (m_tube + ratio * (m_plate + payload_kg)) * G_M_PER_S2, 0.0)
        load_free = np.where(is_l, (m_tube + ratio * m_plate) * G_M_PER_S2, 0.0)
        force0 = (inp.p0_gauge_pa * a_bore + load_att) / inp.stiffness_scale
        x0 = (
            self.characterisation.elastic.extension_at(force0)
            + inp.x0_offset_m
            + values["primed_offset_m"]
        )
        p0_abs = inp.p0_gauge_pa + P_ATM_PA
        mat = integrate.run_matrix(runs.size)
        c = integrate.col
        mat[:, c("x0_m")] = x0
        mat[:, c("p0_abs_pa")] = p0_abs
        mat[:, c("area_m2")] = area
        mat[:, c("series_area_m2")] = series
        mat[:, c("leak_m2_per_pa")] = inp.leak_m2_per_pa
        mat[:, c("delay_s")] = inp.delay_s
        mat[:, c("open_s")] = values["valve_open_s"]
        mat[:, c("stiffness_scale")] = inp.stiffness_scale
        mat[:, c("mass_attached_kg")] = m_att
        mat[:, c("mass_free_kg")] = m_free
        mat[:, c("load_attached_n")] = load_att
        mat[:, c("load_free_n")] = load_free
        mat[:, c("launch")] = is_l.astype(float)
        mat[:, c("rho_ref_kg_m3")] = p0_abs / (R_AIR_J_PER_KG_K * T_AMBIENT_K)
        mat[:, c("t_end_s")] = runs.t_end_s
        # runs that differ only in launch-specific columns still differ; dedupe exact rows
        uniq, inverse = _distinct_rows(mat)
        # viscous friction of the plate acts only in launches: fold it into a
        # per-run coulomb-free viscous term by splitting launch/contraction globals
        glob_c = self._globals(values, inp.shared, launch=False)
        glob_l = self._globals(values, inp.shared, launch=True)
        is_lu = uniq[:, c("launch")] > 0.5
        res = self._sim_split(glob_c, glob_l, uniq, is_lu)
        return res, inverse.ravel(), x0

    def meter_area_m2(self, values: dict[str, float], radius_m: np.ndarray) -> np.ndarray:
        """Effective area of an orifice meter of ``radius_m`` at parameters ``values``:
        the scale every drop-test area is read in (:meth:`Characterisation.equivalent_area_m2
        <host.models.dynamic.characterisation.Characterisation.equivalent_area_m2>`)."""
        return self.discharge(values, radius_m) * np.pi * np.asarray(radius_m) ** 2

    def exhaust_path_area_m2(self, theta: np.ndarray) -> float | None:
        """The measured exhaust path's effective area at ``theta``'s meter discharge
        coefficients; None when the dataset has no exhaust_drop.csv."""
        values = dict(zip(self.names, theta, strict=True))
        return self.characterisation.exhaust_path_area_m2(lambda r: self.meter_area_m2(values, r))

    def discharge(self, values: dict[str, float], radius_m: np.ndarray) -> np.ndarray:
        """Orifice discharge coefficient, linear in radius between the meters' extremes."""
        r_lo = float(self.characterisation.orifice.setting.min())
        r_hi = self.characterisation.dataset.rig.orifice_bore_radius_m
        u = (np.asarray(radius_m, float) - r_lo) / max(r_hi - r_lo, 1e-9)
        return values["cd_small"] + (values["cd_large"] - values["cd_small"]) * u

    def _globals(
        self, values: dict[str, float], shared: SharedInputs, launch: bool
    ) -> integrate.Globals:
        rig = self.characterisation.dataset.rig
        el = self.characterisation.elastic
        visc = values["viscous_n_s_per_m"]
        coulomb = values["coulomb_n"]
        if launch:  # the plate's guide friction, reflected through the linkage
            visc += rig.plate_travel_per_stroke**2 * values["plate_viscous_n_s_per_m"]
            coulomb += rig.plate_travel_per_stroke * values["plate_coulomb_n"]
        return integrate.Globals(
            bore_area_m2=rig.bore_area_m2,
            rest_length_m=rig.tube_length_m,
            dead_volume_m3=shared.dead_volume_m3,
            polytropic_index=shared.polytropic_index,
            viscous_n_s_per_m=visc,
            coulomb_n=coulomb,
            buckle_n_per_m=shared.buckle_n_per_m,
            fold_limit_m=shared.fold_limit_m,
            buckled_damping_n_s_per_m=shared.buckled_damping_n_s_per_m,
            contact_damping_n_s_per_m=values["fold_damping_n_s_per_m"],
            travel_ratio=rig.plate_travel_per_stroke,
            elastic_x_min_m=el.x_min_m,
            elastic_dx_m=el.dx_m,
            elastic_force_n=el.force_n,
        )

    def _sim_split(self, glob_c, glob_l, uniq, is_l) -> integrate.SimResult:
        """The contraction and the launch runs, each kind with its globals, as one
        result whose columns follow ``uniq``'s rows."""
        parts = [
            (mask, integrate.simulate(glob, uniq[mask], self.t_end_s, DT_S, STRIDE))
            for glob, mask in ((glob_c, ~is_l), (glob_l, is_l))
            if mask.any()
        ]
        if len(parts) == 1:  # one kind (a fit of contractions or of launches alone)
            return parts[0][1]
        n = uniq.shape[0]
        n_out = max(r.x_m.shape[0] for _, r in parts)
        x = np.zeros((n_out, n))
        sep = np.zeros(n, bool)
        xs = np.zeros(n)
        vs = np.zeros(n)
        xf = np.zeros(n)
        ok = True
        t = parts[0][1].t_s
        for mask, r in parts:
            x[: r.x_m.shape[0], mask] = r.x_m
            sep[mask], xs[mask], vs[mask], xf[mask] = (
                r.separated,
                r.x_sep_m,
                r.v_sep_up_m_s,
                r.x_final_m,
            )
            ok = ok and r.ok
            t = r.t_s
        return integrate.SimResult(t, x[: t.size], sep, xs, vs, xf, ok)

    def predict(
        self,
        theta: np.ndarray,
        *,
        contractions: bool = True,
        launches: bool = True,
        only: np.ndarray | None = None,
        base: Prediction | None = None,
    ) -> Prediction:
        """Simulate the dataset's runs (contraction trials, then launches).

        Skipped kinds come back as NaN, so a fit that uses only one kind does not
        pay for simulating the other. ``only`` (bool per run) restricts the
        simulation further; runs outside it are then taken from ``base`` (a
        prediction at parameters that differ only in what those runs do not
        see), which is how a Jacobian column of a gate-area correction costs the
        runs at that angle instead of all runs. Runs are integrated independently
        (fixed step), so the result equals a full prediction bit for bit.
        """
        runs = self.runs
        nc = runs.n_contraction
        keep = np.where(runs.is_launch, launches, contractions)
        if only is not None:
            keep = keep & np.asarray(only, bool)
        x0 = np.full(keep.size, np.nan)
        if not keep.any():
            idx = np.full(keep.size, -1)
            res = None
        elif not keep.all():
            res, idx_k, x0[keep] = self.simulate_runs(theta, runs.subset(keep))
            idx = np.full(keep.size, -1)
            idx[keep] = idx_k
        else:
            res, idx, x0 = self.simulate_runs(theta, runs)
        # what the camera reads: the simulated cap position plus the tracked point's
        # constant offset from the static test's origin (``tracking_offset_m``)
        track_m = float(theta[_TRACKING_INDEX])
        x0_l = np.asarray(x0, float)[nc:] + track_m
        trials = self.characterisation.dataset.contraction.trials
        sampled = flat = None
        if res is not None and bool(np.any(idx[:nc] >= 0)):
            frames = self._frames(res.t_s)
            flat = frames.values(res.x_m, idx[:nc]) + track_m
            sampled = frames.split(flat)
        curves = []
        for i, trial in enumerate(trials):
            if idx[i] >= 0 and sampled is not None:
                curves.append(sampled[i])
            elif base is not None:
                curves.append(base.contraction_m[i])
            else:
                curves.append(np.full(trial.time_s.size, np.nan))
        ratio = self.characterisation.dataset.rig.plate_travel_per_stroke
        h_sim = res.height_m(ratio) if res is not None else np.zeros(0)
        h_all = np.append(h_sim, np.nan)
        heights = h_all[idx[nc:]] if runs.n_launch else np.zeros(0)
        ok = res.ok if res is not None else True
        th = np.asarray(theta, float).copy()
        if base is not None:
            heights = np.where(idx[nc:] >= 0, heights, base.height_m)
            if base.launch_x0_m is not None:
                x0_l = np.where(idx[nc:] >= 0, x0_l, base.launch_x0_m)
            ok = ok and base.ok
            return Prediction(curves, heights, ok, None, None, th, x0_l)
        whole = flat if nc and bool(np.all(idx[:nc] >= 0)) else None
        return Prediction(curves, heights, ok, res, idx, th, x0_l, whole)

    def _frames(self, grid_s: np.ndarray) -> FrameSampler:
        """The trials' frames located on the kernel's output grid, once per grid."""
        cached = self._frame_sampler
        if cached is None or cached.grid_size != grid_s.size:
            times = [t.time_s for t in self.characterisation.dataset.contraction.trials]
            cached = self._frame_sampler = FrameSampler.of(times, grid_s)
        return cached

    def runs_seen_by(self, name: str) -> np.ndarray | None:
        """Runs whose simulation depends on parameter ``name`` (None: all of them).

        The gate-area corrections are seen by the SOFD runs commanded to their
        angle (contraction trials and launches alike); the plate and the
        launch-only causes by the launches.
        """
        runs = self.runs
        if name in self.launch_only_names():
            return runs.is_launch.copy()
        gates = self.gates
        for a, p in zip(gates.angles_deg, gates.params, strict=True):
            if p.name == name:
                return (runs.valve == "sofd") & (runs.setting == a)
        return None

    # --- predictions at arbitrary settings (the ModelFit callables) ----------------
    def height_at(
        self, theta: np.ndarray, angle_deg: np.ndarray, supply_pa: float | None = None
    ) -> np.ndarray:
        """Launch height of a fresh run at each commanded angle (rig payload), primed at
        ``supply_pa`` (gauge; None: the rig's nominal supply)."""
        rig = self.characterisation.dataset.rig
        a = np.atleast_1d(np.asarray(angle_deg, float))
        p0 = rig.supply_pressure_pa if supply_pa is None else float(supply_pa)
        runs = fresh_runs(
            "sofd", a, launch=True, p0_gauge_pa=p0, payload_kg=rig.payload_mass_kg,
        )  # fmt: skip
        res, idx, _ = self.simulate_runs(theta, runs)
        return res.height_m(rig.plate_travel_per_stroke)[idx]

    def contraction_at(
        self, theta: np.ndarray, valve: str, setting: float, time_s: np.ndarray
    ) -> np.ndarray:
        rig = self.characterisation.dataset.rig
        runs = fresh_runs(
            valve, np.array([setting]), launch=False, p0_gauge_pa=rig.supply_pressure_pa,
            payload_kg=0.0,
        )  # fmt: skip
        res, idx, _ = self.simulate_runs(theta, runs)
        return np.interp(np.asarray(time_s, float), res.t_s, res.x_m[:, idx[0]])
