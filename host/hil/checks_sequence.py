"""Conformance checks of the hardware sequences: JUMP timing from the EVT
stamps, BUSY, ABORT (line and realtime byte), manual valve/servo commands, and
on the simavr rig the pins themselves: servo pulse widths and valve edges
against the events, in simulated time."""

from __future__ import annotations

from codegen.lookup import table_lookup
from host.board import JumpResult
from host.board.lines import Err, Evt, Ok, format_tenths, parse_status, parse_tenths
from host.hil.context import (
    EDGE_TOL_MS,
    PULSE_TOL_US,
    TIMING_TOL_MS,
    HilContext,
    expect,
)
from host.simavr import RigTrace


def _safe(ctx: HilContext, where: str) -> None:
    st = parse_status(ctx.ok("STATUS?", "STATUS"))
    expect(st.state == "IDLE" and st.valve == "EXHAUST", f"{where}: not in the safe state: {st}")


def _off_ms(edge_ms: float, stamp: int) -> float:
    """How far an edge lies outside the stamped millisecond [stamp, stamp + 1).

    An EVT stamp is the firmware's whole-ms clock, whose phase against the
    rig's reset is unknown to within a millisecond; the edge is in contract
    when it lies within EDGE_TOL_MS of that millisecond.
    """
    return max(0.0, stamp - edge_ms, edge_ms - (stamp + 1))


def _valve_edge(trace: RigTrace, level: int, after_ms: float) -> float | None:
    """Firmware-ms time of the first valve edge to ``level`` at or after ``after_ms`` - 2."""
    for us, v in trace.valve:
        ms = trace.since_reset_ms(us)
        if v == level and ms >= after_ms - 2:
            return ms
    return None


def _settled_width(ctx: HilContext, ms: float) -> float | None:
    """The servo pulse width in force 45 ms (two 20 ms periods and a bit) after firmware
    time ``ms``, once the simulation has got that far (the rig logs widths only on change)."""
    reset = ctx.need_rig().trace().last_reset()
    at = reset + round((ms + 45) * 1000)
    trace = ctx.wait_trace(lambda t: t.now >= at + 15_000)
    return trace.width_at(at)


def _check_pins(ctx: HilContext, prime: Evt, exhaust: Evt, angle: int) -> str:
    """Rig only: valve edges at the PRIME/EXHAUST stamps, pulse width for the angle."""
    trace = ctx.wait_trace(lambda t: _valve_edge(t, 0, exhaust.ms) is not None)
    rise, fall = _valve_edge(trace, 1, prime.ms), _valve_edge(trace, 0, exhaust.ms)
    expect(rise is not None and fall is not None, "no valve edges recorded for the sequence")
    assert rise is not None and fall is not None
    expect(
        _off_ms(rise, prime.ms) <= EDGE_TOL_MS,
        f"valve SUPPLY edge at {rise:.3f} ms, EVT PRIME at {prime.ms}",
    )
    expect(
        _off_ms(fall, exhaust.ms) <= EDGE_TOL_MS,
        f"valve EXHAUST edge at {fall:.3f} ms, EVT EXHAUST at {exhaust.ms}",
    )
    width = _settled_width(ctx, prime.ms)
    want = ctx.pulse_us(angle)
    expect(
        width is not None and abs(width - want) <= PULSE_TOL_US,
        f"servo pulse {width} us for {format_tenths(angle)} deg, expected {want:.1f} us",
    )
    return f"edges {rise - prime.ms:+.2f}/{fall - exhaust.ms:+.2f} ms, pulse {width:.1f} us"


