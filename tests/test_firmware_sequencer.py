"""JUMP / PRIME / EXHAUST / ABORT sequencing and the watchdog, on the host simulator."""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from host.sim import FirmwareSim

PRIME_MS, TIMEOUT_MS, EXHAUST_MS = 1000, 3000, 500
SETTLE_BASE_MS, SETTLE_MS_PER_DEG, SERVO_RANGE_DEG = 50, 3, 160


def settle_ms(travel_tenths: int) -> int:
    return SETTLE_BASE_MS + (SETTLE_MS_PER_DEG * travel_tenths + 9) // 10


def events(lines: list[str]) -> dict[str, int]:
    """EVT name -> ms of its first occurrence."""
    found: dict[str, int] = {}
    for line in lines:
        if line.startswith("EVT "):
            _, ms, name, *_ = line.split()
            found.setdefault(name, int(ms))
    return found


def supply_intervals(fw: FirmwareSim) -> list[tuple[int, int]]:
    """(start, end) ms of every SUPPLY period in the timeline (open one ends now)."""
    out, start = [], None
    for s in fw.timeline:
        if s.supply and start is None:
            start = s.ms
        elif not s.supply and start is not None:
            out.append((start, s.ms))
            start = None
    if start is not None:
        out.append((start, fw.millis))
    return out


def status(fw: FirmwareSim) -> str:
    (line,) = [r for r in fw.command("STATUS?", 1) if r.startswith("OK")]
    return line.split()[2]


def test_jump_primes_with_the_servo_then_exhausts_then_done(fw):
    reply, *evts = fw.command("JUMP 120", 1)
    angle = round(float(reply.split()[-1]) * 10)
    t0 = events(evts)["PRIME"]
    assert evts == [f"EVT {t0} PRIME", f"EVT {t0} SERVO {angle / 10:.1f}"]
    assert settle_ms(angle) < PRIME_MS
    fw.run(PRIME_MS - 10)
    assert status(fw) == "PRIMING"
    fw.run(EXHAUST_MS + 20)
    lines = fw.read_lines()
    assert events(lines) == {"EXHAUST": t0 + PRIME_MS, "DONE": t0 + PRIME_MS + EXHAUST_MS}
    assert status(fw) == "IDLE"
    assert supply_intervals(fw) == [(t0, t0 + PRIME_MS)]
    # the servo is commanded in the same millisecond as the valve
    assert any(s.ms == t0 and s.supply and s.angle_deg == angle / 10 for s in fw.timeline)


def test_settling_holds_the_supply_until_the_servo_arrives(fw):
    assert fw.command("SET prime_ms 100") == ["OK SET prime_ms 100"]
    reply, *evts = fw.command("JUMP 120", 1)
    angle = round(float(reply.split()[-1]) * 10)
    t0 = events(evts)["PRIME"]
    fw.run(t0 + 100 - fw.millis + 5)
    assert status(fw) == "SETTLING"
    fw.run(settle_ms(angle))
    assert events(fw.read_lines())["EXHAUST"] == t0 + settle_ms(angle)


