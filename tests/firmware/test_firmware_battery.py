"""Battery voltage in telemetry: the SIL has no battery and reports 0 ("not measured"),
and the robot image reads it on the ADC channel that board.h and the README's wiring
table give."""
from __future__ import annotations

import re

import numpy as np

from mitotiani import protocol as P
from mitotiani.firmware import firmware_dir
from mitotiani_sim.backends.sil import SilBackend
from mitotiani_sim.plant.encoder import EDGE_DTYPE


def test_sil_reports_battery_not_measured():
    b = SilBackend(robot_id=1)
    try:
        none = np.zeros(0, EDGE_DTYPE)
        b.advance(5_000, none)
        b.uart_write(P.encode(P.Hello(P.FINGERPRINT)))
        b.advance(300_000, none)
        telemetry = [f.msg for f in P.StreamDecoder().feed(b.uart_read()) if isinstance(f.msg, P.Telemetry)]
    finally:
        b.close()
    assert len(telemetry) >= 4
    assert {t.battery_mv for t in telemetry} == {0}


def test_wiring_table_gives_the_divider_board_h_uses():
    board = (firmware_dir() / "targets" / "avr" / "board.h").read_text()
    readme = (firmware_dir() / "README.md").read_text()
    adc = re.search(r"#define MT_BATTERY_ADC\s+(\d+)", board).group(1)
    top = int(re.search(r"#define MT_BATTERY_R_TOP_OHM\s+(\d+)", board).group(1))
    bottom = int(re.search(r"#define MT_BATTERY_R_BOTTOM_OHM\s+(\d+)", board).group(1))
    row = next(line for line in readme.splitlines() if line.startswith("| Battery"))
    assert f"A{adc}" in row and f"ADC{adc}" in row
    assert f"{top / 1000:g}k" in row.replace(" ", "") and f"{bottom / 1000:g}k" in row.replace(" ", "")
