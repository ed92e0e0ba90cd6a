#!/usr/bin/env python3
"""Generate every protocol artefact from protocol/schema.toml.

    python protocol/generate.py           write the generated files
    python protocol/generate.py --check   exit 1 naming every stale file (nothing written)

Outputs: host/mitotiani/protocol.py, firmware/generated/mitotiani_protocol.h (the per-message
parts; each includes its hand-written runtime, host/mitotiani/protocol_runtime.py and
firmware/core/protocol_runtime.h), protocol/vectors.json, protocol/cpp/{vectors,print_fields}.inc
and the tables in protocol/README.md.
Standard library only, so it runs before anything is installed.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

from protogen.emit_cpp import emit_cpp, emit_print_fields  # noqa: E402
from protogen.emit_python import emit_python  # noqa: E402
from protogen.emit_readme import emit_readme  # noqa: E402
from protogen.emit_vectors import emit_vectors_inc, emit_vectors_json  # noqa: E402
from protogen.schema import SchemaError, load_schema  # noqa: E402

SCHEMA = HERE / "schema.toml"


def outputs(schema_path: Path = SCHEMA, root: Path = ROOT) -> dict[Path, str]:
    """Every generated file and its expected content."""
    schema = load_schema(schema_path)
    readme = root / "protocol" / "README.md"
    return {
        root / "host" / "mitotiani" / "protocol.py": emit_python(schema),
        root / "firmware" / "generated" / "mitotiani_protocol.h": emit_cpp(schema),
        root / "protocol" / "vectors.json": emit_vectors_json(schema),
        root / "protocol" / "cpp" / "vectors.inc": emit_vectors_inc(schema),
        root / "protocol" / "cpp" / "print_fields.inc": emit_print_fields(schema),
        readme: emit_readme(schema, readme.read_text(encoding="utf-8") if readme.exists() else None),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only report stale files; exit 1 if any")
    parser.add_argument("--schema", type=Path, default=SCHEMA, help="schema file (default: %(default)s)")
    args = parser.parse_args(argv)
    try:
        files = outputs(args.schema)
    except SchemaError as exc:
        print(f"generate.py: {exc}", file=sys.stderr)
        return 2
    stale = [p for p, text in files.items() if not p.exists() or p.read_text(encoding="utf-8") != text]
    if args.check:
        for p in stale:
            print(f"stale: {p.relative_to(ROOT)} (run: python protocol/generate.py)", file=sys.stderr)
        return 1 if stale else 0
    for p in stale:
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(files[p], encoding="utf-8")
        print(f"wrote {p.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
