"""Conformance checks of the command surface: banner, INFO, TABLE, settings,
every error code, line handling and abuse (garbage, NULs, overlong lines, a
10 kB burst). Each restores the board to IDLE with the valve exhausted."""

from __future__ import annotations

import random

from codegen.lookup import table_crc32
from host.board.lines import Err, Ok, format_tenths, parse_info, parse_status
from host.hil.context import HilContext, Skip, expect

FIRMWARE_NAME = "ipam-sofd"
LINE_MAX = 63


def check_banner(ctx: HilContext) -> str:
    """READY banner after reset names the firmware and the generated table's CRC."""
    ready = ctx.board.ready
    if ready is None:
        raise Skip("opened without reset (--no-reset): no banner to check")
    expect(ready.name == FIRMWARE_NAME, f"banner names {ready.name!r}, expected {FIRMWARE_NAME}")
    expect(
        ready.crc == ctx.generated.crc,
        f"banner TABLE {ready.crc:08x} != generated {ctx.generated.crc:08x}",
    )
    expect(not ctx.board.noise, f"unparseable lines around the banner: {ctx.board.noise[:3]}")
    return f"READY {ready.name} {ready.version} TABLE {ready.crc:08x}"


def check_info(ctx: HilContext) -> str:
    """INFO? matches the generated header: CRC, points, MIN/MAX/MARGIN."""
    info = parse_info(ctx.ok("INFO?", "INFO"))
    g = ctx.generated
    expect(info.name == FIRMWARE_NAME, f"INFO names {info.name!r}")
    expect(info.crc == g.crc, f"INFO TABLE {info.crc:08x} != generated {g.crc:08x}")
    expect(info.points == len(g.table.apex), f"INFO POINTS {info.points} != {len(g.table.apex)}")
    expect(
        (info.min_tenths, info.max_tenths, info.margin_tenths)
        == (g.min_obstacle_tenths, g.max_obstacle_tenths, g.margin_tenths),
        f"INFO MIN/MAX/MARGIN {info.min_tenths}/{info.max_tenths}/{info.margin_tenths} (0.1 mm)"
        f" != generated {g.min_obstacle_tenths}/{g.max_obstacle_tenths}/{g.margin_tenths}",
    )
    lo, hi = format_tenths(info.min_tenths), format_tenths(info.max_tenths)
    return f"{info.points} points, obstacles {lo}..{hi} mm"


def check_id(ctx: HilContext) -> str:
    """ID? names the model and the calibration the table came from."""
    got = ctx.ok("ID?", "ID")
    kv = dict(zip(got.args[::2], got.args[1::2], strict=False))
    expect({"MODEL", "CAL", "HOST"} <= kv.keys(), f"ID? -> {got.raw!r}")
    g = ctx.generated
    if g.model:
        expect(kv["MODEL"] == g.model, f"ID MODEL {kv['MODEL']} != generated {g.model}")
    if g.cal_sha:
        expect(kv["CAL"] == g.cal_sha, f"ID CAL {kv['CAL']} != generated {g.cal_sha}")
    return got.raw


def check_table_dump(ctx: HilContext) -> str:
    """TABLE? equals the generated table row for row, and its CRC."""
    dump = ctx.board.table()
    t = ctx.generated.table
    rows = [(r.index, r.apex_tenths, r.angle_tenths) for r in dump.rows]
    want = [(i, a, g) for i, (a, g) in enumerate(zip(t.apex, t.angle, strict=True))]
    for got_row, want_row in zip(rows, want, strict=False):
        expect(got_row == want_row, f"ROW {got_row} != generated {want_row}")
    expect(len(rows) == len(want), f"{len(rows)} rows, generated table has {len(want)}")
    expect(dump.count == len(want), f"OK TABLE count {dump.count} != {len(want)}")
    expect(dump.crc == ctx.generated.crc, f"OK TABLE crc {dump.crc:08x}")
    expect(table_crc32(t) == dump.crc, "CRC of the dumped rows differs")
    return f"{len(rows)} rows identical, CRC {dump.crc:08x}"


def check_status_idle(ctx: HilContext) -> str:
    """STATUS? at rest: IDLE, valve EXHAUST."""
    st = parse_status(ctx.ok("STATUS?", "STATUS"))
    expect(st.state == "IDLE" and st.valve == "EXHAUST", f"at rest: {st}")
    return f"IDLE at {format_tenths(st.angle_tenths)} deg"


