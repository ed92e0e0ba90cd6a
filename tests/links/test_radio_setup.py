"""`mitotiani radio setup` against the simulated HC-05, through the same port code as a real one."""
from __future__ import annotations

import dataclasses
import itertools
import re
from importlib import resources

import pytest
import serial

from mitotiani.cli.main import main
from mitotiani.links.hc05 import (AtCommandError, AtNoAnswer, AtSession, RadioSetup,
                                  ReadBackMismatch, configure)
from mitotiani.links.hc05_checks import uart_error_percent
from mitotiani_sim.hc05 import AT_BAUD, FIRMWARE_2_0, FIRMWARE_3_0, Hc05Module, serve, unserve

_names = (f"radio-test-{i}" for i in itertools.count())


@pytest.fixture
def module():
    """Serve modules on fresh hc05:// URLs; yields a function (module) -> url."""
    served = []

    def make(m: Hc05Module) -> str:
        name = next(_names)
        served.append(name)
        return serve(m, name)

    yield make
    for name in served:
        unserve(name)


def _setup(url: str, *extra: str, pin: str = "4827") -> int:
    return main(["radio", "setup", "--port", url, "--name", "r1", "--pin", pin,
                 "--timeout", "0.2", *extra])


@pytest.mark.parametrize("firmware", [FIRMWARE_2_0, FIRMWARE_3_0],
                         ids=lambda f: f.version)
def test_setup_writes_every_setting_and_reads_it_back(module, firmware, capsys):
    m = Hc05Module(firmware)
    url = module(m)
    assert _setup(url, "--baud", "38400") == 0
    out = capsys.readouterr().out
    assert (m.name, m.pin, m.uart, m.role) == ("r1", "4827", (38400, 0, 0), 0)
    assert f"firmware {firmware.version}" in out and "read back and verified" in out
    pin_line = 'AT+PSWD="4827"' if firmware.pin_quoted else "AT+PSWD=4827"
    assert pin_line in m.commands
    assert {"AT+NAME?", "AT+PSWD?", "AT+UART?", "AT+ROLE?", "AT+VERSION?"} <= set(m.commands)


@pytest.mark.parametrize("firmware", [
    dataclasses.replace(FIRMWARE_2_0, pad=" ", line_end=b"\n"),
    dataclasses.replace(FIRMWARE_2_0, line_end=b"\n\r"),
    dataclasses.replace(FIRMWARE_3_0, pin_query="PIN"),          # AT+PSWD? unknown
    dataclasses.replace(FIRMWARE_3_0, version="2.0-20100601"),   # says 2.0 but wants quotes
], ids=["padded-lf", "lfcr", "pin-query", "misleading-version"])
def test_setup_copes_with_firmware_differences(module, firmware, capsys):
    m = Hc05Module(firmware)
    assert _setup(module(m)) == 0, capsys.readouterr().err
    assert (m.name, m.pin, m.uart) == ("r1", "4827", (38400, 0, 0))


@pytest.mark.parametrize("pin", ["1234", "0000", "7777", "4321", "7890", "123", "56789"])
def test_a_weak_pin_is_refused_before_anything_is_sent(module, pin, capsys):
    m = Hc05Module()
    assert _setup(module(m), pin=pin) == 2
    err = capsys.readouterr().err
    assert f"PIN {pin} is weak" in err and "--allow-weak-pin" in err
    assert m.commands == [] and m.pin == "1234"


def test_garbage_left_in_the_module_fails_the_first_at_which_is_retried(module):
    m = Hc05Module()
    m.receive(b"noise from a wrong baud", 9600)
    assert _setup(module(m)) == 0
    assert m.commands[1] == "AT" and m.commands[0].endswith("AT") and m.name == "r1"


def test_allow_weak_pin_lets_the_default_pin_through(module):
    m = Hc05Module(pin="0000")
    assert _setup(module(m), "--allow-weak-pin", pin="1234") == 0
    assert m.pin == "1234"


@pytest.mark.parametrize("pin, what", [("12a4", "digits only"), ("1" * 17, "at most 16")])
def test_a_malformed_pin_is_refused_even_when_weak_ones_are_allowed(module, pin, what, capsys):
    assert _setup(module(Hc05Module()), "--allow-weak-pin", pin=pin) == 2
    assert what in capsys.readouterr().err


def test_a_module_in_data_mode_gives_the_at_mode_advice(module, capsys):
    m = Hc05Module(at_mode=False)
    url = module(m)
    assert _setup(url) == 1
    err = capsys.readouterr().err
    assert f"{url} gave no answer to AT" in err
    assert "not in AT mode" in err and "hold its button" in err and "KEY" in err
    assert "baud" in err
    assert m.uart == (9600, 0, 0)


def test_a_port_at_the_wrong_baud_is_named_with_its_baud(module):
    url = module(Hc05Module())
    with serial.serial_for_url(url, baudrate=9600, timeout=0.01) as port:
        with pytest.raises(AtNoAnswer, match=r"within 0.1 s at 9600 baud.*wrong.*38400"):
            configure(AtSession(port, url, timeout_s=0.1), RadioSetup("r1", "4827", 38400))


@pytest.mark.parametrize("line, code, meaning", [
    ("AT+UART=12345,0,0", "12", "invalid baud rate"),
    ("AT+ROLE=7", "11", "invalid module role"),
    ("AT+BOGUS?", "0", "unknown command"),
])
def test_an_error_answer_is_reported_with_its_meaning(module, line, code, meaning):
    url = module(Hc05Module())
    with serial.serial_for_url(url, baudrate=AT_BAUD, timeout=0.01) as port:
        with pytest.raises(AtCommandError, match=re.escape(f"ERROR:({code}) to {line}: ") + f".*{meaning}") as exc:
            AtSession(port, url, timeout_s=0.2).command(line)
    assert exc.value.code == int(code, 16)


