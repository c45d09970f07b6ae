"""The values a user may name on the command line for a Kinovea import.

One owner for the command line's choices and the readers that act on them; kept
free of heavy imports so ``host --help`` stays instant.
"""

from __future__ import annotations

# --time-unit: how a time column reads when the file does not say. "timecode" is
# text such as 0:00:05:60; min/100 and hour/10000 are Kinovea's minute and hour
# fractions.
TIME_UNITS = ("s", "ms", "us", "frames", "timecode", "min/100", "hour/10000")

# --quantity: the kinematics dialog's position components, the only quantities
# that are a displacement (the dialog's names for them as the values).
QUANTITIES = {
    "horizontal-position": "horizontal position",
    "vertical-position": "vertical position",
}
