"""A lockstep host for the shared SIL/PIL scenarios: the real protocol over the world's
sim:// port, as the host's links would speak it, plus raw-frame helpers for the frames
the Python encoder refuses to build (out-of-range fields)."""
from __future__ import annotations

import struct

import numpy as np
import serial

from mitotiani import protocol as P
from mitotiani.links.frame_auth import TEST_KEY, FrameSigner

FRAME_S = 1 / 30
_CONFIG = struct.Struct("<ffffHHHB")   # schema order: kp ki kd kff max_speed max_accel watchdog telemetry


def raw_frame(msg_id: int, payload: bytes, seq: int = 0) -> bytes:
    """A correctly framed (version, CRC, COBS) message with an arbitrary payload."""
    body = bytes((P.PROTOCOL_VERSION << 4, msg_id, seq)) + payload
    return P.cobs_encode(body + struct.pack("<H", P.crc16(body))) + b"\0"


def raw_config(kp=0.1, ki=1.0, kd=0.0, kff=0.05, max_speed_mrad=20000, max_accel_drad=1200,
               watchdog_ms=300, telemetry_hz=20, signer: FrameSigner | None = None) -> bytes:
    """A Config frame from wire integers, so out-of-range values can be sent; signed (seq 0)
    by `signer`, else with mac 0."""
    payload = _CONFIG.pack(kp, ki, kd, kff, max_speed_mrad, max_accel_drad, watchdog_ms, telemetry_hz)
    mac = signer.mac(P.Config.MSG_ID, 0, payload) if signer else 0
    return raw_frame(P.Config.MSG_ID, payload + struct.pack("<I", mac))


class Host:
    def __init__(self, world, i: int = 0):
        self.world = world
        self.i = i
        self.port = serial.serial_for_url(world.port_url(i), timeout=0)
        self.decoder = P.StreamDecoder()
        self.received: list[tuple[float, object]] = []          # (arrival time, message)
        self.seq = 0
        self.signer: FrameSigner | None = None  # from the last identity: signs like the links
        self.t, self.speed, self.angle, self.duty = [], [], [], []

    def send(self, msg_or_bytes) -> None:
        if isinstance(msg_or_bytes, (bytes, bytearray)):
            data = msg_or_bytes
        else:
            data = P.encode(self.signer.sign(msg_or_bytes, 0) if self.signer else msg_or_bytes)
        self.port.write(bytes(data))

    def hello(self, fingerprint: int = P.FINGERPRINT) -> None:
        self.send(P.Hello(fingerprint))

    def run(self, seconds: float, setpoint=None) -> None:
        """Advance frame by frame (30 Hz, like the camera), streaming `setpoint` if given."""
        for _ in range(int(round(seconds / FRAME_S))):
            if setpoint is not None:
                self.seq = (self.seq + 1) & 0xFF
                sp = P.Setpoint(*setpoint)
                self.port.write(P.encode(self.signer.sign(sp, self.seq) if self.signer else sp, seq=self.seq))
            self.world.advance(FRAME_S)
            now = self.world.now()
            self.t.append(now)
            self.speed.append(self.world.wheel_speeds()[self.i].copy())
            self.angle.append(self.world.wheel_angles()[self.i].copy())
            self.duty.append(self.world.duties()[self.i].copy())
            for frame in self.decoder.feed(self.port.read(65536)):
                self.received.append((now, frame.msg))
                if isinstance(frame.msg, P.Identity) and frame.msg.accepted:
                    self.signer = FrameSigner(TEST_KEY, P.FINGERPRINT, frame.msg.robot_id, frame.msg.session)

    def messages(self, kind, after: float = -1.0, before: float = float("inf")) -> list:
        return [m for when, m in self.received if isinstance(m, kind) and after < when < before]

    def arrivals(self, kind) -> np.ndarray:
        return np.array([when for when, m in self.received if isinstance(m, kind)])

    def between(self, series: list, t0: float, t1: float) -> np.ndarray:
        t = np.array(self.t)
        return np.array(series)[(t >= t0) & (t <= t1)]
