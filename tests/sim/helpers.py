"""A minimal lockstep host for world tests: the real protocol over the sim:// port."""
from __future__ import annotations

import numpy as np
import serial

from mitotiani import protocol as P
from mitotiani.links.frame_auth import TEST_KEY, FrameSigner

FRAME_S = 1 / 30


class SetpointSigner:
    """Signs setpoints as the host's links do, for the session of the last identity it
    read (the simulated robots have the test key); before one, setpoints go unsigned and
    the robot refuses them."""

    def __init__(self):
        self.decoder = P.StreamDecoder()
        self.signer: FrameSigner | None = None

    def read(self, data: bytes) -> list:
        frames = self.decoder.feed(data)
        self.see(f.msg for f in frames)
        return frames

    def see(self, msgs) -> None:
        for m in msgs:
            if isinstance(m, P.Identity) and m.accepted:
                self.signer = FrameSigner(TEST_KEY, P.FINGERPRINT, m.robot_id, m.session)

    def setpoint(self, left: float, right: float, seq: int = 0) -> bytes:
        msg = P.Setpoint(left, right)
        return P.encode(self.signer.sign(msg, seq) if self.signer else msg, seq)


class LockstepHost:
    def __init__(self, world, i: int = 0):
        self.world = world
        self.port = serial.serial_for_url(world.port_url(i), timeout=0)
        self.decoder = P.StreamDecoder()
        self.telemetry: list[tuple[float, P.Telemetry]] = []   # (arrival time, message)
        self.identity: P.Identity | None = None
        self.seq = 0
        self.signing = SetpointSigner()
        self.trace_t, self.trace_speed, self.trace_angle, self.trace_duty = [], [], [], []

    def hello(self):
        self.port.write(P.encode(P.Hello(P.FINGERPRINT)))

    def run(self, seconds: float, setpoint=None, index: int = 0):
        """Advance frame by frame, streaming `setpoint` (left, right) or nothing."""
        for _ in range(int(round(seconds / FRAME_S))):
            if setpoint is not None:
                self.seq = (self.seq + 1) & 0xFF
                self.port.write(self.signing.setpoint(*setpoint, seq=self.seq))
            self.world.advance(FRAME_S)
            self.trace_t.append(self.world.now())
            self.trace_speed.append(self.world.wheel_speeds()[index].copy())
            self.trace_angle.append(self.world.wheel_angles()[index].copy())
            self.trace_duty.append(self.world.duties()[index].copy())
            for frame in self.decoder.feed(self.port.read(4096)):
                if isinstance(frame.msg, P.Telemetry):
                    self.telemetry.append((self.world.now(), frame.msg))
                elif isinstance(frame.msg, P.Identity):
                    self.identity = frame.msg
                    self.signing.see([frame.msg])

    def speeds_between(self, t0: float, t1: float) -> np.ndarray:
        t = np.array(self.trace_t)
        return np.array(self.trace_speed)[(t >= t0) & (t <= t1)]

    def duties_between(self, t0: float, t1: float) -> np.ndarray:
        t = np.array(self.trace_t)
        return np.array(self.trace_duty)[(t >= t0) & (t <= t1)]
