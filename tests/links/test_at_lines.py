"""The HC-05 answer parser: any line ends, padding and chunking give the same lines, in the
reader and through a session reading a port."""
from __future__ import annotations

from hypothesis import given
from hypothesis import strategies as st

from mitotiani.links.at_lines import AtLineReader, parse_answer
from mitotiani.links.hc05 import AtSession

# Answer text as a module sends it: printable, no line ends, no padding of its own.
_text = st.text(st.characters(min_codepoint=0x21, max_codepoint=0x7E), min_size=1, max_size=12)
_line = st.lists(_text, min_size=1, max_size=3).map(" ".join)
_line_end = st.sampled_from([b"\r\n", b"\n", b"\r", b"\n\r", b"\r\n\r\n"])
_pad = st.sampled_from([b"", b" ", b"  ", b"\t", b" \t "])


@st.composite
def _stream(draw):
    """(lines, the bytes a module might send for them, where to cut those bytes)."""
    lines = draw(st.lists(_line, min_size=1, max_size=6))
    data = b"".join(draw(_pad) + line.encode() + draw(_pad) + draw(_line_end) for line in lines)
    cuts = sorted(draw(st.lists(st.integers(0, len(data)), max_size=8)))
    return lines, data, cuts


@given(_stream())
def test_lines_survive_any_line_end_padding_and_chunking(stream):
    lines, data, cuts = stream
    reader = AtLineReader()
    got = []
    for start, end in zip([0] + cuts, cuts + [len(data)]):
        got += reader.feed(data[start:end])
    assert got == lines
    assert reader.pending == b""


@given(_line)
def test_a_line_is_held_back_until_its_line_end(line):
    reader = AtLineReader()
    assert reader.feed(line.encode()) == []
    assert reader.feed(b"\r\n") == [line]


@given(st.text(st.characters(min_codepoint=0x21, max_codepoint=0x7E), max_size=20), _pad, _pad)
def test_value_answers_give_key_and_value(value, before, after):
    answer = parse_answer((before + b"+NAME:" + value.encode() + after).decode())
    assert (answer.kind, answer.key, answer.value) == ("value", "NAME", value)
    assert not answer.final


@given(st.integers(0, 0xFF), st.sampled_from(["ERROR:({:X})", "ERROR:({:x})", "ERROR: ({:X})",
                                               "ERROR({:X})", "ERROR:( {:X} )"]), _pad)
def test_error_codes_are_read_as_hex_in_every_spelling(code, spelling, pad):
    answer = parse_answer(spelling.format(code) + pad.decode())
    assert (answer.kind, answer.code, answer.final) == ("error", code, True)


def test_ok_fail_and_unknown_lines():
    assert parse_answer("OK ").kind == "ok" and parse_answer("OK").final
    assert parse_answer("FAIL").kind == "fail"
    other = parse_answer("\xf3\x9a garbage")
    assert other.kind == "other" and not other.final


def test_noise_without_a_line_end_stays_pending():
    reader = AtLineReader()
    assert reader.feed(bytes([0xF3, 0x9A, 0x81])) == []
    assert reader.pending == bytes([0xF3, 0x9A, 0x81])


class _ChunkedPort:
    """Hands a scripted answer back in the given chunk sizes, one chunk per read."""
    baudrate = 38400

    def __init__(self, answer: bytes, sizes: list[int]):
        self.chunks, rest = [], answer
        for n in sizes:
            self.chunks.append(rest[:n])
            rest = rest[n:]
        self.chunks.append(rest)
        self.written = b""

    def write(self, data: bytes) -> int:
        self.written += data
        return len(data)

    @property
    def in_waiting(self) -> int:
        return len(self.chunks[0]) if self.chunks else 0

    def read(self, size: int = 1) -> bytes:
        return self.chunks.pop(0) if self.chunks else b""


@given(st.lists(_text, min_size=0, max_size=3), _line_end, _pad,
       st.lists(st.integers(1, 5), max_size=20))
def test_a_session_reads_values_then_ok_from_any_chunking(values, end, pad, sizes):
    answer = b"".join(b"+UART:" + v.encode() + pad + end for v in values) + b"OK" + pad + end
    port = _ChunkedPort(answer, sizes)
    got = AtSession(port, "test://chunked", timeout_s=5).command("AT+UART?")
    assert [(a.key, a.value) for a in got] == [("UART", v) for v in values]
    assert port.written == b"AT+UART?\r\n"
