"""Each hidden effect leaves its documented signature, and only there.

Every comparison is against the same seed without the effect: the physical
scatter draws do not depend on the effects, so differences are the effect alone.
"""

from __future__ import annotations

import numpy as np
import pytest

from host.bench import effects, simulate_session

SEED = 2


@pytest.fixture(scope="module")
def base():
    return simulate_session("paper", seed=SEED, trials=5)


def _with(**magnitudes):
    return simulate_session("paper", effects=magnitudes, seed=SEED, trials=5)


def _trace(session, kind, setting, trial):
    dyn = session.dynamic
    for col, j in enumerate(dyn.contraction_index):
        runs = dyn.runs
        if runs.kind[j] == kind and runs.setting[j] == setting and runs.trial[j] == trial:
            return dyn.contraction.t_s, dyn.contraction.x_m[:, col]
    raise KeyError((kind, setting, trial))


def _t_below(session, kind, setting, trial, fraction):
    t, x = _trace(session, kind, setting, trial)
    return t[np.argmax(x < fraction * x[0])]


def _heights(session, angle):
    la = session.launch
    sel = la["angle_deg"] == angle
    return la["height_mm"][sel], la["trial"][sel]


def _same(a, b, names=("static", "orifice_drop", "sofd_drop")):
    for name in names:
        for key, value in getattr(a, name).items():
            np.testing.assert_array_equal(value, getattr(b, name)[key], err_msg=f"{name}.{key}")


def test_catalogue_documents_every_effect():
    for e in effects.EFFECTS.values():
        assert e.unit and e.physics and e.signature
        assert e.limit[0] <= e.realistic[0] < e.realistic[1] <= e.limit[1]


def test_effects_are_off_by_default(base):
    assert all(v == 0.0 for v in base.effects.values())


def test_valve_delay_shifts_stroke_onset(base):
    late = _with(valve_delay=20.0)
    for setting in (64.0, 160.0):
        shift = _t_below(late, "sofd", setting, 1, 0.9) - _t_below(base, "sofd", setting, 1, 0.9)
        assert shift == pytest.approx(0.020, abs=0.002)
    np.testing.assert_allclose(late.launch["height_mm"], base.launch["height_mm"], atol=0.5)
    _same(base, late)


def test_rack_drift_trends_heights_within_a_block(base):
    drift = _with(rack_drift=1.5)
    for angle in (32.0, 64.0):
        h_d, trial = _heights(drift, angle)
        h_b, _ = _heights(base, angle)
        gain = h_d - h_b
        assert gain[trial == 1][0] == pytest.approx(0.0, abs=0.5)
        assert np.all(np.diff(gain) > 0)
        assert gain[-1] > 3.0
    _same(base, drift, ("static", "orifice_drop", "sofd_drop", "contraction"))


def test_supply_droop_lowers_later_runs_of_each_block(base):
    droop = _with(supply_droop=10.0)
    for setting in (0.425, 160.0):
        kind = "orifice" if setting < 10 else "sofd"
        first = [_trace(s, kind, setting, 1)[1][0] for s in (base, droop)]
        last = [_trace(s, kind, setting, 5)[1][0] for s in (base, droop)]
        assert first[1] == pytest.approx(first[0], abs=1e-6)
        assert last[1] < last[0] - 0.5e-3  # primed extension shorter
    h_d, trial = _heights(droop, 128.0)
    h_b, _ = _heights(base, 128.0)
    assert np.all((h_d - h_b)[trial > 1] < 0)
    s_d = droop.launch["supply_kpa"][droop.launch["trial"] == 5]
    s_b = base.launch["supply_kpa"][base.launch["trial"] == 5]
    assert np.mean(s_b - s_d) > 7.0


def test_softening_grows_with_sequence(base):
    soft = _with(softening=15.0)
    _same(base, soft)  # the static curve is measured at the start, at full stiffness
    x_soft = soft.dynamic.x0_m
    x_base = base.dynamic.x0_m
    kind = np.asarray(base.dynamic.runs.kind)
    seq = np.asarray(base.dynamic.runs.sequence)
    sel = kind != "nominal"
    gain = (x_soft - x_base)[sel]
    order = np.argsort(seq[sel])
    assert np.all(gain > 0)
    assert gain[order][-1] > 5 * gain[order][0]
    assert np.corrcoef(seq[sel], gain)[0, 1] > 0.9


def test_payload_prestretch_raises_launches_only(base):
    pre = _with(payload_prestretch=3.0)
    _same(base, pre, ("static", "orifice_drop", "sofd_drop", "contraction"))
    for angle in (0.0, 64.0, 160.0):
        assert np.all(_heights(pre, angle)[0] > _heights(base, angle)[0] + 2.0)


def test_exhaust_restriction_slows_large_openings_most(base):
    restr = _with(exhaust_restriction=0.85)
    _same(base, restr)  # the characterisation did not have it
    slow_large = _t_below(restr, "sofd", 160.0, 1, 0.5) - _t_below(base, "sofd", 160.0, 1, 0.5)
    slow_small = _t_below(restr, "sofd", 0.0, 1, 0.5) - _t_below(base, "sofd", 0.0, 1, 0.5)
    assert slow_large > 0.001
    assert slow_small < 0.5 * slow_large
    drop_large = np.mean(_heights(base, 160.0)[0] - _heights(restr, 160.0)[0])
    drop_small = np.mean(_heights(base, 0.0)[0] - _heights(restr, 0.0)[0])
    assert drop_large > 5.0 and drop_large > 3 * abs(drop_small)


def test_blast_leak_speeds_small_sofd_openings_only(base):
    blast = _with(blast_leak=1.5)
    _same(base, blast)  # the steady drop test does not lift the gate
    faster = _t_below(base, "sofd", 0.0, 1, 0.5) - _t_below(blast, "sofd", 0.0, 1, 0.5)
    assert faster > 0.003
    _, x_o = _trace(blast, "orifice", 0.425, 1)
    np.testing.assert_array_equal(x_o, _trace(base, "orifice", 0.425, 1)[1])
    assert np.mean(_heights(blast, 0.0)[0] - _heights(base, 0.0)[0]) > 3.0


def test_unknown_or_out_of_range_effect_is_an_input_error():
    from host.errors import InputError

    with pytest.raises(InputError, match="valid effects"):
        effects.parse(["wobble=1"])
    with pytest.raises(InputError, match=r"0\.\.5"):
        effects.parse(["rack_drift=7"])
    with pytest.raises(InputError, match="NAME=MAGNITUDE"):
        effects.parse(["rack_drift"])
