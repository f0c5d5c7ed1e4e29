"""One source of limits (issue 13): the scenario's `rig:` section is the only copy of the rig's
numbers. Changed in the YAML text of examples/thesis_8.5in.yaml (300 kN, 200 rpm, 40 kN·m and
the default ramps 20 kN/s, 2 rad/s² become 180 kN, 160 rpm, 30 kN·m, 8 kN/s and 30 rpm/s), the
envelope, the NMPC's Limits, the optimiser's SetpointLimits, the closed loop's check and the
virtual rig all follow. Equalities are exact (the same float passed on) except unit
conversions (rel 1e-12) and the NMPC's plan, which satisfies its bounds to its solver's
tolerance (rel 1e-6)."""

import math
from dataclasses import astuple
from pathlib import Path

import numpy as np
import pytest

from drilltwin.app import build_case
from drilltwin.config import ConfigError, load_scenario
from drilltwin.control.envelope import Command, EnvelopeLimits, SafetyEnvelope, Status
from drilltwin.control.nmpc import NMPC, Limits, NMPCOptions
from drilltwin.control.ocp_model import ControlModel
from drilltwin.control.policies import Setup
from drilltwin.control.setpoint import SetpointLimits
from drilltwin.io.channels import Frame
from drilltwin.sim.closed_loop import count_violations
from drilltwin.twin import VirtualRig

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "thesis_8.5in.yaml"
RPM = 2 * math.pi / 60
ORIGINAL = """  max_wob: 300 kN
  max_rotary_speed: 200 rpm
  max_torque: 40 kN*m
"""
CHANGED = """  max_wob: 180 kN
  max_rotary_speed: 160 rpm
  max_torque: 30 kN*m
  wob_ramp: 8 kN/s
  rotary_ramp: 30 rpm/s
"""
NEW = {"max_wob": 180e3, "max_rotary_speed": 160 * RPM, "max_torque": 30e3, "wob_ramp": 8e3,
       "rotary_ramp": 30 * RPM}


def _load(tmp_path: Path, rig_lines: str, name: str = "changed.yaml"):
    text = EXAMPLE.read_text(encoding="utf-8")
    assert text.count(ORIGINAL) == 1
    path = tmp_path / name
    path.write_text(text.replace(ORIGINAL, rig_lines), encoding="utf-8")
    return load_scenario(path)


@pytest.fixture(scope="module")
def changed(tmp_path_factory):
    return _load(tmp_path_factory.mktemp("rig"), CHANGED)


def test_the_yaml_numbers_reach_the_rig_limits(changed):
    rig = changed.rig
    for name, value in NEW.items():
        assert getattr(rig, name) == pytest.approx(value, rel=1e-12), name
    assert load_scenario(EXAMPLE).rig.wob_ramp == 20e3 and load_scenario(EXAMPLE).rig.rotary_ramp == 2.0


def test_every_controller_view_follows_the_rig(changed):
    rig = changed.rig
    env = EnvelopeLimits.from_scenario(changed)
    assert (env.max_wob_n, env.max_rotary_speed_rad_s, env.max_torque_nm, env.max_hook_load_n,
            env.wob_ramp_n_s, env.rotary_ramp_rad_s2) == (rig.max_wob, rig.max_rotary_speed, rig.max_torque,
                                                          rig.max_hook_load, rig.wob_ramp, rig.rotary_ramp)
    nmpc = Limits.from_rig(rig, torque_margin=0.1)
    assert (nmpc.wob_min_n, nmpc.wob_max_n, nmpc.speed_min_rad_s, nmpc.speed_max_rad_s, nmpc.wob_rate_n_s,
            nmpc.speed_rate_rad_s2) == (rig.min_wob, rig.max_wob, rig.min_rotary_speed, rig.max_rotary_speed,
                                        rig.wob_ramp, rig.rotary_ramp)
    assert nmpc.torque_max_nm == pytest.approx(0.9 * 30e3, rel=1e-12)
    opt = SetpointLimits.from_rig(rig, torque_margin=0.1)
    assert opt == SetpointLimits(rig.min_wob, rig.max_wob, rig.min_rotary_speed, rig.max_rotary_speed,
                                 nmpc.torque_max_nm)
    setup = Setup.create(changed, build_case(changed), stand_m=5.0)
    assert setup.limits == nmpc and setup.advisor().limits == opt
    assert VirtualRig(changed).ramp_rates == (rig.wob_ramp, rig.rotary_ramp)


def test_the_nmpc_defaults_are_the_thesis_rig():
    """Limits() (the controller on its own) equals Limits.from_rig of the shipped thesis rig
    (200 rpm converted by pint and by hand: rel 1e-12)."""
    assert astuple(Limits()) == pytest.approx(astuple(Limits.from_rig(load_scenario(EXAMPLE).rig)), rel=1e-12)


def test_no_rig_number_is_passed_by_hand(changed):
    with pytest.raises(ValueError, match="wob_max_n: not the NMPC's own limits"):
        Limits.from_rig(changed.rig, wob_max_n=300e3)
    with pytest.raises(TypeError):
        EnvelopeLimits.from_scenario(changed, wob_ramp_n_s=20e3)
    with pytest.raises(ValueError, match=r"torque_margin = 1\.0: valid range 0 <= margin < 1"):
        SetpointLimits.from_rig(changed.rig, torque_margin=1.0)


def _frame(t_s: float, wob_n: float, speed_rad_s: float) -> Frame:
    return Frame(t_s, {"wob": wob_n, "hook_load": 1.0e6, "surface_torque": 15e3, "rop": 0.005,
                       "rotary_speed": speed_rad_s})


