"""The NMPC auto-driller in closed loop with the full RGD delay simulator as the plant, its
fallbacks, its agreement with IPOPT on the same NLP, and the EKF on surface measurements.

The thesis case (examples/thesis_8.5in.yaml) from the thesis's unstable start, 100 kN and
10 rad/s (thesis ch. 3, "MATLAB MPC Simulation and Results"; linear stability: the critical
speed at 100 kN is 12.9 rad/s, `sim.stability`), with a 5 % bit-speed kick. These tests use
the interpreted CasADi functions (codegen=False) and a generous deadline: they check
behaviour, the benchmark (benchmarks/bench_nmpc.py) measures speed.
"""

import logging
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from drilltwin.app import build_case
from drilltwin.config import load_scenario
from drilltwin.control._loop import run_closed_loop
from drilltwin.control._solvers import Result
from drilltwin.control.nmpc import NMPC, OCP, Limits, NMPCOptions, Weights
from drilltwin.control.observer import EKF, plant_state, surface_measurement
from drilltwin.control.ocp_model import ControlModel, Rock
from drilltwin.sim.rgd import RGDSimulator

ROOT = Path(__file__).resolve().parents[2]
START = (100e3, 10.0)
DEPTH0 = 1990.0
STEPS = 200  # 20 s at 0.1 s
NOISE = (500.0, 50.0, 1e-3)  # hook-load WOB [N], surface torque [N·m], block depth [m]
OPTIONS = NMPCOptions(codegen=False, deadline_s=5.0)


@pytest.fixture(scope="module")
def case():
    return build_case(load_scenario(ROOT / "examples" / "thesis_8.5in.yaml"))


@pytest.fixture(scope="module")
def model(case):
    return ControlModel(case.bit, case.string, case.options)


def _plant(case):
    return RGDSimulator(case.bit, case.string, *START, dt_s=1e-3, options=case.options, layers=case.layers,
                        start_depth_m=DEPTH0, perturbation=0.05)


@pytest.fixture(scope="module")
def closed_loop(case, model):
    """NMPC + EKF at 100 Hz on noisy surface sensors, 20 s."""
    obs_model = ControlModel(case.bit, case.string, case.options, dt_s=0.01)
    ekf = EKF(obs_model, obs_model.steady_state(*START, depth_m=DEPTH0))
    nmpc = NMPC(model, Limits(), OPTIONS)
    result, log = run_closed_loop(_plant(case), nmpc, STEPS, observer=ekf, noise_std=NOISE, seed=7)
    return nmpc, result, log


def test_fixed_set_point_sticks(case):
    """The premise: held at 100 kN and 10 rad/s the plant bounces and sticks (ω reaches 0)
    within the same 20 s."""
    result = _plant(case).run(STEPS * 0.1)
    assert result.bit_speed_rad_s[result.t_s > 4.0].min() == 0.0


def test_closed_loop_drills_without_stick_slip(case, closed_loop):
    """After the first torsional period (~4 s) the bit never stops; it drills farther than
    at the fixed set point; every solve succeeds."""
    nmpc, result, _ = closed_loop
    fixed = _plant(case).run(STEPS * 0.1)
    late = result.t_s > 4.0
    print(f"min bit speed after 4 s {result.bit_speed_rad_s[late].min():.2f} rad/s; drilled "
          f"{result.depth_m[-1] - DEPTH0:.2f} m vs {fixed.depth_m[-1] - DEPTH0:.2f} m fixed; {nmpc.stats.summary()}")
    assert result.bit_speed_rad_s[late].min() > Limits().bit_speed_min_rad_s
    assert result.depth_m[-1] - DEPTH0 > 1.5 * (fixed.depth_m[-1] - DEPTH0)
    assert nmpc.stats.failed == 0 and nmpc.stats.late == 0 and nmpc.stats.steps == STEPS


def test_closed_loop_respects_every_limit(case, closed_loop):
    """Logged commands stay in their bounds and move at most rate·dt per step; after the
    start-up transient (4 s) the plant's depth of cut, surface torque and bit speed stay in
    the envelope."""
    _, result, log = closed_loop
    lim = Limits()
    u = log.commands
    tol = 1e-9
    assert np.all(u[:, 0] >= lim.wob_min_n * (1 - tol)) and np.all(u[:, 0] <= lim.wob_max_n * (1 + tol))
    assert np.all(u[:, 1] >= lim.speed_min_rad_s * (1 - tol)) and np.all(u[:, 1] <= lim.speed_max_rad_s * (1 + tol))
    steps = np.abs(np.diff(np.vstack([START, u]), axis=0))
    assert np.all(steps <= lim.rates() * 0.1 * (1 + tol))
    late = result.t_s > 4.0
    assert np.nanmax(result.depth_of_cut_m[late]) / case.bit.blades <= lim.doc_max_m
    assert result.bit_speed_rad_s.max() <= lim.bit_speed_max_rad_s
    twist = log.q_true[:, 3]
    assert np.max(-case.string.k_torsion_nm_rad * twist) <= lim.torque_max_nm


