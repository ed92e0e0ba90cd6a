"""The `pil` backend: the AVR image that would be flashed, emulated by simavr through the
harness library (harness.c), behind the same FirmwareBackend interface as `sil`.

The world drives it exactly like the SIL library: encoder edges in, signed duties and
UART bytes out. The harness paces received bytes at the firmware's own baud setting,
counts control ticks with a probe on the image's tick functions (symbols.py) and puts a
battery voltage on the ADC pin of the board's divider (set_battery_mv)."""
from __future__ import annotations

import ctypes
import math
import numbers
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mitotiani.robot import RobotDescription, load_robot
from mitotiani_sim.backends.ctypes_backend import (COMMON_SIGNATURES, AbiMismatch, CtypesBackend, key_bytes,
                                                   load_library)

from .build import BatteryDivider, build_harness, read_battery_divider
from .symbols import TickProbe, tick_probe

ABI_VERSION = 1
F_CPU_HZ = 16_000_000
_CORE_STATES = {0: "limbo", 1: "stopped", 2: "running", 3: "sleeping", 4: "step", 5: "step done",
                6: "done", 7: "crashed"}


# ATmega328P interrupt vectors in table order (datasheet, "Reset and Interrupt Vectors").
VECTORS = ("RESET", "INT0", "INT1", "PCINT0", "PCINT1", "PCINT2", "WDT", "TIMER2_COMPA",
           "TIMER2_COMPB", "TIMER2_OVF", "TIMER1_CAPT", "TIMER1_COMPA", "TIMER1_COMPB",
           "TIMER1_OVF", "TIMER0_COMPA", "TIMER0_COMPB", "TIMER0_OVF", "SPI_STC", "USART_RX",
           "USART_UDRE", "USART_TX", "ADC", "EE_READY", "ANALOG_COMP", "TWI", "SPM_READY")


class _IsrStats(ctypes.Structure):
    _fields_ = [("count", ctypes.c_uint32), ("cycles", ctypes.c_uint64)]


class _TickStats(ctypes.Structure):
    _fields_ = [("ticks", ctypes.c_uint32), ("last_cycles", ctypes.c_uint32),
                ("max_cycles", ctypes.c_uint32), ("sum_cycles", ctypes.c_uint64)]


@dataclass(frozen=True)
class TickCycles:
    """Control-tick cost measured in the emulator (interrupts taken inside included)."""

    ticks: int
    mean_cycles: float
    max_cycles: int
    last_cycles: int

    def cpu_load(self, rate_hz: float) -> float:
        """Fraction of the 16 MHz core the tick takes at `rate_hz` (mean cost)."""
        return self.mean_cycles * rate_hz / F_CPU_HZ


@dataclass(frozen=True)
class InterruptCycles:
    """Interrupt service time since the MCU was created, per vector name."""

    count: dict[str, int]
    cycles: dict[str, int]
    cycles_inside_ticks: int    # part of the above that interrupted a control tick

    @property
    def total_cycles(self) -> int:
        return sum(self.cycles.values())


class EmulatorStopped(RuntimeError):
    """The emulated core stopped (crash, or sleep with interrupts off)."""


SIGNATURES = {
    **COMMON_SIGNATURES,
    "create": (ctypes.c_void_p, [ctypes.c_char_p, ctypes.c_uint8]),
    "create_with_key": (ctypes.c_void_p, [ctypes.c_char_p, ctypes.c_uint8, ctypes.c_char_p]),
    "load_eeprom_hex": (ctypes.c_int, [ctypes.c_void_p, ctypes.c_char_p]),
    "set_tick_probe": (None, [ctypes.c_void_p, ctypes.c_uint32, ctypes.c_uint32, ctypes.c_int]),
    "tick_stats_get": (None, [ctypes.c_void_p, ctypes.POINTER(_TickStats)]),
    "isr_stats_get": (ctypes.c_uint64, [ctypes.c_void_p, ctypes.POINTER(_IsrStats), ctypes.c_uint32]),
    "core_state": (ctypes.c_int, [ctypes.c_void_p, ctypes.POINTER(ctypes.c_uint32),
                                  ctypes.POINTER(ctypes.c_uint64)]),
    "peek": (ctypes.c_uint8, [ctypes.c_void_p, ctypes.c_uint16]),
    "tx_dropped": (ctypes.c_uint32, [ctypes.c_void_p]),
    "set_battery_mv": (None, [ctypes.c_void_p, ctypes.c_uint32]),
}
_U32_MAX = 0xFFFF_FFFF


def _load(path: Path) -> ctypes.CDLL:
    try:
        return load_library(path, "mt_pil_", SIGNATURES, ABI_VERSION)
    except AbiMismatch as exc:
        raise RuntimeError(f"PIL harness {path} has ABI version {exc.args[0]}, expected {ABI_VERSION}; "
                           "delete build/pil/ to rebuild it") from None


def default_elf(baud: int | None = None) -> Path:
    """The project's AVR image, built (or taken from its cache) by the firmware build. The
    flash/RAM budget is the firmware's own test; the emulator runs the image regardless."""
    from mitotiani.firmware.build import build_avr
    return Path(build_avr(baud=baud, check_budget=False).elf)


