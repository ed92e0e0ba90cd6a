"""Scripted robots that speak the generated protocol, for the link tests.

`ScriptedRobot` is the robot's logic alone (bytes in, bytes out): it answers hello with
identity, config with config_reply, ping with pong, and sends a telemetry frame after every
setpoint (echoing a setpoint seq, optionally a few setpoints late). It can go mute, reset
its uptime, or skip its own frame sequence numbers.

Two transports carry it: `FakeRobotPeer` serves it on socket://127.0.0.1:<port> from a
thread (it can drop the connection and come back on the same port), and `MemoryRobotPort`
is an in-process pyserial-like port for deterministic lockstep tests (it can vanish).
"""
from __future__ import annotations

import dataclasses
import socket
import threading
import time

import serial

from mitotiani import protocol
from mitotiani.links.errors import PortOpenError


def telemetry(uptime_ms: int, last_seq: int, status: int, **over) -> protocol.Telemetry:
    values = dict(uptime_ms=uptime_ms, enc_left=0, enc_right=0, speed_left=0.0, speed_right=0.0,
                  duty_left=0.0, duty_right=0.0, status=status, last_setpoint_seq=last_seq,
                  rx_bad_cobs=0, rx_bad_length=0, rx_bad_crc=0, rx_unknown_id=0, rx_bad_version=0,
                  rx_bad_mac=0, rx_replayed=0,
                  loop_overruns=0, battery_mv=7400, stack_free=512)
    values.update(over)
    return protocol.Telemetry(**values)


@dataclasses.dataclass
class Script:
    fingerprint: int = protocol.FINGERPRINT
    protocol_version: int = protocol.PROTOCOL_VERSION  # what identity claims (frames keep the real one)
    robot_id: int = 3
    accepted: int = 1
    answer_hello: bool = True
    answer_config: bool = True
    echo_lag: int = 0                    # echo the seq of the setpoint received this many setpoints ago
    telemetry_per_setpoint: bool = True
    telemetry_hz: float = 0.0            # socket peer only: also send telemetry periodically (wall time)
    config_reject_field: str | None = None
    config_reject_result: str = "out_of_range"
    skip_tx_seq_every: int = 0           # every k-th outgoing frame skips one seq number
    mute: bool = False                   # receive everything, answer nothing


class ScriptedRobot:
    def __init__(self, script: Script | None = None):
        self.script = script or Script()
        self.decoder = protocol.StreamDecoder()
        self.setpoints: list[tuple[int, float, float]] = []
        self.hellos = 0
        self.stops = 0
        self.configs: list = []
        self.handshake_done = False
        self._uptime_ms = 1000
        self._tx_seq = 0
        self._tx_count = 0

    @property
    def frames_sent(self) -> int:
        return self._tx_count

    def reset_uptime(self) -> None:
        """A power cycle: uptime restarts and the handshake is forgotten."""
        self._uptime_ms = 0
        self.handshake_done = False

    def receive(self, data: bytes) -> bytes:
        """Bytes from the host in, the robot's answers out."""
        out = []
        for frame in self.decoder.feed(data):
            out.append(self._on_frame(frame.seq, frame.msg))
        return b"".join(out)

    def frame(self, msg) -> bytes:
        if self.script.mute:
            return b""
        self._tx_count += 1
        if self.script.skip_tx_seq_every and self._tx_count % self.script.skip_tx_seq_every == 0:
            self._tx_seq = (self._tx_seq + 1) % 256  # this seq number is "lost"
        data = protocol.encode(msg, seq=self._tx_seq)
        self._tx_seq = (self._tx_seq + 1) % 256
        return data

    def telemetry_frame(self) -> bytes:
        self._uptime_ms += 10
        seqs = [s for s, _, _ in self.setpoints]
        lag = self.script.echo_lag
        echo = seqs[-1 - lag] if len(seqs) > lag else 0
        flags = protocol.Status(0)
        if self.handshake_done:
            flags |= protocol.Status.HANDSHAKE_DONE | protocol.Status.MOTORS_ENABLED
        return self.frame(telemetry(self._uptime_ms, echo, int(flags)))

    def _on_frame(self, seq: int, msg) -> bytes:
        s = self.script
        if isinstance(msg, protocol.Hello):
            self.hellos += 1
            if not s.answer_hello:
                return b""
            ok = int(msg.fingerprint == s.fingerprint and s.accepted)
            self.handshake_done = bool(ok)
            return self.frame(protocol.Identity(robot_id=s.robot_id, fw_major=1, fw_minor=2, fw_patch=3,
                                                protocol_version=s.protocol_version,
                                                fingerprint=s.fingerprint, accepted=ok, session=self.hellos))
        if isinstance(msg, protocol.Setpoint):
            self.setpoints.append((seq, msg.left, msg.right))
            return self.telemetry_frame() if s.telemetry_per_setpoint else b""
        if isinstance(msg, protocol.Stop):
            self.stops += 1
        elif isinstance(msg, protocol.Ping):
            return self.frame(protocol.Pong(token=msg.token, uptime_ms=self._uptime_ms))
        elif isinstance(msg, protocol.Config):
            self.configs.append(msg._replace(mac=0))  # this fake does not check MACs
            if not s.answer_config:
                return b""
            names = [f.name for f in dataclasses.fields(protocol.Config)]
            if s.config_reject_field is not None:
                result = protocol.ConfigResult[s.config_reject_result.upper()]
                return self.frame(protocol.ConfigReply(result=result, field_index=names.index(s.config_reject_field)))
            return self.frame(protocol.ConfigReply(result=protocol.ConfigResult.ACCEPTED, field_index=255))
        return b""