def test_failed_solves_use_the_shifted_plan_then_hold(model, caplog):
    """After one good plan, failures apply that plan's later inputs in order, then hold
    toward the safe point at the rate limits; each is counted and logged."""
    nmpc = NMPC(model, Limits(), replace(OPTIONS, horizon=5), u_start=START)
    q0 = model.steady_state(*START, depth_m=DEPTH0)
    good = nmpc.step(q0, DEPTH0 + 30.0)
    assert good.fallback is None
    nmpc.solver.solve = lambda w, *args, **kw: Result(w, None, False, "forced failure", 1)
    nmpc.safe_point = (60e3, 8.0)
    with caplog.at_level(logging.WARNING, logger="drilltwin.control.nmpc"):
        plans = [nmpc.step(q0, DEPTH0 + 30.0) for _ in range(6)]
    assert [p.fallback for p in plans] == ["shifted"] * 4 + ["hold"] * 2
    for k, p in enumerate(plans[:4], start=1):
        np.testing.assert_allclose(p.u0, good.inputs[k], rtol=1e-12)
    rate = Limits().rates() * 0.1
    np.testing.assert_allclose(plans[4].u0, np.maximum(np.array(good.inputs[4]) - rate, (60e3, 8.0)), rtol=1e-12)
    s = nmpc.stats
    assert (s.steps, s.solved, s.failed, s.shifted, s.held) == (7, 1, 6, 4, 2)
    assert sum("forced failure" in r.message for r in caplog.records) == 6


def test_a_failed_warm_solve_is_tried_again_from_the_state_held(model):
    """A warm start from a bad linearisation point (the shifted plan) fails; the same step
    solves again from the measured state held over the horizon, and that plan is used."""
    nmpc = NMPC(model, Limits(), replace(OPTIONS, horizon=5), u_start=START)
    q0 = model.steady_state(*START, depth_m=DEPTH0)
    nmpc.step(q0, DEPTH0 + 30.0)
    real, guesses = nmpc.solver.solve, []

    def fail_when_warm(w, lbw, ubw, p, lam, first):
        guesses.append((w.copy(), lam))
        return Result(w, None, False, "forced failure", 1) if len(guesses) == 1 else real(w, lbw, ubw, p, lam, first)

    nmpc.solver.solve = fail_when_warm
    plan = nmpc.step(q0, DEPTH0 + 30.0)
    assert plan.fallback is None and plan.status == "ok"
    assert len(guesses) == 2 and guesses[1][1] is None
    retry = guesses[1][0]
    np.testing.assert_array_equal(retry, nmpc.ocp.initial_guess(retry[:nmpc.ocp.nx]))
    s = nmpc.stats
    assert (s.steps, s.solved, s.failed, s.retried) == (2, 2, 0, 1)


def test_late_solve_is_rejected_and_counted(model):
    nmpc = NMPC(model, Limits(), replace(OPTIONS, horizon=5, deadline_s=1e-9), u_start=START)
    plan = nmpc.step(model.steady_state(*START, depth_m=DEPTH0), DEPTH0 + 30.0)
    assert plan.status == "late" and plan.fallback == "hold" and plan.u0 == START
    assert nmpc.stats.late == 1 and nmpc.stats.rejected_fraction == 1.0


def test_rti_start_up_converges_to_the_ipopt_solution(model):
    """The RTI start-up iterates (line-search Gauss-Newton SQP) and IPOPT (exact Hessian)
    solve the same NLP from the same state; their first inputs agree to 1e-4 relative and
    their plans to 1e-3 of the input range."""
    q0 = model.steady_state(*START, depth_m=DEPTH0)
    q0[4] *= 1.05
    plans = [NMPC(model, Limits(), replace(OPTIONS, solver=s), u_start=START).warm_up(q0, DEPTH0 + 30.0)
             for s in ("rti", "ipopt")]
    np.testing.assert_allclose(plans[0].u0, plans[1].u0, rtol=1e-4)
    lim = Limits()
    span = np.array([lim.wob_max_n - lim.wob_min_n, lim.speed_max_rad_s - lim.speed_min_rad_s])
    assert np.max(np.abs(plans[0].inputs - plans[1].inputs) / span) < 1e-3


