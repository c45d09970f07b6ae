"""Small, valid datasets written by the tests themselves (known answers, no bench).

``build_dataset(directory)`` writes a contract-conforming dataset whose content
follows exact formulas, so fits have known answers: the static curve is an exact
quadratic, pressure drops are exact lines, contractions are smooth exponentials.
Tests then corrupt one file (``replace_in``/``rewrite``) to check one rule.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

RIG_TOML = """\
name = "test-rig"
[actuator]
tube_outer_diameter_mm = 12.77
tube_wall_mm = 1.59
tube_length_mm = 70.0
moving_mass_g = 26.0
[supply]
pressure_kpa = 250.0
[orifice_meter]
bore_radius_mm = 2.125
[sofd]
servo_min_deg = 0.0
servo_max_deg = 160.0
deg_per_percent_open = 1.6
[catapult]
payload_mass_g = 100.0
plate_travel_per_stroke = 1.0
[tracking]
frame_rate_hz = 960.0
"""

STATIC_COEFFS_MM = (0.0, 0.12, 2.0e-4)  # displacement_mm = c0 + c1 p + c2 p^2 (p in kPa)
RADII_MM = (0.425, 0.85, 1.275, 1.7, 2.125)
ANGLES_DEG = (0.0, 32.0, 64.0, 96.0, 128.0, 160.0)


def drop_line_kpa(radius_mm: float) -> tuple[float, float]:
    """(slope, intercept) of drop vs supply for one orifice: bigger holes drop less."""
    area = np.pi * radius_mm**2
    return 0.95 - 0.04 * area, -2.0 + 0.1 * area


def build_dataset(directory: Path, *, launch: bool = True) -> Path:
    """Write a valid dataset into ``directory`` and return it."""
    directory.mkdir(parents=True, exist_ok=True)
    (directory / "rig.toml").write_text(RIG_TOML)
    c0, c1, c2 = STATIC_COEFFS_MM
    rows = ["trial,pressure_kpa,displacement_mm"]
    for trial in (1, 2, 3):
        for p in range(0, 301, 25):
            rows.append(f"{trial},{p},{c0 + c1 * p + c2 * p * p:.6f}")
    (directory / "static.csv").write_text("\n".join(rows) + "\n")

    rows = ["radius_mm,trial,supply_kpa,drop_kpa"]
    for r in RADII_MM:
        slope, intercept = drop_line_kpa(r)
        for trial in (1, 2):
            for p in range(0, 301, 25):
                drop = slope * p if p < 50 else slope * p + intercept
                rows.append(f"{r},{trial},{p},{max(drop, 0.0):.6f}")
    (directory / "orifice_drop.csv").write_text("\n".join(rows) + "\n")

    rows = ["angle_deg,trial,supply_kpa,drop_kpa"]
    for a in ANGLES_DEG:
        slope = 0.9 - 0.004 * a
        for p in range(0, 301, 25):
            rows.append(f"{a},1,{p},{slope * p:.6f}")
    (directory / "sofd_drop.csv").write_text("\n".join(rows) + "\n")

    rows = ["valve,setting,trial,time_s,displacement_mm,sequence"]
    seq = 0
    stroke_mm = c0 + c1 * 250 + c2 * 250 * 250
    for valve, settings in (("orifice", RADII_MM), ("sofd", ANGLES_DEG)):
        for s in settings:
            tau = 0.2 / (1.0 + (s if valve == "orifice" else s / 40.0))
            for trial in (1, 2, 3):
                seq += 1
                for k in range(40):
                    t = -0.005 + k / 960.0
                    x = stroke_mm if t < 0 else stroke_mm * np.exp(-t / tau)
                    rows.append(f"{valve},{s},{trial},{t:.6f},{x:.5f},{seq}")
    (directory / "contraction.csv").write_text("\n".join(rows) + "\n")

    if launch:
        rows = ["angle_deg,trial,height_mm,sequence,supply_kpa,payload_g"]
        for a in ANGLES_DEG:
            for trial in (1, 2, 3):
                seq += 1
                rows.append(f"{a},{trial},{50 + 0.55 * a + trial:.3f},{seq},250.0,100")
        (directory / "launch.csv").write_text("\n".join(rows) + "\n")
    return directory


def rewrite(path: Path, transform: Callable[[str], str]) -> None:
    """Apply ``transform`` to a file's text."""
    path.write_text(transform(path.read_text()))


def replace_line(path: Path, number: int, text: str) -> None:
    """Replace 1-based line ``number`` of a file."""
    lines = path.read_text().split("\n")
    lines[number - 1] = text
    path.write_text("\n".join(lines))
