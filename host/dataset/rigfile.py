"""Read ``rig.toml``: the rig's constants, converted to SI.

Unknown keys are kept (``Rig.extra``) and ignored. A missing required key, a
value of the wrong type or a value outside its physical range is an
:class:`InputError` naming the key and, where the key exists, its line.
"""

from __future__ import annotations

import math
import re
import tomllib
from pathlib import Path
from typing import Any

from host.dataset.csvtable import read_text
from host.dataset.types import Rig
from host.errors import InputError

MM, KPA, G = 1e-3, 1e3, 1e-3

# (section, key, required, scale to SI, lower bound, lower bound inclusive)
_KEYS: list[tuple[str, str, bool, float, float, bool]] = [
    ("actuator", "tube_outer_diameter_mm", True, MM, 0.0, False),
    ("actuator", "tube_wall_mm", True, MM, 0.0, False),
    ("actuator", "tube_length_mm", True, MM, 0.0, False),
    ("actuator", "moving_mass_g", False, G, 0.0, False),
    ("supply", "pressure_kpa", True, KPA, 0.0, False),
    ("orifice_meter", "bore_radius_mm", True, MM, 0.0, False),
    ("sofd", "servo_min_deg", True, 1.0, -math.inf, True),
    ("sofd", "servo_max_deg", True, 1.0, -math.inf, True),
    ("sofd", "deg_per_percent_open", False, 1.0, 0.0, False),
    ("catapult", "payload_mass_g", True, G, 0.0, True),
    ("catapult", "plate_travel_per_stroke", True, 1.0, 0.0, False),
    ("catapult", "plate_mass_g", False, G, 0.0, False),
    ("tracking", "frame_rate_hz", True, 1.0, 0.0, False),
    ("sensors", "pressure_noise_kpa", False, KPA, 0.0, True),
]

PRESSURE_NOISE_KPA = 2.0
"""Default of ``[sensors] pressure_noise_kpa``: how far below zero a gauge reading at
atmospheric pressure may read from noise and zero drift and still be a reading.
Two kPa is ~0.3 % of a 0-700 kPa gauge's span, the class of the cheap pressure
sensors these rigs use (their offset error alone is 0.25-1 % of span)."""


def _line_of(text: str, section: str, key: str | None = None) -> int | None:
    """Line number of ``[section]`` (or of ``key`` inside it), for messages."""
    in_section = False
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        header = re.fullmatch(r"\[\s*([^\]]+?)\s*\]\s*(#.*)?", line)
        if header:
            in_section = header.group(1) == section
            if in_section and key is None:
                return number
            continue
        if in_section and key is not None and re.match(rf"{re.escape(key)}\s*=", line):
            return number
    return None


def load_rig(path: Path) -> Rig:
    """Parse and check ``rig.toml``."""
    name = path.name
    text = read_text(path)
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        match = re.search(r"at line (\d+)", str(exc))
        raise InputError(
            f"not valid TOML ({exc})", file=name, line=int(match.group(1)) if match else None
        ) from None
    except RecursionError:
        # tomllib recurses per nesting level; a corrupt file of brackets must not crash.
        raise InputError("not valid TOML (nested too deeply)", file=name, line=1) from None
    values: dict[str, float | None] = {}
    for section, key, required, scale, low, inclusive in _KEYS:
        table = doc.get(section)
        where = f"[{section}] {key}"
        if table is not None and not isinstance(table, dict):
            raise InputError(
                f"[{section}] must be a table", file=name, line=_line_of(text, section, section)
            )
        if table is None or key not in table:
            if required:
                raise InputError(
                    f"missing required key {where}", file=name, line=_line_of(text, section)
                )
            values[key] = None
            continue
        raw = table[key]
        line = _line_of(text, section, key)
        if isinstance(raw, bool) or not isinstance(raw, int | float):
            raise InputError(f"{where}: expected a number, got {raw!r}", file=name, line=line)
        value = float(raw)
        if not math.isfinite(value):
            raise InputError(
                f"{where}: expected a finite number, got {raw!r}", file=name, line=line
            )
        if value < low or (value == low and not inclusive):
            bound = f">= {low:g}" if inclusive else f"> {low:g}"
            raise InputError(
                f"{where}: expected a value {bound}, got {raw!r}", file=name, line=line
            )
        values[key] = value * scale
    if values["tube_wall_mm"] * 2 >= values["tube_outer_diameter_mm"]:  # type: ignore[operator]
        raise InputError(
            "[actuator] tube_wall_mm: two walls must be thinner than the outer diameter",
            file=name,
            line=_line_of(text, "actuator", "tube_wall_mm"),
        )
    if values["servo_max_deg"] <= values["servo_min_deg"]:  # type: ignore[operator]
        raise InputError(
            "[sofd] servo_max_deg must be greater than servo_min_deg",
            file=name,
            line=_line_of(text, "sofd", "servo_max_deg"),
        )
    rig_name = doc.get("name", path.parent.name)
    known = {(s, k) for s, k, *_ in _KEYS}
    extra: dict[str, Any] = {}
    for section, table in doc.items():
        if isinstance(table, dict):
            rest = {k: v for k, v in table.items() if (section, k) not in known}
            if rest:
                extra[section] = rest
        elif section != "name":
            extra[section] = table
    return Rig(
        name=str(rig_name),
        tube_outer_diameter_m=values["tube_outer_diameter_mm"],  # type: ignore[arg-type]
        tube_wall_m=values["tube_wall_mm"],  # type: ignore[arg-type]
        tube_length_m=values["tube_length_mm"],  # type: ignore[arg-type]
        moving_mass_kg=values["moving_mass_g"],
        supply_pressure_pa=values["pressure_kpa"],  # type: ignore[arg-type]
        orifice_bore_radius_m=values["bore_radius_mm"],  # type: ignore[arg-type]
        servo_min_deg=values["servo_min_deg"],  # type: ignore[arg-type]
        servo_max_deg=values["servo_max_deg"],  # type: ignore[arg-type]
        deg_per_percent_open=values["deg_per_percent_open"],
        payload_mass_kg=values["payload_mass_g"],  # type: ignore[arg-type]
        plate_travel_per_stroke=values["plate_travel_per_stroke"],  # type: ignore[arg-type]
        plate_mass_kg=values["plate_mass_g"],
        frame_rate_hz=values["frame_rate_hz"],  # type: ignore[arg-type]
        extra=extra,
        pressure_noise_pa=(
            PRESSURE_NOISE_KPA * KPA
            if values["pressure_noise_kpa"] is None
            else values["pressure_noise_kpa"]
        ),
    )
