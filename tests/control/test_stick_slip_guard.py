"""The NMPC's stick-slip guard (control.stick_slip_guard): what it takes for stick-slip, how it
cuts and relaxes the WOB ceiling, how the ceiling reaches the plan, and the plant case of the
stick-slip suite (benchmarks/bench_stick_slip.py, case 11: 1 km, ε = σ = 240 MPa, μ 0.3,
200 kN, stiff top drive) where the NMPC without it drives the bit into a stall."""

import importlib.util
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from drilltwin.app import build_case
from drilltwin.config import load_scenario
from drilltwin.control.nmpc import NMPC, Limits, NMPCOptions
from drilltwin.control.ocp_model import ControlModel
from drilltwin.control.policies import Setup, drill, make_policy
from drilltwin.control.stick_slip_guard import GuardSettings, StickSlipGuard
from drilltwin.sim.closed_loop import LoopSettings
from drilltwin.sim.stability import critical_speed

ROOT = Path(__file__).resolve().parents[2]
DT = 0.1        # control interval [s]
NOISE = 200.0   # torque sensor [N·m], the rig sensors' default
W = 200e3       # applied WOB [N]
OMEGA = 10.0    # rotary speed [rad/s]
RIG_TORQUE = 40e3  # the thesis rig's surface torque limit [N·m]; the NMPC plans 10 % below it


@pytest.fixture(scope="module")
def case():
    return build_case(load_scenario(ROOT / "examples" / "thesis_8.5in.yaml"))


def _feed(guard, t0, duration, torque, wob=W, resets=0, seed=1):
    """Samples every DT from t0 for duration [s] of torque(t) [N·m] plus sensor noise; the
    ceilings seen, one per sample."""
    rng = np.random.default_rng(seed)
    out = []
    for k in range(round(duration / DT)):
        t = t0 + k * DT
        guard.update(t, torque(t) + NOISE * rng.standard_normal(), OMEGA, wob, resets)
        out.append(guard.ceiling_n)
    return out


def _oscillation(guard, severity):
    """A torsional oscillation at the string's period whose bit-speed amplitude is severity × Ω0."""
    amp = severity * guard.impedance_nms * OMEGA
    return lambda t: 20e3 + amp * math.sin(2 * math.pi * t / guard.period_s)


def test_torsional_oscillation_cuts_the_ceiling_once_per_period(case):
    guard = StickSlipGuard(case.string, Limits(), RIG_TORQUE, NOISE)
    seen = _feed(guard, 0.0, 2.5 * guard.period_s, _oscillation(guard, 0.8))
    assert seen[int(0.9 * guard.period_s / DT)] is None  # less than a period: no verdict yet
    assert guard.ceiling_n == pytest.approx(0.85 * W)
    assert 1 <= guard.events["oscillation"] <= 2  # at most one event per period
    assert guard.events["torque"] == guard.events["observer"] == 0


def test_ramps_noise_and_mild_oscillation_are_not_stick_slip(case):
    """A torque ramp (WOB ramped at the rig's 20 kN/s for 10 s: +25 kN·m), noise, and an
    oscillation of bit-speed amplitude 0.3 × Ω0 leave the guard inactive."""
    guard = StickSlipGuard(case.string, Limits(), RIG_TORQUE, NOISE)
    mild = _oscillation(guard, 0.3)
    seen = _feed(guard, 0.0, 10.0, lambda t: 5e3 + 2.5e3 * t)
    seen += _feed(guard, 10.0, 4 * guard.period_s, lambda t: mild(t) + 10e3)
    assert all(c is None for c in seen)


def test_torque_limit_and_observer_reset_are_events(case):
    """Torque held above the rig's limit is an event; held at the NMPC's own planning bound (10 %
    below it) it is smooth drilling; an observer reset is an event at once."""
    lim = Limits()
    guard = StickSlipGuard(case.string, lim, RIG_TORQUE, NOISE)
    assert all(c is None for c in _feed(guard, 0.0, 3 * guard.period_s, lambda t: 0.9 * RIG_TORQUE))
    _feed(guard, 3 * guard.period_s, 1.5 * guard.period_s, lambda t: RIG_TORQUE + 1e3)
    assert guard.events["torque"] == 1 and guard.ceiling_n == pytest.approx(0.85 * W)
    guard = StickSlipGuard(case.string, lim, RIG_TORQUE, NOISE)
    _feed(guard, 0.0, 0.5, lambda t: 10e3)
    _feed(guard, 0.5, 0.1, lambda t: 10e3, resets=1)
    assert guard.events["observer"] == 1 and guard.ceiling_n == pytest.approx(0.85 * W)


def test_ceiling_relaxes_slowly_once_smooth(case):
    """After a cut to 170 kN: held for smooth_periods (3 P), then back up at 0.15 × 300 kN per
    10 P, monotonically, to the rig's 300 kN (inactive) after 3 P + 130/45 × 10 P."""
    lim = Limits()
    guard = StickSlipGuard(case.string, lim, RIG_TORQUE, NOISE)
    _feed(guard, 0.0, 0.2, lambda t: 10e3)
    _feed(guard, 0.2, 0.1, lambda t: 10e3, resets=1)
    p, t_cut = guard.period_s, 0.2
    relax = 3 * p + (lim.wob_max_n - 0.85 * W) / (0.15 * lim.wob_max_n) * 10 * p
    seen = _feed(guard, 0.3, relax + 2 * p, lambda t: 10e3, resets=1)
    times = 0.3 + DT * np.arange(len(seen))
    values = np.array([lim.wob_max_n if c is None else c for c in seen])
    assert np.all(values[times < t_cut + 3 * p - DT] == pytest.approx(0.85 * W))
    assert np.all(np.diff(values) >= 0)
    assert values[np.searchsorted(times, t_cut + 3 * p + 0.5 * (relax - 3 * p))] == pytest.approx(
        0.5 * (0.85 * W + lim.wob_max_n), rel=0.02)
    assert seen[np.searchsorted(times, t_cut + relax - 2 * DT)] is not None
    assert seen[-1] is None


