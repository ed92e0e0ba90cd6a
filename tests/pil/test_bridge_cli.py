"""`python -m mitotiani_sim.bridge --backend {sil,pil}` serves robots of that backend to a
host in another process. Only the emulated AVR measures its stack, so telemetry's
stack_free tells the two apart from outside."""
from __future__ import annotations

import subprocess
import sys
import time

import pytest
import serial

from mitotiani import protocol as P

from .test_serial_device import handshake


@pytest.mark.parametrize("backend", ["sil", "pil"])
def test_the_bridge_command_serves_the_chosen_backend(backend):
    proc = subprocess.Popen([sys.executable, "-m", "mitotiani_sim.bridge", "--robots", "1", "--port", "0",
                             "--backend", backend], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = proc.stdout.readline()
        assert line.startswith("robot0: socket://"), (line, proc.stderr.read() if proc.poll() is not None else "")
        with serial.serial_for_url(line.split(": ", 1)[1].strip(), timeout=0.05) as port:
            dec = P.StreamDecoder()
            ident = handshake(port, dec, timeout_s=10.0)
            assert ident.robot_id == 0 and ident.accepted == 1
            telemetry = []
            deadline = time.monotonic() + 5.0
            while not telemetry and time.monotonic() < deadline:
                telemetry = [f.msg for f in dec.feed(port.read(4096)) if isinstance(f.msg, P.Telemetry)]
        assert telemetry, "no telemetry after the handshake"
        if backend == "pil":
            assert all(t.stack_free >= 128 for t in telemetry)
        else:
            assert all(t.stack_free == 0 for t in telemetry)
    finally:
        proc.terminate()
        proc.wait(timeout=10)
        proc.stdout.close()
        proc.stderr.close()


def test_the_bridge_command_refuses_an_unknown_backend():
    proc = subprocess.run([sys.executable, "-m", "mitotiani_sim.bridge", "--backend", "hil"],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert "--backend" in proc.stderr and "pil" in proc.stderr and "sil" in proc.stderr
