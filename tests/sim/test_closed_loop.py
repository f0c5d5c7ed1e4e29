"""Closed-loop runs on the full RGD plant: the scores against closed forms at steady drilling,
the violation counts of a command log, and the short sticking / no-sticking contrast of the
thesis's unstable start (100 kN, 10 rad/s; thesis chapter 3, MPC simulation) between the
fixed set point and the NMPC, both with no input, rate or envelope violation."""

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from drilltwin.app import build_case
from drilltwin.config import RigLimits, load_scenario
from drilltwin.control.envelope import Command
from drilltwin.control.nmpc import NMPCOptions
from drilltwin.control.policies import Setup, drill, make_policy
from drilltwin.physics.bit_rock import BitRock
from drilltwin.physics.drillstring import LumpedString
from drilltwin.sim.closed_loop import LoopSettings, Mismatch, count_violations, plant_physics

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "thesis_8.5in.yaml"
VIOLATIONS = ("input_violations_proposed", "rate_violations_proposed", "input_violations_applied",
              "rate_violations_applied", "envelope_refusals", "envelope_violations", "envelope_halts")


@pytest.fixture(scope="module")
def thesis():
    sc = load_scenario(EXAMPLE)
    return sc, build_case(sc)


def unstable_start(thesis, **kw):
    """The thesis's unstable start, 30 m above the base of its single layer, with the
    benchmark's ±20 % model mismatch (plant friction +20 %, damping −20 %)."""
    sc, case = thesis
    return Setup.create(sc, case, stand_m=30.0, start_depth_m=1970.0, start=Command(100e3, 10.0),
                        mismatch=Mismatch(0.2, -0.2), dt_s=5e-3, perturbation=0.02, **kw)


def test_steady_run_scores_match_the_closed_form(thesis):
    """At the stable thesis point 1 (150 kN, 15 rad/s) held from steady drilling, the bit
    drills 1 m at V0 = d0·Ω/2π, d0 = (W − σal)/(ξεa + C_aΩ/2π) (thesis Eq. 3-23), and the MSE
    at the bit is Teale's (W_b/A + ωT/(A·V), thesis Eq. 3-1) with W_b = ξεad0 + σal and
    T = a²εd0/2 + μγa·σal/2 (Eq. 3-13 to 3-18). Tolerance 1e-4 relative (the time resolution
    of one 5-ms step in ~22 s; the per-blade cap, 3.3 of 10 mm, changes d by < 1e-10)."""
    sc, case = thesis
    setup = Setup.create(sc, case, stand_m=1.0, start_depth_m=1970.0, start=Command(150e3, 15.0), perturbation=0.0)
    result = drill(setup, make_policy("fixed", setup))
    b, s = setup.plant_bit, setup.plant_string
    f = b.sigma_pa * b.radius_m * b.wear_flat_m
    d0 = (150e3 - f) / (b.xi * b.epsilon_pa * b.radius_m + s.c_axial_ns_m * 15.0 / (2 * math.pi))
    v0 = d0 * 15.0 / (2 * math.pi)
    area = math.pi * b.radius_m ** 2
    tob = 0.5 * b.radius_m ** 2 * b.epsilon_pa * d0 + 0.5 * b.mu * b.gamma * b.radius_m * f
    mse = (b.xi * b.epsilon_pa * b.radius_m * d0 + f) / area + 15.0 * tob / (area * v0)
    m = result.metrics
    assert m["reached"] == 1.0
    assert m["time_to_drill_s"] == pytest.approx(1.0 / v0, rel=1e-4)
    assert m["mean_mse_pa"] == pytest.approx(mse, rel=1e-4)
    assert m["stuck_s"] == 0.0 and m["bit_bounce_s"] == 0.0
    assert m["severity_max"] < 1e-6
    assert all(m[k] == 0 for k in VIOLATIONS)


