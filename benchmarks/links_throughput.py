"""Host-side cost of the robot links, against the bare generated protocol in the same run.

1. receive: decoding a buffered telemetry stream through RobotLink.poll() (counters, RTT,
   loss and reset checks) vs protocol.StreamDecoder.feed alone on the same bytes;
2. send: LinkManager.send_wheel_speeds for n robots vs a loop of protocol.encode + write.

Ports are in-memory byte buffers (no OS, no radio) so that only host code is timed.

    .venv/bin/python benchmarks/links_throughput.py
"""
from __future__ import annotations

import time

import numpy as np

from mitotiani import protocol
from mitotiani.links import LinkManager, LinkSettings, LinkState, RobotEntry, RobotLink
from mitotiani.robot import load_robot


class MemoryPort:
    """Just enough of a pyserial port: reads drain `rx`, writes go to a counter."""

    def __init__(self):
        self.rx = bytearray()
        self.tx_bytes = 0
        self.is_open = True

    @property
    def in_waiting(self) -> int:
        return len(self.rx)

    def read(self, size: int = 1) -> bytes:
        out = bytes(self.rx[:size])
        del self.rx[:size]
        return out

    def write(self, data: bytes) -> int:
        self.tx_bytes += len(data)
        return len(data)

    def close(self) -> None:
        self.is_open = False


def best_of(fn, repeats: int = 5) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def telemetry_stream(n: int) -> bytes:
    status = int(protocol.Status.HANDSHAKE_DONE | protocol.Status.MOTORS_ENABLED)
    frames = []
    for i in range(n):
        tm = protocol.Telemetry(uptime_ms=1000 + 50 * i, enc_left=i, enc_right=-i, speed_left=1.0,
                                speed_right=-1.0, duty_left=0.25, duty_right=-0.25, status=status,
                                last_setpoint_seq=i % 256, rx_bad_cobs=0, rx_bad_length=0, rx_bad_crc=0,
                                rx_unknown_id=0, rx_bad_version=0, rx_bad_mac=0, rx_replayed=0,
                                loop_overruns=0, battery_mv=7400,
                                stack_free=300)
        frames.append(protocol.encode(tm, seq=(i + 1) % 256))
    return b"".join(frames)


def ready_link(port: MemoryPort, clock) -> RobotLink:
    link = RobotLink("mem://0", clock=clock, opener=lambda url, baud, timeout: port,
                     settings=LinkSettings(silence_timeout_s=1e9, ping_interval_s=1e8))
    link.open()
    link.poll()
    port.rx += protocol.encode(protocol.Identity(robot_id=1, fw_major=1, fw_minor=0, fw_patch=0,
                                                 protocol_version=protocol.PROTOCOL_VERSION,
                                                 fingerprint=protocol.FINGERPRINT, accepted=1, session=1))
    link.poll()
    assert link.state == LinkState.READY
    return link


def bench_receive(n_frames: int = 20000) -> None:
    stream = telemetry_stream(n_frames)
    chunks = [stream[i:i + 4096] for i in range(0, len(stream), 4096)]

    def bare():
        dec = protocol.StreamDecoder()
        for c in chunks:
            dec.feed(c)
        assert dec.frames_ok == n_frames

    t = [0.0]
    port = MemoryPort()
    link = ready_link(port, lambda: t[0])

    def through_link():
        before = link.counters.telemetry_received
        port.rx += stream
        while port.rx:
            t[0] += 0.001
            link.poll()
        assert link.counters.telemetry_received - before == n_frames

    base, ours = best_of(bare), best_of(through_link)
    print(f"receive {n_frames} telemetry frames ({len(stream)} bytes):")
    print(f"  baseline protocol.StreamDecoder.feed : {n_frames / base / 1e3:8.1f} kframes/s")
    print(f"  RobotLink.poll (lockstep)            : {n_frames / ours / 1e3:8.1f} kframes/s"
          f"   ratio {ours / base:.2f}x the baseline's time")


def bench_send(n_robots: int, steps: int = 2000) -> None:
    desc = load_robot()
    ports = [MemoryPort() for _ in range(n_robots)]
    by_url = {f"mem://{i}": p for i, p in enumerate(ports)}
    t = [0.0]
    fleet = LinkManager([RobotEntry(f"r{i}", f"mem://{i}", i, desc) for i in range(n_robots)],
                        clock=lambda: t[0], opener=lambda url, baud, timeout: by_url[url],
                        settings=LinkSettings(silence_timeout_s=1e9, ping_interval_s=1e8))
    for link, port in zip(fleet.links, ports):
        link.open()
        link.poll()
        port.rx += protocol.encode(protocol.Identity(robot_id=1, fw_major=1, fw_minor=0, fw_patch=0,
                                                     protocol_version=protocol.PROTOCOL_VERSION,
                                                     fingerprint=protocol.FINGERPRINT, accepted=1, session=1))
        link.poll()
    wheels = np.random.default_rng(0).uniform(-20, 20, (steps, n_robots, 2))

    def bare():
        for k in range(steps):
            for i, (left, right) in enumerate(wheels[k].tolist()):
                ports[i].write(protocol.encode(protocol.Setpoint(left=left, right=right), seq=k % 256))

    def fleet_send():
        for k in range(steps):
            fleet.send_wheel_speeds(wheels[k])

    base, ours = best_of(bare, 3), best_of(fleet_send, 3)
    print(f"send to {n_robots:3d} robots: baseline encode+write {base / steps * 1e6:8.1f} us/step, "
          f"LinkManager.send_wheel_speeds {ours / steps * 1e6:8.1f} us/step, ratio {ours / base:.2f}x")


if __name__ == "__main__":
    bench_receive()
    for n in (4, 16, 100):
        bench_send(n)