@pytest.mark.parametrize("kw, field", [({"severity": 0.0}, "severity"), ({"cut": 1.0}, "cut"),
                                       ({"smooth_periods": math.nan}, "smooth_periods"),
                                       ({"relax_periods": -1.0}, "relax_periods")])
def test_bad_settings_are_refused(kw, field):
    with pytest.raises(ValueError, match=field):
        GuardSettings(**kw)


def test_bad_samples_are_refused(case):
    with pytest.raises(ValueError, match="torque_noise_nm"):
        StickSlipGuard(case.string, Limits(), RIG_TORQUE, -1.0)
    with pytest.raises(ValueError, match="torque_limit_nm"):
        StickSlipGuard(case.string, Limits(), math.nan, NOISE)
    guard = StickSlipGuard(case.string, Limits(), RIG_TORQUE, NOISE)
    with pytest.raises(ValueError, match="torque_nm"):
        guard.update(0.0, math.nan, OMEGA, W, 0)
    guard.update(0.0, 10e3, OMEGA, W, 0)
    with pytest.raises(ValueError, match="t_s"):
        guard.update(0.0, 10e3, OMEGA, W, 0)


def test_the_ceiling_reaches_the_plan_at_the_ramp(case):
    """Set on a running NMPC (no rebuild), a 150-kN ceiling caps every planned W0 at the WOB
    the 20-kN/s ramp reaches from 250 kN by then, then at 150 kN."""
    model = ControlModel(case.bit, case.string, case.options)
    lim = Limits()
    u0 = (250e3, 15.0)
    nmpc = NMPC(model, lim, NMPCOptions(codegen=False, deadline_s=5.0), u_start=u0)
    q0 = model.steady_state(*u0, depth_m=1990.0)
    free = nmpc.warm_up(q0, 2020.0)
    assert free.inputs[:, 0].min() > 150e3  # without the ceiling the plan stays far above it
    nmpc.wob_ceiling_n = 150e3
    plan = nmpc.step(q0, 2020.0)
    reach = u0[0] - lim.wob_rate_n_s * model.dt_s * np.arange(1, len(plan.inputs) + 1)
    assert np.all(plan.inputs[:, 0] <= np.maximum(150e3, reach) + 1.0)
    assert plan.inputs[-1, 0] <= 150e3 + 1.0


def _bench():
    spec = importlib.util.spec_from_file_location("bench_stick_slip", ROOT / "benchmarks" / "bench_stick_slip.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_guard_takes_the_nmpc_out_of_a_stall_on_the_suite_case():
    """Suite case 11 over 25 s (NMPC on the stiff drive, generous deadline so the run does not
    depend on the machine's load): without the guard the NMPC ramps WOB to the rig's 300 kN
    and the bit stalls for more than a third of the time; with it the bit sticks under 5 %
    and still drills faster than the stiff drive holding the set point."""
    bench = _bench()
    c = bench.case_grid(100)[11]
    sc = bench.scenario_for(c)
    model = build_case(sc)
    crit = critical_speed(sc.bit_rock(c["length_m"]), model.string, c["wob_n"], model.options).omega_c_rad_s
    setup = bench.setups(c, bench.SPEED_FRACTION * crit, 25.0)["stiff"]
    setup = replace(setup, nmpc_options=replace(setup.nmpc_options, deadline_s=5.0))
    fixed = drill(setup, make_policy("fixed", setup)).metrics
    unguarded = make_policy("nmpc", setup)
    unguarded.guard = None
    without = drill(setup, unguarded).metrics
    guarded = drill(setup, make_policy("nmpc", setup))
    assert without["stuck_fraction"] > 0.35
    assert guarded.metrics["stuck_fraction"] < 0.05
    assert guarded.metrics["mean_rop_m_s"] > fixed["mean_rop_m_s"]
    assert sum(guarded.policy["guard_events"].values()) >= 1


def test_the_guard_never_acts_on_the_demo_wells_smooth_drilling():
    """The demo well (examples/demo_well.yaml, the live twin's setup offline) over 60 s: no
    guard event, and the NMPC's applied commands are the same with and without the guard."""
    scenario = load_scenario(ROOT / "examples" / "demo_well.yaml")
    depth = scenario.simulation.start_depth
    setup = Setup.create(scenario, build_case(scenario), stand_m=min(30.0, scenario.formation.base_m - depth),
                         start_depth_m=depth, settings=LoopSettings(max_duration_s=60.0))
    setup = replace(setup, nmpc_options=replace(setup.nmpc_options, deadline_s=5.0))
    guarded = drill(setup, make_policy("nmpc", setup))
    bare = make_policy("nmpc", setup)
    bare.guard = None
    unguarded = drill(setup, bare)
    assert guarded.metrics["stuck_fraction"] == 0.0
    assert sum(guarded.policy["guard_events"].values()) == 0 and guarded.policy["guard_ceiling_n"] is None
    for column in ("wob_applied_n", "speed_applied_rad_s"):
        assert np.array_equal(guarded.log[column], unguarded.log[column])
