"""Errors of the serial client. Each names what it was waiting for, because
"timeout" alone is useless at a bench at 2 a.m.; the awaited token tells the
operator whether the board never booted, never answered, or stopped mid-jump."""

from __future__ import annotations


class BoardError(Exception):
    """Base of everything the serial client raises about the board or the port."""


class BoardTimeout(BoardError, TimeoutError):
    """Nothing matching ``awaited`` arrived within ``seconds``."""

    def __init__(self, awaited: str, seconds: float, port: str = "") -> None:
        where = f" on {port}" if port else ""
        super().__init__(f"timed out after {seconds:.1f} s{where} awaiting {awaited}")
        self.awaited = awaited
        self.seconds = seconds


class PortVanished(BoardError):
    """The serial port went away (USB unplugged, rig killed) while in use."""

    def __init__(self, port: str, doing: str, cause: BaseException | None = None) -> None:
        detail = f" ({cause})" if cause else ""
        super().__init__(f"serial port {port} vanished while {doing}{detail}")
        self.port = port


class BoardReset(BoardError):
    """A READY banner arrived while a reply was pending: that reply will never come."""

    def __init__(self, awaited: str) -> None:
        super().__init__(f"the board reset (READY banner) while awaiting {awaited}")
        self.awaited = awaited


class CommandFailed(BoardError):
    """The board answered ``ERR ...`` where the caller needed ``OK``."""

    def __init__(self, command: str, reply: str) -> None:
        super().__init__(f"{command!r} failed: {reply}")
        self.command = command
        self.reply = reply


class TableMismatch(BoardError):
    """The board's table CRC is not the CRC of the table the host generated."""

    def __init__(self, board_crc: int, expected_crc: int, source: str) -> None:
        self.summary = (
            f"board table CRC {board_crc:08x} != {expected_crc:08x} generated from {source}"
        )
        super().__init__(f"{self.summary}; flash the current firmware or pass --force")
        self.board_crc = board_crc
        self.expected_crc = expected_crc


class CalibrationMismatch(BoardError):
    """The board's table was generated from another calibration than the given one."""

    def __init__(self, board_sha: str, expected_sha: str, calibration: str) -> None:
        self.summary = (
            f"board table comes from calibration sha256 {board_sha}..., not "
            f"{expected_sha}... of {calibration}"
        )
        super().__init__(f"{self.summary}; flash that calibration's table or pass --force")
        self.board_sha = board_sha
        self.expected_sha = expected_sha


class DatasetMismatch(BoardError):
    """The calibration behind the table was fitted to another dataset than the given one.

    Raised before the port is opened: a table fitted to last month's bench data
    jumps to last month's heights, and nothing on the board can tell.
    """

    def __init__(self, calibration: str, recorded: str, dataset: str, actual: str) -> None:
        super().__init__(
            f"calibration {calibration} was fitted to dataset sha256 {recorded}, but {dataset} "
            f"has sha256 {actual}; recalibrate or pass --force"
        )
        self.recorded = recorded
        self.actual = actual
