"""The PIL harness itself: what only the emulated MCU shows (UART pacing at the
firmware's baud, Timer1 registers, resets, several MCUs per process) and its errors."""
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from mitotiani import protocol as P
from mitotiani.links.frame_auth import TEST_KEY, FrameSigner
from mitotiani.robot import load_robot
from mitotiani_sim import backends
from mitotiani_sim.pil.backend import EmulatorStopped, PilBackend
from mitotiani_sim.pil.pins import read_pin_map
from mitotiani_sim.plant import EDGE_DTYPE

NONE = np.zeros(0, EDGE_DTYPE)
F_CPU = 16e6
UCSR0A, UBRR0L, UBRR0H = 0xC0, 0xC4, 0xC5
ICR1L, ICR1H = 0x86, 0x87


def byte_time_s(b: PilBackend) -> float:
    """One 8N1 frame at the divisor the firmware wrote (datasheet: UBRR, U2X)."""
    ubrr = b.peek(UBRR0L) | (b.peek(UBRR0H) << 8)
    div = 8 if b.peek(UCSR0A) & 0x02 else 16
    return 10 * div * (ubrr + 1) / F_CPU


def booted_with_hello(robot_id: int) -> tuple[PilBackend, P.StreamDecoder]:
    """An MCU past its boot (receiver enabled) with a hello on its line, and a decoder."""
    b = PilBackend(robot_id=robot_id)
    b.advance(5000, NONE)
    b.uart_write(P.encode(P.Hello(P.FINGERPRINT)))
    return b, P.StreamDecoder()


def drain(b: PilBackend, decoder: P.StreamDecoder) -> list:
    return [f.msg for f in decoder.feed(b.uart_read())]


def signer(identity: "P.Identity") -> FrameSigner:
    """Signs setpoints as the host's link would, with the image's EEPROM key (the test key)."""
    return FrameSigner(TEST_KEY, P.FINGERPRINT, identity.robot_id, identity.session)


def test_registered_as_backend_pil():
    assert "pil" in backends.available()
    b = backends.create("pil", robot_id=4)
    try:
        assert isinstance(b, PilBackend) and b.robot_id == 4
    finally:
        b.close()


def test_the_uart_runs_at_the_robot_description_baud():
    b = PilBackend(robot_id=1)
    b.advance(2000, NONE)
    assert byte_time_s(b) == pytest.approx(10 / load_robot().link.baud, rel=0.005)   # 0.16 % at 38400
    b.close()


def test_received_bytes_arrive_one_frame_time_apart():
    """A ping's pong can only start once the whole ping has crossed the line at the baud."""
    b = PilBackend(robot_id=1)
    b.advance(5000, NONE)
    b.uart_read()
    ping = P.encode(P.Ping(token=0xA5A5A5A5))
    byte_s = byte_time_s(b)
    t0 = 5000
    assert b.uart_write(ping * 3) == 3 * len(ping)
    first_byte_at, stamps = None, []
    for k in range(1, 1200):                      # 20 µs steps
        t = t0 + 20 * k
        b.advance(t, NONE)
        out = b.uart_read()
        if out:
            stamps += [t] * len(out)
            first_byte_at = first_byte_at or t
    assert first_byte_at is not None
    elapsed = (first_byte_at - t0) * 1e-6
    assert len(ping) * byte_s <= elapsed <= len(ping) * byte_s + 1e-3
    # The replies leave at the baud too: consecutive bytes one frame time apart (20 µs steps).
    gaps = np.diff(np.unique(stamps)) * 1e-6
    assert np.all(gaps >= byte_s - 20e-6)
    b.close()


def test_pongs_answer_every_ping_in_a_burst():
    b = PilBackend(robot_id=1)
    dec = P.StreamDecoder()
    b.advance(5000, NONE)
    for tok in range(5):
        b.uart_write(P.encode(P.Ping(token=tok)))
    b.advance(60_000, NONE)
    pongs = [m for m in drain(b, dec) if isinstance(m, P.Pong)]
    assert [p.token for p in pongs] == list(range(5))
    assert all(1 <= p.uptime_ms <= 60 for p in pongs)
    b.close()


def test_bytes_before_the_uart_is_enabled_are_lost():
    """At t = 0 the MCU has not run its start-up yet, as after a real power-on."""
    b = PilBackend(robot_id=1)
    dec = P.StreamDecoder()
    b.uart_write(P.encode(P.Hello(P.FINGERPRINT)))
    b.advance(100_000, NONE)
    assert not any(isinstance(m, P.Identity) for m in drain(b, dec))
    b.uart_write(P.encode(P.Hello(P.FINGERPRINT)))
    b.advance(200_000, NONE)
    assert any(isinstance(m, P.Identity) for m in drain(b, dec))
    b.close()


