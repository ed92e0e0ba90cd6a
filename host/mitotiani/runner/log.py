"""The log of one run, written as it runs.

Three files per run, side by side:
  <run>.meta.json     written first: config, seed, versions, robot names (what repeats it)
  <run>.bin           one float64 record per robot per camera frame (runner.records),
                      each frame written and flushed in one call as it comes
  <run>.events.jsonl  marker lost/found, link dropped/reconnected, interrupt, end

The records are all numbers (robot by index, NaN when not measured), copied as raw bytes,
so a deterministic run gives a bit-identical log and the run loop never formats a float.
`read_run` is the one reader; the report exports each log as CSV and Parquet (report.export).
"""
from __future__ import annotations

import json
import platform
import subprocess
from dataclasses import dataclass
from pathlib import Path
from typing import Any
from collections.abc import Iterable

import numpy as np

from mitotiani.runner.records import RecordsError, RecordWriter, read_records

COLUMNS = (
    "t", "stage", "robot",
    "xd", "yd", "vxd", "vyd",              # desired point and its velocity (eq. 13-14)
    "x", "y", "theta", "seen",             # measured control point and heading; seen = 0/1
    "ex", "ey", "err",                     # e = xi - xi_D and its norm
    "ux", "uy",                            # controller output (eq. 2)
    "wl_cmd", "wr_cmd", "stopped",         # wheel setpoints sent; stopped = 1 when held
    "link_ok", "speed_l", "speed_r", "status", "ack_seq",   # link and latest telemetry
    "rtt_ms", "setpoints_sent", "telemetry_rx", "rx_rejected", "drops", "reconnects",
)
STAGE_CONVERGE, STAGE_TRACK = 0, 1
_INDEX = {c: i for i, c in enumerate(COLUMNS)}
_ROBOT = _INDEX["robot"]


def versions() -> dict[str, Any]:
    """Versions of everything that shapes a run's result."""
    import cv2
    import scipy
    import serial

    import mitotiani
    out: dict[str, Any] = {
        "mitotiani": mitotiani.__version__, "python": platform.python_version(),
        "numpy": np.__version__, "scipy": scipy.__version__, "opencv": cv2.__version__,
        "pyserial": serial.__version__, "git_commit": _git_commit(),
    }
    try:
        from mitotiani import protocol
        out["protocol_version"] = protocol.PROTOCOL_VERSION
        out["protocol_fingerprint"] = f"0x{protocol.FINGERPRINT:08X}"
    except ImportError:  # the generated module is absent only in a broken checkout
        out["protocol_fingerprint"] = None
    return out


def _git_commit() -> str | None:
    here = Path(__file__).resolve().parent
    try:
        res = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True,
                             text=True, timeout=5)
    except (OSError, subprocess.SubprocessError):
        return None
    return res.stdout.strip() or None if res.returncode == 0 else None


class RunLog:
    """Writer of one run's files; use as a context manager so the files are always closed."""

    def __init__(self, out_dir: str | Path, run_name: str):
        self.dir = Path(out_dir)
        self.dir.mkdir(parents=True, exist_ok=True)
        self.name = run_name
        self.records_path = records_path(self.dir, run_name)
        self.events_path = self.dir / f"{run_name}.events.jsonl"
        self.meta_path = self.dir / f"{run_name}.meta.json"
        # Opened here, so that a directory we cannot write fails now, with its name.
        self._records = RecordWriter(self.records_path, COLUMNS)
        self._events = open(self.events_path, "w")
        self.rows = 0
        self._robots = np.arange(0)       # the robot column, kept while n stays

    def write_meta(self, meta: dict[str, Any]) -> None:
        self.meta_path.write_text(json.dumps(meta, indent=2, sort_keys=True, default=str) + "\n")

    def frame(self, columns: dict[str, np.ndarray | float]) -> None:
        """One camera frame: every column is a scalar (same for all robots) or an (n,) array."""
        n = max(np.size(v) for v in columns.values())
        table = np.full((n, len(COLUMNS)), np.nan)
        for name, value in columns.items():
            table[:, _INDEX[name]] = value
        self.frame_table(table)

    def frame_table(self, table: np.ndarray) -> None:
        """One camera frame as an (n, len(COLUMNS)) array in COLUMNS order (robot filled in),
        written before it returns: the caller may fill the same array for the next frame."""
        n = len(table)
        if len(self._robots) != n:
            self._robots = np.arange(n)
        table[:, _ROBOT] = self._robots
        self._records.write(table)
        self.rows += n

    def event(self, t: float, kind: str, robot: str | None = None, **detail: Any) -> None:
        record = {"t": round(float(t), 6), "kind": kind, "robot": robot, **detail}
        self._events.write(json.dumps(record, sort_keys=True, default=str) + "\n")
        self._events.flush()

    def close(self) -> None:
        """Close both files."""
        try:
            self._records.close()
        finally:
            self._events.close()

    def __enter__(self) -> RunLog:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def records_path(folder: str | Path, run_name: str) -> Path:
    return Path(folder) / f"{run_name}.bin"


