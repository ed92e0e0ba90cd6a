"""The battery reading of the real AVR image, end to end: a pack voltage on the emulated
board, through the divider of board.h onto ADC7, converted by the firmware and reported in
telemetry as the host receives it over its sim:// port.

Tolerances come from the divider and the reference, not from observed readings. An ideal
10-bit ADC truncates: code = floor(V / step) with step = Vref (Rtop + Rbottom) / Rbottom / 1024,
so code * step lies in (V - step, V]. The firmware multiplies the code by the step rounded to
2^-10 mV and rounds the product: under 0.5 mV at the top code, plus 0.5 mV. Hence
V - step - 1 < reported < V + 1 (mV)."""
from __future__ import annotations

import dataclasses
import math
import re

import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from mitotiani import protocol as P
from mitotiani_sim.pil.build import read_battery_divider
from mitotiani_sim.pil.pins import PinMapError
from mitotiani_sim.world import World

from .host import FRAME_S, Host

FIRMWARE_ROUNDING_MV = 1.0
DIVIDER = read_battery_divider()               # board.h: what the firmware is built with
FULL_SCALE_MV = DIVIDER.mv_per_count * 1024    # the pack voltage that puts Vref on the pin


def within_one_step(reported: int, battery_mv: float) -> bool:
    return battery_mv - DIVIDER.mv_per_count - FIRMWARE_ROUNDING_MV < reported < battery_mv + FIRMWARE_ROUNDING_MV


def telemetry(host: Host, after_ms: float = -1.0) -> list:
    """Telemetry the host received, stamped by the firmware later than `after_ms`."""
    return [m for _, m in host.received if isinstance(m, P.Telemetry) and m.uptime_ms > after_ms]


def period_ms(robot) -> float:
    return 1000.0 / robot.link.telemetry_hz


def settled(host: Host, robot, set_at_s: float) -> list:
    """Frames whose conversion started after the voltage was set at `set_at_s`: the
    firmware reports the conversion it started one frame earlier, so skip one period."""
    return telemetry(host, after_ms=set_at_s * 1000.0 + period_ms(robot))


def start(robot, name: str, **kw) -> tuple[World, Host]:
    world = World([[0.0, 0.0, 0.0]], robot=robot, names=[name], backend="pil", robot_ids=[4], seed=1, **kw)
    host = Host(world)
    host.run(FRAME_S)              # the firmware enables its receiver first
    host.hello()
    host.run(0.3)
    return world, host


@pytest.fixture(scope="module")
def session(robot):
    world, host = start(robot, "battery")
    yield world, host
    world.close()


def set_and_run(session, robot, battery_mv: float, seconds: float = 0.2) -> list:
    world, host = session
    world.backends[0].set_battery_mv(battery_mv)
    t = world.now()
    host.run(seconds)
    frames = settled(host, robot, t)
    assert frames, f"no telemetry whose conversion started after the change at {t:.3f} s"
    return frames


def test_every_pil_robot_reports_its_description_battery(robot):
    """With nothing set, the board carries the description's nominal pack voltage."""
    six_six = dataclasses.replace(robot, motor=dataclasses.replace(robot.motor, battery_v=6.6))
    for description in (robot, six_six):
        world, host = start(description, f"nominal-{description.motor.battery_v}")
        try:
            first, *frames = telemetry(host)
            nominal_mv = description.motor.battery_v * 1000
            assert world.backends[0].battery_mv == round(nominal_mv)
            assert first.battery_mv == 0      # no conversion yet since power-up: "not measured"
            assert frames and all(within_one_step(t.battery_mv, nominal_mv) for t in frames), \
                [t.battery_mv for t in frames]
        finally:
            world.close()


@pytest.mark.parametrize("volts", [6.0, 7.4, 8.4])
def test_pack_voltages_read_within_one_adc_step(session, robot, volts):
    frames = set_and_run(session, robot, volts * 1000)
    assert all(within_one_step(t.battery_mv, volts * 1000) for t in frames), [t.battery_mv for t in frames]


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(mv=st.integers(0, math.floor(FULL_SCALE_MV) - 1))
def test_any_voltage_below_full_scale_reads_within_one_step(session, robot, mv):
    frames = set_and_run(session, robot, mv)
    assert all(within_one_step(t.battery_mv, mv) for t in frames), [t.battery_mv for t in frames]


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(mv=st.integers(math.ceil(FULL_SCALE_MV), 0xFFFF_FFFF))
@example(mv=math.ceil(FULL_SCALE_MV))
@example(mv=math.ceil((65536 + 1000) / DIVIDER.pin_mv(1.0)))   # pin mV past 16 bits: would wrap to ~1 V
@example(mv=0xFFFF_FFFF)
def test_beyond_full_scale_saturates_at_the_top_code(session, robot, mv):
    """Past the divider's full scale the pin is above AVcc: the ADC gives 0x3FF, never a
    wrapped smaller code (simavr keeps pin voltages in 16 bits)."""
    frames = set_and_run(session, robot, mv)
    assert all(abs(t.battery_mv - DIVIDER.top_code_mv) < FIRMWARE_ROUNDING_MV for t in frames), \
        [t.battery_mv for t in frames]


