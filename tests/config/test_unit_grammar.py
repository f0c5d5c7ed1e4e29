"""The restricted unit grammar of drilltwin.units: number, unit names, products, quotients and
small integer powers, under a length cap; no expression is evaluated, so nothing can hang."""

import math
import subprocess
import sys
import textwrap
import time

import pytest

from drilltwin.units import MAX_QUANTITY_CHARS, QuantityError, affine_conversion, parse_quantity, to_unit

FOOT, LBF, G0 = 0.3048, 4.4482216152605, 9.80665


@pytest.mark.parametrize("text", ["10**10**10 m", "10**10**7 m", "10**10**8 N", "(10**10)**10 m",
                                  "10^10^10 m", "2**2**2**2**2 m", "m**10**10"])
def test_towers_of_powers_are_refused_at_once(text):
    """Each of these hung or took seconds through pint's evaluator; the grammar refuses them in a
    fresh interpreter well inside the bound (the subprocess is killed at 20 s if it hangs)."""
    code = textwrap.dedent(f"""
        import time
        from drilltwin.units import QuantityError, parse_quantity
        parse_quantity("1 m", "length", "warm-up")      # builds the unit registry
        t0 = time.perf_counter()
        try:
            parse_quantity({text!r}, "length", "x")
        except QuantityError as exc:
            print(round(time.perf_counter() - t0, 3), exc)
        else:
            print("accepted")
        """)
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=20)
    assert run.returncode == 0, run.stderr
    elapsed, _, message = run.stdout.partition(" ")
    assert float(elapsed) < 0.5, run.stdout
    assert message.startswith(f"x = {text!r}: ")


@pytest.mark.parametrize("text, fragment", [
    ("10**3 m", "power"),
    ("m**4", "power"),
    ("m**-9", "power"),
    ("1 m / 0", "cannot read it as a quantity"),
    ("(1e200 m/m)**2 m", "not a finite number"),
    ("__import__('os')", "cannot read it as a quantity"),
    ("1 m)", "cannot read it as a quantity"),
    ("((1 m)", "cannot read it as a quantity"),
    ("1 m +", "cannot read it as a quantity"),
    ("1 m + 2 m", "cannot read it as a quantity"),
    ("m[/x]", "cannot read it as a quantity"),
    ("1e999 m", "not a finite number"),
    ("nan m", "not a finite number"),
])
def test_outside_the_grammar_is_a_clean_error(text, fragment):
    with pytest.raises(QuantityError) as info:
        parse_quantity(text, "length", "well.depth")
    assert str(info.value).startswith(f"well.depth = {text!r}: ")
    assert fragment in str(info.value)


def test_a_long_text_is_refused_and_shown_cut():
    text = "1 " + "m*" * 60 + "m"
    with pytest.raises(QuantityError) as info:
        parse_quantity(text, "length", "well.depth")
    assert str(info.value).startswith(f"well.depth = {repr(text)[:MAX_QUANTITY_CHARS]}... ({len(repr(text))} characters): "
                                      "cannot read it as a "
                                      f"quantity: longer than {MAX_QUANTITY_CHARS} characters")


@pytest.mark.parametrize("digits", [400, 5000])
def test_a_huge_integer_is_a_clean_error_not_an_overflow(digits):
    with pytest.raises(QuantityError, match="too large a number") as info:
        parse_quantity(10 ** digits, "length", "hole_size")
    assert len(str(info.value)) < 200


def test_a_long_number_string_is_refused_quickly():
    t0 = time.perf_counter()
    with pytest.raises(QuantityError):
        parse_quantity("9" * 100_000 + " m", "length", "x")
    assert time.perf_counter() - t0 < 0.1


@pytest.mark.parametrize("text, kind, expected", [
    ("150 kN", "force", 150e3), ("10 rad/s", "angular_speed", 10.0), ("120 rpm", "angular_speed", 4 * math.pi),
    ("8.5 in", "length", 0.2159), ("1.2 sg", "density", 1200.0), ("340 MPa", "pressure", 340e6),
    ("20 m/h", "speed", 20 / 3600), ("60 s", "time", 60.0), ("20 t", "force", 20e3 * G0),
    ("1 klbf", "force", 1e3 * LBF), ("1 ft", "length", FOOT), ("-5 in", "length", -0.127),
    ("15 lbf/100ft2", "pressure", 15 * LBF / (100 * FOOT ** 2)), ("2 m3/h", "flow_rate", 2 / 3600),
    ("1.2 g/cm3", "density", 1200.0), ("40 kN*m", "torque", 40e3), ("40 kN·m", "torque", 40e3),
    ("40 kN.m", "torque", 40e3), ("1 ft-lbf", "torque", FOOT * LBF), ("50 N*m", "torque", 50.0),
    ("100 rad/s^2", "angular_acceleration", 100.0), ("0.5 rad/s**2", "angular_acceleration", 0.5),
    ("10 kN/s", "force_rate", 1e4), ("1 MN/s", "force_rate", 1e6), ("2000 L/min", "flow_rate", 2000 / 60e3),
    ("1e3 m", "length", 1e3), ("1.5E-3 s", "time", 1.5e-3), (".5 m", "length", 0.5), ("5. m", "length", 5.0),
    ("+3 m", "length", 3.0), ("2 (m)", "length", 2.0), ("3 kg/m**3", "density", 3.0), ("1.5kN", "force", 1.5e3),
    ("12 kg m/s**2", "force", 12.0), ("1 mm/s", "speed", 1e-3), ("5 kgf", "force", 5 * G0),
])
def test_the_spellings_in_use_still_convert(text, kind, expected):
    assert parse_quantity(text, kind, "x") == pytest.approx(expected, rel=1e-12)


def test_unit_strings_of_logs_and_to_unit_use_the_same_grammar():
    assert affine_conversion("10 kN", "N") == pytest.approx((1e4, 0.0))
    assert affine_conversion("degC", "K") == pytest.approx((1.0, 273.15))
    assert affine_conversion("KFT.LBF", "N*m")[0] == pytest.approx(1e3 * FOOT * LBF)
    assert to_unit(FOOT / 3600, "ft/h") == pytest.approx(1.0)
    with pytest.raises(ValueError, match="unknown unit"):
        affine_conversion("10**10**10 m", "m")
