"""Serial client for the firmware: protocol parsers, the ``Board`` class, errors.

``lines`` holds pure parsers of the lines the firmware sends; ``client`` the pyserial ``Board``;
``generated`` reads the table codegen wrote (for the CRC check before a JUMP);
``fake`` a pty fake board used by tests when no hardware or simulator is present.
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
