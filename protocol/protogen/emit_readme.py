"""The generated part of protocol/README.md: one byte-layout table per message, between
marker comments so that the hand-written prose around them survives regeneration."""
from __future__ import annotations

from .emit_vectors import valid_vectors
from .schema import HEADER_SIZE, Field, Schema

BEGIN = "<!-- BEGIN GENERATED TABLES (protocol/generate.py; edit protocol/schema.toml instead) -->"
END = "<!-- END GENERATED TABLES -->"

_SKELETON = f"""# Mitotiani wire protocol

{BEGIN}
{END}
"""


def _range(f: Field, schema: Schema) -> str:
    if f.enum:
        return ", ".join(f"{i} {v}" for i, v in enumerate(schema.enums[f.enum].values))
    if f.flags:
        return f"bits of `{f.flags}` (mask 0x{schema.flags[f.flags].mask:X})"
    return f"{f.lo!r} … {f.hi!r}"


def _spaced(hexstr: str) -> str:
    return " ".join(hexstr[i:i + 2] for i in range(0, len(hexstr), 2))


def tables(schema: Schema) -> str:
    examples = [v for v in valid_vectors(schema) if v["name"].endswith("random") or not v["fields"]]
    out = [f"Schema fingerprint **0x{schema.fingerprint:08X}**, protocol version **{schema.protocol_version}**. "
           f"Longest frame: {schema.max_frame_size} bytes ({schema.max_encoded_size} COBS-encoded, "
           f"{schema.max_encoded_size + 1} on the wire).", "",
           "| message | id | direction | payload | frame | on the wire |", "| --- | --- | --- | --- | --- | --- |"]
    for m in schema.messages:
        out.append(f"| `{m.name}` | {m.id} | {m.direction.replace('_', ' ')} | {m.payload_size} B "
                   f"| {m.frame_size} B | {m.wire_size} B |")
    for m in schema.messages:
        out += ["", f"### `{m.name}` (id {m.id}, {m.direction.replace('_', ' ')})", "", m.doc, "",
                "| offset | size | field | type | unit | scale | valid range | meaning |",
                "| --- | --- | --- | --- | --- | --- | --- | --- |",
                "| 0 | 1 | *version, flags* | u8 | | | "
                f"`{schema.protocol_version} << 4` | protocol version (high nibble), reserved flags 0 |",
                f"| 1 | 1 | *message id* | u8 | | | `{m.id}` | |",
                "| 2 | 1 | *sequence* | u8 | | | 0 … 255 | sender's frame counter |"]
        for f in m.fields:
            scale = "" if f.scale is None else repr(f.scale)
            out.append(f"| {HEADER_SIZE + f.offset} | {f.size} | `{f.name}` | {f.type} | {f.unit} | {scale} "
                       f"| {_range(f, schema)} | {f.doc} |")
        out.append(f"| {HEADER_SIZE + m.payload_size} | 2 | *CRC* | u16 | | | | CRC-16/CCITT-FALSE of bytes 0 … "
                   f"{HEADER_SIZE + m.payload_size - 1} |")
        example = next(v for v in examples if v["message"] == m.name)
        args = ", ".join(f"{k}={v!r}" for k, v in example["fields"].items())
        out += ["", f"Example: `{m.class_name}({args})`, seq {example['seq']}:", "",
                f"    frame  {_spaced(example['frame'])}", f"    wire   {_spaced(example['wire'])}"]
    for fs in schema.flags.values():
        out += ["", f"### flags `{fs.name}`", "", fs.doc, "", "| bit | value | name | meaning |", "| --- | --- | --- | --- |"]
        out += [f"| {i} | 0x{b.value:X} | `{b.name}` | {b.doc} |" for i, b in enumerate(fs.bits)]
    for es in schema.enums.values():
        out += ["", f"### enum `{es.name}`", "", es.doc, "", "| value | name |", "| --- | --- |"]
        out += [f"| {i} | `{v}` |" for i, v in enumerate(es.values)]
    return "\n".join(out)


def emit_readme(schema: Schema, current: str | None) -> str:
    """`current` with its generated section replaced (or a skeleton README when missing)."""
    text = current if current and BEGIN in current and END in current else _SKELETON
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    return f"{head}{BEGIN}\n{tables(schema)}\n{END}{tail}"
