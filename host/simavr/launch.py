"""Start one rig process on its own pty and stop it again.

Each rig owns the pty it opens and prints its path, so any number of rigs can
run side by side (pytest workers, CI) without uart_pty's fixed symlink. The
rig resets the AVR when a client opens the port; open it with
:meth:`host.board.Board.open` and the READY banner arrives like a DTR reset.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import tempfile
import time
from pathlib import Path

from host.simavr.build import RigUnavailable, rig_binary
from host.simavr.trace import RigTrace, parse_trace

START_TIMEOUT_S = 10.0


class Rig:
    """A running rig: ``port`` to open, ``trace()`` for what the pins did."""

    def __init__(
        self, elf: Path, *, speed: float = 1.0, log: Path | None = None, link: Path | None = None
    ) -> None:
        self.elf = Path(elf)
        if not self.elf.is_file():
            raise RigUnavailable(f"firmware ELF not found: {self.elf}")
        self.speed = speed
        self._tmp: tempfile.TemporaryDirectory[str] | None = None
        if log is None:
            self._tmp = tempfile.TemporaryDirectory(prefix="ipam-rig-")
            log = Path(self._tmp.name) / "rig.log"
        self.log_path = Path(log)
        self.link = Path(link) if link is not None else None
        """A stable path to the pty (a symlink), made on start and removed on close."""
        self.port = ""
        self.proc: subprocess.Popen[bytes] | None = None

    def start(self) -> Rig:
        binary = rig_binary()
        self.set_adc_mv(0, 0, 0)
        cmd = [str(binary), "--speed", str(self.speed), "--log", str(self.log_path),
               "--adc-file", str(self.adc_path), str(self.elf)]  # fmt: skip
        # stdout/stderr go to files, not pipes: simavr prints loader chatter and a
        # pipe nobody drains would eventually block the simulation.
        self._out = self.log_path.with_suffix(".stdout")
        self._err = self.log_path.with_suffix(".stderr")
        with self._out.open("wb") as out, self._err.open("wb") as err:
            self.proc = subprocess.Popen(cmd, stdout=out, stderr=err, start_new_session=True)
        deadline = time.monotonic() + START_TIMEOUT_S
        while not self.port:
            if time.monotonic() > deadline or self.proc.poll() is not None:
                detail = self._err.read_text(errors="replace").strip()
                self.stop()
                raise RigUnavailable(f"the simavr rig did not start: {detail or 'no PTY line'}")
            for line in self._out.read_text(errors="replace").splitlines(keepends=True):
                if line.startswith("PTY ") and line.endswith("\n"):
                    self.port = line[4:].strip()
            time.sleep(0.01)
        if self.link is not None:
            self._link_make(self.link)
        return self

    def _link_make(self, link: Path) -> None:
        """Point ``link`` at our pty; another rig's live link is refused, a stale one replaced."""
        if link.is_symlink() and link.exists() and os.readlink(link) != self.port:
            target = os.readlink(link)
            self.stop()
            raise RigUnavailable(f"{link} already points at a running rig ({target}); pick another")
        if link.exists() and not link.is_symlink():
            self.stop()
            raise RigUnavailable(f"{link} exists and is not a link to a rig; pick another path")
        link.unlink(missing_ok=True)
        link.symlink_to(self.port)

    @property
    def adc_path(self) -> Path:
        """The file the rig reads its analog inputs from at every conversion."""
        return self.log_path.with_suffix(".adc")

    def set_adc_mv(self, channel: int, exhaust_mv: int, supply_mv: int | None = None) -> None:
        """What ADC ``channel`` sees (mV at AVcc = 5 V): ``exhaust_mv`` while the valve is
        at EXHAUST, ``supply_mv`` (default the same) while it is at SUPPLY; written
        atomically, so a running rig never reads half a file."""
        supply_mv = exhaust_mv if supply_mv is None else supply_mv
        tmp = self.adc_path.with_suffix(".adc.tmp")
        tmp.write_text(f"{channel} {int(exhaust_mv)} {int(supply_mv)}\n")
        os.replace(tmp, self.adc_path)

    def set_supply_kpa(self, kpa: float, primed_kpa: float | None = None) -> None:
        """The default supply-pressure sensor on A0 at ``kpa`` (the tank), and at
        ``primed_kpa`` (default the same) once the valve is at SUPPLY."""
        from host.board.pressure import mv_at_kpa

        self.set_adc_mv(0, mv_at_kpa(kpa), mv_at_kpa(kpa if primed_kpa is None else primed_kpa))

    def trace(self) -> RigTrace:
        """Parse the log as written so far (the rig flushes every line)."""
        try:
            return parse_trace(self.log_path.read_text())
        except OSError:
            return RigTrace()

    def stop(self) -> None:
        """Stop our rig process (by its own pid, never by name)."""
        if self.proc is not None and self.proc.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.kill(self.proc.pid, signal.SIGTERM)
            try:
                self.proc.wait(5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(5)

    def close(self) -> None:
        self.stop()
        if self.link is not None and self.link.is_symlink() and os.readlink(self.link) == self.port:
            self.link.unlink(missing_ok=True)
        if self._tmp is not None:
            self._tmp.cleanup()
            self._tmp = None

    def __enter__(self) -> Rig:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()
