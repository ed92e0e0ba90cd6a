"""The robot image's encoder interrupts (assembly, firmware/targets/avr/encoders_isr.S)
count as the core decoder the SIL runs: the same random edges, legal and illegal, on both
wheels give the same telemetry counts and encoder-fault flags in the emulated AVR (simavr)
and in the SIL library."""
from __future__ import annotations

import shutil

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mitotiani import protocol as P

pytest.importorskip("mitotiani_sim.pil.backend")
if not shutil.which("avr-g++"):
    pytest.skip("gcc-avr is not installed", allow_module_level=True)

from mitotiani_sim.backends.sil import SilBackend  # noqa: E402
from mitotiani_sim.pil.backend import PilBackend  # noqa: E402
from mitotiani_sim.plant.encoder import EDGE_DTYPE  # noqa: E402

GRAY = (0b00, 0b01, 0b11, 0b10)  # forward: A leading B
START_US = 5_000
FAULTS = P.Status.ENCODER_FAULT_LEFT | P.Status.ENCODER_FAULT_RIGHT

# Per edge: which wheel, the move along the Gray cycle (+1, -1, or 2 = both channels at
# once, illegal) and the gap before it (long enough for the handler to finish first).
moves = st.lists(st.tuples(st.integers(0, 1), st.sampled_from([1, 1, 1, -1, -1, 2]),
                           st.integers(150, 3000)), min_size=1, max_size=120)


def edges_of(seq) -> tuple[np.ndarray, int]:
    pos, t, rows = [0, 0], START_US + 1000, []
    for wheel, step, gap in seq:
        t += gap
        pos[wheel] += step
        rows.append((t, wheel, GRAY[pos[wheel] % 4]))
    e = np.zeros(len(rows), EDGE_DTYPE)
    e["t_us"], e["wheel"], e["ab"] = zip(*rows)
    return e, t


def telemetry_after(backend, edges: np.ndarray, t_end: int) -> P.Telemetry:
    none = np.zeros(0, EDGE_DTYPE)
    try:
        backend.advance(START_US, none)
        backend.advance(t_end + 1000, edges)
        backend.uart_write(P.encode(P.Hello(P.FINGERPRINT)))  # telemetry starts with it
        backend.advance(t_end + 200_000, none)
        frames = [f.msg for f in P.StreamDecoder().feed(backend.uart_read())]
        return [m for m in frames if isinstance(m, P.Telemetry)][-1]
    finally:
        backend.close()


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(moves)
def test_avr_interrupts_count_as_the_core_decoder(seq):
    edges, t_end = edges_of(seq)
    avr = telemetry_after(PilBackend(robot_id=1), edges, t_end)
    sil = telemetry_after(SilBackend(robot_id=1), edges, t_end)
    assert (avr.enc_left, avr.enc_right) == (sil.enc_left, sil.enc_right)
    assert avr.status & FAULTS == sil.status & FAULTS


def test_a_fault_on_one_wheel_is_that_wheels():
    # left: two steps forward, then 11 -> 00 (both channels); right: three steps back
    seq = [(0, 1, 500), (0, 1, 500), (0, 2, 500), (1, -1, 500), (1, -1, 500), (1, -1, 500)]
    edges, t_end = edges_of(seq)
    avr = telemetry_after(PilBackend(robot_id=1), edges, t_end)
    assert (avr.enc_left, avr.enc_right) == (2, -3)
    assert avr.status & FAULTS == P.Status.ENCODER_FAULT_LEFT
