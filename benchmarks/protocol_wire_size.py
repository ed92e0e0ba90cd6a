"""Bytes on the wire per message, beside what MAVLink v2 needs for the same fields; plus the
flash and RAM the generated C++ protocol costs on the ATmega328P.

    .venv/bin/python benchmarks/protocol_wire_size.py

Baseline: MAVLink v2 carrying the same fields: 10 header bytes + payload + 2 CRC bytes (no
signing), fields reordered largest first and trailing zero bytes truncated (at least one
payload byte kept). The script checks that formula against pymavlink's own encoder on
MAVLink messages before using it. Target (DESIGN §5): a setpoint frame <= 16 bytes with its MAC
(<= 12 without one).
"""
from __future__ import annotations

import os
import shutil
import struct
import subprocess
import tempfile
from pathlib import Path

os.environ.setdefault("MAVLINK20", "1")

from mitotiani import protocol as P  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SIZE = {"u8": 1, "i8": 1, "u16": 2, "i16": 2, "u32": 4, "i32": 4, "f32": 4}
CODE = {"u8": "B", "i8": "b", "u16": "H", "i16": "h", "u32": "I", "i32": "i", "f32": "f"}


def mavlink_v2_size(fields: list[tuple[str, object]]) -> int:
    """Wire size of a MAVLink v2 frame carrying `fields` [(wire type, raw value)]."""
    ordered = sorted(fields, key=lambda f: -SIZE[f[0]])  # MAVLink sorts by field size, stable
    payload = b"".join(struct.pack("<" + CODE[t], v) for t, v in ordered)
    payload = payload.rstrip(b"\0") or b"\0"
    return 10 + len(payload) + 2


def check_formula_against_pymavlink() -> list[str]:
    from pymavlink.dialects.v20 import common as mavlink

    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    cases = [
        ("PING", mavlink.MAVLink_ping_message(123456789, 7, 1, 1),
         [("u32", 123456789), ("u32", 0), ("u32", 7), ("u8", 1), ("u8", 1)]),  # time_usec is u64 = 2 x u32
        ("HEARTBEAT", mavlink.MAVLink_heartbeat_message(2, 3, 81, 0, 4, 3),
         [("u32", 0), ("u8", 2), ("u8", 3), ("u8", 81), ("u8", 4), ("u8", 3)]),
        ("MANUAL_CONTROL (2 axes)", mavlink.MAVLink_manual_control_message(1, 500, -500, 0, 0, 0),
         [("i16", 500), ("i16", -500), ("i16", 0), ("i16", 0), ("u16", 0), ("u8", 1)]),
    ]
    lines = []
    for name, msg, fields in cases:
        real = len(msg.pack(mav))
        computed = mavlink_v2_size(fields)
        assert real == computed, f"{name}: pymavlink {real} B, formula {computed} B"
        lines.append(f"  {name}: pymavlink {real} B = formula {computed} B")
    return lines


def typical_raw(spec: P.FieldSpec, vector_fields: dict) -> object:
    value = vector_fields[spec.name]
    if spec.scale is not None:
        return round(value / spec.scale)
    return float(value) if spec.wire_type == "f32" else int(value)


def avr_cost() -> str:
    if not shutil.which("avr-g++"):
        return "avr-g++ not installed: flash/RAM not measured"
    out = Path(tempfile.mkdtemp(prefix="mitotiani-avr-"))
    empty = out / "empty.cpp"
    empty.write_text("volatile unsigned char rx, tx;\nint main() { for (;;) tx = rx; }\n")
    flags = ["-std=gnu++14", "-Os", "-mmcu=atmega328p", f"-I{ROOT / 'firmware' / 'generated'}"]
    sizes = {}
    for name, src in [("empty program (baseline)", empty), ("protocol use", ROOT / "protocol" / "cpp" / "avr_size_check.cpp")]:
        elf = out / (src.stem + ".elf")
        subprocess.run(["avr-g++", *flags, str(src), "-o", str(elf)], check=True)
        text, data, bss = (int(x) for x in subprocess.run(["avr-size", str(elf)], capture_output=True, text=True,
                                                            check=True).stdout.splitlines()[1].split()[:3])
        sizes[name] = (text + data, data + bss)
    (bf, br), (pf, pr) = sizes["empty program (baseline)"], sizes["protocol use"]
    return (f"ATmega328P, avr-g++ -Os, decode every host->robot and encode every robot->host message "
            f"(protocol/cpp/avr_size_check.cpp):\n  flash {pf} B vs {bf} B for an empty program: +{pf - bf} B "
            f"(firmware budget 10240 B, {100 * (pf - bf) / 10240:.0f} %)\n  static RAM {pr} B vs {br} B: +{pr - br} B "
            f"(budget 512 B, {100 * (pr - br) / 512:.0f} %); the stream decoder alone is {P.MAX_ENCODED_SIZE + 8} B")


def main() -> None:
    import json

    vectors = json.loads((ROOT / "protocol" / "vectors.json").read_text())
    typical = {}
    for vec in vectors["valid"]:
        if vec["name"].endswith("_random") and vec["message"] not in typical:
            typical[vec["message"]] = vec["fields"]
    print("MAVLink v2 size formula checked against pymavlink:")
    print("\n".join(check_formula_against_pymavlink()))
    print(f"\n{'message':>13} {'payload':>8} {'mitotiani':>10} {'MAVLink v2':>11} {'MAVLink v2':>11} {'saved':>6}")
    print(f"{'':>13} {'':>8} {'wire':>10} {'typical':>11} {'no zeros':>11} {'':>6}")
    for cls in P.MESSAGES:
        ours = cls.PAYLOAD_SIZE + 7
        fields = [(f.wire_type, typical_raw(f, typical.get(cls.NAME, {}))) for f in cls.FIELDS]
        mav_typical = mavlink_v2_size(fields)
        mav_full = 12 + max(1, cls.PAYLOAD_SIZE)
        print(f"{cls.NAME:>13} {cls.PAYLOAD_SIZE:>7}B {ours:>9}B {mav_typical:>10}B {mav_full:>10}B "
              f"{mav_typical - ours:>5}B")
    setpoint = len(P.encode(P.Setpoint(left=-31.5, right=31.5), 200))
    print(f"\nsetpoint frame: {setpoint} B on the wire (target <= 16 B with its MAC; MAVLink v2 overhead alone is 12 B) "
          f"-> {'met' if setpoint <= 16 else 'NOT met'}")
    print("\n" + avr_cost())


if __name__ == "__main__":
    main()