def test_instances_are_independent():
    a, c = PilBackend(robot_id=11), PilBackend(robot_id=12)
    da, dc = P.StreamDecoder(), P.StreamDecoder()
    a.advance(5000, NONE)
    c.advance(5000, NONE)
    a.uart_write(P.encode(P.Hello(P.FINGERPRINT)))
    for t in range(10_000, 200_001, 10_000):
        a.advance(t, NONE)
        c.advance(t, NONE)
    ids_a = [m for m in drain(a, da) if isinstance(m, P.Identity)]
    ids_c = [m for m in drain(c, dc) if isinstance(m, P.Identity)]
    assert [m.robot_id for m in ids_a] == [11] and ids_c == []
    a.uart_write(P.encode(signer(ids_a[0]).sign(P.Setpoint(10.0, -10.0), 1), seq=1))
    c.uart_write(P.encode(P.Setpoint(10.0, -10.0), seq=1))
    a.advance(260_000, NONE)
    c.advance(260_000, NONE)
    la, ra = a.outputs()
    assert la > 0 > ra                                 # no encoder edges: the PID pushes
    assert c.outputs() == (0.0, 0.0)                   # no handshake, no motion
    a.close()
    c.close()


def test_duty_follows_timer1_and_direction_pins_through_reversals():
    b, dec = booted_with_hello(2)
    b.advance(20_000, NONE)
    sg = signer(next(m for m in drain(b, dec) if isinstance(m, P.Identity)))
    top = b.peek(ICR1L) | (b.peek(ICR1H) << 8)
    assert top > 0
    t = 20_000
    for k, sp in enumerate([(5.0, -5.0), (-5.0, 5.0), (5.0, -5.0), (-20.0, 20.0)]):
        for j in range(30):                            # 0.3 s: past the slew limit
            t += 10_000
            seq = (k * 30 + j) & 0xFF
            b.uart_write(P.encode(sg.sign(P.Setpoint(*sp), seq), seq=seq))
            b.advance(t, NONE)
        left, right = b.outputs()
        assert np.sign(left) == np.sign(sp[0]) and np.sign(right) == np.sign(sp[1])
        assert b.peek(ICR1L) | (b.peek(ICR1H) << 8) == top      # TOP survives PB0 flips
    tel = [m for m in drain(b, dec) if isinstance(m, P.Telemetry)]
    # The H-bridge sees the firmware's duty to one compare step (1 / TOP).
    b.advance(t + 60_000, NONE)
    last = [m for m in drain(b, dec) if isinstance(m, P.Telemetry)][-1]
    left, right = b.outputs()
    assert abs(left - last.duty_left) <= 1.0 / top + 1e-4
    assert abs(right - last.duty_right) <= 1.0 / top + 1e-4
    assert tel
    b.close()


def test_reset_is_a_power_cycle():
    b, dec = booted_with_hello(9)
    t = 15_000
    b.advance(t, NONE)
    sg = signer(next(m for m in drain(b, dec) if isinstance(m, P.Identity)))
    for k in range(30):
        t += 10_000
        b.uart_write(P.encode(sg.sign(P.Setpoint(8.0, 8.0), k), seq=k))
        b.advance(t, NONE)
    assert b.outputs()[0] > 0
    b.reset()
    dec.feed(b.uart_read())
    b.advance(1000, NONE)                              # boot: the UART is not listening at t = 0
    for k in range(30):                                # setpoints but no new handshake
        b.uart_write(P.encode(P.Setpoint(8.0, 8.0), seq=k))
        b.advance((k + 1) * 10_000, NONE)              # time restarted at 0
    assert b.outputs() == (0.0, 0.0)
    b.uart_write(P.encode(P.Ping(token=7)))
    b.advance(320_000, NONE)
    msgs = drain(b, dec)
    pong = [m for m in msgs if isinstance(m, P.Pong)]
    assert pong and pong[0].uptime_ms <= 320
    tel = [m for m in msgs if isinstance(m, P.Telemetry)]
    assert tel and not tel[-1].status & P.Status.HANDSHAKE_DONE
    assert not tel[-1].status & P.Status.RESET_BY_WATCHDOG
    b.uart_write(P.encode(P.Hello(P.FINGERPRINT)))
    b.advance(350_000, NONE)
    (ident,) = [m for m in drain(b, dec) if isinstance(m, P.Identity)]
    assert ident.robot_id == 9                         # the EEPROM id survives a reset
    b.close()


def test_ticks_are_counted_and_cost_cycles():
    b = PilBackend(robot_id=1)
    assert b.probe is not None, "the image has no tick symbols (see symbols.py)"
    ticks = sum(b.advance(t, NONE) for t in range(10_000, 1_000_001, 10_000))
    assert abs(ticks - 100) <= 1                       # 100 Hz for 1 s
    cyc = b.tick_cycles()
    assert cyc.ticks == ticks
    assert 0 < cyc.mean_cycles <= cyc.max_cycles < F_CPU / 100
    b.close()


