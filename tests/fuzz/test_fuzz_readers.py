"""Fuzz of the log readers through their entry point `drilltwin.io.read.read_log`, on files
written to a temporary folder: CSV, LAS and WITSML built from plausible parts and then broken
(random bytes, mutated or repeated header names, huge lines and numbers, NaN/inf/1e308 values,
truncation). A reader either returns a log with at least one row or raises its documented
error, a one-line ValueError naming the file; never anything else, and never in more than 2 s.

2,540 cases in all (hypothesis, derandomized so that a CI run is repeatable).
"""

import math
import tempfile
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from case_timer import bounded
from hypothesis import strategies as st

from drilltwin.io.read import read_log
from drilltwin.io.witsml import NAMESPACE

LIMIT_S = 2.0
COMMON = dict(deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow,
                                                                      HealthCheck.data_too_large])
FOLDER = Path(tempfile.mkdtemp(prefix="fuzz-readers-"))

NAMES = ["time", "MD (m)", "Hole Depth (m)", "Bit Depth (m)", "WOB (kN)", "WOB klbf", "SWOB (t)", "ROP (m/h)",
         "ROP ft/h", "RPM", "Torque (kN.m)", "SPP (psi)", "Flow In (L/min)", "Bit Size (in)", "Gamma Ray (gAPI)",
         "TVD (m)", "WOB (blorbs)", "", "x", "Mud Weight (sg)", "hole_depth_ft", "Temperature In (degC)"]
MNEMONICS = ["DEPT", "DMEA", "WOB", "SWOB", "ROP", "ROPA", "RPM", "TQA", "SPPA", "BS", "GR", "TIME", "FOO"]
UNITS = ["M", "FT", "KN", "KLBF", "M/H", "RPM", "KN.M", "PSI", "IN", "GAPI", "S", "", "BLORBS", "MIN"]
HUGE = "9" * 140_000


def cells():
    """One CSV/LAS/WITSML cell: numbers (incl. NaN, inf, 1e308, -0), times, text, empties, a
    huge number now and then."""
    numbers = st.floats(allow_nan=True, allow_infinity=True).map(repr)
    return st.one_of(numbers, st.integers(-10**30, 10**30).map(str),
                     st.sampled_from(["", "nan", "NaN", "inf", "-inf", "1e308", "-1e308", "-0", "-999.25", "1_000",
                                      "2024-01-01T00:00:00Z", "2024-13-45T99:99:99", "yesterday", "12,5", HUGE]),
                     st.text(max_size=12))


def _write(name: str, data: bytes) -> Path:
    path = FOLDER / name
    path.write_bytes(data)
    return path


def check(path: Path) -> None:
    """read_log returns a usable log or raises a one-line ValueError naming the file, in time."""
    start = time.monotonic()
    try:
        with bounded(f"reading {path.name}"):
            log = read_log(path)
    except ValueError as exc:
        message = str(exc)
        assert not isinstance(exc, UnicodeError), repr(exc)
        assert "\n" not in message and path.name in message, message
    else:
        assert len(log) >= 1
        for ch, values in log.values.items():
            assert not any(math.isnan(v) for v in values[log.valid[ch]]), ch   # a valid value is a number
    assert time.monotonic() - start < LIMIT_S


def _mutate(data: bytes, edits) -> bytes:
    """Apply (position fraction, kind, payload) edits: overwrite, insert, truncate."""
    for where, kind, payload in edits:
        at = int(where * len(data))
        if kind == "truncate":
            data = data[:at]
        elif kind == "insert":
            data = data[:at] + payload + data[at:]
        else:
            data = data[:at] + payload + data[at + len(payload):]
    return data


EDITS = st.lists(st.tuples(st.floats(0, 1), st.sampled_from(["truncate", "insert", "overwrite"]),
                           st.one_of(st.binary(max_size=8), st.sampled_from([b",", b"\n", b"\r", b'"', b"\x00",
                                                                             b"\xff\xfe", b"~A", b"<", b"&#0;"]))),
                 max_size=3)


@settings(max_examples=900, **COMMON)
@given(header=st.lists(st.sampled_from(NAMES), min_size=1, max_size=7),
       rows=st.lists(st.lists(cells(), min_size=1, max_size=8), max_size=12), edits=EDITS)
def test_csv(header, rows, edits):
    text = "\n".join([",".join(f'"{h}"' if "," in h else h for h in header)] + [",".join(r) for r in rows])
    check(_write("fuzz.csv", _mutate(text.encode("utf-8", "surrogatepass"), edits)))


def _las(curves, rows, wrap: str) -> str:
    head = f"~Version\nVERS. 2.0 :\nWRAP. {wrap} :\n~Well\nNULL. -999.25 :\nWELL. fuzz :\n~Curve\n"
    return head + "".join(f"{m}.{u} : curve\n" for m, u in curves) + "~A\n" + "\n".join(" ".join(r) for r in rows)


@settings(max_examples=760, **COMMON)
@given(curves=st.lists(st.tuples(st.sampled_from(MNEMONICS), st.sampled_from(UNITS)), min_size=1, max_size=6),
       rows=st.lists(st.lists(cells().filter(lambda c: c.strip() and " " not in c), min_size=1, max_size=7),
                     max_size=10),
       wrap=st.sampled_from(["NO", "YES", "MAYBE"]), edits=EDITS)
def test_las(curves, rows, wrap, edits):
    check(_write("fuzz.las", _mutate(_las(curves, rows, wrap).encode("utf-8", "surrogatepass"), edits)))


def _witsml(mnemonics, units, rows, index_type, index_curve) -> str:
    data = "".join(f"<data>{','.join(r)}</data>" for r in rows)
    return (f'<?xml version="1.0" encoding="UTF-8"?><logs xmlns="{NAMESPACE}" version="1.4.1.1">'
            f'<log uid="L1"><name>fuzz</name><indexType>{index_type}</indexType><indexCurve>{index_curve}</indexCurve>'
            f"<logData><mnemonicList>{','.join(mnemonics)}</mnemonicList><unitList>{','.join(units)}</unitList>"
            f"{data}</logData></log></logs>")


@settings(max_examples=760, **COMMON)
@given(mnemonics=st.lists(st.sampled_from(MNEMONICS), min_size=1, max_size=6),
       units=st.lists(st.sampled_from(UNITS + ["m", "klbf", "rpm"]), min_size=1, max_size=6),
       rows=st.lists(st.lists(cells().map(lambda c: c.replace("<", "").replace("&", "")), min_size=1, max_size=7),
                     max_size=10),
       index_type=st.sampled_from(["measured depth", "date time", "elapsed time", ""]),
       index_curve=st.sampled_from(MNEMONICS), edits=EDITS)
def test_witsml(mnemonics, units, rows, index_type, index_curve, edits):
    text = _witsml(mnemonics, units, rows, index_type, index_curve)
    check(_write("fuzz.xml", _mutate(text.encode("utf-8", "surrogatepass"), edits)))


@pytest.mark.parametrize("suffix", [".csv", ".las", ".xml"])
@settings(max_examples=40, **COMMON)
@given(data=st.binary(max_size=600))
def test_random_bytes(suffix, data):
    check(_write(f"bytes{suffix}", data))
