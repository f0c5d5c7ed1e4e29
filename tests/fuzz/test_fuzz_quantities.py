"""Fuzz of quantity text (issue 14): parse_quantity on every kind, every command-line quantity
option (found in the cli sources, through common.quantity with that option's kind) and a
command run through CliRunner. The only outcomes are an SI float that is finite, a
QuantityError or a clean exit 2; each case ends within CASE_S (a hard timer, so a hang fails
the case instead of stalling the run). 3,300 cases."""

from __future__ import annotations

import math
import re
from pathlib import Path

import pytest
import typer
from hypothesis import HealthCheck, given, settings
from case_timer import bounded
from hypothesis import strategies as st
from typer.testing import CliRunner

from drilltwin.cli import app
from drilltwin.cli.common import quantity
from drilltwin.units import KINDS, QuantityError, parse_quantity

"""Longest one case may take [s]."""
FUZZ = settings(deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True)
"""deadline=None: the hard per-case timer (CASE_S) bounds each case instead."""
CLI = Path(__file__).resolve().parents[2] / "src" / "drilltwin" / "cli"
OPTIONS = sorted({(m["kind"], m["field"]) for path in CLI.glob("*.py")
                  for m in re.finditer(r'quantity\([^,()]+, "(?P<kind>\w+)", "(?P<field>--[\w-]+)"', path.read_text())})
"""(kind, option) of every command-line quantity option."""

UNITS = ["m", "ft", "in", "mm", "kN", "N", "lbf", "klbf", "t", "tf", "kgf", "MPa", "psi", "bar", "Pa", "rpm",
         "rad/s", "rad/s^2", "rpm/s", "s", "ms", "min", "h", "m/h", "ft/h", "m/s", "sg", "ppg", "g/cm3", "kg/m3",
         "gpm", "L/min", "m3/h", "kN*m", "kN·m", "ft-lbf", "kN.m", "cP", "lbf/100ft2", "lb/ft", "psi/ft", "kN/s",
         "Hz", "degC", "kNN", "furlong", "inf", "nan", "e", "_", "µm"]
NUMBERS = st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr), st.integers().map(str),
                    st.sampled_from(["1e308", "1e309", "-0", ".5", "5.", "1e", "10**10**10", "9" * 400, "0x10",
                                     "1_000", "(2)", "--1", "+-1"]))
PIECES = st.one_of(NUMBERS, st.sampled_from(UNITS),
                   st.sampled_from(["*", "/", "**", "^", "(", ")", " ", "-", "+", ".", "·", "[/x]", ",", "**10",
                                    "**-3", "**3", "2", "3", "e5"]))
TEXT = st.one_of(
    st.tuples(NUMBERS, st.sampled_from(UNITS)).map(" ".join),         # mostly valid: a number and a unit
    st.lists(PIECES, max_size=12).map("".join),                         # grammar pieces in any order
    st.text(max_size=40),                                               # any characters
    st.text(alphabet="0123456789.eE+-*/^() mNkrpsft", max_size=60),     # the grammar's own alphabet
)


def test_every_option_is_found():
    assert len(OPTIONS) >= 30 and ("angular_speed", "--speed") in OPTIONS and ("force", "--wob") in OPTIONS


@settings(FUZZ, max_examples=1500)
@given(text=TEXT, kind=st.sampled_from(sorted(KINDS)))
def test_parse_quantity_gives_a_finite_float_or_a_quantity_error(text, kind):
    with bounded(repr(text)):
        try:
            value = parse_quantity(text, kind, "x")
        except QuantityError as exc:
            assert str(exc).startswith("x = ") and len(str(exc)) < 400
        else:
            assert math.isfinite(value)


@settings(FUZZ, max_examples=1500)
@given(text=TEXT, option=st.sampled_from(OPTIONS))
def test_every_cli_quantity_option_gives_a_float_or_exit_2(text, option):
    kind, field = option
    with bounded(f"{field} {text!r}"):
        try:
            value = quantity(text, kind, field, 0.0)
        except typer.Exit as exc:
            assert exc.exit_code == 2
        else:
            assert math.isfinite(value)


@pytest.fixture(scope="module")
def runner():
    return CliRunner()


@settings(FUZZ, max_examples=300)
@given(text=TEXT)
def test_a_command_with_a_fuzzed_option_exits_cleanly(runner, text):
    """solids is the cheapest command with quantity options; a value it takes runs it."""
    with bounded(f"solids --rop {text!r}"):
        res = runner.invoke(app, ["solids", "--rop", text, "--bit", "8.5 in", "--json"])
    assert res.exit_code in (0, 2), (text, res.output, res.exception)
    assert res.exception is None or isinstance(res.exception, SystemExit), (text, res.exception)