def test_missing_image_is_named():
    with pytest.raises(FileNotFoundError, match="nope.elf"):
        PilBackend(elf="/nonexistent/nope.elf")


def test_a_file_that_is_not_an_avr_elf_is_refused(tmp_path):
    bad = tmp_path / "firmware.elf"
    bad.write_bytes(b"not an elf at all")
    with pytest.raises(RuntimeError, match="firmware.elf"):
        PilBackend(elf=bad)


def build_fixture(tmp_path, name: str) -> Path:
    if not shutil.which("avr-gcc"):
        pytest.skip("avr-gcc (gcc-avr) not installed")
    elf = tmp_path / f"{name}.elf"
    src = Path(__file__).with_name("fixtures") / f"{name}.c"
    subprocess.run(["avr-gcc", "-mmcu=atmega328p", "-DF_CPU=16000000UL", "-Os", "-o", str(elf), str(src)],
                   check=True)
    return elf


def test_a_stopped_core_is_reported(tmp_path):
    elf = build_fixture(tmp_path, "halt")
    b = PilBackend(elf=elf)
    assert b.probe is None                             # no firmware symbols: ticks not counted
    with pytest.raises(EmulatorStopped, match="halt.elf"):
        b.advance(1000, NONE)
    b.close()


def test_robot_id_255_is_refused():
    with pytest.raises(ValueError, match="EEPROM"):
        PilBackend(robot_id=255)


def test_every_encoder_edge_takes_one_interrupt():
    """A edges reach INT0 (left) / INT1 (right), B edges PCINT2: one entry each when the
    edges are far enough apart for the ISR to finish in between."""
    b = PilBackend(robot_id=1)
    b.advance(5000, NONE)
    gray = [0, 1, 3, 2]
    rows = []
    t = 6000
    for k in range(1, 41):                             # left forward 40 edges, 300 µs apart
        rows.append((t, 0, gray[k % 4]))
        t += 300
    for k in range(1, 21):                             # right backward 20 edges
        rows.append((t, 1, gray[-k % 4]))
        t += 300
    e = np.zeros(len(rows), EDGE_DTYPE)
    e["t_us"], e["wheel"], e["ab"] = zip(*rows)
    before = b.interrupt_cycles().count
    b.advance(t + 1000, e)
    after = b.interrupt_cycles().count
    delta = {k: after.get(k, 0) - before.get(k, 0) for k in ("INT0", "INT1", "PCINT2")}
    assert delta == {"INT0": 20, "INT1": 10, "PCINT2": 30}
    b.uart_write(P.encode(P.Hello(P.FINGERPRINT)))     # counts reach telemetry as +40 / -20
    b.advance(t + 200_000, NONE)
    last = [m for m in drain(b, P.StreamDecoder()) if isinstance(m, P.Telemetry)][-1]
    assert (last.enc_left, last.enc_right) == (40, -20)
    assert not last.status & (P.Status.ENCODER_FAULT_LEFT | P.Status.ENCODER_FAULT_RIGHT)
    b.close()


def test_hardware_watchdog_resets_keep_the_encoder_levels(tmp_path, capfd):
    """The fixture prints PIND at every start and is reset by the hardware watchdog every
    15 ms. A reset clears PINx in simavr; the harness puts the encoders' levels back, as
    the wheels do not move when the MCU resets."""
    pins = read_pin_map()
    enc = [pins[n] for n in ("ENC_LEFT_A", "ENC_LEFT_B", "ENC_RIGHT_A", "ENC_RIGHT_B")]
    assert {p.port for p in enc} == {"D"}, "the fixture reads PIND only"
    b = PilBackend(elf=build_fixture(tmp_path, "watchdog_loop"))
    e = np.zeros(2, EDGE_DTYPE)
    e["t_us"], e["wheel"], e["ab"] = [1000, 2000], [0, 1], [0b11, 0b01]   # left A = B = 1, right A = 1
    b.advance(200_000, e)
    out = b.uart_read()
    lines = out.split(b"\n")[:-1]
    # 15 ms nominal watchdog period over 200 ms (simavr times it from the nominal value).
    assert 8 <= len(lines) <= 14
    assert all(len(line) == 2 and line[:1] == b"S" for line in lines)
    expected = (1 << enc[0].bit) | (1 << enc[1].bit) | (1 << enc[2].bit)
    mask = sum(1 << p.bit for p in enc)
    assert lines[0][1] & mask == 0                        # first start: before the edges
    assert all(line[1] & mask == expected for line in lines[1:])
    assert "S" not in capfd.readouterr().out              # no console echo of the UART
    b.close()
