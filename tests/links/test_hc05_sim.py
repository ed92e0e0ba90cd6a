"""The simulated HC-05 answers as the module's AT command set documents, on hc05:// ports."""
from __future__ import annotations

import dataclasses

import pytest
import serial

from mitotiani_sim.hc05 import AT_BAUD, FIRMWARE_2_0, FIRMWARE_3_0, Hc05Module, serve, unserve


def _say(module: Hc05Module, line: bytes, baud: int = AT_BAUD) -> bytes:
    return module.receive(line, baud)


def test_commands_end_with_crlf_and_answers_follow_the_datasheet():
    m = Hc05Module()
    assert _say(m, b"AT\r\n") == b"OK\r\n"
    assert _say(m, b"AT+VERSION?\r\n") == b"+VERSION:2.0-20100601\r\nOK\r\n"
    assert _say(m, b"AT+UART=38400,0,0\r") == b""           # no LF yet: nothing happens
    assert _say(m, b"\n") == b"OK\r\n" and m.uart == (38400, 0, 0)
    assert _say(m, b"AT+UART?\r\n") == b"+UART:38400,0,0\r\nOK\r\n"


@pytest.mark.parametrize("line, code", [
    (b"AT+FOO?\r\n", "0"), (b"ATX\r\n", "0"), (b"AT+NAME=\r\n", "4"),
    (b"AT+NAME=" + b"n" * 33 + b"\r\n", "3"), (b"AT+PSWD=\r\n", "F"),
    (b"AT+PSWD=" + b"1" * 17 + b"\r\n", "10"), (b"AT+ROLE=7\r\n", "11"),
    (b"AT+UART=12345,0,0\r\n", "12"), (b"AT+UART=38400,3,0\r\n", "13"),
    (b"AT+UART=38400,0,5\r\n", "14"),
])
def test_unknown_commands_and_bad_parameters_get_the_datasheet_error(line, code):
    m = Hc05Module()
    before = (m.name, m.pin, m.uart, m.role)
    assert _say(m, line) == f"ERROR:({code})\r\n".encode()
    assert (m.name, m.pin, m.uart, m.role) == before


def test_firmware_3_wants_the_pin_quoted_and_answers_with_pin():
    m = Hc05Module(FIRMWARE_3_0)
    assert _say(m, b"AT+PSWD=4827\r\n") == b"ERROR:(1D)\r\n" and m.pin == "1234"
    assert _say(m, b'AT+PSWD="4827"\r\n') == b"OK\r\n" and m.pin == "4827"
    assert _say(m, b"AT+PSWD?\r\n") == b'+PIN:"4827"\r\nOK\r\n'


def test_firmware_2_answers_name_only_while_the_button_is_held():
    m = Hc05Module(FIRMWARE_2_0, key_held=False)
    assert _say(m, b"AT+NAME?\r\n") == b""
    m.key_held = True
    assert _say(m, b"AT+NAME?\r\n") == b"+NAME:HC-05\r\nOK\r\n"


def test_a_padded_lf_firmware_profile():
    m = Hc05Module(dataclasses.replace(FIRMWARE_2_0, pad=" ", line_end=b"\n"))
    assert _say(m, b"AT+ROLE?\r\n") == b"+ROLE:0 \nOK \n"


def test_bytes_at_another_baud_arrive_garbled_both_ways():
    m = Hc05Module()
    assert _say(m, b"AT\r\n", baud=9600) == b""
    assert m.commands == []                       # no line end survived
    # The garbage stays in the module's line buffer: the next command fails, then it works.
    assert _say(m, b"AT\r\n") == b"ERROR:(0)\r\n"
    assert _say(m, b"AT\r\n") == b"OK\r\n"


def test_data_mode_answers_nothing_and_passes_bytes_to_the_radio():
    m = Hc05Module(at_mode=False, uart=(38400, 0, 0))
    assert m.baud == 38400
    assert _say(m, b"AT\r\n") == b"" and bytes(m.radio_bytes) == b"AT\r\n"
    m.power_cycle(key_held=True)
    assert m.at_mode and m.baud == AT_BAUD and _say(m, b"AT\r\n") == b"OK\r\n"


def test_an_hc05_url_reaches_a_served_module_at_the_port_baud():
    m = Hc05Module()
    url = serve(m, "sim-module-test")
    try:
        with serial.serial_for_url(url, baudrate=AT_BAUD, timeout=0) as port:
            port.write(b"AT\r\n")
            assert port.in_waiting == 4 and port.read(10) == b"OK\r\n"
            port.baudrate = 9600
            port.write(b"AT\r\n")
            assert port.read(10) == b""
    finally:
        unserve("sim-module-test")
    with pytest.raises(serial.SerialException, match="no simulated HC-05 named 'sim-module-test'"):
        serial.serial_for_url(url)