class _ModuleThatFailsToStoreThePin(Hc05Module):
    def _set_pswd(self, param):
        return ["ERROR:(2)"]


def test_an_error_during_setup_is_shown_with_its_meaning(module, capsys):
    assert _setup(module(_ModuleThatFailsToStoreThePin())) == 1
    err = capsys.readouterr().err
    assert "ERROR:(2) to AT+PSWD=4827: PSKEY write error" in err   # not retried in the other form


class _ModuleThatKeepsItsName(Hc05Module):
    def _set_name(self, name):
        return ["OK"]


def test_a_setting_that_reads_back_different_is_named(module, capsys):
    url = module(_ModuleThatKeepsItsName())
    with serial.serial_for_url(url, baudrate=AT_BAUD, timeout=0.01) as port:
        with pytest.raises(ReadBackMismatch, match="name reads back 'HC-05', expected 'r1'") as exc:
            configure(AtSession(port, url, timeout_s=0.2), RadioSetup("r1", "4827", 38400))
    assert exc.value.settings == ["name"]
    assert _setup(url) == 1 and "did not keep" in capsys.readouterr().err


def test_a_pin_stored_with_its_quotes_is_caught_by_the_read_back(module, capsys):
    # Claims 3.0 (so the PIN goes quoted) but keeps the quotes as part of the PIN, as 2.0 would.
    m = Hc05Module(dataclasses.replace(FIRMWARE_2_0, version="3.0-20170601"))
    assert _setup(module(m)) == 1
    assert m.pin == '"4827"'
    assert """PIN reads back '"4827"', expected '4827'""" in capsys.readouterr().err


def test_name_query_silence_on_2_0_says_to_hold_the_button(module, capsys):
    assert _setup(module(Hc05Module(key_held=False))) == 1
    assert "AT+NAME? only while the button is held" in capsys.readouterr().err


def test_dry_run_prints_the_lines_and_opens_nothing(capsys):
    assert _setup("hc05://nobody-is-served", "--dry-run") == 0
    out = capsys.readouterr().out
    for line in ("AT", "AT+NAME=r1", "AT+PSWD=4827", 'AT+PSWD="4827"', "AT+UART=38400,0,0",
                 "AT+ROLE=0", "AT+PSWD?", "AT+PIN?", "AT+VERSION?"):
        assert line in out


@pytest.mark.parametrize("baud, message", [
    ("12345", "cannot run its data mode at 12345 baud"),
    ("9600", "talks at link.baud = 38400, not 9600"),
])
def test_a_baud_the_module_or_firmware_cannot_use_is_refused(module, baud, message, capsys):
    m = Hc05Module()
    assert _setup(module(m), "--baud", baud) == 2
    assert message in capsys.readouterr().err and m.commands == []


def _robot_at(tmp_path, baud: int) -> str:
    path = tmp_path / f"robot_{baud}.toml"
    reference = (resources.files("mitotiani.data") / "mitotiani_v1.toml").read_text()
    path.write_text(reference.replace("baud = 38400", f"baud = {baud}"))
    return str(path)


@pytest.mark.parametrize("baud, error", [(57600, "0.8 %"), (115200, "2.1 %")])
def test_57600_and_115200_are_set_with_a_warning_about_the_uart_error(module, tmp_path, capsys,
                                                                      baud, error):
    m = Hc05Module()
    assert _setup(module(m), "--robot", _robot_at(tmp_path, baud), "--baud", str(baud)) == 0
    assert m.uart == (baud, 0, 0)
    assert f"warning: {baud} baud is {error} off" in capsys.readouterr().err


def test_38400_is_set_without_a_warning(module, capsys):
    assert _setup(module(Hc05Module()), "--baud", "38400") == 0
    assert "warning" not in capsys.readouterr().err


def test_a_baud_the_16_mhz_uart_cannot_make_is_refused(module, tmp_path, capsys):
    assert _setup(module(Hc05Module()), "--robot", _robot_at(tmp_path, 230400)) == 2
    assert "3.5 % off 230400 baud" in capsys.readouterr().err


def test_uart_error_matches_the_atmega328p_datasheet_at_16_mhz():
    assert uart_error_percent(38400) == pytest.approx(0.16, abs=0.01)
    assert uart_error_percent(57600) == pytest.approx(0.79, abs=0.01)    # U2X
    assert uart_error_percent(115200) == pytest.approx(2.12, abs=0.01)   # U2X


def test_a_port_that_does_not_open_names_the_adapter(capsys):
    assert _setup("/dev/ttyUSB-radio-test-none") == 2
    err = capsys.readouterr().err
    assert "cannot open /dev/ttyUSB-radio-test-none" in err and "USB-serial adapter" in err


def test_radio_without_an_action_prints_its_usage(capsys):
    assert main(["radio"]) == 2
    assert "setup" in capsys.readouterr().out


def test_a_port_that_goes_away_is_an_error_not_a_traceback(module):
    url = module(Hc05Module())
    port = serial.serial_for_url(url, baudrate=AT_BAUD, timeout=0.01)
    port.close()
    with pytest.raises(AtNoAnswer, match="cannot send AT: .*unplugged"):
        AtSession(port, url, timeout_s=0.1).command("AT")
