"""The run log's binary records: exact float64 round trip, a torn final frame dropped and
counted, CSV and Parquet exports equal to the log, failures named."""
from __future__ import annotations

import numpy as np
import pyarrow as pa
import pyarrow.csv as pa_csv
import pyarrow.parquet as pq
import pytest
from hypothesis import given, settings, strategies as st
from hypothesis.extra.numpy import arrays

from mitotiani.report.export import export_run
from mitotiani.runner.log import COLUMNS, LogError, RunLog, read_run
from mitotiani.runner.records import RecordWriter, read_records

ROBOTS = 3
any_float = st.floats(allow_nan=True, allow_infinity=True, allow_subnormal=True)
frames = st.lists(arrays(np.float64, (ROBOTS, len(COLUMNS)), elements=any_float),
                  min_size=1, max_size=6)


def _same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    """Equal to the bit, NaN included (every NaN the log writes is a copy of its input)."""
    return a.shape == b.shape and np.array_equal(a.view(np.int64), b.view(np.int64))


def _numbers(table) -> np.ndarray:
    assert table.column_names == list(COLUMNS)
    return np.column_stack([c.to_numpy() for c in table.columns]).astype(np.float64)


def _log(folder, tables) -> None:
    with RunLog(folder, "r") as log:
        log.write_meta({"robots": [f"r{i}" for i in range(ROBOTS)]})
        for table in tables:
            log.frame_table(table.copy())


def _with_robot_index(tables) -> np.ndarray:
    want = np.concatenate(tables)
    want[:, COLUMNS.index("robot")] = np.tile(np.arange(ROBOTS), len(tables))
    return want


@settings(max_examples=15, deadline=None)
@given(rows=arrays(np.float64, st.tuples(st.integers(0, 8), st.integers(1, 6)),
                   elements=any_float))
def test_records_round_trip_to_the_bit(tmp_path_factory, rows):
    path = tmp_path_factory.mktemp("rec") / "x.bin"
    writer = RecordWriter(path, [f"c{i}" for i in range(rows.shape[1])])
    writer.write(rows)
    writer.close()
    back = read_records(path)
    assert back.columns == tuple(f"c{i}" for i in range(rows.shape[1]))
    assert _same_bits(back.rows, rows) and back.torn_bytes == 0


def _check_log_and_exports(folder, tables) -> None:
    _log(folder, tables)
    run = read_run(folder, "r")
    want = _with_robot_index(tables)
    assert run.table.shape == (len(tables), ROBOTS, len(COLUMNS))
    assert _same_bits(run.rows, want) and run.torn_bytes == 0
    paths = export_run(run)
    assert paths["csv"].read_text().split("\n", 1)[0] == ",".join(COLUMNS)
    floats = pa_csv.ConvertOptions(column_types={c: pa.float64() for c in COLUMNS})
    from_csv = _numbers(pa_csv.read_csv(paths["csv"], convert_options=floats))
    from_parquet = _numbers(pq.read_table(paths["parquet"]))
    assert _same_bits(from_parquet, want)
    # text keeps every float's value and sign; a NaN's payload is not text's to keep
    nan = np.isnan(want)
    assert np.array_equal(np.isnan(from_csv), nan)
    assert _same_bits(from_csv[~nan], want[~nan])


@settings(max_examples=10, deadline=None)
@given(tables=frames)
def test_a_run_log_reads_back_exactly_and_exports_the_same_values(tmp_path_factory, tables):
    _check_log_and_exports(tmp_path_factory.mktemp("run"), tables)


def test_exports_keep_the_awkward_floats(tmp_path):
    awkward = [-0.0, 5e-324, -np.inf, np.inf, np.nan, 1e22, 0.1, 1 / 3, 1.0, -1e-300]
    table = np.resize(np.array(awkward), (ROBOTS, len(COLUMNS)))
    _check_log_and_exports(tmp_path, [table, -table])


@settings(max_examples=20, deadline=None)
@given(cut=st.integers(1, ROBOTS * len(COLUMNS) * 8 - 1))
def test_a_final_frame_cut_anywhere_is_dropped_and_counted(tmp_path_factory, cut):
    folder = tmp_path_factory.mktemp("torn")
    tables = [np.full((ROBOTS, len(COLUMNS)), k + 0.5) for k in range(4)]
    _log(folder, tables)
    path = folder / "r.bin"
    path.write_bytes(path.read_bytes()[:-cut])     # the host was killed writing frame 4
    run = read_run(folder, "r")
    assert run.table.shape[0] == 3
    assert _same_bits(run.rows, _with_robot_index(tables[:3]))
    assert run.torn_bytes == ROBOTS * len(COLUMNS) * 8 - cut


def test_events_keep_only_complete_lines(tmp_path):
    _log(tmp_path, [np.zeros((ROBOTS, len(COLUMNS)))])
    events = tmp_path / "r.events.jsonl"
    events.write_text('{"kind": "start", "t": 0.0}\n{"kind": "mark')   # cut by a kill
    assert [e["kind"] for e in read_run(tmp_path, "r").events] == ["start"]


def test_a_file_of_another_format_is_refused_naming_it(tmp_path):
    _log(tmp_path, [np.zeros((ROBOTS, len(COLUMNS)))])
    (tmp_path / "r.bin").write_text("t,stage,robot\n0,0,0\n")
    with pytest.raises(LogError, match=r"r\.bin: not a mitotiani-records file"):
        read_run(tmp_path, "r")


def test_a_log_that_cannot_be_written_fails_at_once_naming_it(tmp_path):
    with pytest.raises(OSError, match="no such dir"):
        RecordWriter(tmp_path / "no such dir" / "x.bin", ["a"])