def check_settings(ctx: HilContext) -> str:
    """GET every declared key, SET round trip, SAVE, and the errors of bad SET/GET."""
    keys = ctx.declared.setting_keys
    for key in keys:
        ctx.setting(key)
    key = "exhaust_ms"
    value = ctx.setting(key)
    ctx.ok(f"SET {key} {value + 1}", "SET")
    got = ctx.ok(f"GET {key}", "GET")
    expect(got.args[-1] == str(value + 1), f"after SET {key} {value + 1}: {got.raw!r}")
    ctx.ok(f"SET {key} {value}", "SET")
    ctx.ok("SAVE", "SAVE")
    for bad in ("GET nosuchkey", "SET nosuchkey 1"):
        ctx.err(bad, "UNKNOWN nosuchkey")
    ctx.err(f"SET {key} x", "SYNTAX NUMBER")
    bounds = next(s for s in ctx.declared.settings if s.key == key)
    ctx.err(f"SET {key} {bounds.hi + 1}", f"RANGE {bounds.lo} {bounds.hi}")
    return ", ".join(f"{k}={ctx.settings[k]}" for k in keys)


def check_arity(ctx: HilContext) -> str:
    """Every declared command answers ERR SYNTAX ARGS to a wrong word count, never acts."""
    checked = []
    for command in ctx.declared.commands:
        if command.test_only:
            continue
        short = " ".join([command.name, *["1"] * (command.words - 2)])
        long = " ".join([command.name, *["1"] * command.words])
        for line in ([short] if command.words > 1 else []) + [long]:
            ctx.err(line, "SYNTAX ARGS")
        checked.append(command.name)
    st = parse_status(ctx.ok("STATUS?", "STATUS"))
    expect(st.state == "IDLE" and st.valve == "EXHAUST", f"after the wrong word counts: {st}")
    return f"{len(checked)} commands: {' '.join(checked)}"


def check_errors(ctx: HilContext) -> str:
    """The whole error line (code and detail) for the contract's bad inputs."""
    ctx.err("FROB", "UNKNOWN FROB")
    for line in ("JUMP abc", "JUMP 1.23", "JUMP -5", "ANGLE x", "ANGLE -1"):
        ctx.err(line, "SYNTAX NUMBER")
    for line in ("JUMP", "JUMP 12 13", "ANGLE", "STATUS? now"):
        ctx.err(line, "SYNTAX ARGS")
    g = ctx.generated
    lo, hi = format_tenths(g.min_obstacle_tenths), format_tenths(g.max_obstacle_tenths)
    for obstacle in (g.min_obstacle_tenths - 1, g.max_obstacle_tenths + 1):
        ctx.err(f"JUMP {format_tenths(obstacle)}", f"RANGE {lo} {hi}")
    low, top = ctx.setting("servo_min_deg"), ctx.setting("servo_max_deg")
    ctx.err(f"ANGLE {top + 1}", f"RANGE {format_tenths(low * 10)} {format_tenths(top * 10)}")
    return "UNKNOWN, SYNTAX NUMBER x5, SYNTAX ARGS x4, RANGE x3"


def check_too_long(ctx: HilContext) -> str:
    """A line over 63 characters is ERR TOO_LONG; 63 is parsed; the next line is normal."""
    ctx.err("X" * (LINE_MAX + 1), "TOO_LONG")
    ctx.err("X" * LINE_MAX, "UNKNOWN " + "X" * LINE_MAX)
    ctx.err("STATUS? " + "Y" * 200, "TOO_LONG")
    ctx.ok("STATUS?", "STATUS")
    return "64 -> TOO_LONG, 63 -> parsed"


def check_line_endings(ctx: HilContext) -> str:
    """CR, LF, CRLF end a line; commands are case-insensitive; blanks are trimmed."""
    b = ctx.board
    for raw in (b"status?\r", b"StAtUs?\r\n", b"   STATUS?   \n", b"\r\n\n\rSTATUS?\n"):
        b.write(raw)
        got = ctx.next_reply(raw)
        expect(isinstance(got, Ok) and got.word == "STATUS", f"{raw!r} -> {got.raw!r}")
    return "CR, LF, CRLF, case, blanks"


