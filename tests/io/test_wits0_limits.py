"""Issue 14: WITS0 input past the parser's limits is a counted, skipped bad record, never a
traceback: a capture row of '[' + 100,000 '-' + '1]' (a MemoryError in ast.literal_eval), rows
that are not a list of string literals, over-long rows and lines; and a frame stamped in 2098
on a live feed does not become the record's last time (which dropped the good frames after it)."""

import pytest

from drilltwin.io.channels import Frame
from drilltwin.io.wits0 import (MAX_AHEAD_S, MAX_CAPTURE_ROW_CHARS, ParseReport, Wits0Decoder, encode_frame,
                                parse_lines, read_capture_lines)

T0 = 1_700_000_000.0
GOOD = "['&&', '01083000.5', '!!', '']"


def _capture(tmp_path, rows):
    path = tmp_path / "capture.wits"
    path.write_text("".join(f"{row}\r\n{i}\r\n" for i, row in enumerate(rows, 1)))
    return path


def test_a_deeply_nested_capture_row_is_a_counted_bad_record(tmp_path):
    path = _capture(tmp_path, [GOOD, "[" + "-" * 100_000 + "1]", GOOD])
    report = ParseReport()
    lines = list(read_capture_lines(path, report))
    assert lines == ["&&", "01083000.5", "!!"] * 2
    assert report.lines_rejected == {"bad_capture_row": 1}
    assert report.lines == 1


@pytest.mark.parametrize("row", [
    "[" + "-" * 100 + "1]",                  # not a string
    "['&&', 1]",                             # a number in the list
    "['&&' '!!']",                           # no comma
    "['&&', '!!'",                           # not closed
    "['&&', __import__('os').getcwd()]",     # code, not a literal
    "[[['&&']]]",                            # nested lists
    "['" + "x" * (MAX_CAPTURE_ROW_CHARS + 1) + "']",
])
def test_rows_that_are_not_a_list_of_string_literals_are_skipped(tmp_path, row):
    report = ParseReport()
    assert list(read_capture_lines(_capture(tmp_path, [row, GOOD]), report)) == ["&&", "01083000.5", "!!"]
    assert report.lines_rejected == {"bad_capture_row": 1}


def test_string_literals_of_a_capture_row_keep_their_escapes(tmp_path):
    path = _capture(tmp_path, ["['&&', \"0112it's\", '0113\\t1', '!!', '']"])
    assert list(read_capture_lines(path)) == ["&&", "0112it's", "0113\t1", "!!"]


def test_an_overlong_line_given_as_text_is_rejected_like_one_from_the_socket():
    report = ParseReport()
    frames = list(parse_lines(["&&", "0108" + "1" * 100_000, "01083000.5", "!!"], report=report, clock=lambda: T0))
    assert [f.values for f in frames] == [{"bit_depth": 3000.5}]
    assert report.lines_rejected == {"line_too_long": 1}
    assert report.unaccounted() == (0, 0)


def _wire(t, depth):
    return encode_frame(Frame(t, {"bit_depth": depth})).encode()


def test_a_frame_far_ahead_of_the_live_clock_is_passed_on_and_does_not_hold_back_the_next():
    """Before: the 2099 frame became record 01's last time; the next four were dropped as out of order."""
    decoder = Wits0Decoder(clock=lambda: T0 + 2.5)
    out = []
    for t, depth in ((T0, 3000.0), (4_070_908_800.0, 3000.1), (T0 + 1, 3000.2), (T0 + 2, 3000.3)):  # 2099-01-01
        out += decoder.feed(_wire(t, depth))
    assert [f.time_s for f in out] == [T0, 4_070_908_800.0, T0 + 1, T0 + 2]
    assert not decoder.report.frames_dropped and decoder.report.unaccounted() == (0, 0)
    within = Wits0Decoder(clock=lambda: T0)           # up to a day ahead is the record's clock
    for t in (T0 + MAX_AHEAD_S, T0 + 1):
        within.feed(_wire(t, 1.0))
    assert within.report.frames_dropped == {"out_of_order": 1}
