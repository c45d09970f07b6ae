"""The runs the dynamic model simulates, as one typed table.

A run is one stroke of the actuator: a contraction trial (lying on its guide,
tracked) or a launch (standing, throwing the plate and payload). The dataset's
runs (:func:`dataset_runs`: every contraction trial, then every launch) and the
fresh runs of a prediction at arbitrary settings (:func:`fresh_runs`: the jump
table's height curve, a contraction at one setting) are the same structure, so
the model simulates both through one path and a cause sees the same fields.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from host.dataset import Dataset

T_END_MARGIN_S = 0.002
"""A contraction trial is integrated this far past its setting's longest record."""


@dataclass(frozen=True)
class RunTable:
    """Runs to simulate, one entry per run (arrays over runs, SI).

    In a dataset's table the contraction trials come first, then the launches
    (``is_launch`` is False then True).
    """

    is_launch: np.ndarray  # bool
    valve: np.ndarray  # str (object array): "orifice" | "sofd"
    setting: np.ndarray  # orifice radius (m) or commanded servo angle (deg)
    sequence: np.ndarray  # int, the session's run number, -1 when unknown
    block_pos: np.ndarray  # int, 0-based position in its block of identical runs
    session_frac: np.ndarray  # sequence / max sequence (0..1), 0 when unknown
    p0_gauge_pa: np.ndarray  # priming pressure before any cause (nominal or measured)
    p0_measured: np.ndarray  # bool: the priming pressure was measured (launch.csv)
    payload_kg: np.ndarray  # payload on the plate (0 for contraction runs)
    t_end_s: np.ndarray  # integration end per run; 0 = the whole simulation

    @property
    def size(self) -> int:
        return int(self.setting.size)

    @property
    def n_launch(self) -> int:
        return int(np.count_nonzero(self.is_launch))

    @property
    def n_contraction(self) -> int:
        return self.size - self.n_launch

    def subset(self, keep: np.ndarray) -> RunTable:
        """The runs where ``keep`` (bool per run) is set, in order."""
        return RunTable(**{f.name: getattr(self, f.name)[keep] for f in fields(self)})


def fresh_runs(
    valve: str, settings: np.ndarray, *, launch: bool, p0_gauge_pa: float, payload_kg: float
) -> RunTable:
    """Runs at ``settings`` with no session history (first of their block, nominal supply)."""
    n = settings.size
    return RunTable(
        is_launch=np.full(n, launch),
        valve=np.array([valve] * n, dtype=object),
        setting=settings.astype(float),
        sequence=-np.ones(n, int),
        block_pos=np.zeros(n, int),
        session_frac=np.zeros(n),
        p0_gauge_pa=np.full(n, p0_gauge_pa),
        p0_measured=np.zeros(n, bool),
        payload_kg=np.full(n, payload_kg),
        t_end_s=np.zeros(n),
    )


def _block_positions(keys: list[tuple], sequence: np.ndarray, order_hint: np.ndarray) -> np.ndarray:
    """0-based position of each run within its block of identical consecutive runs."""
    n = len(keys)
    seq = np.where(sequence >= 0, sequence, -1)
    if np.all(seq >= 0):
        order = np.argsort(seq, kind="stable")
    else:
        order = np.lexsort((order_hint, np.array([hash(k) for k in keys])))
    pos = np.zeros(n, int)
    prev = None
    k = 0
    for idx in order:
        k = k + 1 if keys[idx] == prev else 0
        pos[idx] = k
        prev = keys[idx]
    return pos


def dataset_runs(dataset: Dataset) -> RunTable:
    """The dataset's runs: every contraction trial, then every launch.

    Launches prime at launch.csv's measured supply where it has one (nominal
    elsewhere) and carry its payload (rig.toml's where it has none); contraction
    trials at contraction.csv's supply reading where it has one (a session over
    several supply pressures), nominal elsewhere. Each contraction trial is
    integrated only as far as its setting's longest record.
    """
    trials = dataset.contraction.trials
    launch = dataset.launch
    rig = dataset.rig
    nc = len(trials)
    valve = [t.valve for t in trials]
    setting = [t.setting for t in trials]
    seq = [t.sequence if t.sequence is not None else -1 for t in trials]
    tr = [t.trial for t in trials]
    is_launch = [False] * nc
    nl = 0
    p0_l = np.zeros(0)
    payload_l = np.zeros(0)
    measured = False
    if launch is not None:
        nl = launch.angle_deg.size
        valve += ["sofd"] * nl
        setting += list(launch.angle_deg)
        seq += list(launch.sequence if launch.has_sequence else -np.ones(nl, int))
        tr += list(launch.trial)
        is_launch += [True] * nl
        measured = bool(launch.has_supply)
        nominal = rig.supply_pressure_pa
        p0_l = launch.supply_pa.copy() if measured else np.full(nl, nominal)
        p0_l = np.where(np.isfinite(p0_l), p0_l, nominal)
        payload_l = launch.payload_kg if launch.has_payload else np.full(nl, np.nan)
        payload_l = np.where(np.isfinite(payload_l), payload_l, rig.payload_mass_kg)
    p0_c = np.array(
        [rig.supply_pressure_pa if t.supply_pa is None else t.supply_pa for t in trials], float
    )
    sequence = np.array(seq, int)
    keys = [("L" if il else "C", v, s) for il, v, s in zip(is_launch, valve, setting, strict=True)]
    pos = _block_positions(keys, sequence, np.array(tr))
    smax = sequence.max() if sequence.size and sequence.max() > 0 else 0
    frac = np.where(sequence > 0, sequence / smax, 0.0) if smax > 0 else np.zeros(sequence.size)
    t_end = np.zeros(len(valve))
    longest: dict[tuple[str, float], float] = {}
    for t in trials:
        key = (t.valve, t.setting)
        longest[key] = max(longest.get(key, 0.0), float(t.time_s.max()))
    for i, t in enumerate(trials):
        t_end[i] = longest[(t.valve, t.setting)] + T_END_MARGIN_S
    return RunTable(
        is_launch=np.array(is_launch, bool),
        valve=np.array(valve, dtype=object),
        setting=np.array(setting, float),
        sequence=sequence,
        block_pos=pos,
        session_frac=frac,
        p0_gauge_pa=np.concatenate([p0_c, p0_l]),
        p0_measured=np.concatenate(
            [np.array([t.supply_pa is not None for t in trials], bool), np.full(nl, measured)]
        ),
        payload_kg=np.concatenate([np.zeros(nc), payload_l]),
        t_end_s=t_end,
    )
