"""What `mitotiani radio setup` refuses before talking to a module: a bad name, a weak or
malformed PIN, a baud the HC-05 cannot set or the robot's firmware does not talk at."""
from __future__ import annotations

from mitotiani.robot import RobotDescription

# The data-mode rates of the module's AT+UART (its datasheet prints 230400 as "23400").
HC05_BAUDS = (4800, 9600, 19200, 38400, 57600, 115200, 230400, 460800, 921600, 1382400)
MAX_NAME_BYTES = 32          # longer: ERROR:(3)
MAX_PIN_DIGITS = 16          # longer: ERROR:(10)
F_CPU_HZ = 16_000_000        # the reference robot's ATmega328P
# At 16 MHz 38400 is 0.16 % off, 57600 0.8 % and 115200 2.1 % (both with U2X): they work,
# with less margin for the module's own clock and the wiring.
UART_WARN_PERCENT = 0.5
UART_REFUSE_PERCENT = 3.0    # 8N1 tolerates about 4.5 % for both ends together


class RadioSettingError(ValueError):
    """A requested module setting is refused; the message says what to give instead."""


def check_name(name: str) -> str:
    if not name or name != name.strip():
        raise RadioSettingError(f"module name {name!r} is empty or has leading/trailing spaces: "
                                "give e.g. --name r1")
    if not name.isascii() or not name.isprintable() or "," in name:
        raise RadioSettingError(f"module name {name!r} must be printable ASCII without commas")
    if len(name) > MAX_NAME_BYTES:
        raise RadioSettingError(f"module name {name!r} has {len(name)} characters; the HC-05 "
                                f"takes at most {MAX_NAME_BYTES}")
    return name


def pin_weakness(pin: str) -> str | None:
    """Why ``pin`` is easy to guess, or None. ``pin`` is all digits."""
    if len(pin) < 4:
        return "it has fewer than 4 digits"
    if len(set(pin)) == 1:
        return "it repeats one digit"
    steps = {(int(b) - int(a)) % 10 for a, b in zip(pin, pin[1:])}
    if steps in ({1}, {9}):
        return "its digits are sequential"
    return None


def check_pin(pin: str, allow_weak: bool) -> str:
    if not pin.isascii() or not pin.isdigit():
        raise RadioSettingError(f"PIN {pin!r} must be digits only (phones and BlueZ agents "
                                "offer a numeric keypad): give e.g. --pin 4827")
    if len(pin) > MAX_PIN_DIGITS:
        raise RadioSettingError(f"PIN has {len(pin)} digits; the HC-05 takes at most {MAX_PIN_DIGITS}")
    why = pin_weakness(pin)
    if why and not allow_weak:
        raise RadioSettingError(f"PIN {pin} is weak: {why} (1234 is the factory default, anyone "
                                "nearby can pair with it): pick another, or pass --allow-weak-pin")
    return pin


def uart_error_percent(baud: int, f_cpu_hz: int = F_CPU_HZ) -> float:
    """How far the ATmega328P's UART is from ``baud``, with the U2X choice the firmware
    makes (firmware/targets/avr/uart.h: the divisor with the smaller error)."""
    def actual(div: int) -> float:
        ubrr = max(0, (f_cpu_hz + div * baud // 2) // (div * baud) - 1)
        return f_cpu_hz / (div * (ubrr + 1))
    best = min((actual(16), actual(8)), key=lambda a: abs(a - baud))
    return 100.0 * abs(best - baud) / baud


def check_baud(baud: int, robot: RobotDescription) -> list[str]:
    """Refuse a baud the module or the robot's firmware cannot use; return warnings."""
    if baud not in HC05_BAUDS:
        raise RadioSettingError(f"the HC-05 cannot run its data mode at {baud} baud; it supports "
                                f"{', '.join(map(str, HC05_BAUDS))}")
    if baud != robot.link.baud:
        raise RadioSettingError(
            f"the firmware for robot description {robot.name!r} talks at link.baud = "
            f"{robot.link.baud}, not {baud}: give --baud {robot.link.baud}, or flash firmware built "
            f"for {baud} (mitotiani flash --baud {baud}) and give --robot a description whose "
            f"link.baud is {baud}")
    error = uart_error_percent(baud)
    if error > UART_REFUSE_PERCENT:
        raise RadioSettingError(f"the robot's 16 MHz UART is {error:.1f} % off {baud} baud, too far "
                                f"for reliable bytes: use 38400 (0.16 %)")
    if error > UART_WARN_PERCENT:
        return [f"{baud} baud is {error:.1f} % off on the robot's 16 MHz UART: expect corrupted "
                "frames on a marginal link; 38400 is 0.16 % off"]
    return []
