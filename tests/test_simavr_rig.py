"""The simavr rig with a tiny AVR program built here (no dependency on the real
firmware): pty bridge, reset on open, no lost bytes, servo pulses, valve edges."""

from __future__ import annotations

import subprocess
import time
from pathlib import Path

import pytest
import serial
from device import simavr_or_skip

from host.simavr import Rig, RigUnavailable

ECHO_C = r"""
#include <avr/io.h>
#include <avr/wdt.h>
static void put(char c) { while (!(UCSR0A & (1 << UDRE0))); UDR0 = c; }
int main(void) {
    MCUSR = 0; wdt_disable();
    UCSR0A = 1 << U2X0; UBRR0 = 16;
    UCSR0B = (1 << RXEN0) | (1 << TXEN0); UCSR0C = 3 << UCSZ00;
    DDRB |= (1 << PB1) | (1 << PB5); DDRD |= 1 << PD7;
    ICR1 = 39999; OCR1A = 2999;            /* 20 ms period, 1500 us pulse */
    TCCR1A = (1 << COM1A1) | (1 << WGM11);
    TCCR1B = (1 << WGM13) | (1 << WGM12) | (1 << CS11);
    for (const char *s = "READY echo\r\n"; *s; s++) put(*s);
    for (;;) {
        if (!(UCSR0A & (1 << RXC0))) continue;
        char c = UDR0;
        put(c);
        if (c == '1') OCR1A = 1999;         /* 1000 us */
        if (c == '2') OCR1A = 3999;         /* 2000 us */
        if (c == 'v') PORTD ^= 1 << PD7;
        if (c == 2) { wdt_enable(WDTO_15MS); for (;;) {} }  /* hang: the watchdog resets */
        if (c == 1) for (volatile uint32_t i = 0; i < 300000UL; i++) {} /* ~0.3 s deaf */
    }
}
"""


@pytest.fixture(scope="module")
def echo_elf(tmp_path_factory: pytest.TempPathFactory) -> Path:
    simavr_or_skip()
    d = tmp_path_factory.mktemp("echo")
    (d / "echo.c").write_text(ECHO_C)
    elf = d / "echo.elf"
    cmd = ["avr-gcc", "-mmcu=atmega328p", "-DF_CPU=16000000UL", "-Os", "-o", str(elf)]
    subprocess.run([*cmd, str(d / "echo.c")], check=True)
    return elf


def _read_until(ser: serial.Serial, n: int, timeout: float = 20.0) -> bytes:
    got = b""
    deadline = time.monotonic() + timeout
    while len(got) < n and time.monotonic() < deadline:
        got += ser.read(max(1, ser.in_waiting))
    return got


@pytest.mark.avr
def test_banner_echo_and_pins(echo_elf: Path) -> None:
    with Rig(echo_elf, speed=1) as rig:
        ser = serial.Serial(rig.port, 115200, timeout=0.1)
        assert _read_until(ser, 12) == b"READY echo\r\n"
        time.sleep(0.1)
        for cmd in (b"v1", b"v2"):  # each width must last two pulses to count as settled
            ser.write(cmd)
            assert _read_until(ser, 2) == cmd
            time.sleep(0.2)
        ser.close()
        trace = rig.trace()
    assert len(trace.resets) == 1
    widths = [round(w) for _, w in trace.pwm]
    assert widths[:3] == [1500, 1000, 2000]
    assert [v for _, v in trace.valve][-2:] == [1, 0]
    # the '1' arrives after the first 'v' edge: the width change follows it in sim time
    assert trace.pwm[1][0] >= trace.valve[-2][0]


@pytest.mark.avr
def test_burst_loses_nothing_and_reopen_resets(echo_elf: Path) -> None:
    burst = bytes(range(32, 127)) * 110  # ~10 kB, every printable byte
    with Rig(echo_elf, speed=0) as rig:
        ser = serial.Serial(rig.port, 115200, timeout=0.1)
        assert _read_until(ser, 12).startswith(b"READY")
        ser.write(burst)
        assert _read_until(ser, len(burst)) == burst
        ser.close()
        time.sleep(0.2)  # a pty has no DTR: the rig sees the close, then the reopen
        ser = serial.Serial(rig.port, 115200, timeout=0.1)
        assert _read_until(ser, 12) == b"READY echo\r\n"
        ser.close()
        assert len(rig.trace().resets) == 2


@pytest.mark.avr
def test_flow_control_while_the_firmware_is_deaf(echo_elf: Path) -> None:
    """The program stops reading for ~0.3 s; simavr's 64-byte FIFO fills, the rig
    holds the rest (XOFF) and every byte still arrives, in order."""
    burst = b"\x01" + bytes(range(65, 91)) * 40  # 0x01 then ~1 kB while it is deaf
    with Rig(echo_elf, speed=0) as rig:
        ser = serial.Serial(rig.port, 115200, timeout=0.1)
        assert _read_until(ser, 12).startswith(b"READY")
        ser.write(burst)
        assert _read_until(ser, len(burst)) == burst
        ser.close()


@pytest.mark.avr
def test_watchdog_reset_is_logged(echo_elf: Path) -> None:
    with Rig(echo_elf, speed=0) as rig:
        ser = serial.Serial(rig.port, 115200, timeout=0.1)
        assert _read_until(ser, 12) == b"READY echo\r\n"
        ser.write(b"\x02")
        assert _read_until(ser, 13) == b"\x02READY echo\r\n"
        ser.close()
        assert len(rig.trace().resets) == 2


@pytest.mark.avr
def test_two_rigs_side_by_side(echo_elf: Path) -> None:
    with Rig(echo_elf, speed=0) as a, Rig(echo_elf, speed=0) as b:
        assert a.port != b.port
        sa = serial.Serial(a.port, 115200, timeout=0.1)
        sb = serial.Serial(b.port, 115200, timeout=0.1)
        assert _read_until(sa, 12).startswith(b"READY")
        assert _read_until(sb, 12).startswith(b"READY")
        sa.write(b"a")
        sb.write(b"b")
        assert _read_until(sa, 1) == b"a"
        assert _read_until(sb, 1) == b"b"
        sa.close()
        sb.close()


def test_missing_elf_is_clear(tmp_path: Path) -> None:
    with pytest.raises(RigUnavailable, match="ELF not found"):
        Rig(tmp_path / "nope.elf")


def test_missing_libsimavr_is_a_clear_message(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from host.simavr import build

    monkeypatch.setattr(build, "INCLUDE", tmp_path / "no-simavr")
    with pytest.raises(RigUnavailable, match="apt-get install simavr libsimavr-dev"):
        build.rig_binary()
