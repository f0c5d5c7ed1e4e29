"""Rig sensors, the driller policies and their wiring: sensor readings against the closed-form
steady state, seeded noise of the declared spread, the 1 Hz hold, ramping at the limits,
the drill-off scan's verdicts against linear stability, the section example's binding
limits, and the `drilltwin autodrill` command."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from drilltwin.app import build_case
from drilltwin.config import load_scenario
from drilltwin.control._drill_off import DrillOffScan, ScanPoint
from drilltwin.control.envelope import Command, EnvelopeLimits
from drilltwin.control.policies import HoldPolicy, Setup, drill, envelope_violations, make_policy, rock_estimate
from drilltwin.control.sensors import RigSensors, SensorSpec, string_weight_in_mud_n
from drilltwin.control.setpoint import optimize_setpoint, stability_table
from drilltwin.estimate.ekf import RockBitEKF
from drilltwin.sim.closed_loop import Mismatch

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@pytest.fixture(scope="module")
def thesis():
    sc = load_scenario(EXAMPLES / "thesis_8.5in.yaml")
    return sc, build_case(sc)


def steady_setup(thesis, **kw):
    sc, case = thesis
    return Setup.create(sc, case, stand_m=1.0, start_depth_m=1970.0, start=Command(150e3, 15.0), perturbation=0.0,
                        **kw)


def test_sensors_read_the_closed_form_steady_state(thesis):
    """Steady drilling at thesis point 1 (150 kN, 15 rad/s): the hook reads W0 (string
    unstretched), the top drive Ω0, the surface torque T0 + C_tΩ0 (K_t times the twist of
    thesis Eq. 3-24), ROP V0 = d0Ω0/2π (Eq. 3-23), the hook load the buoyed weight less W0."""
    setup = steady_setup(thesis)
    plant = setup.plant(150e3, 15.0)
    b, s = setup.plant_bit, setup.plant_string
    f = b.sigma_pa * b.radius_m * b.wear_flat_m
    d0 = (150e3 - f) / (b.xi * b.epsilon_pa * b.radius_m + s.c_axial_ns_m * 15.0 / (2 * math.pi))
    t0 = 0.5 * b.radius_m ** 2 * b.epsilon_pa * d0 + 0.5 * b.mu * b.gamma * b.radius_m * f
    truth = setup.rig_sensors(plant).truth()
    assert truth.wob_n == pytest.approx(150e3, rel=1e-12)
    assert truth.rotary_speed_rad_s == 15.0
    assert truth.torque_nm == pytest.approx(t0 + s.c_torsion_nms * 15.0, rel=1e-9)
    assert truth.rop_m_s == pytest.approx(d0 * 15.0 / (2 * math.pi), rel=1e-9)
    assert truth.hook_load_n == pytest.approx(string_weight_in_mud_n(setup.scenario) - 150e3, rel=1e-12)
    assert truth.block_depth_m == pytest.approx(1970.0, abs=1e-12)


def test_string_weight_in_mud_is_archimedes(thesis):
    """250 m of 135.4 kg/m collars and 1750 m of 29.02 kg/m pipe (API RP 7G), steel 7850 kg/m³,
    mud 1200 kg/m³: W = Σ m g (1 − 1200/7850) within 0.1 % (catalogue masses)."""
    sc, _ = thesis
    lb_ft = 1.48816394
    mass = 250 * 91 * lb_ft + 1750 * 19.5 * lb_ft
    assert string_weight_in_mud_n(sc) == pytest.approx(mass * 9.80665 * (1 - 1200 / 7850), rel=1e-3)


def test_noise_is_seeded_with_the_declared_spread(thesis):
    """4000 reads of an unchanging plant: each channel's sample std equals the declared one
    within 5 % (the standard error of a std from 4000 samples is 1.1 %); the same seed
    repeats the draws, another does not."""
    setup = steady_setup(thesis)
    plant = setup.plant(150e3, 15.0)
    spec = SensorSpec(seed=7)

    def draws(seed):
        sensors = RigSensors(plant, setup.weight_in_mud_n, SensorSpec(seed=seed))
        return np.array([[r.wob_n, r.torque_nm, r.rotary_speed_rad_s, r.rop_m_s, r.block_depth_m]
                         for r in (sensors.read() for _ in range(4000))])

    a = draws(7)
    np.testing.assert_allclose(a.std(axis=0, ddof=1), spec.stds(), rtol=0.05)
    np.testing.assert_array_equal(a, draws(7))
    assert not np.array_equal(a, draws(8))


def test_one_hertz_sensors_hold_the_last_sample(thesis):
    """At 1 Hz, reads every 0.1 s: a fresh sample at t = 0, 1, 2 s; in between the same values
    with fresh = False."""
    setup = steady_setup(thesis)
    plant = setup.plant(150e3, 15.0)
    sensors = RigSensors(plant, setup.weight_in_mud_n, SensorSpec(sample_interval_s=1.0))
    readings = []

    def control(_m):
        readings.append(sensors.read())
        return 150e3, 15.0

    plant.run(3.0, controller=control, control_interval_s=0.1)
    fresh = [round(r.t_s, 6) for r in readings if r.fresh]
    assert fresh == [0.0, 1.0, 2.0]
    for k, r in enumerate(readings):
        assert r.t_s == readings[10 * (k // 10)].t_s and r.wob_n == readings[10 * (k // 10)].wob_n


def test_hold_policy_ramps_at_the_limits(thesis):
    """From (100 kN, 10 rad/s) to (220 kN, 200 rpm) at 20 kN/s and 2 rad/s² in 0.1-s steps:
    WOB arrives after 120/2 = 60 steps, speed after ⌈10.944/0.2⌉ = 55, never faster."""
    setup = steady_setup(thesis)
    target = Command(220e3, setup.limits.speed_max_rad_s)  # 200 rpm
    policy = HoldPolicy("best-fixed", target, setup.limits)
    policy.start(0.0, None, Command(100e3, 10.0))
    cmds = [Command(100e3, 10.0)]
    for k in range(1, 80):
        cmds.append(policy.propose(0.1 * k, None).command)
        policy.applied(cmds[-1], True)
    w = np.array([c.wob_n for c in cmds])
    o = np.array([c.rotary_speed_rad_s for c in cmds])
    assert np.all(np.abs(np.diff(w)) <= 2e3 * (1 + 1e-9)) and np.all(np.abs(np.diff(o)) <= 0.2 * (1 + 1e-9))
    assert np.argmax(w >= target.wob_n) == 60 and np.argmax(o >= target.rotary_speed_rad_s) == 55
    assert w[-1] == target.wob_n and o[-1] == target.rotary_speed_rad_s


def test_best_fixed_minimises_the_interval_time():
    """Layers of 100 m and 50 m: A drills them at 0.10 and 0.05 m/s (2000 s), B at 0.08 and
    0.08 m/s (1875 s), C is faster but inadmissible in the second layer: B is best, at
    150 m / 1875 s = 0.08 m/s."""
    def pt(layer, wob, rop, reason=""):
        return ScanPoint(layer, wob, 20.0, rop, 1e4, wob, 0.0, 0.0, 1e-3, reason)

    scan = DrillOffScan((pt(0, 1e5, 0.10), pt(1, 1e5, 0.05), pt(0, 2e5, 0.08), pt(1, 2e5, 0.08),
                         pt(0, 3e5, 0.20), pt(1, 3e5, 0.20, "torque limit")), (100.0, 50.0))
    best, rop = scan.best()
    assert best == Command(2e5, 20.0) and rop == pytest.approx(0.08)
    with pytest.raises(ValueError, match="no set point is admissible in all 2 layers"):
        DrillOffScan((pt(0, 1e5, 0.1, "founder point"), pt(1, 1e5, 0.1)), (1.0, 1.0)).best()


def test_drill_off_scan_rejects_stick_slip_and_keeps_stable_points(thesis):
    """On the mismatched plant (μ +20 %, damping −20 %) in the thesis rock: at 10 rad/s, below
    the critical speed (~13 rad/s, `sim.stability`), both WOBs show stick-slip (torque
    oscillation, or the hook WOB pushed off the set point as the bit falls behind); at 200 rpm,
    where `sim.stability` gives growth rates of −0.05 1/s at 100-140 kN, both are admissible
    and the higher WOB drills faster."""
    setup = Setup.create(*thesis, stand_m=30.0, start_depth_m=1970.0, mismatch=Mismatch(0.2, -0.2), dt_s=5e-3,
                         perturbation=0.02)
    top = 200 * 2 * math.pi / 60
    scan = setup.scan([100e3, 140e3], [10.0, top], hold_s=60.0)
    verdict = {(p.omega_rad_s, p.wob_n): p.reason for p in scan.points}
    assert verdict[(10.0, 100e3)] == "torsional oscillation (stick-slip)"
    assert verdict[(10.0, 140e3)] in ("torsional oscillation (stick-slip)", "WOB not held (drilling dysfunction)")
    assert verdict[(top, 100e3)] == verdict[(top, 140e3)] == ""
    assert scan.best()[0] == Command(140e3, top)


def test_envelope_replay_counts_applied_commands_outside_the_envelope(thesis):
    """A steady run's log passes the envelope replay; with one applied WOB raised by 50 kN
    (25 times the 2 kN a 20 kN/s ramp allows in 0.1 s) the replay refuses that row and the
    drop back on the next: 2 violations."""
    setup = steady_setup(thesis)
    result = drill(setup, make_policy("fixed", setup))
    limits = EnvelopeLimits.from_scenario(setup.scenario)
    assert envelope_violations(result, limits, setup.start) == result.metrics["envelope_violations"] == 0
    result.log["wob_applied_n"][40] += 50e3
    assert envelope_violations(result, limits, setup.start) == 2


def test_rock_estimate_maps_the_contact_force_onto_the_models_wear_flat(thesis):
    """Only σ·l is observable: an estimate σ = 150 MPa, l = 2 mm is σ = 300 MPa for a model
    with l = 1 mm; ε and μ pass unchanged."""
    _, case = thesis
    est = RockBitEKF(case.bit, case.string)
    est.z = np.log([200e6, 150e6, 0.5, 2e-3])
    rock = rock_estimate(est, 1e-3)
    assert (rock.epsilon_pa, rock.sigma_pa, rock.mu) == pytest.approx((200e6, 300e6, 0.5), rel=1e-12)


def test_section_example_binds_a_different_limit_per_layer():
    """examples/section_300m.yaml: the static optimum of the controllers' model in each layer
    is held by the torsional stability edge in the thesis rock and the soft layer and by the
    top-drive torque in the hard layer; ε steps by ×1.5 then ÷2 (brief: ×1.5 to ×2)."""
    sc = load_scenario(EXAMPLES / "section_300m.yaml")
    setup = Setup.create(sc, build_case(sc), stand_m=300.0)
    layers = setup.interval_layers()
    assert [h for h, _, _ in layers] == [100.0, 100.0, 100.0]
    eps = [e for _, e, _ in layers]
    assert [eps[1] / eps[0], eps[1] / eps[2]] == pytest.approx([1.5, 255 / 128])
    adv = setup.advisor()
    active = []
    for _, e, s in layers:
        bit = adv.bit.with_rock(e, s)
        table = stability_table(bit, adv.string, adv.limits, adv.options)
        opt = optimize_setpoint(bit, adv.string, adv.limits, "rop", adv.margin, adv.options, table=table)
        active.append(opt.active)
    assert "stability: upper speed limit (torsional mode)" in active[0]
    assert "rig max torque (surface)" in active[1]
    assert "stability: upper speed limit (torsional mode)" in active[2]


def test_autodrill_command_writes_plots_and_json(tmp_path):
    from drilltwin.cli import app

    out = tmp_path / "run"
    result = CliRunner().invoke(app, ["autodrill", str(EXAMPLES / "section_300m.yaml"), "--policy", "fixed",
                                      "--stand", "1 m", "--out", str(out), "--json"])
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout[result.stdout.index("{"):])
    assert report["policy"] == "fixed" and report["metrics"]["reached"] == 1.0
    assert report["metrics"]["envelope_refusals"] == 0
    for name in ("time.png", "depth.png", "stability_path.png", "commands.csv", "summary.json"):
        assert (out / name).stat().st_size > 0
    bad = CliRunner().invoke(app, ["autodrill", str(EXAMPLES / "section_300m.yaml"), "--stand", "400 m",
                                   "--start-depth", "2000 m", "--out", str(out)])   # 2000-2400 m: base 2300 m
    assert bad.exit_code == 2 and "leaves the formation" in bad.output