class MemoryRobotPort:
    """A pyserial-like port onto a ScriptedRobot; answers are readable at once."""

    def __init__(self, robot: ScriptedRobot):
        self.robot = robot
        self.rx = bytearray()
        self.is_open = True
        self.vanished = False          # reads and writes fail, as on a device that went away

    def opener(self, url: str, baud: int, timeout) -> MemoryRobotPort:
        """For RobotLink(opener=...): refuses while the device is gone."""
        if self.vanished:
            raise PortOpenError(f"no such port {url}: gone")
        self.is_open = True
        self.rx.clear()
        self.robot.decoder = protocol.StreamDecoder()
        return self

    @property
    def in_waiting(self) -> int:
        return len(self.rx)

    def read(self, size: int = 1) -> bytes:
        if self.vanished:
            raise serial.SerialException("device reports readiness to read but returned no data")
        out = bytes(self.rx[:size])
        del self.rx[:size]
        return out

    def write(self, data: bytes) -> int:
        if self.vanished:
            raise serial.SerialException("write failed: device gone")
        self.rx += self.robot.receive(bytes(data))
        return len(data)

    def inject(self, data: bytes) -> None:
        """Bytes from the robot's side that the robot did not produce (line noise)."""
        self.rx += data

    def close(self) -> None:
        self.is_open = False


class FakeRobotPeer:
    def __init__(self, script: Script | None = None, port: int = 0):
        self.robot = ScriptedRobot(script)
        self._listener = None
        self.port = port
        self._conn: socket.socket | None = None
        self._lock = threading.Lock()
        self._running = False
        self._thread: threading.Thread | None = None
        self.connections = 0

    # The robot's record, as seen by the tests.
    script = property(lambda self: self.robot.script)
    setpoints = property(lambda self: self.robot.setpoints)
    hellos = property(lambda self: self.robot.hellos)
    stops = property(lambda self: self.robot.stops)
    configs = property(lambda self: self.robot.configs)
    frames_sent = property(lambda self: self.robot.frames_sent)

    @property
    def url(self) -> str:
        return f"socket://127.0.0.1:{self.port}"

    # -------------------------------------------------------------- lifecycle
    def start(self) -> FakeRobotPeer:
        self._listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self._listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self._listener.bind(("127.0.0.1", self.port))
        self.port = self._listener.getsockname()[1]
        self._listener.listen(1)
        self._listener.settimeout(0.02)
        self._running = True
        self._thread = threading.Thread(target=self._serve, daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        """Close the connection and stop listening: the port vanishes."""
        self._running = False
        if self._thread is not None:
            self._thread.join()
            self._thread = None
        with self._lock:
            if self._conn is not None:
                self._conn.close()
                self._conn = None
        if self._listener is not None:
            self._listener.close()
            self._listener = None

    def restart(self) -> None:
        """Come back on the same port (a robot switched on again, radio link re-established)."""
        self.start()

    def reset_uptime(self) -> None:
        self.robot.reset_uptime()

    def send_raw(self, data: bytes) -> None:
        with self._lock:
            if self._conn is not None:
                try:
                    self._conn.sendall(data)
                except OSError:
                    pass

    # -------------------------------------------------------------- serving
    def _serve(self) -> None:
        next_tm = time.monotonic()
        while self._running:
            if self._conn is None:
                try:
                    conn, _ = self._listener.accept()
                except (TimeoutError, OSError):
                    continue
                conn.settimeout(0.005)
                with self._lock:
                    self._conn = conn
                self.connections += 1
                self.robot.decoder = protocol.StreamDecoder()
            try:
                data = self._conn.recv(4096)
                if not data:  # the host closed its side
                    with self._lock:
                        self._conn.close()
                        self._conn = None
                    continue
            except TimeoutError:
                data = b""
            except OSError:
                with self._lock:
                    self._conn = None
                continue
            if data:
                self.send_raw(self.robot.receive(data))
            hz = self.script.telemetry_hz
            if hz > 0 and self.robot.handshake_done and time.monotonic() >= next_tm:
                next_tm = time.monotonic() + 1.0 / hz
                self.send_raw(self.robot.telemetry_frame())