def _one_jump(ctx: HilContext, obstacle: int) -> str:
    # The contract's hold time assumes a settled servo (the firmware may wait
    # longer for a move still under way, or right after a reset).
    before = ctx.rest_servo()
    result: JumpResult = ctx.board.jump(format_tenths(obstacle))
    expect(result.ok, f"JUMP {format_tenths(obstacle)} -> {result.reply.raw!r}")
    chosen = result.chosen
    assert chosen is not None
    target = obstacle + ctx.generated.margin_tenths
    expect(chosen.obstacle_tenths == obstacle, f"OK JUMP echoes {chosen.obstacle_tenths}")
    expect(chosen.target_tenths == target, f"TARGET {chosen.target_tenths} != obstacle + margin")
    want = table_lookup(ctx.generated.table, target)
    expect(chosen.angle_tenths == want, f"ANGLE {chosen.angle_tenths} != reference lookup {want}")
    names = [e.name for e in result.events]
    expect(names == ["PRIME", "SERVO", "EXHAUST", "DONE"], f"events {names}")
    prime, servo, exhaust, done = result.events
    expect(servo.args and parse_tenths(servo.args[0]) == want, f"EVT SERVO {servo.args} != {want}")
    hold = max(ctx.setting("prime_ms"), ctx.settle_ms(abs(want - before)))
    got_hold = exhaust.ms - prime.ms
    expect(
        abs(got_hold - hold) <= TIMING_TOL_MS,
        f"SUPPLY held {got_hold} ms, expected max(prime_ms, settle) = {hold} ms",
    )
    got_exhaust = done.ms - exhaust.ms
    expect(
        abs(got_exhaust - ctx.setting("exhaust_ms")) <= TIMING_TOL_MS,
        f"EXHAUST -> DONE {got_exhaust} ms, expected exhaust_ms = {ctx.setting('exhaust_ms')}",
    )
    note = f"{format_tenths(obstacle)} mm: {format_tenths(want)} deg, hold {got_hold} ms"
    if ctx.rig is not None:
        note += "; " + _check_pins(ctx, prime, exhaust, want)
    _safe(ctx, "after DONE")
    # checked last so a stamp slip does not hide the timing and pin results above
    expect(
        prime.ms == servo.ms,
        f"PRIME at {prime.ms} ms but SERVO at {servo.ms} ms (contract: same ms); {note}",
    )
    return note


