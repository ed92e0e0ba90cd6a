"""What every simulated port answers alike: no modem lines to drive, all of them ready, and
nothing waiting to go out (writes are handed over at once)."""
from __future__ import annotations

from serial.serialutil import SerialBase


class VirtualPort(SerialBase):
    @property
    def out_waiting(self) -> int:
        return 0

    def _update_break_state(self):
        pass

    def _update_rts_state(self):
        pass

    def _update_dtr_state(self):
        pass

    @property
    def cts(self):
        return True

    @property
    def dsr(self):
        return True

    @property
    def ri(self):
        return False

    @property
    def cd(self):
        return True
