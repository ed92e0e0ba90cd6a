"""The numbers of a run log: fixed-size float64 records appended to one binary file.

    line 1    a JSON header (format, version, dtype, columns), padded with spaces to a
              multiple of 64 bytes so that the records after it are aligned for np.memmap
    then      one record per row: len(columns) little-endian float64, nothing else

Why not text: formatting a frame's floats exactly (repr) costs 17x (4 robots) to 140x
(100 robots) writing their bytes (benchmarks/run_log_write.py).
Why not an Arrow IPC stream: each message carries its own metadata, 2.6x the bytes of a
4-robot frame and ~50x the time of a raw write here. Fixed records also make a kill easy to
survive: everything before the first incomplete record is whole, whatever was cut, so the
reader only has to drop the tail that does not fill a record (and say how much it dropped).

Any tool reads them after the header line:  f.readline(); np.fromfile(f, "<f8")
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from collections.abc import Sequence

import numpy as np

FORMAT, VERSION, DTYPE = "mitotiani-records", 1, "<f8"
_ALIGN = 64


class RecordsError(ValueError):
    """A file that is not a records file of this format."""


def header(columns: Sequence[str]) -> bytes:
    text = json.dumps({"format": FORMAT, "version": VERSION, "dtype": DTYPE,
                       "columns": list(columns)})
    padded = -(-(len(text) + 1) // _ALIGN) * _ALIGN
    return (text.ljust(padded - 1) + "\n").encode()


class RecordWriter:
    """Appends rows to a records file; every `write` is on disk (in the OS) when it returns."""

    def __init__(self, path: Path, columns: Sequence[str]):
        self.path, self.columns = Path(path), tuple(columns)
        # Unbuffered: each write goes to the OS in one call, with no buffer to copy or flush.
        self._file = open(self.path, "wb", buffering=0)
        self._write(header(self.columns))

    def write(self, rows: np.ndarray) -> None:
        """Rows (k, len(columns)) in one write call: a kill can only cut the last of them."""
        self._write(np.ascontiguousarray(rows, dtype=DTYPE).data)

    def _write(self, data) -> None:
        data = memoryview(data)
        if not data.nbytes:          # no rows: nothing to write (and a cast would refuse)
            return
        data = data.cast("B")
        while data:                  # a raw write may take part of it (a full disk raises)
            data = data[self._file.write(data):]

    def close(self) -> None:
        self._file.close()


@dataclass
class Records:
    columns: tuple[str, ...]
    rows: np.ndarray        # (R, len(columns)) float64: the whole records only
    torn_bytes: int         # bytes after the last whole record (a write cut by a kill)


def read_records(path: Path) -> Records:
    path = Path(path)
    with open(path, "rb") as f:
        first = f.readline()
        try:
            head = json.loads(first)
        except ValueError:
            head = None
        if not isinstance(head, dict) or head.get("format") != FORMAT:
            raise RecordsError(f"{path}: not a {FORMAT} file")
        if head.get("version") != VERSION or head.get("dtype") != DTYPE:
            raise RecordsError(f"{path}: {FORMAT} version {head.get('version')} "
                               f"({head.get('dtype')}) is not version {VERSION} ({DTYPE})")
        columns = tuple(head["columns"])
        body = f.read()
    width = len(columns) * np.dtype(DTYPE).itemsize
    whole = len(body) // width * width
    rows = np.frombuffer(body, DTYPE, count=whole // 8).reshape(-1, len(columns))
    return Records(columns, rows.astype(np.float64), len(body) - whole)