def test_rock_parameters_reach_the_plan_without_rebuilding(model):
    """The same NMPC planned with another rock: its converged plan obeys that rock's dynamics
    (multiple-shooting gaps < 1e-4 of the state scales) and not the default rock's."""
    soft = Rock(100e6, 120e6, 0.5)
    nmpc = NMPC(model, Limits(), OPTIONS, u_start=START)
    q0 = model.steady_state(*START, rock=soft, depth_m=DEPTH0)
    plan = nmpc.warm_up(q0, DEPTH0 + 30.0, rock=soft)
    x, u = plan.states, plan.inputs

    def gaps(rock):
        return max(np.max(np.abs(np.asarray(model.step(x[k], u[k], rock.vector())).ravel() - x[k + 1]) / model.scale_q)
                   for k in range(len(u)))

    assert gaps(soft) < 1e-4
    assert gaps(model.rock0) > 1e-2


def test_ekf_tracks_the_plant_from_surface_sensors(case):
    """Stable drilling (150 kN, 15 rad/s) after a 5 % kick the model does not know about,
    noisy surface sensors at 100 Hz, 10 s: over the last 5 s the EKF's bit-speed and ROP
    errors are below 0.1 rad/s and 1 mm/s (measured 0.02 rad/s and 0.1 mm/s) and at least
    5x below those of the same model run without updates."""
    obs = ControlModel(case.bit, case.string, case.options, dt_s=0.01)
    sim = RGDSimulator(case.bit, case.string, 150e3, 15.0, dt_s=1e-3, options=case.options, start_depth_m=DEPTH0,
                       perturbation=0.05)
    ekf = EKF(obs, obs.steady_state(150e3, 15.0, depth_m=DEPTH0))
    q_open = obs.steady_state(150e3, 15.0, depth_m=DEPTH0)
    rng = np.random.default_rng(11)
    err_ekf, err_open = [], []
    for k in range(1000):
        if k:
            sim.run(0.01)
            q_open = np.asarray(obs.step(q_open, (150e3, 15.0), obs.rock0.vector())).ravel()
        m = surface_measurement(sim)
        m = type(m)(m.t_s, *(m.vector() + rng.normal(0.0, NOISE)), m.surface_speed_rad_s, m.block_speed_m_s)
        truth = plant_state(sim, obs)
        err_ekf.append(np.abs(ekf.step(m, (150e3, 15.0)) - truth))
        err_open.append(np.abs(q_open - truth))
    e, o = np.array(err_ekf[500:]), np.array(err_open[500:])
    print(f"EKF mean |error|: bit speed {e[:, 4].mean():.3g} rad/s, ROP {e[:, 2].mean() * 1e3:.3g} mm/s; "
          f"open loop {o[:, 4].mean():.3g} rad/s, {o[:, 2].mean() * 1e3:.3g} mm/s")
    assert e[:, 4].mean() < 0.1 and e[:, 2].mean() < 1e-3
    assert e[:, 4].mean() < 0.2 * o[:, 4].mean() and e[:, 2].mean() < 0.2 * o[:, 2].mean()


def test_limits_take_the_scenario_rig():
    """examples/thesis_8.5in.yaml: max WOB 300 kN, 200 rpm, 40 kN·m (a 25 % torque margin: 30
    kN·m); the rates are the rig's default ramps."""
    rig = load_scenario(ROOT / "examples" / "thesis_8.5in.yaml").rig
    lim = Limits.from_rig(rig, torque_margin=0.25)
    assert lim.wob_max_n == pytest.approx(300e3)
    assert lim.speed_max_rad_s == pytest.approx(200 * 2 * np.pi / 60)
    assert lim.torque_max_nm == 30e3 and lim.wob_rate_n_s == Limits().wob_rate_n_s


def test_bad_settings_are_refused(model):
    with pytest.raises(ValueError, match="wob_min_n"):
        Limits(wob_min_n=400e3)
    with pytest.raises(ValueError, match="speed_rate_rad_s2"):
        Limits(speed_rate_rad_s2=0.0)
    with pytest.raises(ValueError, match="solver"):
        NMPCOptions(solver="fmincon")
    with pytest.raises(ValueError, match="energy_kind"):
        Weights(energy_kind="dse")
    with pytest.raises(ValueError, match="doc_max_m"):
        OCP(model, Limits(doc_max_m=0.02), Weights(), 5)
    nmpc = NMPC(model, Limits(), replace(OPTIONS, horizon=5), u_start=START)
    q = model.steady_state(*START)
    q[2] = np.nan
    with pytest.raises(ValueError, match="q_hat"):
        nmpc.step(q, 30.0)
    with pytest.raises(ValueError, match="target_depth_m"):
        nmpc.step(model.steady_state(*START), float("inf"))
    with pytest.raises(ValueError, match="measurement_std"):
        EKF(model, model.steady_state(*START), measurement_std=(1.0, 0.0, 1.0))
