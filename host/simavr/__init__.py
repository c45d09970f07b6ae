"""The simavr rig: the real AVR firmware ELF run under simavr with its UART on a pty.

Named after the simulator to keep it apart from the physical rig a dataset was
measured on (``rig.toml``) and from the virtual bench. ``build`` compiles
``firmware/simavr/rig.c`` on demand (:mod:`host.cbuild`); ``firmware`` builds the
AVR ELF with the offline PlatformIO build; ``launch`` runs one rig per call on its
own pty; ``trace`` parses the log.
"""

from host.simavr.build import RigUnavailable, rig_binary
from host.simavr.launch import Rig
from host.simavr.trace import RigTrace, parse_trace

__all__ = ["Rig", "RigTrace", "RigUnavailable", "parse_trace", "rig_binary"]