def check_garbage(ctx: HilContext) -> str:
    """Random bytes and NULs give exactly one reply per line and lose nothing after."""
    rng = random.Random(1234)
    forbidden = {0x0A, 0x0D, 0x18}
    replies = 0
    for _ in range(20):
        junk = bytes(b for b in rng.randbytes(40) if b not in forbidden) + b"Z\n"
        ctx.board.write(junk)
        got = ctx.next_reply(junk)
        expect(isinstance(got, Err), f"garbage {junk[:20]!r} -> {got.raw!r}, expected an ERR")
        replies += 1
    ctx.board.write(b"\x00STA\x00TUS?\x00\n")
    got = ctx.next_reply(b"NUL-laced STATUS?")
    expect(isinstance(got, Ok | Err), "no reply to a NUL-laced line")
    ctx.ok("STATUS?", "STATUS")
    extra = ctx.board.drain(0.2)
    stray = [ln for ln in extra if isinstance(ln, Ok | Err)]
    expect(not stray, f"more replies than lines: {stray[:3]}")
    return f"{replies} garbage lines, {replies} replies; NUL line -> {got.raw}"


def check_burst(ctx: HilContext) -> str:
    """A 10 kB burst of overlong lines and garbage: one ERR TOO_LONG per line, none lost."""
    rng = random.Random(99)
    lines = []
    size = 0
    while size < 10 * 1024:
        # printable, so the firmware's drop of control bytes cannot shorten it below 64
        body = b"B" + bytes(rng.choice(b"ABCDEFGH ") for _ in range(77)) + b"E"
        lines.append(body + b"\n")
        size += 80
    ctx.board.write(b"".join(lines))
    for i in range(len(lines)):
        got = ctx.next_reply(lines[i])
        expect(got.raw == "ERR TOO_LONG", f"burst line {i}: {got.raw!r}, expected ERR TOO_LONG")
    ctx.ok("STATUS?", "STATUS")
    return f"{size} bytes, {len(lines)} lines, {len(lines)} replies"


def check_pressure(ctx: HilContext) -> str:
    """PRESSURE? reads the supply sensor: a set input reads back within a kPa or two."""
    got = ctx.ok("PRESSURE?", "PRESSURE")
    expect(len(got.args) == 3 and got.args[1] == "ADC", f"PRESSURE? -> {got.raw!r}")
    try:
        ctx.set_supply(231.4)
    except Skip:
        return f"{got.raw} (the sensor's input is the board's own)"
    got = ctx.ok("PRESSURE?", "PRESSURE")
    kpa = float(got.args[0])
    expect(abs(kpa - 231.4) <= 2.0, f"sensor at 231.4 kPa reads {got.raw!r}")
    return got.raw


def check_low_supply_refused(ctx: HilContext) -> str:
    """2-D table: a JUMP below the lowest tabled pressure is ERR PRESSURE LOW and the
    valve never leaves EXHAUST."""
    supply = ctx.generated.supply
    if supply is None:
        raise Skip("a 1-D table: JUMP does not read the sensor")
    lowest = supply.pressure[0] / 10
    ctx.set_supply(lowest - 20.0)
    edges = len(ctx.rig.trace().valve) if ctx.rig is not None else 0
    obstacle = format_tenths(supply.min_obstacle[0])
    got = ctx.reply(f"JUMP {obstacle}")
    expect(
        got.raw.startswith("ERR PRESSURE LOW ") and got.raw.endswith(f" {lowest:.1f}"),
        f"JUMP {obstacle} at {lowest - 20:.1f} kPa -> {got.raw!r}, expected "
        f"'ERR PRESSURE LOW <kPa> {lowest:.1f}'",
    )
    status = parse_status(ctx.ok("STATUS?", "STATUS"))
    expect(status.valve == "EXHAUST", f"valve {status.valve} after a refused JUMP")
    if ctx.rig is not None:
        late = ctx.rig.trace().valve[edges:]
        expect(not any(v for _, v in late), "the valve pin went HIGH on a refused JUMP")
    ctx.set_supply(supply.pressure[-1] / 10)
    return got.raw


CHECKS = [
    ("banner", check_banner),
    ("info", check_info),
    ("id", check_id),
    ("table_dump", check_table_dump),
    ("status_idle", check_status_idle),
    ("settings", check_settings),
    ("arity", check_arity),
    ("errors", check_errors),
    ("too_long", check_too_long),
    ("line_endings", check_line_endings),
    ("garbage", check_garbage),
    ("burst_10k", check_burst),
    ("pressure", check_pressure),
    ("low_supply_refused", check_low_supply_refused),
]
