"""Parse the rig's log: resets, valve and LED edges, servo pulse widths.

Times stay in simulated microseconds since the simulation started (the rig
prints ``cycles * 1e6 / F_CPU``); :meth:`RigTrace.since_reset_ms` turns one
into the firmware's clock for comparing with ``EVT`` stamps.
"""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class RigTrace:
    """Everything the rig recorded, in order."""

    resets: list[int] = field(default_factory=list)
    valve: list[tuple[int, int]] = field(default_factory=list)
    """(us, level) edges of PD7; level 1 = SUPPLY."""
    led: list[tuple[int, int]] = field(default_factory=list)
    pwm: list[tuple[int, float]] = field(default_factory=list)
    """(us of the rising edge, width us) whenever the OC1A pulse width changed."""
    ocr: list[tuple[int, int]] = field(default_factory=list)
    halted: str | None = None
    now: int = 0
    """Latest simulated time the log reached (us), from any stamped line."""

    def last_reset(self) -> int:
        return self.resets[-1] if self.resets else 0

    def since_reset_ms(self, us: int) -> float:
        """Simulated time ``us`` as ms since the last reset (the firmware's EVT clock)."""
        return (us - self.last_reset()) / 1000.0

    def width_at(self, us: int) -> float | None:
        """The servo pulse width in force at simulated time ``us`` (None before any)."""
        width = None
        for t, w in self.pwm:
            if t > us:
                break
            width = w
        return width

    def valve_edges_after(self, us: int) -> list[tuple[int, int]]:
        return [(t, v) for t, v in self.valve if t >= us]


def parse_trace(text: str) -> RigTrace:
    """Read the rig log; unknown or truncated lines (a log still being written) are skipped."""
    trace = RigTrace()
    for line in text.splitlines():
        words = line.split()
        try:
            kind = words[0]
            if len(words) > 1 and words[1].isdigit():
                trace.now = max(trace.now, int(words[1]))
            if kind == "TICK":
                continue
            if kind == "RESET":
                trace.resets.append(int(words[1]))
            elif kind == "PIN" and words[2] in ("VALVE", "LED"):
                edges = trace.valve if words[2] == "VALVE" else trace.led
                edges.append((int(words[1]), int(words[3])))
            elif kind == "PWM":
                trace.pwm.append((int(words[1]), float(words[2])))
            elif kind == "OCR1A":
                trace.ocr.append((int(words[1]), int(words[2])))
            elif kind == "HALT":
                trace.halted = words[2]
        except (IndexError, ValueError):
            continue
    return trace