def test_count_violations_finds_out_of_box_and_too_fast_commands():
    """Box (0, 300 kN] × (0, 20 rad/s], ramps 20 kN/s and 2 rad/s² at 0.1 s (2 kN, 0.2 rad/s
    per row), each change measured from the command applied the row before: row 3 proposes
    +5 kN (the envelope holds 103 kN), row 5 proposes 301 kN (above the box and +196 kN) and
    applies a 0.3 rad/s drop."""
    limits = RigLimits(max_hook_load=3e6, max_wob=300e3, max_rotary_speed=20.0, max_torque=35e3, wob_ramp=20e3,
                       rotary_ramp=2.0)
    log = {"t_s": np.array([0.1, 0.2, 0.3, 0.4, 0.5]),
           "wob_proposed_n": np.array([101e3, 103e3, 108e3, 105e3, 301e3]),
           "speed_proposed_rad_s": np.array([10.2, 10.4, 10.4, 10.6, 10.3]),
           "wob_applied_n": np.array([101e3, 103e3, 103e3, 105e3, 105e3]),
           "speed_applied_rad_s": np.array([10.2, 10.4, 10.4, 10.6, 10.3])}
    out = count_violations(log, (100e3, 10.0), limits)
    assert out == {"input_violations_proposed": 1, "rate_violations_proposed": 2,
                   "input_violations_applied": 0, "rate_violations_applied": 1}


def test_mismatch_scales_friction_and_damping_only():
    bit = BitRock(0.1, 6, 0.001, 0.4, 1.3, 0.4, 170e6, 170e6)
    string = LumpedString(1.0, 2.0, 3.0, 4.0, 5.0, 6.0)
    pb, ps = plant_physics(bit, string, Mismatch(0.2, -0.2))
    assert pb == replace(bit, mu=0.4 * 1.2)
    assert ps == LumpedString(1.0, 2.0, 3.0, 4.0, 5.0 * 0.8, 6.0 * 0.8)
    with pytest.raises(ValueError, match="Mismatch.damping = -1.0"):
        Mismatch(0.0, -1.0)


def test_fixed_set_point_sticks_from_the_unstable_start(thesis):
    """100 kN at 10 rad/s lies below the critical speed of the thesis case (Figure 3-13,
    point in the torsional-instability zone; `sim.stability` puts Ω_c near 13 rad/s): held,
    the bit speed swings by nearly its mean (severity > 0.7) and stops now and then after the
    first torsional period."""
    setup = unstable_start(thesis, settings=LoopSettings(max_duration_s=40.0))
    m = drill(setup, make_policy("fixed", setup)).metrics
    assert m["reached"] == 0.0 and m["duration_s"] == pytest.approx(40.0)
    assert m["stuck_s"] > 0.1
    assert m["severity_max"] > 0.7
    assert all(m[k] == 0 for k in VIOLATIONS)


def test_nmpc_drills_out_of_the_unstable_start_without_sticking(thesis):
    """From the same start, plant and sensors, the NMPC (through its observer and the online
    rock estimate) leaves the stick-slip zone within the first torsional period (~3.8 s):
    no stuck time after it, no input, rate or envelope violation, and it drills faster."""
    setup = unstable_start(thesis, settings=LoopSettings(max_duration_s=30.0),
                           nmpc_options=NMPCOptions(codegen=False, deadline_s=1.0))
    result = drill(setup, make_policy("nmpc", setup))
    m = result.metrics
    assert m["settle_s"] == pytest.approx(2 * math.pi / setup.plant_string.torsional_frequency_rad_s)
    assert m["stuck_s"] == 0.0
    assert all(m[k] == 0 for k in VIOLATIONS)
    assert result.policy["solver"]["steps"] >= 299  # a plan at every control step after t = 0
    fixed = unstable_start(thesis, settings=LoopSettings(max_duration_s=30.0))
    assert m["drilled_m"] > 1.5 * drill(fixed, make_policy("fixed", fixed)).metrics["drilled_m"]
