"""A minimal ctypes view of the SIL library, written from the C header alone (not the
simulator's backend), so these tests check the ABI as any other user would see it."""
from __future__ import annotations

import ctypes
from pathlib import Path

import mitotiani.protocol as proto
from mitotiani.links.frame_auth import FrameSigner, TEST_KEY


class Edge(ctypes.Structure):
    _fields_ = [("t_us", ctypes.c_uint32), ("wheel", ctypes.c_uint8), ("ab", ctypes.c_uint8),
                ("pad", ctypes.c_uint8 * 2)]


def load(path: Path) -> ctypes.CDLL:
    lib = ctypes.CDLL(str(path))
    vp, u32, u8 = ctypes.c_void_p, ctypes.c_uint32, ctypes.c_uint8
    fp = ctypes.POINTER(ctypes.c_float)
    lib.mt_sil_abi_version.restype = u32
    lib.mt_sil_create.restype = vp
    lib.mt_sil_create.argtypes = [u8]
    lib.mt_sil_create_with_key.restype = vp
    lib.mt_sil_create_with_key.argtypes = [u8, ctypes.c_char_p]
    lib.mt_sil_destroy.argtypes = [vp]
    lib.mt_sil_reset.argtypes = [vp]
    lib.mt_sil_advance.restype = u32
    lib.mt_sil_advance.argtypes = [vp, u32, ctypes.POINTER(Edge), u32]
    lib.mt_sil_outputs.argtypes = [vp, fp, fp]
    lib.mt_sil_uart_write.restype = u32
    lib.mt_sil_uart_write.argtypes = [vp, ctypes.c_char_p, u32]
    lib.mt_sil_uart_read.restype = u32
    lib.mt_sil_uart_read.argtypes = [vp, ctypes.c_char_p, u32]
    return lib


class SilRobot:
    """One SIL robot and an honest host for it: send() signs authenticated messages with
    `host_key` for the session of the last identity read (send_unsigned() does not)."""

    def __init__(self, lib: ctypes.CDLL, robot_id: int = 0, key: bytes | None = None,
                 host_key: bytes | None = None):
        self.lib = lib
        self.h = lib.mt_sil_create(robot_id) if key is None else lib.mt_sil_create_with_key(robot_id, key)
        assert self.h
        self.t_us = 0
        self.decoder = proto.StreamDecoder()
        self.host_key = host_key or key or TEST_KEY
        self.signer: FrameSigner | None = None

    def close(self) -> None:
        if self.h:
            self.lib.mt_sil_destroy(self.h)
            self.h = None

    def write(self, data: bytes) -> int:
        return self.lib.mt_sil_uart_write(self.h, data, len(data))

    def send(self, msg, seq: int = 0) -> None:
        self.send_unsigned(self.signer.sign(msg, seq) if self.signer else msg, seq)

    def send_unsigned(self, msg, seq: int = 0) -> bytes:
        frame = proto.encode(msg, seq)
        assert self.write(frame) == len(frame)
        return frame

    def advance(self, dt_us: int, edges: list[tuple[int, int, int]] = ()) -> int:
        self.t_us += dt_us
        arr = (Edge * max(1, len(edges)))()
        for i, (t, wheel, ab) in enumerate(edges):
            arr[i].t_us, arr[i].wheel, arr[i].ab = t, wheel, ab
        return self.lib.mt_sil_advance(self.h, self.t_us, arr, len(edges))

    def outputs(self) -> tuple[float, float]:
        left, right = ctypes.c_float(), ctypes.c_float()
        self.lib.mt_sil_outputs(self.h, ctypes.byref(left), ctypes.byref(right))
        return left.value, right.value

    def read_frames(self) -> list:
        buf = ctypes.create_string_buffer(4096)
        n = self.lib.mt_sil_uart_read(self.h, buf, len(buf))
        msgs = [f.msg for f in self.decoder.feed(buf.raw[:n])]
        for m in msgs:
            if isinstance(m, proto.Identity) and m.accepted:
                self.signer = FrameSigner(self.host_key, proto.FINGERPRINT, m.robot_id, m.session)
        return msgs

    def handshake(self) -> list:
        self.send(proto.Hello(fingerprint=proto.FINGERPRINT))
        self.advance(1000)
        return self.read_frames()
