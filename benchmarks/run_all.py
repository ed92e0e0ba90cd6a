"""Run every benchmark in this folder, one after the other, and keep their output.

Each benchmark names its own baseline and prints ratios measured in the same run; this
script only sequences them (never in parallel: they would measure each other) and writes
everything they print to results/benchmarks.txt as well.

    .venv/bin/python benchmarks/run_all.py [NAME_FRAGMENT ...]
"""
from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def main(argv: list[str]) -> int:
    scripts = sorted(p for p in HERE.glob("*.py") if p.name != Path(__file__).name)
    if argv:
        scripts = [p for p in scripts if any(a in p.stem for a in argv)]
    out_path = HERE.parent / "results" / "benchmarks.txt"
    out_path.parent.mkdir(parents=True, exist_ok=True)
    failed = []
    with out_path.open("w") as out:
        for script in scripts:
            header = f"==== {script.name} ===="
            print(header, flush=True)
            out.write(header + "\n")
            start = time.perf_counter()
            proc = subprocess.run([sys.executable, str(script)], capture_output=True, text=True)
            text = proc.stdout + (proc.stderr if proc.returncode else "")
            print(text, end="", flush=True)
            out.write(text)
            footer = f"---- {script.name}: exit {proc.returncode}, {time.perf_counter() - start:.0f} s\n"
            print(footer, flush=True)
            out.write(footer)
            out.flush()
            if proc.returncode:
                failed.append(script.name)
    print(f"wrote {out_path}")
    if failed:
        print("failed: " + ", ".join(failed), file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