@pytest.mark.parametrize("per_deg", [20, 1])
def test_a_settle_time_set_while_the_gate_moves_applies_to_that_move(fw, per_deg):
    """ANGLE, then SET settle_ms_per_deg before the gate arrives, then a JUMP to that
    same angle: the JUMP waits for the move as the settings now describe it, slower
    or faster (the fuzzer's 'EXHAUST before the servo had settled')."""
    fw.command("SET prime_timeout_ms 20000")
    fw.command("SET prime_ms 10")
    fw.run(2000)  # the boot move has settled
    rest = round(fw.timeline[-1].angle_deg * 10)
    reply = fw.command("JUMP 120", 1)[0]
    angle = round(float(reply.split()[-1]) * 10)
    fw.run(3000)
    assert "DONE" in events(fw.read_lines())
    assert fw.command(f"ANGLE {rest / 10:.1f}", 1) == [f"OK ANGLE {rest / 10:.1f}"]
    fw.run(2000)
    fw.read_lines()
    moved_at = fw.millis
    assert fw.command(f"ANGLE {angle / 10:.1f}", 1)[0].startswith("OK ANGLE")
    fw.run(5)  # a later millisecond: the move is under way
    assert fw.command(f"SET settle_ms_per_deg {per_deg}", 1) == [
        f"OK SET settle_ms_per_deg {per_deg}"
    ]
    fw.command("JUMP 120", 1)
    fw.run(SETTLE_BASE_MS + 20 * abs(angle - rest) // 10 + 50)
    arrival = moved_at + SETTLE_BASE_MS + (per_deg * abs(angle - rest) + 9) // 10
    exhaust = events(fw.read_lines())["EXHAUST"]
    assert exhaust == max(arrival, moved_at + 5 + 1 + 10)  # or prime_ms, if that is later


@pytest.mark.parametrize("idle_days", [1, 25, 40, 60])
def test_a_gate_that_settled_days_ago_is_not_waited_for_again(fw, idle_days):
    """The settle wait is time since the move: a deadline stored in the past reads
    as the future again after 24.8 days (a signed look), and a JUMP to the angle
    the gate already holds would wait as long again, past prime_timeout_ms. At 60
    days the clock itself has wrapped; the sequencer's deadlines must hold across."""
    reply = fw.command("JUMP 120", 1)[0]
    fw.run(PRIME_MS + EXHAUST_MS + 20)
    assert "DONE" in events(fw.read_lines())
    fw.idle(idle_days * 86_400_000)
    again, *evts = fw.command("JUMP 120", 1)
    assert again == reply
    t0 = events(evts)["PRIME"]
    fw.run(PRIME_MS + EXHAUST_MS + 20)
    lines = fw.read_lines()
    assert events(lines) == {
        "EXHAUST": (t0 + PRIME_MS) % 2**32,
        "DONE": (t0 + PRIME_MS + EXHAUST_MS) % 2**32,
    }, lines


def test_hardware_commands_are_busy_during_a_jump_but_queries_are_not(fw):
    fw.command("JUMP 100", 1)
    for line in ("JUMP 50", "ANGLE 10", "PRIME", "EXHAUST", "SET prime_ms 900", "SAVE", "TABLE?"):
        assert fw.command(line, 1) == ["ERR BUSY"], line
    for line in ("STATUS?", "INFO?", "ID?", "GET prime_ms"):
        assert fw.command(line, 1)[0].startswith("OK"), line


@pytest.mark.parametrize("how", ["line", "realtime"])
def test_abort_while_primed_closes_the_gate_before_venting(fw, how):
    fw.command("JUMP 120", 1)
    fw.run(settle_ms(int(fw.timeline[-1].angle_deg * 10)) + 20)  # gate arrived, still primed
    angle = fw.timeline[-1].angle_deg
    if how == "line":
        assert fw.command("ABORT", 1) == ["OK ABORT"]
    else:
        fw.realtime_abort()
        fw.run(1)
        assert fw.read_lines() == []  # the realtime byte gets no reply line
    t_abort = fw.millis - 1
    assert fw.timeline[-1].angle_deg == 0.0 and fw.timeline[-1].supply
    fw.run(1000)
    lines = fw.read_lines()
    close = settle_ms(int(angle * 10))
    assert events(lines) == {"ABORTED": t_abort + close}
    vent = next(s for s in fw.timeline if s.ms >= t_abort and not s.supply)
    assert vent.ms == t_abort + close and vent.angle_deg == 0.0
    assert status(fw) == "IDLE"


def test_realtime_abort_inside_a_line_leaves_the_line_intact(fw):
    fw.write(b"STA\x18TUS?\n")
    fw.run(2)
    lines = fw.read_lines()
    assert "OK STATUS IDLE ANGLE 0.0 VALVE EXHAUST" in lines
    assert any(line.endswith("ABORTED") for line in lines)


def test_abort_when_idle_or_exhausting_is_immediate(fw):
    lines = fw.command("ABORT", 1)
    assert lines[0] == "OK ABORT" and lines[1].endswith("ABORTED")
    fw.command("JUMP 50", PRIME_MS + 100)
    fw.read_lines()
    lines = fw.command("ABORT", 1)
    assert lines[0] == "OK ABORT" and lines[1].endswith("ABORTED")
    fw.run(EXHAUST_MS)
    assert "DONE" not in events(fw.read_lines())


def test_manual_prime_vents_by_itself_within_the_timeout(fw):
    assert fw.command("ANGLE 30", 1) == ["OK ANGLE 30.0"]
    lines = fw.command("PRIME", 1)
    assert lines[0] == "OK PRIME"
    t0 = events(lines)["PRIME"]
    assert fw.command("PRIME", 1) == ["OK PRIME"]  # does not extend the timeout
    fw.run(TIMEOUT_MS + 200)
    evts = events(fw.read_lines())
    settle_max = SETTLE_BASE_MS + SETTLE_MS_PER_DEG * SERVO_RANGE_DEG
    assert evts["TIMEOUT"] == t0 + TIMEOUT_MS - settle_max
    assert evts["ABORTED"] == evts["TIMEOUT"] + settle_ms(300)
    assert supply_intervals(fw) == [(t0, evts["ABORTED"])]


def test_manual_prime_angle_and_exhaust_make_a_manual_jump(fw):
    fw.command("PRIME", 100)
    assert fw.command("ANGLE 40", 1) == ["OK ANGLE 40.0"]
    lines = fw.command("EXHAUST", 1)
    assert lines[0] == "OK EXHAUST" and lines[1].endswith("EXHAUST")
    assert not fw.timeline[-1].supply and fw.timeline[-1].angle_deg == 40.0


def test_watchdog_reset_after_a_hung_loop_is_safe_and_reported(fw):
    fw.command("PRIME", 10)
    assert fw.command("HANG", 1) == ["OK HANG"]
    assert fw.hung and fw.timeline[-1].supply
    fw.run(600)
    lines = fw.read_lines()
    assert lines[0].startswith("READY ipam-sofd 0.1.0 TABLE ")
    assert lines[1].endswith("RESET WATCHDOG")
    assert not fw.timeline[-1].supply
    assert all(end - start <= 510 for start, end in supply_intervals(fw))


def test_reset_while_primed_vents(fw):
    fw.command("JUMP 100", 200)
    fw.reset()
    assert not fw.timeline[-1].supply
    assert any(line.startswith("READY") for line in fw.read_lines())


actions = st.one_of(
    st.tuples(st.just("line"), st.sampled_from(["JUMP 30", "JUMP 120", "JUMP 130.8", "PRIME"])),
    st.tuples(st.just("line"), st.sampled_from(["EXHAUST", "ABORT", "ANGLE 0", "ANGLE 160"])),
    st.tuples(st.just("byte"), st.just("\x18")),
    st.tuples(st.just("wait"), st.integers(1, 3500)),
)


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(st.lists(actions, min_size=1, max_size=12))
def test_supply_never_outlasts_the_timeout_and_aborts_always_vent(fw, script):
    aborts = []
    for kind, value in script:
        if kind == "wait":
            fw.run(value)
            continue
        fw.write(value.encode() + (b"\n" if kind == "line" else b""))
        if value in ("ABORT", "\x18"):
            aborts.append(fw.millis)
        fw.run(1)
    fw.run(TIMEOUT_MS + 100)
    settle_max = SETTLE_BASE_MS + SETTLE_MS_PER_DEG * SERVO_RANGE_DEG
    intervals = supply_intervals(fw)
    assert all(end - start <= TIMEOUT_MS for start, end in intervals)
    for t in aborts:
        assert all(not (start <= t and end > t + settle_max + 1) for start, end in intervals)
    assert not fw.timeline[-1].supply
    fw.command("ABORT", 1)
    fw.timeline.clear()


def test_run_until_waits_for_the_end_of_a_jump(fw):
    fw.send("JUMP 90")
    lines = fw.run_until("EVT", 10)
    assert lines[0].startswith("OK JUMP 90.0 ")
    done = fw.run_until("EVT") + fw.run_until("EVT")
    assert done[-1].split()[2] == "DONE"
    with pytest.raises(TimeoutError):
        fw.run_until("EVT", 50)
