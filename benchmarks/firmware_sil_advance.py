"""Cost of the SIL firmware library itself (no plant, no link): simulated seconds per
wall second for N robots whose wheels turn at 10 rad/s (~3,000 encoder edges per robot
per second), the firmware streaming telemetry at 20 Hz.

Measured: one mt_sil_advance per robot per 33.3 ms camera frame, with that frame's edges
in one batch (how the simulator calls it). Baseline, same run and same edges: one call per
robot per 1 ms (a caller that steps the firmware like a 1 kHz loop).

    .venv/bin/python benchmarks/firmware_sil_advance.py [--robots 4 100] [--seconds 10]
"""
from __future__ import annotations

import argparse
import ctypes
import time

import numpy as np

import mitotiani.protocol as proto
from mitotiani.firmware import build_sil
from mitotiani.links.frame_auth import TEST_KEY, FrameSigner
from mitotiani.robot import load_robot

EDGE = np.dtype([("t_us", "<u4"), ("wheel", "u1"), ("ab", "u1"), ("pad", "u1", (2,))])
GRAY = np.array([0b00, 0b01, 0b11, 0b10], dtype=np.uint8)


def load():
    lib = ctypes.CDLL(str(build_sil()))
    vp, u32, u8 = ctypes.c_void_p, ctypes.c_uint32, ctypes.c_uint8
    lib.mt_sil_create.restype, lib.mt_sil_create.argtypes = vp, [u8]
    lib.mt_sil_destroy.argtypes = [vp]
    lib.mt_sil_advance.restype, lib.mt_sil_advance.argtypes = u32, [vp, u32, vp, u32]
    lib.mt_sil_uart_write.restype, lib.mt_sil_uart_write.argtypes = u32, [vp, ctypes.c_char_p, u32]
    lib.mt_sil_uart_read.restype, lib.mt_sil_uart_read.argtypes = u32, [vp, vp, u32]
    return lib


def edges(seconds: float, speed: float) -> np.ndarray:
    """Both wheels' quadrature edges at a constant speed, sorted by time."""
    period_us = load_robot().encoder.rad_per_count / speed * 1e6
    n = int(seconds * 1e6 / period_us)
    k = np.arange(1, n + 1)
    out = np.zeros(2 * n, dtype=EDGE)
    out["t_us"] = np.repeat((k * period_us).astype(np.uint32), 2)
    out["wheel"] = np.tile([0, 1], n)
    out["ab"] = np.repeat(GRAY[k % 4], 2)
    return out


def run(lib, robots: int, seconds: float, step_us: int, all_edges: np.ndarray) -> float:
    """Simulated seconds per wall second."""
    handles = [lib.mt_sil_create(i) for i in range(robots)]
    hello = proto.encode(proto.Hello(fingerprint=proto.FINGERPRINT))
    rx = ctypes.create_string_buffer(4096)
    times = all_edges["t_us"]
    base = all_edges.ctypes.data
    try:
        signers = []  # each robot's session, from its identity: setpoints signed as the links sign
        for h in handles:
            lib.mt_sil_uart_write(h, hello, len(hello))
            lib.mt_sil_advance(h, 0, base, 0)
            n = lib.mt_sil_uart_read(h, rx, len(rx))
            ident = next(f.msg for f in proto.StreamDecoder().feed(rx.raw[:n]) if isinstance(f.msg, proto.Identity))
            signers.append(FrameSigner(TEST_KEY, proto.FINGERPRINT, ident.robot_id, ident.session))
        t, i0, frame = 0, 0, 0
        start = time.perf_counter()
        end_us = int(seconds * 1e6)
        while t < end_us:
            t = min(t + step_us, end_us)
            i1 = int(np.searchsorted(times, t, side="right"))
            if t // 33_333 != frame:  # a setpoint per robot per camera frame
                frame = t // 33_333
                for h, signer in zip(handles, signers):
                    setpoint = proto.encode(signer.sign(proto.Setpoint(left=10.0, right=10.0), frame & 0xFF),
                                            frame & 0xFF)
                    lib.mt_sil_uart_write(h, setpoint, len(setpoint))
            for h in handles:
                lib.mt_sil_advance(h, t, base + i0 * EDGE.itemsize, i1 - i0)
                lib.mt_sil_uart_read(h, rx, len(rx))
            i0 = i1
        return seconds / (time.perf_counter() - start)
    finally:
        for h in handles:
            lib.mt_sil_destroy(h)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, nargs="+", default=[4, 100])
    ap.add_argument("--seconds", type=float, default=10.0)
    args = ap.parse_args()
    lib = load()
    all_edges = edges(args.seconds, 10.0)
    print(f"SIL firmware only, wheels at 10 rad/s ({len(all_edges) / args.seconds:.0f} edges/s per robot), "
          f"{args.seconds:g} s simulated")
    print(f"{'robots':>6s} {'per frame (x real time)':>24s} {'1 ms steps (x real time)':>25s} {'ratio':>6s}")
    for n in args.robots:
        batch = max(run(lib, n, args.seconds, 33_333, all_edges) for _ in range(2))
        fine = max(run(lib, n, min(args.seconds, 2.0), 1_000, all_edges) for _ in range(2))
        print(f"{n:6d} {batch:24.1f} {fine:25.1f} {batch / fine:6.1f}")


if __name__ == "__main__":
    main()
