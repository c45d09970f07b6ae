"""The table's integer format and the bit-exact Python twin of the firmware lookup.

Units: apex heights in tenths of a millimetre (uint16), servo angles in tenths of
a degree (uint16), one slope per segment in Q16 tenths-of-a-degree per
tenth-of-a-millimetre (uint32). Codegen precomputes the slopes so the firmware
never divides: an AVR 32-bit division alone costs about 600 cycles.

``table_lookup`` here and ``table_lookup()`` in ``firmware/src/table_lookup.c``
must return identical integers for every input; keep the two in step.
"""

from __future__ import annotations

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
