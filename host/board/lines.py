"""Pure parsers of the lines the firmware sends (the serial protocol: docs/PROTOCOL.md).

Named ``lines``, not ``protocol``, to keep it apart from the bench's measurement
procedure (:mod:`host.bench.procedure`).

Kept free of any I/O so the same code reads a real board, the simavr rig and the
host-compiled simulator, and so hypothesis can hammer it. Decimal quantities are
parsed into integer tenths, never floats: the contract prints exactly one decimal,
and the harness compares against the table's integers bit for bit.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

_DECIMAL = re.compile(r"^(-?)(\d+)(?:\.(\d))?$")

SEQUENCE_ENDS: dict[str, tuple[str, ...]] = {
    "JUMP": ("DONE", "ABORTED", "TIMEOUT"),
    "PRIME": ("EXHAUST", "ABORTED"),
    "ABORT": ("ABORTED",),
}
"""For each command whose ``OK`` starts a sequence, the events that end it (the first
one seen). A JUMP runs to ``DONE``, or ``ABORTED`` after ABORT/0x18, or ``TIMEOUT``
when the main loop's supply guard cut it (unreachable under the settings rules); a
manual PRIME ends with ``EXHAUST``, or ``ABORTED`` (its own time limit announces
``TIMEOUT`` first, then aborts); an ABORT with ``ABORTED``. docs/PROTOCOL.md."""


class ProtocolError(ValueError):
    """A line that claims to be a known kind (``OK INFO``...) but is malformed."""


def parse_tenths(text: str) -> int:
    """``"12.3"`` -> 123; at most one fractional digit, as the contract prints."""
    m = _DECIMAL.match(text)
    if m is None:
        raise ProtocolError(f"not a decimal with at most one fractional digit: {text!r}")
    sign, whole, frac = m.groups()
    value = int(whole) * 10 + int(frac or 0)
    return -value if sign else value


def parse_argument_tenths(text: str) -> int:
    """A number as the firmware reads a command's argument (``JUMP 87.5``): unsigned,
    at most one fractional digit. ``-5``, ``+5``, ``.5``, ``5.``, ``1e2`` are refused
    here exactly as the firmware answers them (``ERR SYNTAX NUMBER``)."""
    if not re.fullmatch(r"\d+(?:\.\d)?", text):
        raise ProtocolError(f"not an unsigned decimal with at most one fractional digit: {text!r}")
    return parse_tenths(text)


def format_tenths(value: int) -> str:
    """123 -> ``"12.3"``: the exact inverse of :func:`parse_tenths` for printing commands."""
    sign = "-" if value < 0 else ""
    whole, frac = divmod(abs(value), 10)
    return f"{sign}{whole}.{frac}"


def parse_crc(text: str) -> int:
    """An 8-digit hex CRC32 as printed by the firmware."""
    if not re.fullmatch(r"[0-9a-fA-F]{8}", text):
        raise ProtocolError(f"not an 8-digit hex CRC32: {text!r}")
    return int(text, 16)


@dataclass(frozen=True)
class Ready:
    """``READY <name> <version> TABLE <crc>``: the board has just reset."""

    name: str
    version: str
    crc: int
    raw: str = field(default="", compare=False)


@dataclass(frozen=True)
class Ok:
    """``OK <WORD> ...``: the one reply to a command that succeeded."""

    word: str
    args: tuple[str, ...]
    raw: str


@dataclass(frozen=True)
class Err:
    """``ERR <CODE> [detail]``: the one reply to a command that failed."""

    code: str
    detail: str
    raw: str


@dataclass(frozen=True)
class Evt:
    """``EVT <ms> <NAME> [args]``: an asynchronous event stamped in firmware ms."""

    ms: int
    name: str
    args: tuple[str, ...]
    raw: str


@dataclass(frozen=True)
class Row:
    """``ROW <i> <apex_mm> <deg>`` of a ``TABLE?`` dump, in tenths."""

    index: int
    apex_tenths: int
    angle_tenths: int
    raw: str = field(default="", compare=False)


@dataclass(frozen=True)
class Other:
    """Anything else (boot noise, debug prints): kept, never fatal."""

    raw: str


Line = Ready | Ok | Err | Evt | Row | Other


def parse_line(text: str) -> Line:
    """Classify one received line (without its terminator).

    Unknown shapes become :class:`Other` rather than raising: a stray byte of
    line noise must not kill a session, and the harness reports it instead.
    """
    raw = text.strip()
    words = raw.split()
    if not words:
        return Other(raw)
    head = words[0]
    try:
        if head == "READY" and len(words) == 5 and words[3] == "TABLE":
            return Ready(words[1], words[2], parse_crc(words[4]), raw)
        if head == "OK" and len(words) >= 2:
            return Ok(words[1], tuple(words[2:]), raw)
        if head == "ERR" and len(words) >= 2:
            return Err(words[1], " ".join(words[2:]), raw)
        if head == "EVT" and len(words) >= 3 and words[1].isdigit():
            return Evt(int(words[1]), words[2], tuple(words[3:]), raw)
        if head == "ROW" and len(words) == 4 and words[1].isdigit():
            return Row(int(words[1]), parse_tenths(words[2]), parse_tenths(words[3]), raw)
    except ProtocolError:
        return Other(raw)
    return Other(raw)


def _pairs(args: tuple[str, ...], keys: tuple[str, ...], what: str) -> dict[str, str]:
    """Read ``KEY value`` pairs in the given order; extra trailing pairs are allowed."""
    if len(args) < 2 * len(keys):
        raise ProtocolError(f"{what}: expected {' '.join(k + ' <v>' for k in keys)}")
    out = {}
    for i, key in enumerate(keys):
        if args[2 * i] != key:
            got = args[2 * i]
            raise ProtocolError(f"{what}: expected {key!r} at word {2 * i + 3}, got {got!r}")
        out[key] = args[2 * i + 1]
    return out


@dataclass(frozen=True)
class Info:
    """The ``INFO?`` reply, decimals in tenths."""

    name: str
    version: str
    crc: int
    points: int
    min_tenths: int
    max_tenths: int
    margin_tenths: int
    supply_tenths: int
    payload_tenths: int


def parse_info(reply: Ok) -> Info:
    """``OK INFO <name> <ver> TABLE <crc> POINTS n MIN . MAX . MARGIN . SUPPLY . PAYLOAD .``."""
    if reply.word != "INFO" or len(reply.args) < 2:
        raise ProtocolError(f"not an INFO reply: {reply.raw!r}")
    keys = ("TABLE", "POINTS", "MIN", "MAX", "MARGIN", "SUPPLY", "PAYLOAD")
    kv = _pairs(reply.args[2:], keys, "INFO")
    if not kv["POINTS"].isdigit():
        raise ProtocolError(f"INFO: POINTS is not an integer: {kv['POINTS']!r}")
    return Info(
        name=reply.args[0],
        version=reply.args[1],
        crc=parse_crc(kv["TABLE"]),
        points=int(kv["POINTS"]),
        min_tenths=parse_tenths(kv["MIN"]),
        max_tenths=parse_tenths(kv["MAX"]),
        margin_tenths=parse_tenths(kv["MARGIN"]),
        supply_tenths=parse_tenths(kv["SUPPLY"]),
        payload_tenths=parse_tenths(kv["PAYLOAD"]),
    )


@dataclass(frozen=True)
class Status:
    """The ``STATUS?`` reply."""

    state: str
    angle_tenths: int
    valve: str


STATES = ("IDLE", "PRIMING", "SETTLING", "EXHAUSTING")
VALVES = ("SUPPLY", "EXHAUST")


def parse_status(reply: Ok) -> Status:
    """``OK STATUS <state> ANGLE <deg> VALVE <SUPPLY|EXHAUST>``."""
    if reply.word != "STATUS" or not reply.args:
        raise ProtocolError(f"not a STATUS reply: {reply.raw!r}")
    kv = _pairs(reply.args[1:], ("ANGLE", "VALVE"), "STATUS")
    state, valve = reply.args[0], kv["VALVE"]
    if state not in STATES or valve not in VALVES:
        raise ProtocolError(f"STATUS: unknown state or valve in {reply.raw!r}")
    return Status(state, parse_tenths(kv["ANGLE"]), valve)


@dataclass(frozen=True)
class JumpReply:
    """The ``OK JUMP`` reply: what the firmware chose for an obstacle."""

    obstacle_tenths: int
    target_tenths: int
    angle_tenths: int


def parse_jump(reply: Ok) -> JumpReply:
    """``OK JUMP <obstacle_mm> TARGET <apex_mm> ANGLE <deg>``."""
    if reply.word != "JUMP" or not reply.args:
        raise ProtocolError(f"not a JUMP reply: {reply.raw!r}")
    kv = _pairs(reply.args[1:], ("TARGET", "ANGLE"), "JUMP")
    return JumpReply(
        parse_tenths(reply.args[0]), parse_tenths(kv["TARGET"]), parse_tenths(kv["ANGLE"])
    )


@dataclass(frozen=True)
class Identity:
    """The ``ID?`` reply: where the board's table came from."""

    model: str
    cal_sha: str
    """The calibration's sha256 prefix the table was stamped with."""
    host_version: str


def parse_id(reply: Ok) -> Identity:
    """``OK ID MODEL <model> CAL <sha256-prefix> HOST <version>``."""
    if reply.word != "ID":
        raise ProtocolError(f"not an ID reply: {reply.raw!r}")
    kv = _pairs(reply.args, ("MODEL", "CAL", "HOST"), "ID")
    return Identity(kv["MODEL"], kv["CAL"], kv["HOST"])


@dataclass(frozen=True)
class TableDump:
    """Rows of a ``TABLE?`` dump plus the count and CRC of its closing ``OK TABLE``."""

    rows: tuple[Row, ...]
    count: int
    crc: int


def parse_table_end(reply: Ok) -> tuple[int, int]:
    """``OK TABLE <n> <crc>`` -> (n, crc)."""
    if reply.word != "TABLE" or len(reply.args) < 2 or not reply.args[0].isdigit():
        raise ProtocolError(f"not an OK TABLE reply: {reply.raw!r}")
    return int(reply.args[0]), parse_crc(reply.args[1])
