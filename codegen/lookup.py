"""The table's integer format and the bit-exact Python twin of the firmware lookup.

Units: apex heights in tenths of a millimetre (uint16), servo angles in tenths of
a degree (uint16), one slope per segment in Q16 tenths-of-a-degree per
tenth-of-a-millimetre (uint32). Codegen precomputes the slopes so the firmware
never divides: an AVR 32-bit division alone costs about 600 cycles.

``table_lookup`` here and ``table_lookup()`` in ``firmware/src/table_lookup.c``
must return identical integers for every input; keep the two in step.
"""

from __future__ import annotations

import itertools
import struct
import zlib
from dataclasses import dataclass

SLOPE_SHIFT = 16
"""Slopes are Q16: angle = angle[i] + ((t - apex[i]) * slope[i] + HALF) >> 16."""
SLOPE_HALF = 1 << (SLOPE_SHIFT - 1)
U16_MAX = 0xFFFF
U32_MAX = 0xFFFF_FFFF


@dataclass(frozen=True)
class JumpTable:
    """Strictly increasing apex (0.1 mm) -> angle (0.1 deg) points and segment slopes."""

    apex: tuple[int, ...]
    angle: tuple[int, ...]
    slope: tuple[int, ...]


def slope_compute(d_apex: int, d_angle: int) -> int:
    """Q16 slope of one segment, rounded to nearest (integer maths, no floats)."""
    return ((d_angle << SLOPE_SHIFT) + d_apex // 2) // d_apex


def table_make(apex: list[int] | tuple[int, ...], angle: list[int] | tuple[int, ...]) -> JumpTable:
    """Build a table from its points, computing slopes; checks every format limit."""
    apex, angle = tuple(apex), tuple(angle)
    if len(apex) < 2 or len(apex) != len(angle):
        raise ValueError("a table needs >= 2 points, one angle per apex")
    for a, b in ((apex[i], apex[i + 1]) for i in range(len(apex) - 1)):
        if not 0 <= a < b <= U16_MAX:
            raise ValueError("apex column must be strictly increasing uint16")
    for a, b in ((angle[i], angle[i + 1]) for i in range(len(angle) - 1)):
        if not 0 <= a < b <= U16_MAX:
            raise ValueError("angle column must be strictly increasing uint16")
    slope = []
    for i in range(len(apex) - 1):
        d_apex, d_angle = apex[i + 1] - apex[i], angle[i + 1] - angle[i]
        s = slope_compute(d_apex, d_angle)
        if d_apex * s + SLOPE_HALF > U32_MAX:
            raise ValueError("segment product would overflow uint32")
        slope.append(s)
    return JumpTable(apex, angle, tuple(slope))


def table_lookup(table: JumpTable, target: int) -> int:
    """Angle (0.1 deg) for a target apex (0.1 mm), clamped to the table's ends.

    Binary search for the segment, then one 32-bit multiply and a shift, exactly
    as the C code does it.
    """
    apex = table.apex
    if target <= apex[0]:
        return table.angle[0]
    if target >= apex[-1]:
        return table.angle[-1]
    lo, hi = 0, len(apex) - 1
    while hi - lo > 1:
        mid = (lo + hi) >> 1
        if target >= apex[mid]:
            lo = mid
        else:
            hi = mid
    product = ((target - apex[lo]) * table.slope[lo] + SLOPE_HALF) & U32_MAX
    return table.angle[lo] + (product >> SLOPE_SHIFT)


def table_serialise(table: JumpTable) -> bytes:
    """The bytes the table CRC32 covers (docs/CODEGEN.md, "Table bytes").

    Little-endian: point count (u16), then per point apex (u16) and angle (u16),
    then per segment slope (u32). The firmware reads the same bytes from flash.
    """
    out = [struct.pack("<H", len(table.apex))]
    out += [struct.pack("<HH", a, g) for a, g in zip(table.apex, table.angle, strict=True)]
    out += [struct.pack("<I", s) for s in table.slope]
    return b"".join(out)


def table_crc32(table: JumpTable) -> int:
    """zlib CRC32 (IEEE, reflected, init and xorout 0xFFFFFFFF) of the table bytes."""
    return zlib.crc32(table_serialise(table)) & U32_MAX


# --- 2-D tables: one row of points per supply pressure ---------------------------------

FRAC_SHIFT = 15
"""The pressure fraction between two rows is Q15 (0..32768)."""
FRAC_ONE = 1 << FRAC_SHIFT
FRAC_HALF = 1 << (FRAC_SHIFT - 1)
INV_SHIFT = 24
"""Row spacing reciprocals are Q24: frac = ((p - P_j) * inv_j + 2^8) >> 9."""


@dataclass(frozen=True)
class SupplyTable:
    """A 2-D table: rows of apex (0.1 mm) -> angle (0.1 deg) points, one per pressure.

    ``points`` holds every row's points one row after the other (``row_start[j]``
    is row j's first point, ``row_start[-1]`` the total); its slopes between two
    rows are 0 (never used). Per row: the pressure (0.1 kPa gauge, strictly
    increasing), the margin and the clearable obstacle range (0.1 mm); per gap
    between rows the Q24 reciprocal of its width.
    """

    points: JumpTable
    row_start: tuple[int, ...]
    pressure: tuple[int, ...]
    margin: tuple[int, ...]
    min_obstacle: tuple[int, ...]
    max_obstacle: tuple[int, ...]
    pressure_inv: tuple[int, ...]

    @property
    def rows(self) -> int:
        return len(self.pressure)

    def row(self, j: int) -> JumpTable:
        """Row j as a 1-D table."""
        a, b = self.row_start[j], self.row_start[j + 1]
        p = self.points
        return JumpTable(p.apex[a:b], p.angle[a:b], p.slope[a : b - 1])


def supply_table_make(
    rows: list[JumpTable],
    pressure: list[int],
    margin: list[int],
    min_obstacle: list[int],
    max_obstacle: list[int],
) -> SupplyTable:
    """Join 1-D rows into a 2-D table; checks every format limit."""
    n = len(rows)
    if n < 2 or not len(pressure) == len(margin) == len(min_obstacle) == len(max_obstacle) == n:
        raise ValueError("a 2-D table needs >= 2 rows, each with a pressure, margin and range")
    if any(not 0 <= a < b <= U16_MAX for a, b in itertools.pairwise(pressure)):
        raise ValueError("row pressures must be strictly increasing uint16")
    for values in (margin, min_obstacle, max_obstacle):
        if any(not 0 <= v <= U16_MAX for v in values):
            raise ValueError("row margins and ranges must be uint16")
    apex: list[int] = []
    angle: list[int] = []
    slope: list[int] = []
    start = [0]
    for r in rows:
        if apex:
            slope.append(0)  # no segment between two rows
        apex += r.apex
        angle += r.angle
        slope += r.slope
        start.append(len(apex))
    if start[-1] > 0xFF:
        raise ValueError("a 2-D table holds at most 255 points (8-bit point indices)")
    inv = [((1 << INV_SHIFT) + (b - a) // 2) // (b - a) for a, b in itertools.pairwise(pressure)]
    return SupplyTable(
        JumpTable(tuple(apex), tuple(angle), tuple(slope)),
        tuple(start),
        tuple(pressure),
        tuple(margin),
        tuple(min_obstacle),
        tuple(max_obstacle),
        tuple(inv),
    )


def supply_at(table: SupplyTable, kpa_tenths: int) -> tuple[int, int] | None:
    """(row, Q15 fraction) of a pressure between the rows; None below the lowest row."""
    p = table.pressure
    if kpa_tenths < p[0]:
        return None
    j = 0
    while j + 2 < len(p) and kpa_tenths >= p[j + 1]:
        j += 1
    if kpa_tenths >= p[j + 1]:
        return j, FRAC_ONE
    scaled = ((kpa_tenths - p[j]) * table.pressure_inv[j]) & U32_MAX
    shift = INV_SHIFT - FRAC_SHIFT
    return j, (scaled + (1 << (shift - 1))) >> shift


def lerp(a: int, b: int, frac: int) -> int:
    """a + (b - a) * frac in Q15, rounded half away from a, as the firmware does it."""
    if b >= a:
        return a + (((b - a) * frac + FRAC_HALF) >> FRAC_SHIFT)
    return a - (((a - b) * frac + FRAC_HALF) >> FRAC_SHIFT)


def supply_margin(table: SupplyTable, at: tuple[int, int]) -> int:
    j, f = at
    return lerp(table.margin[j], table.margin[j + 1], f)


def supply_range(table: SupplyTable, at: tuple[int, int]) -> tuple[int, int]:
    """The clearable obstacles (0.1 mm) at a pressure: the rows' ranges interpolated."""
    j, f = at
    return (
        lerp(table.min_obstacle[j], table.min_obstacle[j + 1], f),
        lerp(table.max_obstacle[j], table.max_obstacle[j + 1], f),
    )


PLACE_SHIFT = 16
"""A target's place in the apex range at a pressure is Q16 (0..65536)."""


def place_in(lo: int, hi: int, target: int) -> int:
    """Q16 place of ``target`` in lo..hi (the 2-D lookup's one division)."""
    if target >= hi:
        return 1 << PLACE_SHIFT
    if target <= lo:
        return 0
    return ((target - lo) << PLACE_SHIFT) // (hi - lo)


def place_apex(row: JumpTable, place: int) -> int:
    """The apex (0.1 mm) at a Q16 place in a row's own apex range, rounded."""
    lo, span = row.apex[0], row.apex[-1] - row.apex[0]
    return lo + ((place * span + (1 << (PLACE_SHIFT - 1))) >> PLACE_SHIFT)


def supply_lookup(table: SupplyTable, at: tuple[int, int], target: int) -> int:
    """Angle (0.1 deg) for a target apex at a pressure (``table_lookup_at`` in C).

    The two rows' apex ranges interpolated to the pressure; the target's place in
    that range carried to each row's own range; each row's 1-D lookup there; the
    two angles interpolated in pressure.
    """
    j, f = at
    low, high = table.row(j), table.row(j + 1)
    lo = lerp(low.apex[0], high.apex[0], f)
    hi = lerp(low.apex[-1], high.apex[-1], f)
    place = place_in(lo, hi, target)
    return lerp(
        table_lookup(low, place_apex(low, place)), table_lookup(high, place_apex(high, place)), f
    )


def supply_serialise(table: SupplyTable) -> bytes:
    """The bytes a 2-D table's CRC32 covers: the 1-D bytes of all its points, then
    the row count (u16), per row its first point, pressure, margin, lowest and
    highest clearable obstacle (u16 each), then per gap its reciprocal (u32)."""
    out = [table_serialise(table.points), struct.pack("<H", table.rows)]
    for j in range(table.rows):
        out.append(
            struct.pack(
                "<HHHHH",
                table.row_start[j],
                table.pressure[j],
                table.margin[j],
                table.min_obstacle[j],
                table.max_obstacle[j],
            )
        )
    out += [struct.pack("<I", v) for v in table.pressure_inv]
    return b"".join(out)


def supply_crc32(table: SupplyTable) -> int:
    return zlib.crc32(supply_serialise(table)) & U32_MAX
