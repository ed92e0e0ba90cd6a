"""Stack depth on the real image: the firmware paints its free RAM at start-up and reports
the untouched part as telemetry.stack_free. After a run that exercises handshake,
configuration, setpoints, telemetry and pings, both the firmware's own figure and the
painted bytes read straight out of the emulated RAM must leave a margin."""
import shutil
import subprocess

import numpy as np
import pytest

from mitotiani import protocol as P
from mitotiani.links.config_message import config_from_robot
from mitotiani_sim.world import World

from .host import Host

MARGIN = 128          # bytes: room for a deeper call path or an interrupt we did not hit
PAINT = 0xC5          # firmware/targets/avr/system.cpp
SPL, SPH, RAMEND = 0x5D, 0x5E, 0x8FF


def _symbol(elf, name: str) -> int:
    out = subprocess.run([shutil.which("avr-nm"), str(elf)], capture_output=True, text=True, check=True).stdout
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 3 and parts[2] == name:
            return int(parts[0], 16) & 0xFFFF          # data space: strip the 0x800000 offset
    raise LookupError(f"{name} not in {elf}")


@pytest.fixture(scope="module")
def exercised(request):
    from mitotiani.robot import load_robot
    robot = load_robot()
    with World([[0, 0, 0]], robot=robot, names=["stack"], backend="pil") as world:
        host = Host(world)
        host.hello()
        host.run(0.3)
        host.send(config_from_robot(robot))
        host.run(0.3)
        for k in range(20):                              # 2 per frame: the replies fit the TX ring
            host.send(P.Ping(token=k))
            if k % 2:
                host.run(1 / 30)
        host.send(b"\x07garbage\x00\x00\x01\x02\x00")
        host.run(1.0, setpoint=(15.0, -12.0))
        host.run(1.0, setpoint=(-25.0, 25.0))
        host.run(0.5)                                     # watchdog stop path
        fw = world.backends[0]
        ram = np.array([fw.peek(a) for a in range(0x100, RAMEND + 1)], dtype=np.uint8)
        sp = fw.peek(SPL) | (fw.peek(SPH) << 8)
        yield host, fw, ram, sp


def test_the_run_exercised_the_firmware(exercised):
    host, *_ = exercised
    assert host.messages(P.Identity) and host.messages(P.ConfigReply)
    assert len(host.messages(P.Pong)) == 20
    assert any(m.status & P.Status.WATCHDOG_STOP for m in host.messages(P.Telemetry))


def test_reported_stack_free_leaves_a_margin(exercised):
    host, *_ = exercised
    tel = host.messages(P.Telemetry)
    assert tel[-1].stack_free >= MARGIN
    free = [m.stack_free for m in tel]
    assert all(a >= b for a, b in zip(free, free[1:]))   # a high-water mark only goes down


def test_painted_ram_agrees_with_the_report(exercised):
    host, fw, ram, sp = exercised
    end = _symbol(fw.elf, "_end")
    assert end < sp <= RAMEND
    above = ram[end - 0x100:sp - 0x100]
    untouched = int(np.argmax(above != PAINT)) if np.any(above != PAINT) else len(above)
    assert untouched >= MARGIN
    reported = host.messages(P.Telemetry)[-1].stack_free
    # The firmware stops its walk at four painted bytes in a row, so it may count a few
    # painted bytes inside a frame as free; it must never report less than is untouched.
    assert untouched <= reported <= untouched + 8
