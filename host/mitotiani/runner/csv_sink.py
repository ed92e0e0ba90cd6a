"""Where a run log's CSV rows go: a writer process (mitotiani.runner.csv_writer) fed raw
float64 tables through a pipe, or, where no process can be started, this process.

Both write the same text; the process spares the run loop the float formatting."""
from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from mitotiani.runner import csv_writer

_WRITER = Path(csv_writer.__file__)
# Time a closing log may take to write what is still in the pipe: generous for 100 robots
# on a loaded machine, but bounded so that a hung writer cannot hang the host.
CLOSE_TIMEOUT_S = 60.0
# Frames are sent in batches: a hard crash of the host (not an exception, not Ctrl-C: those
# close the log) loses at most the last SEND_EVERY_S of wall time.
SEND_BYTES = 32 * 1024
PIPE_BYTES = 1024 * 1024  # Linux's default limit for an unprivileged process
SEND_EVERY_S = 0.02


class SinkError(OSError):
    """The CSV writer process failed: the CSV may end before the run did."""


class InlineSink:
    """Rows formatted and written here, flushed every frame."""

    def __init__(self, csv_path: Path, columns: int):
        self.path, self.columns = csv_path, columns
        self._file = open(csv_path, "a", newline="")
        self._formats: dict[int, str] = {}

    def write(self, table: np.ndarray) -> None:
        n = len(table)
        fmt = self._formats.get(n)
        if fmt is None:
            fmt = self._formats[n] = csv_writer.row_format(n, self.columns)
        self._file.write(fmt % tuple(table.ravel().tolist()))
        self._file.flush()

    def close(self) -> None:
        self._file.close()


def _grow_pipe(fd: int) -> None:
    """Let the pipe hold the first second or so of a run: the writer takes tens of
    milliseconds to start, and the run loop must not wait for it meanwhile."""
    try:
        import fcntl
        fcntl.fcntl(fd, fcntl.F_SETPIPE_SZ, PIPE_BYTES)
    except (ImportError, AttributeError, OSError):
        pass   # not Linux, or above the system's limit: the default pipe works, a bit slower


class ProcessSink:
    """Rows sent as bytes to a csv_writer process that appends them to the file."""

    def __init__(self, csv_path: Path, columns: int):
        self.path, self.columns = csv_path, columns
        posix = os.name == "posix"
        self._proc = subprocess.Popen(
            [sys.executable, "-I", "-S", str(_WRITER), str(csv_path), str(columns)],
            stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, close_fds=True,
            # its own session: a Ctrl-C at the terminal reaches the host only, which
            # then stops the robots and closes the log
            start_new_session=posix,
            creationflags=0 if posix else subprocess.CREATE_NEW_PROCESS_GROUP)
        self._pipe = self._proc.stdin
        _grow_pipe(self._pipe.fileno())
        self._pending: list[bytes] = []
        self._pending_bytes = 0
        self._sent_at = time.monotonic()

    def write(self, table: np.ndarray) -> None:
        data = np.ascontiguousarray(table, dtype=np.float64)
        self._pending.append(len(data).to_bytes(4, "little") + data.tobytes())
        self._pending_bytes += len(self._pending[-1])
        # Frames leave in batches: one pipe write and one wake-up of the writer per batch,
        # not per frame, and never more than SEND_EVERY_S behind the run.
        now = time.monotonic()
        if self._pending_bytes >= SEND_BYTES or now - self._sent_at >= SEND_EVERY_S:
            self._send(now)

    def _send(self, now: float) -> None:
        data, self._pending, self._pending_bytes, self._sent_at = b"".join(self._pending), [], 0, now
        try:
            self._pipe.write(data)
            self._pipe.flush()
        except (BrokenPipeError, ValueError) as exc:
            raise SinkError(f"{self.path}: the CSV writer process has stopped "
                            f"(exit code {self._proc.poll()}); see its message above") from exc

    def close(self) -> None:
        try:
            if self._pending:
                self._send(time.monotonic())
            self._pipe.close()
        except (SinkError, BrokenPipeError):
            pass   # the writer is gone: reported below from its exit code
        try:
            code = self._proc.wait(timeout=CLOSE_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            self._proc.kill()
            self._proc.wait()
            raise SinkError(f"{self.path}: the CSV writer did not finish within "
                            f"{CLOSE_TIMEOUT_S:.0f} s; the CSV may be incomplete") from None
        if code != 0:
            raise SinkError(f"{self.path}: the CSV writer exited with code {code}; "
                            f"the CSV may be incomplete")


def open_sink(csv_path: Path, columns: int) -> InlineSink | ProcessSink:
    """A writer process where one can be started, else inline."""
    if sys.executable:
        try:
            return ProcessSink(csv_path, columns)
        except OSError:
            pass   # e.g. no process creation allowed: same rows, written here
    return InlineSink(csv_path, columns)
