"""The harness takes its pins from the firmware's board header; a header it cannot
emulate is refused by name, never guessed."""
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mitotiani_sim.pil.pins import Pin, PinMapError, board_header, compile_defines, read_pin_map

INPUTS = ("ENC_LEFT_A", "ENC_LEFT_B", "ENC_RIGHT_A", "ENC_RIGHT_B", "DIR_LEFT", "DIR_RIGHT")
pins = st.tuples(st.sampled_from("BCD"), st.integers(0, 7)).map(lambda t: Pin(*t))


def header(assign: dict[str, Pin], extra: str = "") -> str:
    lines = [f"#define MT_{name}  P{p.port}{p.bit}  // comment" for name, p in assign.items()]
    return "#pragma once\n#include <avr/io.h>\n" + extra + "\n".join(lines) + "\n"


def test_the_firmware_board_header_is_readable():
    pin_map = read_pin_map()
    assert set(INPUTS) <= set(pin_map) and {"PWM_LEFT", "PWM_RIGHT"} <= set(pin_map)
    text = board_header().read_text()
    for name, pin in pin_map.items():
        assert f"P{pin.port}{pin.bit}" in text.split(f"MT_{name}", 1)[1].splitlines()[0]
    flags = compile_defines(pin_map)
    assert any(f.startswith("-DMT_PWM_LEFT_OCR=") for f in flags)


@settings(max_examples=60, deadline=None)
@given(assign=st.fixed_dictionaries({n: pins for n in INPUTS}),
       pwm=st.permutations([Pin("B", 1), Pin("B", 2)]))
def test_any_pin_assignment_round_trips(tmp_path_factory, assign, pwm):
    path = tmp_path_factory.mktemp("board") / "board.h"
    full = {**assign, "PWM_LEFT": pwm[0], "PWM_RIGHT": pwm[1]}
    path.write_text(header(full, extra="#define MT_UNRELATED 5\n"))
    got = read_pin_map(path)
    assert {k: got[k] for k in full} == full
    flags = compile_defines(got)
    for name in INPUTS:
        assert f"-DMT_{name}_PORT='{full[name].port}'" in flags
        assert f"-DMT_{name}_BIT={full[name].bit}" in flags
    assert f"-DMT_PWM_LEFT_OCR='{'A' if pwm[0].bit == 1 else 'B'}'" in flags


def test_a_missing_pin_is_named(tmp_path):
    path = tmp_path / "board.h"
    assign = {n: Pin("D", i) for i, n in enumerate(INPUTS)}
    path.write_text(header({**assign, "PWM_LEFT": Pin("B", 1)}))
    with pytest.raises(PinMapError, match="MT_PWM_RIGHT"):
        read_pin_map(path)


@given(pin=pins.filter(lambda p: (p.port, p.bit) not in {("B", 1), ("B", 2)}))
@settings(max_examples=20, deadline=None)
def test_a_pwm_pin_off_timer1_is_refused(pin):
    assign = {n: Pin("D", i) for i, n in enumerate(INPUTS)}
    with pytest.raises(PinMapError, match="Timer1"):
        compile_defines({**assign, "PWM_LEFT": pin, "PWM_RIGHT": Pin("B", 2)})