def test_change_mid_run_shows_one_conversion_later(session, robot):
    world, host = session
    before_mv, after_mv = 6200, 8100
    set_and_run(session, robot, before_mv)
    world.advance(0.01)      # k/30 s + 10 ms: between two 20 Hz telemetry frames, never on one
    t_change = world.now()
    world.backends[0].set_battery_mv(after_mv)
    host.run(0.3)
    after = telemetry(host, after_ms=t_change * 1000)
    assert len(after) >= 4
    # The first frame read the conversion started at the frame before the change.
    assert within_one_step(after[0].battery_mv, before_mv), [t.battery_mv for t in after]
    assert all(within_one_step(t.battery_mv, after_mv) for t in after[1:]), [t.battery_mv for t in after]


def test_power_cycle_keeps_the_pack_and_first_frame_says_not_measured(robot):
    """After a reset no conversion has run: the ADC register reads 0, which the firmware
    reports as "not measured"; the pack is still connected, so the next frame reads it."""
    world, host = start(robot, "battery-reset")
    try:
        set_and_run((world, host), robot, 7000)
        world.reset_robot(0)
        host.run(0.1)
        reset_at = len(host.received)
        host.hello()
        host.run(0.3)
        frames = [m for _, m in host.received[reset_at:] if isinstance(m, P.Telemetry)]
        assert len(frames) >= 3
        assert frames[0].uptime_ms < 400       # the firmware's clock restarted with the reset
        assert frames[0].battery_mv == 0
        assert all(within_one_step(t.battery_mv, 7000) for t in frames[1:]), [t.battery_mv for t in frames]
    finally:
        world.close()


@pytest.mark.parametrize("bad", [-1, -0.5, float("nan"), float("inf"), 2 ** 32, True, "7400", None])
def test_bad_battery_voltages_are_refused_by_name(session, bad):
    world, _ = session
    before = world.backends[0].battery_mv
    with pytest.raises(ValueError, match="battery voltage must be a finite number of millivolts"):
        world.backends[0].set_battery_mv(bad)
    assert world.backends[0].battery_mv == before


# ---- the divider comes from board.h, the firmware's single source ----------------------

@settings(max_examples=30, deadline=None)
@given(channel=st.integers(0, 7), r_top=st.integers(0, 10 ** 7), r_bottom=st.integers(1, 10 ** 7),
       vref=st.integers(1100, 5500), suffix=st.sampled_from(["", "u", "UL", "ul"]))
def test_board_header_divider_round_trips(tmp_path_factory, channel, r_top, r_bottom, vref, suffix):
    header = tmp_path_factory.mktemp("board") / "board.h"
    header.write_text(f"#define MT_BATTERY_ADC {channel}\n#define MT_BATTERY_R_TOP_OHM {r_top}{suffix}\n"
                      f"#define MT_BATTERY_R_BOTTOM_OHM    {r_bottom}{suffix} // comment\n"
                      f"#define MT_BATTERY_VREF_MV {vref}{suffix}\n")
    d = read_battery_divider(header)
    assert (d.adc_channel, d.r_top_ohm, d.r_bottom_ohm, d.vref_mv) == (channel, r_top, r_bottom, vref)
    assert d.pin_mv(FULL_SCALE_MV) == pytest.approx(FULL_SCALE_MV * r_bottom / (r_top + r_bottom))


@pytest.mark.parametrize("text, named", [
    ("#define MT_BATTERY_ADC 7\n#define MT_BATTERY_R_BOTTOM_OHM 4700\n#define MT_BATTERY_VREF_MV 5000\n",
     "MT_BATTERY_R_TOP_OHM"),
    ("#define MT_BATTERY_ADC 9\n#define MT_BATTERY_R_TOP_OHM 1\n#define MT_BATTERY_R_BOTTOM_OHM 1\n"
     "#define MT_BATTERY_VREF_MV 5000\n", "ADC0..ADC7"),
    ("#define MT_BATTERY_ADC 7\n#define MT_BATTERY_R_TOP_OHM 1\n#define MT_BATTERY_R_BOTTOM_OHM 0\n"
     "#define MT_BATTERY_VREF_MV 5000\n", "MT_BATTERY_R_BOTTOM_OHM > 0"),
])
def test_board_header_without_a_usable_divider_is_refused_by_name(tmp_path, text, named):
    header = tmp_path / "board.h"
    header.write_text(text)
    with pytest.raises(PinMapError, match=re.escape(named)):
        read_battery_divider(header)
