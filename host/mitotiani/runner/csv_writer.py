"""The CSV half of a run log, in its own process: it reads frames as raw float64 tables on
stdin and appends them as text rows to the CSV, flushed frame by frame.

Why a process: writing a float exactly (repr) costs about as much as the rest of a
lockstep frame together, and a second core does it at no cost to the run loop. The
formatting is the one the run log always used ('%r' of every value), so a log is
bit-identical whichever process writes it.

Run by file path with only the standard library (python -I -S), so it starts in a few
milliseconds:  python -I -S csv_writer.py <csv path> <columns>
Wire format per frame: u32 little-endian row count, then rows x columns float64 (native).
A frame cut short (the host was killed mid-write) is dropped, as a torn row would be.
"""
from __future__ import annotations

import array
import os
import signal
import struct
import sys

_COUNT = struct.Struct("<I")


def row_format(rows: int, columns: int) -> str:
    """printf format of one frame: `rows` rows of `columns` values each."""
    return (",".join(["%r"] * columns) + "\n") * rows


def run(csv_path: str, columns: int, source) -> None:
    formats: dict[int, str] = {}
    with open(csv_path, "a", newline="") as out:
        while True:
            head = source.read(_COUNT.size)
            if len(head) < _COUNT.size:
                return                                  # the host closed the log
            (rows,) = _COUNT.unpack(head)
            body = source.read(rows * columns * 8)
            if len(body) < rows * columns * 8:
                return
            values = array.array("d")
            values.frombytes(body)
            fmt = formats.get(rows)
            if fmt is None:
                fmt = formats[rows] = row_format(rows, columns)
            out.write(fmt % tuple(values))
            out.flush()


def main() -> None:
    # Ctrl-C is the host's to handle: it stops the robots and closes the log, which ends
    # this process after the last frame is written.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # A lower priority than the run loop, so that new rows rarely preempt it, but enough
    # share (nice 5: a third of the loop's weight; it needs about a sixth) to keep up on a
    # saturated machine. The idle class would stall the loop there once the pipe is full.
    if hasattr(os, "nice"):
        try:
            os.nice(5)
        except OSError:
            pass
    run(sys.argv[1], int(sys.argv[2]), sys.stdin.buffer)


if __name__ == "__main__":
    main()