class PilBackend(CtypesBackend):
    """One robot: an emulated ATmega328P at 16 MHz running the AVR image `elf`."""

    prefix = "mt_pil_"

    def __init__(self, robot_id: int = 0, elf: str | os.PathLike | None = None,
                 baud: int | None = None, harness: str | os.PathLike | None = None,
                 robot: RobotDescription | None = None, key: bytes | None = None,
                 eeprom: str | os.PathLike | None = None):
        """With no `elf` the project's image is built for `baud`, else for the baud of the
        robot description `robot` (the world passes its own), else the firmware's default.
        The battery starts at the description's nominal `motor.battery_v` (the reference
        robot's without one). `key`: the MAC key in EEPROM bytes 16..31 (None: the image's,
        the test key). `eeprom`: an Intel HEX of EEPROM bytes written over that before the
        MCU starts, as `mitotiani flash` writes them (its robot id byte, if any, wins)."""
        if not 0 <= int(robot_id) <= 254:
            # EEPROM byte 0 holds the id and 0xFF means "erased" to the firmware.
            raise ValueError(f"robot id must be 0..254 for the AVR image (EEPROM 0xFF means erased), got {robot_id!r}")
        if elf is None and baud is None and robot is not None:
            baud = robot.link.baud
        self.elf = Path(elf) if elf is not None else default_elf(baud)
        if not self.elf.is_file():
            raise FileNotFoundError(f"AVR image {self.elf} does not exist; build it with "
                                    "mitotiani.firmware.build.build_avr()")
        self._lib = _load(Path(harness) if harness is not None else build_harness())
        self.robot_id = int(robot_id)
        handle = self._lib.mt_pil_create(str(self.elf).encode(), self.robot_id) if key is None else \
            self._lib.mt_pil_create_with_key(str(self.elf).encode(), self.robot_id, key_bytes(key))
        if not handle:
            raise RuntimeError(f"simavr could not load {self.elf} as an ATmega328P image "
                               "(is it an AVR ELF built with -mmcu=atmega328p?)")
        self._bind(handle)
        if eeprom is not None and self._lib.mt_pil_load_eeprom_hex(handle, str(eeprom).encode()) < 0:
            raise ValueError(f"simavr could not read {eeprom} as an Intel HEX of EEPROM bytes (0..1023)")
        self.probe: TickProbe | None = tick_probe(str(self.elf))
        self._set_probe()
        # The divider the harness was built with: board.h, the firmware's own source.
        self.battery_divider: BatteryDivider = read_battery_divider()
        self.set_battery_mv(round((robot or load_robot()).motor.battery_v * 1000))

    def _set_probe(self) -> None:
        if self.probe is not None:
            self._lib.mt_pil_set_tick_probe(self._h, self.probe.start, self.probe.end, int(self.probe.skip_first))

    # ---- FirmwareBackend (the rest is CtypesBackend's) ---------------------------------
    def advance(self, t_us: int, edges: np.ndarray) -> int:
        ticks = self._advance_raw(t_us, edges)
        state, pc, _ = self.core_state()
        if state in (6, 7):
            raise EmulatorStopped(f"the emulated AVR stopped ({_CORE_STATES[state]}) at pc 0x{pc:04x} "
                                  f"running {self.elf}; disassemble with avr-objdump -d to see where")
        return ticks

    def reset(self) -> None:
        super().reset()
        self._set_probe()

    # ---- what only an emulator has: an ADC ----------------------------------------------
    def set_battery_mv(self, mv: float) -> None:
        """The battery pack's voltage in mV, before the board's divider (board.h). The MCU
        samples it at the next conversion it starts: the firmware reads one conversion per
        telemetry frame and reports the previous one, so the change shows from the second
        frame on. Above the divider's full scale the reading saturates at the ADC's top
        code. Kept across resets. The SIL backend has no ADC (its telemetry says 0, "not
        measured") and no such method. Call it between advances (or holding the world's
        lock), as for every other call on a backend."""
        if isinstance(mv, bool) or not isinstance(mv, numbers.Real) or not math.isfinite(mv) \
                or not 0 <= mv <= _U32_MAX:
            raise ValueError(f"battery voltage must be a finite number of millivolts in 0..{_U32_MAX}, "
                             f"got {mv!r} (e.g. 7400 for a 2S pack at 7.4 V)")
        self._battery_mv = int(round(mv))
        self._lib.mt_pil_set_battery_mv(self._h, self._battery_mv)

    @property
    def battery_mv(self) -> int:
        """The battery voltage (mV) the emulated board is given now."""
        return self._battery_mv

    # ---- what only an emulator can tell ----------------------------------------------
    def tick_cycles(self) -> TickCycles:
        """Cycles per control tick so far (zeros when the image has no tick symbols)."""
        s = _TickStats()
        self._lib.mt_pil_tick_stats_get(self._h, ctypes.byref(s))
        mean = s.sum_cycles / s.ticks if s.ticks else 0.0
        return TickCycles(int(s.ticks), mean, int(s.max_cycles), int(s.last_cycles))

    def interrupt_cycles(self) -> InterruptCycles:
        """Per-vector interrupt entries and cycles (vector to RETI) since creation."""
        arr = (_IsrStats * len(VECTORS))()
        inside = self._lib.mt_pil_isr_stats_get(self._h, arr, len(VECTORS))
        used = [(name, s) for name, s in zip(VECTORS, arr) if s.count]
        return InterruptCycles({n: int(s.count) for n, s in used}, {n: int(s.cycles) for n, s in used}, int(inside))

    def core_state(self) -> tuple[int, int, int]:
        """(simavr state, program counter in bytes, cycles since reset)."""
        pc, cyc = ctypes.c_uint32(), ctypes.c_uint64()
        state = self._lib.mt_pil_core_state(self._h, ctypes.byref(pc), ctypes.byref(cyc))
        return int(state), int(pc.value), int(cyc.value)

    def peek(self, address: int) -> int:
        """One byte of the MCU's data space (registers, I/O or RAM)."""
        return int(self._lib.mt_pil_peek(self._h, address))

    @property
    def tx_dropped(self) -> int:
        """Bytes the firmware sent that did not fit the harness's 4 KiB transmit buffer."""
        return int(self._lib.mt_pil_tx_dropped(self._h))
