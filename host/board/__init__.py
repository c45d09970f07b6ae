"""Serial client for the firmware: protocol parsers, the ``Board`` class, errors.

``lines`` holds pure parsers of the lines the firmware sends; ``link`` the byte
links (a serial port; the host-compiled firmware's is :class:`host.sim.SimLink`);
``client`` the ``Board``; ``generated`` reads the table codegen wrote (for the CRC
check before a JUMP).
"""

from host.board.client import Board, JumpResult
from host.board.errors import (
    BoardError,
    BoardReset,
    BoardTimeout,
    CommandFailed,
    PortVanished,
    TableMismatch,
)

__all__ = [
    "Board",
    "BoardError",
    "BoardReset",
    "BoardTimeout",
    "CommandFailed",
    "JumpResult",
    "PortVanished",
    "TableMismatch",
]
