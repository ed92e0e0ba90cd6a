"""The run log's CSV writer process: same bytes as formatting in-process, exact floats,
torn frames dropped, failures reported."""
from __future__ import annotations

import io
import struct
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from hypothesis.extra.numpy import arrays

from mitotiani.runner import csv_writer
from mitotiani.runner.csv_sink import InlineSink, ProcessSink, SinkError

COLUMNS = 5
tables = st.integers(1, 6).flatmap(lambda n: arrays(
    np.float64, (n, COLUMNS), elements=st.floats(allow_nan=True, allow_infinity=True)))


@settings(max_examples=15, deadline=None)
@given(frames=st.lists(tables, min_size=1, max_size=8))
def test_process_writes_the_bytes_inline_writes_and_floats_round_trip(tmp_path_factory, frames):
    d = tmp_path_factory.mktemp("sink")
    paths = {}
    for cls in (InlineSink, ProcessSink):
        paths[cls] = d / f"{cls.__name__}.csv"
        sink = cls(paths[cls], COLUMNS)
        for table in frames:
            sink.write(table)
        sink.close()
    text = paths[ProcessSink].read_text()
    assert text == paths[InlineSink].read_text()
    back = np.array([[float(v) for v in line.split(",")] for line in text.splitlines()])
    want = np.concatenate(frames)
    assert back.shape == want.shape
    nan = np.isnan(want)
    assert np.array_equal(np.isnan(back), nan)
    # bit-exact (-0.0 and subnormals included)
    assert np.array_equal(back[~nan].view(np.int64), want[~nan].view(np.int64))

def _wire(table: np.ndarray) -> bytes:
    return struct.pack("<I", len(table)) + np.ascontiguousarray(table).tobytes()


def test_a_frame_cut_short_is_dropped(tmp_path):
    whole = np.arange(2 * COLUMNS, dtype=float).reshape(2, COLUMNS) + 0.5
    torn = _wire(whole * 3)[:-3]               # the host died in the middle of a frame
    out = tmp_path / "x.csv"
    csv_writer.run(str(out), COLUMNS, io.BytesIO(_wire(whole) + torn))
    rows = out.read_text().splitlines()
    assert len(rows) == 2
    assert [float(v) for v in rows[1].split(",")] == list(whole[1])


def test_a_writer_that_cannot_open_its_file_is_reported_at_close(tmp_path):
    sink = ProcessSink(tmp_path / "no such dir" / "x.csv", COLUMNS)
    with pytest.raises(SinkError, match=r"no such dir.*(exited with code|has stopped)"):
        for _ in range(50):                    # writes may fail already: the pipe closes
            sink.write(np.zeros((1, COLUMNS)))
        sink.close()