@dataclass
class RunData:
    """A run log read back: arrays over (frame, robot)."""
    name: str
    meta: dict
    robots: list[str]
    t: np.ndarray            # (T,)
    table: np.ndarray        # (T, n, len(COLUMNS))
    events: list[dict]
    path: Path | None = None   # the records file it was read from
    torn_bytes: int = 0        # bytes of an incomplete final frame, left out (a kill)

    def col(self, name: str) -> np.ndarray:
        return self.table[:, :, _INDEX[name]]

    @property
    def rows(self) -> np.ndarray:
        """(T * n, len(COLUMNS)): one row per robot per frame, as the log stores them."""
        return self.table.reshape(-1, len(COLUMNS))

    @property
    def desired(self) -> np.ndarray:
        return self.table[:, :, [_INDEX["xd"], _INDEX["yd"]]]

    @property
    def measured(self) -> np.ndarray:
        return self.table[:, :, [_INDEX["x"], _INDEX["y"]]]

    @property
    def err(self) -> np.ndarray:
        return self.col("err")

    @property
    def stage(self) -> np.ndarray:
        return self.table[:, 0, _INDEX["stage"]]


class LogError(ValueError):
    """A log file that cannot be read back."""


def read_run(folder_or_file: str | Path, run_name: str | None = None) -> RunData:
    """Read `<run>.bin`, `<run>.meta.json` and `<run>.events.jsonl` back (the folder and
    the run's name, or the path of its .bin). Whole frames only: an incomplete final frame
    (the host was killed while writing it) is left out and counted in `torn_bytes`."""
    path = Path(folder_or_file)
    bin_path = records_path(path, run_name) if run_name else path
    name = bin_path.name.removesuffix(".bin")
    meta_path = bin_path.with_name(f"{name}.meta.json")
    if not bin_path.is_file() or not meta_path.is_file():
        raise LogError(f"run {name!r}: {bin_path} or {meta_path} is missing")
    meta = json.loads(meta_path.read_text())
    robots = list(meta.get("robots", []))
    try:
        records = read_records(bin_path)
    except RecordsError as exc:
        raise LogError(str(exc)) from exc
    if records.columns != COLUMNS:
        raise LogError(f"{bin_path}: unexpected columns {list(records.columns[:5])}...")
    flat = records.rows
    n = len(robots) or (int(flat[:, _INDEX["robot"]].max()) + 1 if flat.size else 0)
    frames = flat.shape[0] // n if n else 0
    table = flat[: frames * n].reshape(frames, n, len(COLUMNS)) if n else np.empty((0, 0, len(COLUMNS)))
    torn = records.torn_bytes + (flat.shape[0] - frames * n) * flat.itemsize * len(COLUMNS)
    events_path = bin_path.with_name(f"{name}.events.jsonl")
    events = [json.loads(line) for line in _lines(events_path)]
    return RunData(name, meta, robots, table[:, 0, 0] if frames else np.empty(0), table, events,
                   bin_path, torn)


def _lines(path: Path) -> Iterable[str]:
    """The complete lines: a line cut by a kill has no newline yet and is left out."""
    if path.is_file():
        yield from (line for line in path.read_text().split("\n")[:-1] if line.strip())
