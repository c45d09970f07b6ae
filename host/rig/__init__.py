"""The Python side of the simavr rig: build the C program, find the firmware ELF,
launch the rig on a pty, and read its log of servo pulses and valve edges.

``build`` compiles ``firmware/simavr/rig.c`` on demand (cached by a hash of the
source and flags); ``firmware`` builds the AVR ELF with the offline PlatformIO
build; ``launch`` runs one rig per call on its own pty; ``trace`` parses the log.
"""

from host.rig.build import RigUnavailable, rig_binary
from host.rig.launch import Rig
from host.rig.trace import RigTrace, parse_trace

__all__ = ["Rig", "RigTrace", "RigUnavailable", "parse_trace", "rig_binary"]