def test_the_envelope_refuses_a_set_point_above_the_new_maximum(tmp_path, changed):
    """185 kN and 170 rpm, each within every ramp of the last safe command, are refused for the
    rig's new limits (180 kN, 160 rpm) and pass the shipped rig's (300 kN, 200 rpm)."""
    start = Command(170e3, 155 * RPM)
    above = Command(175e3, 158 * RPM), Command(185e3, 158 * RPM), Command(175e3, 170 * RPM)
    for scenario, refused in ((changed, True), (load_scenario(EXAMPLE), False)):
        env = SafetyEnvelope(EnvelopeLimits.from_scenario(scenario), start, now=0.0)
        t = 0.0
        for proposal in above:
            t += 1.5  # 12 kN and 4.7 rad/s at the new ramps: every step is within them
            decision = env.check(proposal, t, _frame(t, start.wob_n, start.rotary_speed_rad_s))
            if proposal is above[0] or not refused:
                assert decision.status is Status.ACCEPTED, decision.reasons
            else:
                assert decision.status is Status.REFUSED
                limit = "rig WOB limit" if proposal.wob_n > 180e3 else "rig rotary-speed limit"
                assert [r for r in decision.reasons if limit in r], decision.reasons
                assert decision.command == above[0]


def test_the_envelope_ramp_follows_the_rig(changed):
    """At 8 kN/s a 10-kN step in 1 s is refused; at the shipped 20 kN/s it passes."""
    for scenario, accepted in ((changed, False), (load_scenario(EXAMPLE), True)):
        env = SafetyEnvelope(EnvelopeLimits.from_scenario(scenario), Command(150e3, 15.0), now=0.0)
        decision = env.check(Command(160e3, 15.0), 1.0, _frame(1.0, 150e3, 15.0))
        assert decision.accepted is accepted
        if not accepted:
            assert any("WOB ramp 8 kN/s" in r for r in decision.reasons), decision.reasons


def test_the_closed_loop_check_follows_the_rig(changed):
    """count_violations against scenario.rig: 181 kN is outside the new box and a 1-kN step in
    0.1 s beyond the new 8 kN/s ramp (0.8 kN); the shipped rig counts neither."""
    log = {"t_s": np.array([0.1, 0.2]), "wob_proposed_n": np.array([179e3, 181e3]),
           "speed_proposed_rad_s": np.array([15.0, 15.0]), "wob_applied_n": np.array([179e3, 179e3]),
           "speed_applied_rad_s": np.array([15.0, 15.0])}
    new = count_violations(log, (178e3, 15.0), changed.rig)
    assert new == {"input_violations_proposed": 1, "rate_violations_proposed": 2,
                   "input_violations_applied": 0, "rate_violations_applied": 1}
    assert set(count_violations(log, (178e3, 15.0), load_scenario(EXAMPLE).rig).values()) == {0}


def _nmpc_inputs(scenario, u0: tuple[float, float]) -> tuple[Limits, np.ndarray, np.ndarray]:
    """(limits, every planned input, the applied inputs) of the NMPC on Limits.from_rig(scenario.rig):
    its warm-up plan from steady drilling at u0 with the target 30 m down, then 20 steps (2 s)
    along its own prediction."""
    case = build_case(scenario)
    lim = Limits.from_rig(scenario.rig)
    model = ControlModel(case.bit, case.string, case.options)
    nmpc = NMPC(model, lim, NMPCOptions(codegen=False, deadline_s=5.0), u_start=u0)
    target = scenario.simulation.start_depth + 30.0
    plans = [nmpc.warm_up(model.steady_state(*u0, depth_m=scenario.simulation.start_depth), target)]
    for _ in range(20):
        plans.append(nmpc.step(plans[-1].states[1], target))
    assert all(p.fallback is None for p in plans), [p.status for p in plans]
    return lim, np.vstack([p.inputs for p in plans]), np.array([u0] + [p.u0 for p in plans])


def test_the_nmpc_never_plans_above_the_new_maximum(changed):
    """From steady drilling at 178 kN, 150 rpm, the NMPC on the shipped rig plans beyond 180 kN
    and 160 rpm; on the changed rig it drives both up to those new maxima and never beyond
    them (solver tolerance, rel 1e-6), nor faster than the new ramps."""
    u0 = (178e3, 150 * RPM)
    _, free, _ = _nmpc_inputs(load_scenario(EXAMPLE), u0)
    lim, inputs, applied = _nmpc_inputs(changed, u0)
    top = np.array([lim.wob_max_n, lim.speed_max_rad_s])
    assert np.all(free.max(axis=0) > top * (1 + 1e-3))
    assert np.all(inputs <= top * (1 + 1e-6)) and np.all(inputs.max(axis=0) >= top * (1 - 1e-6))
    assert np.all(np.abs(np.diff(applied, axis=0)) <= lim.rates() * 0.1 * (1 + 1e-6))


def test_bad_rig_limits_name_the_field_and_range(tmp_path):
    cases = {"  wob_ramp: 0 kN/s\n": r"rig\.wob_ramp = '0 kN/s'.*valid range > 0 N/s",
             "  wob_ramp: 5 MN/s\n": r"wob_ramp 5e\+06 N/s .*valid range 0 < wob_ramp <= 1e\+06 N/s",
             "  rotary_ramp: 2 rad/s\n": r"rig\.rotary_ramp = '2 rad/s': this is an angular speed",
             "  min_wob: 250 kN\n": r"min_wob 250000 N .*must be below max_wob 180000 N"}
    for i, (line, message) in enumerate(cases.items()):
        key = line.split(":")[0]
        kept = "".join(k for k in CHANGED.splitlines(keepends=True) if not k.startswith(key + ":"))
        with pytest.raises(ConfigError, match=message):
            _load(tmp_path, kept + line, f"bad{i}.yaml")
