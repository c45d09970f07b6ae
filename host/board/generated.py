"""The table the host generated, read back from codegen's output files.

Before a JUMP the client proves the board runs this table (``INFO?`` CRC) and the
harness proves it row for row (``TABLE?``). Reading the generated C files, rather
than regenerating from a calibration, checks exactly what was compiled; the CRC
stamped in the header is re-derived from the arrays so a hand-edited file shows.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from codegen.lookup import JumpTable, SupplyTable, supply_crc32, table_crc32
from host.errors import InputError

FIRMWARE_DIR = Path(__file__).resolve().parents[2] / "firmware"


@dataclass(frozen=True)
class GeneratedTable:
    """A generated table, its stamped CRC and where it came from."""

    table: JumpTable
    crc: int
    margin_tenths: int
    min_obstacle_tenths: int
    max_obstacle_tenths: int
    source: str
    model: str = ""
    cal_sha: str = ""
    servo_min_deg: int = 0
    servo_max_deg: int = 180
    supply: SupplyTable | None = None
    """A 2-D table's rows (``table`` then holds all their points); None for 1-D."""


def _text_define(header: str, name: str) -> str:
    m = re.search(rf'#define\s+{name}\s+"([^"]*)"', header)
    return m.group(1) if m else ""


def _define(header: str, name: str, path: Path) -> int:
    m = re.search(rf"#define\s+{name}\s+(0x[0-9a-fA-F]+|\d+)[uUlL]*", header)
    if m is None:
        raise InputError(f"no #define {name}", file=path)
    return int(m.group(1), 0)


def _array(source: str, name: str, path: Path) -> tuple[int, ...]:
    m = re.search(rf"{name}\s*\[[^\]]*\][^=]*=\s*\{{([^}}]*)\}}", source)
    if m is None:
        raise InputError(f"no array {name}", file=path)
    return tuple(int(v.rstrip("uUlL"), 0) for v in re.findall(r"0x[0-9a-fA-F]+|\d+", m.group(1)))


def load_generated(firmware_dir: Path = FIRMWARE_DIR) -> GeneratedTable:
    """Read ``include/jump_table.h`` and ``src/jump_table.c`` under ``firmware_dir``."""
    h_path = firmware_dir / "include" / "jump_table.h"
    c_path = firmware_dir / "src" / "jump_table.c"
    try:
        header, source = h_path.read_text(), c_path.read_text()
    except OSError as exc:
        msg = f"cannot read the generated table: {exc.strerror}"
        raise InputError(msg, file=exc.filename) from None
    table = JumpTable(
        _array(source, "jump_table_apex", c_path),
        _array(source, "jump_table_angle", c_path),
        _array(source, "jump_table_slope", c_path),
    )
    crc = _define(header, "JUMP_TABLE_CRC32", h_path)
    supply = None
    if re.search(r"#define\s+JUMP_TABLE_PRESSURES\s", header):
        supply = SupplyTable(
            table,
            _array(source, "jump_table_row", c_path),
            _array(source, "jump_table_pressure", c_path),
            _array(source, "jump_table_row_margin", c_path),
            _array(source, "jump_table_row_min", c_path),
            _array(source, "jump_table_row_max", c_path),
            _array(source, "jump_table_pressure_inv", c_path),
        )
    computed = table_crc32(table) if supply is None else supply_crc32(supply)
    if computed != crc:
        raise InputError(
            f"stamped CRC {crc:08x} != CRC {computed:08x} of the arrays in {c_path}",
            file=h_path,
        )
    return GeneratedTable(
        table,
        crc,
        _define(header, "JUMP_TABLE_MARGIN_TENTHS", h_path),
        _define(header, "JUMP_TABLE_MIN_OBSTACLE_TENTHS", h_path),
        _define(header, "JUMP_TABLE_MAX_OBSTACLE_TENTHS", h_path),
        str(h_path),
        _text_define(header, "JUMP_TABLE_MODEL"),
        _text_define(header, "JUMP_TABLE_CAL_SHA256"),
        _define(header, "JUMP_TABLE_SERVO_MIN_DEG", h_path),
        _define(header, "JUMP_TABLE_SERVO_MAX_DEG", h_path),
        supply,
    )
