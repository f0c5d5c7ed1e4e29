"""Fuzzing the WITS0 parser with arbitrary input (hypothesis, 1,900 cases in all, each under 2 s):
bytes from a socket in any chunks, text lines, and capture-file rows.

Properties: nothing raises but the capture reader's documented ValueError (a wrong frame
counter); every line and frame is accounted for in the parse report; every frame that comes out
has a finite time and finite values inside their channel's range; a capture row that is a
list of strings gives back exactly those strings. (tests/io/test_wits0_fuzz.py mutates valid
frames; this file feeds input that need not look like WITS0 at all.)
"""

import math

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from drilltwin.io.channels import CHANNELS
from drilltwin.io.wits0 import ParseReport, Wits0Decoder, parse_lines, read_capture_lines

T0 = 1_700_000_000.0
CASE = dict(deadline=2000, derandomize=True, database=None, suppress_health_check=[HealthCheck.too_slow])

# pieces that a WITS0 stream is made of, for input that sometimes gets far into the parser
PIECES = [b"&&", b"!!", b"\r\n", b"\n", b"0108", b"0110", b"0113", b"0116", b"0104", b"0105", b"0106", b"0199",
          b"1108", b"2024-02-29 12:00:00", b"2099-12-31 23:59:59", b"20240229", b"991231", b"120000", b"235960",
          b"6707.1", b"-1", b"1e308", b"nan", b"inf", b"1_0", b" ", b"\t", b"\x00", b"\xff", b"9" * 5000]
STREAM = st.lists(st.one_of(st.binary(max_size=40), st.sampled_from(PIECES)), max_size=80).map(b"".join)
LINE_TEXT = st.text(st.characters(codec="utf-8"), max_size=60)
ROW_TEXT = st.text(st.characters(codec="utf-8", exclude_characters="\r\n"), max_size=120)


def _check_frames(frames, report):
    for f in frames:
        assert math.isfinite(f.time_s) and f.values
        for name, v in f.values.items():
            ch = CHANNELS[name]
            assert math.isfinite(v) and ch.low <= v <= ch.high, (name, v)
    assert report.unaccounted() == (0, 0)


@settings(max_examples=800, **CASE)
@given(STREAM, st.lists(st.integers(1, 200), max_size=20), st.booleans())
def test_any_bytes_in_any_chunks_never_raise_and_are_accounted_for(data, cuts, clocked):
    decoder = Wits0Decoder(clock=(lambda: T0) if clocked else None, max_line_bytes=256)
    frames, at = [], 0
    for n in cuts:
        frames += decoder.feed(data[at:at + n])
        at += n
    frames += decoder.feed(data[at:])
    frames += decoder.end_stream()
    _check_frames(frames, decoder.report)


@settings(max_examples=400, **CASE)
@given(st.lists(st.one_of(LINE_TEXT, st.sampled_from([p.decode("latin-1") for p in PIECES])), max_size=60))
def test_any_text_lines_never_raise_and_are_accounted_for(lines):
    report = ParseReport()
    frames = list(parse_lines(lines, report=report, clock=lambda: T0))
    _check_frames(frames, report)


@settings(max_examples=400, **CASE)
@given(st.lists(st.one_of(ROW_TEXT, st.sampled_from(["[", "]", "['&&', '!!']", "[" + "-" * 2000 + "1]", "['\\",
                                                     "['\\U0011ffff']", "['\\x4']", "[''", "1", "0"])),
                max_size=12))
def test_any_capture_rows_are_records_bad_records_or_a_counter_error(tmp_path_factory, rows):
    path = tmp_path_factory.getbasetemp() / "fuzz_rows.wits"
    path.write_text("\n".join(rows), encoding="utf-8", errors="surrogatepass")
    report = ParseReport()
    try:
        lines = list(read_capture_lines(path, report))
    except ValueError as exc:           # the reader's one documented error
        assert "frame counter" in str(exc)
        return
    assert all(isinstance(line, str) for line in lines)
    assert set(report.lines_rejected) <= {"bad_capture_row"}


@settings(max_examples=300, **CASE)
@given(st.lists(st.lists(st.text(max_size=30), max_size=8), max_size=6))
def test_a_capture_row_that_is_a_list_of_strings_gives_back_those_strings(tmp_path_factory, records):
    path = tmp_path_factory.getbasetemp() / "fuzz_records.wits"
    path.write_text("".join(f"{items!r}\r\n{i}\r\n" for i, items in enumerate(records, 1)), encoding="utf-8",
                    errors="surrogatepass")
    report = ParseReport()
    want = [line for items in records for line in (items[:-1] if items and items[-1] == "" else items)]
    assert list(read_capture_lines(path, report)) == want
    assert not report.lines_rejected
