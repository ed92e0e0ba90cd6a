"""Decode throughput of mitotiani.protocol's stream decoder on a realistic telemetry stream,
beside pymavlink parsing a stream of equally sized MAVLink v2 frames, measured in the same run.

    .venv/bin/python benchmarks/protocol_decode_throughput.py [--frames N] [--repeats R]

Baseline: pymavlink's MAVLink(...).parse_buffer() (robust parsing on) on SERVO_OUTPUT_RAW
frames (18 fields, 49 bytes on the wire) against our telemetry (17 fields, 46 bytes), and on
MAVLink PING frames against our pong (the same job, 26 vs 15 bytes). Ours is StreamDecoder
(pure Python over the `cobs` package's C decoder and binascii's CRC). All streams are fed in
the same chunk sizes, every decoded message is touched, the runs are interleaved and the best
of R repeats is kept. Times are this thread's CPU time, so other jobs on a shared machine do
not decide the ratio (both decoders are single-threaded and CPU-bound). The baseline line says
which CRC pymavlink uses (the C `fastcrc` package when installed, as pymavlink 2.4.50
requires; else its pure-Python x25crc) and whether `cobs` runs its C extension.
"""
from __future__ import annotations

import argparse
import math
import os
import time

os.environ.setdefault("MAVLINK20", "1")

from mitotiani import protocol as P  # noqa: E402


def telemetry_stream(n: int) -> tuple[bytes, int]:
    """A robot's output at 50 Hz: telemetry with smoothly varying speeds, integrating
    encoders and a slowly sagging battery, and a pong every 50th frame."""
    frames = []
    enc_l = enc_r = 0
    for i in range(n):
        t = 0.02 * i
        wl, wr = 12 * math.sin(0.7 * t), 12 * math.cos(0.5 * t)
        enc_l += round(wl * 0.02 * 937 / (2 * math.pi))
        enc_r += round(wr * 0.02 * 937 / (2 * math.pi))
        if i % 50 == 49:
            frames.append(P.encode(P.Pong(token=i, uptime_ms=20 * i), i & 0xFF))
            continue
        frames.append(P.encode(P.Telemetry(
            uptime_ms=20 * i, enc_left=enc_l, enc_right=enc_r,
            speed_left=wl + 0.05 * math.sin(13 * t), speed_right=wr + 0.05 * math.cos(11 * t),
            duty_left=max(-1.0, min(1.0, wl / 15)), duty_right=max(-1.0, min(1.0, wr / 15)),
            status=P.Status.HANDSHAKE_DONE | P.Status.MOTORS_ENABLED, last_setpoint_seq=(i // 2) & 0xFF,
            rx_bad_cobs=0, rx_bad_length=0, rx_bad_crc=i // 5000, rx_unknown_id=0, rx_bad_version=0,
            rx_bad_mac=0, rx_replayed=0,
            loop_overruns=i // 20000, battery_mv=7800 - i // 100, stack_free=312), i & 0xFF))
    return b"".join(frames), len(frames)


def pong_stream(n: int) -> tuple[bytes, int]:
    return b"".join(P.encode(P.Pong(token=0x1234567 + i, uptime_ms=20 * i + 1), i & 0xFF) for i in range(n)), n


def mavlink_stream(n: int, kind: str):
    from pymavlink.dialects.v20 import common as mavlink

    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    if kind == "telemetry":
        frames = [mavlink.MAVLink_servo_output_raw_message(
            20_000 * i + 1, 1, *[1100 + (i * 7 + 37 * k) % 800 for k in range(16)]).pack(mav) for i in range(n)]
    else:  # MAVLink's own ping, the counterpart of our pong
        frames = [mavlink.MAVLink_ping_message(20_000 * i + 1, i + 1, 1, 1).pack(mav) for i in range(n)]
    return b"".join(frames), len(frames), len(frames[0]), mavlink


def run_ours(decoder, stream: bytes, chunk: int) -> tuple[int, float]:
    dec = decoder()
    n = 0
    t0 = time.thread_time()
    for k in range(0, len(stream), chunk):
        for frame in dec.feed(stream[k:k + chunk]):
            _ = frame.msg.MSG_ID  # touch it, as a consumer would
            n += 1
    return n, time.thread_time() - t0


def run_mavlink(mavlink, stream: bytes, chunk: int) -> tuple[int, float]:
    parser = mavlink.MAVLink(None)
    parser.robust_parsing = True
    n = 0
    t0 = time.thread_time()
    for k in range(0, len(stream), chunk):
        for msg in parser.parse_buffer(stream[k:k + chunk]) or ():
            msg.get_msgId()
            n += 1
    return n, time.thread_time() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=20_000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--chunks", type=int, nargs="+", default=[4096, 256, 46])
    args = ap.parse_args()
    from importlib.metadata import version
    from cobs import cobs
    from pymavlink.generator import mavcrc
    print(f"baseline: pymavlink {version('pymavlink')}, robust_parsing on, CRC "
          f"{'fastcrc (C)' if mavcrc.mcrf4xx else 'pure Python (fastcrc not installed)'}")
    print(f"ours: cobs {version('cobs')} ({'C extension' if cobs._using_extension else 'pure Python'})")
    cases = [("telemetry", telemetry_stream(args.frames), "SERVO_OUTPUT_RAW", mavlink_stream(args.frames, "telemetry")),
             ("pong", pong_stream(args.frames), "PING", mavlink_stream(args.frames, "ping"))]
    for label, (ours, n_ours), mav_name, (theirs, n_theirs, mav_size, mavlink) in cases:
        print(f"\n{label}: {n_ours} mitotiani frames ({len(ours) / n_ours:.1f} B/frame) vs "
              f"{n_theirs} MAVLink v2 {mav_name} frames ({mav_size} B/frame)")
        print(f"{'chunk':>6} {'mitotiani frames/s':>19} {'pymavlink frames/s':>19} {'ratio':>7}")
        for chunk in args.chunks:
            best_ours = best_theirs = 0.0
            for _ in range(args.repeats):
                n, dt = run_ours(P.StreamDecoder, ours, chunk)
                assert n == n_ours, "the decoder lost frames"
                best_ours = max(best_ours, n / dt)
                n, dt = run_mavlink(mavlink, theirs, chunk)
                assert n == n_theirs, "pymavlink lost frames"
                best_theirs = max(best_theirs, n / dt)
            print(f"{chunk:>6} {best_ours:>19,.0f} {best_theirs:>19,.0f} {best_ours / best_theirs:>6.2f}x")
    print("target: >= 5x pymavlink")


if __name__ == "__main__":
    main()