def check_jump_timing(ctx: HilContext) -> str:
    """JUMP at the table's ends and middle: chosen angle, event order and timing."""
    g = ctx.generated
    lo, hi = g.min_obstacle_tenths, g.max_obstacle_tenths
    notes = [_one_jump(ctx, ob) for ob in (lo, (lo + hi) // 2, hi)]
    return " | ".join(notes)


def check_busy(ctx: HilContext) -> str:
    """During a sequence, moving commands get ERR BUSY; STATUS?/INFO? still answer."""
    g = ctx.generated
    ctx.board.forget_events()
    reply = ctx.reply(f"JUMP {format_tenths(g.min_obstacle_tenths)}")
    expect(isinstance(reply, Ok), f"JUMP -> {reply.raw!r}")
    try:
        for line in ("JUMP 50", "ANGLE 10", "PRIME", "EXHAUST", "SET exhaust_ms 100", "SAVE"):
            ctx.err(line, "BUSY")
        st = parse_status(ctx.ok("STATUS?", "STATUS"))
        expect(st.state in ("PRIMING", "SETTLING"), f"STATUS during the sequence: {st}")
        expect(st.valve == "SUPPLY", f"valve during PRIMING: {st.valve}")
        ctx.ok("INFO?", "INFO")
    finally:
        ctx.board.wait_event(("DONE", "ABORTED"))
    _safe(ctx, "after the BUSY sequence")
    return "BUSY x6, STATUS and INFO answered"


def _abort(ctx: HilContext, how: bytes) -> str:
    g = ctx.generated
    travel_from = table_lookup(g.table, g.max_obstacle_tenths + g.margin_tenths)
    ctx.rest_servo()  # the bound below is the settle time of travel_from -> min alone
    ctx.board.forget_events()
    reply = ctx.reply(f"JUMP {format_tenths(g.max_obstacle_tenths)}")
    expect(isinstance(reply, Ok), f"JUMP -> {reply.raw!r}")
    prime = ctx.board.wait_event(("PRIME",))
    seen = ctx.board.now()
    ctx.board.write(how)
    lag_ms = (ctx.board.now() - seen) * 1000 * ctx.speed
    if how != b"\x18":
        got = ctx.next_reply(how)
        expect(isinstance(got, Ok) and got.word == "ABORT", f"ABORT -> {got.raw!r}")
    aborted = ctx.board.wait_event(("ABORTED", "DONE"))
    expect(aborted.name == "ABORTED", "the sequence ran to DONE despite ABORT")
    # "at once": the gate's settle time for its travel back, plus how late we sent it
    # and USB-serial latency (up to ~16 ms per direction on FTDI parts, so 50 ms);
    # a loose bound that still catches an ABORT left waiting for the sequence's
    # end. On the rig the pins give the exact figure (see _abort_pins).
    took = aborted.ms - prime.ms
    bound = ctx.settle_ms(abs(travel_from - ctx.setting("servo_min_deg") * 10)) + lag_ms + 50
    expect(took <= bound, f"ABORTED {took} ms after PRIME; expected <= {bound:.0f} ms")
    st = parse_status(ctx.ok("STATUS?", "STATUS"))
    low = ctx.setting("servo_min_deg") * 10
    expect(
        (st.state, st.valve, st.angle_tenths) == ("IDLE", "EXHAUST", low),
        f"after ABORT: {st}, expected IDLE EXHAUST at {format_tenths(low)} deg",
    )
    note = f"ABORTED {aborted.ms - prime.ms} ms after PRIME"
    if ctx.rig is not None:
        note += "; " + _abort_pins(ctx, prime, aborted, travel_from, low)
    extra = [ln for ln in ctx.board.drain(0.2) if isinstance(ln, Ok | Err)]
    expect(not extra, f"stray replies after ABORT: {extra}")
    return note


def _abort_pins(ctx: HilContext, prime: Evt, aborted: Evt, start: int, low: int) -> str:
    """Rig only: the gate closes at once, SUPPLY lasts that travel's settle time, then EXHAUST."""
    trace = ctx.wait_trace(lambda t: _valve_edge(t, 0, aborted.ms) is not None)
    fall = _valve_edge(trace, 0, aborted.ms)
    expect(fall is not None, "no valve EXHAUST edge after ABORT")
    assert fall is not None
    expect(
        _off_ms(fall, aborted.ms) <= EDGE_TOL_MS,
        f"valve edge {fall:.2f} ms vs ABORTED {aborted.ms}",
    )
    # the close command is the last servo write before the valve vented
    writes = [trace.since_reset_ms(us) for us, _ in trace.ocr]
    close = next((ms for ms in reversed(writes) if prime.ms <= ms <= fall), None)
    expect(close is not None, "no servo command recorded after PRIME")
    assert close is not None
    settle = ctx.settle_ms(abs(start - low))
    held = fall - close
    expect(
        abs(held - settle) <= EDGE_TOL_MS + TIMING_TOL_MS,
        f"SUPPLY held {held:.1f} ms after the gate was told to close, expected settle {settle} ms",
    )
    width = _settled_width(ctx, close)
    want = ctx.pulse_us(low)
    expect(
        width is not None and abs(width - want) <= PULSE_TOL_US,
        f"pulse after ABORT {width} us, expected {want:.1f}",
    )
    return f"gate closed, SUPPLY {held:.1f} ms (settle {settle}), pulse {width:.1f} us"


def check_abort_line(ctx: HilContext) -> str:
    """ABORT mid-sequence ends in the safe state (gate at min flow, valve exhausted)."""
    return _abort(ctx, b"ABORT\n")


def check_abort_realtime(ctx: HilContext) -> str:
    """The realtime byte 0x18 aborts without a line terminator."""
    return _abort(ctx, b"\x18")


def check_abort_idle(ctx: HilContext) -> str:
    """ABORT at rest is accepted and leaves the board safe."""
    ctx.ok("ABORT", "ABORT")
    ctx.board.drain(0.2)
    _safe(ctx, "after ABORT at rest")
    return "OK ABORT"


def check_manual(ctx: HilContext) -> str:
    """ANGLE, PRIME, EXHAUST: replies, STATUS, and on the rig the pins."""
    top = ctx.setting("servo_max_deg") * 10
    angle = (top // 2) // 10 * 10
    got = ctx.ok(f"ANGLE {format_tenths(angle)}", "ANGLE")
    expect(got.args and parse_tenths(got.args[0]) == angle, f"{got.raw!r}")
    ctx.ok("PRIME", "PRIME")
    st = parse_status(ctx.ok("STATUS?", "STATUS"))
    expect(st.valve == "SUPPLY" and st.angle_tenths == angle, f"after PRIME: {st}")
    ctx.ok("EXHAUST", "EXHAUST")
    st = parse_status(ctx.ok("STATUS?", "STATUS"))
    expect(st.valve == "EXHAUST" and st.state == "IDLE", f"after EXHAUST: {st}")
    ctx.ok(f"ANGLE {format_tenths(ctx.setting('servo_min_deg') * 10)}", "ANGLE")
    ctx.board.drain(0.1)
    return f"ANGLE {format_tenths(angle)}, PRIME, EXHAUST"


def check_servo_pulses(ctx: HilContext) -> str:
    """Rig only: the OC1A pulse width for a sweep of commanded angles, +-10 us."""
    ctx.need_rig()
    lo, hi = ctx.setting("servo_min_deg") * 10, ctx.setting("servo_max_deg") * 10
    angles = sorted({lo, hi, *range(lo, hi + 1, max(1, (hi - lo) // 8)), lo + 5, hi - 5})
    worst = 0.0
    for angle in angles:
        n0 = len(ctx.need_rig().trace().ocr)
        ctx.ok(f"ANGLE {format_tenths(angle)}", "ANGLE")
        # wait for the OCR1A write, then three 20 ms periods of simulated time
        trace = ctx.wait_trace(lambda t, n0=n0: len(t.ocr) > n0)
        expect(len(trace.ocr) > n0, f"ANGLE {format_tenths(angle)}: no servo register write")
        written = trace.ocr[n0][0]
        trace = ctx.wait_trace(lambda t, w=written: t.now >= w + 60_000)
        width = trace.width_at(written + 45_000)
        want = ctx.pulse_us(angle)
        expect(
            width is not None and abs(width - want) <= PULSE_TOL_US,
            f"ANGLE {format_tenths(angle)}: pulse {width} us, expected {want:.1f} us",
        )
        assert width is not None
        worst = max(worst, abs(width - want))
    ctx.ok(f"ANGLE {format_tenths(lo)}", "ANGLE")
    return f"{len(angles)} angles, worst error {worst:.2f} us"


def check_prime_timeout(ctx: HilContext) -> str:
    """A manual PRIME left on is vented by the firmware within prime_timeout_ms."""
    limit = ctx.setting("prime_timeout_ms")
    ctx.board.forget_events()
    ctx.ok("PRIME", "PRIME")
    prime = ctx.board.wait_event(("PRIME",))
    timeout_s = (limit + 2000) / 1000 / min(1.0, ctx.speed)
    end = ctx.board.wait_event(("ABORTED",), timeout=timeout_s)
    held = end.ms - prime.ms
    expect(held <= limit, f"SUPPLY for {held} ms after a manual PRIME; prime_timeout_ms = {limit}")
    names = [e.name for e in ctx.board.events if prime.ms <= e.ms <= end.ms]
    expect("TIMEOUT" in names, f"no EVT TIMEOUT before the vent: {names}")
    _safe(ctx, "after the priming timeout")
    note = f"vented {held} ms after PRIME (limit {limit})"
    if ctx.rig is not None:
        trace = ctx.wait_trace(lambda t: _valve_edge(t, 0, end.ms) is not None)
        fall = _valve_edge(trace, 0, end.ms)
        expect(fall is not None and _off_ms(fall, end.ms) <= EDGE_TOL_MS, "no vent edge")
        note += "; valve edge at the ABORTED stamp"
    return note


def check_supply_limit(ctx: HilContext) -> str:
    """Rig only: over the whole run, no SUPPLY interval on PD7 outlasted prime_timeout_ms."""
    limit = ctx.setting("prime_timeout_ms")
    trace = ctx.need_rig().trace()
    longest, since = 0.0, None
    for us, level in trace.valve:
        if level and since is None:
            since = us
        elif not level and since is not None:
            longest = max(longest, (us - since) / 1000.0)
            since = None
    expect(since is None, "the valve is still at SUPPLY at the end of the run")
    expect(longest <= limit, f"SUPPLY held {longest:.1f} ms > prime_timeout_ms {limit}")
    count = sum(1 for _, v in trace.valve if v)
    return f"{count} SUPPLY intervals, longest {longest:.1f} ms (limit {limit})"


def check_after_abuse(ctx: HilContext) -> str:
    """After everything above, a normal JUMP still runs to DONE."""
    g = ctx.generated
    return _one_jump(ctx, (g.min_obstacle_tenths + g.max_obstacle_tenths) // 2)


CHECKS = [
    ("manual", check_manual),
    ("servo_pulses", check_servo_pulses),
    ("jump_timing", check_jump_timing),
    ("busy", check_busy),
    ("abort_idle", check_abort_idle),
    ("abort_line", check_abort_line),
    ("abort_realtime", check_abort_realtime),
    ("prime_timeout", check_prime_timeout),
]
FINAL = [("jump_after_abuse", check_after_abuse), ("supply_limit", check_supply_limit)]
