"""The virtual rig: drilling at the simulator's ROP, surface channels from the model and hand
calculations, set points through the rig's limits and ramps, seeded noise and dropouts."""

import math
from pathlib import Path

import numpy as np
import pytest

from drilltwin.app import build_case
from drilltwin.config import MudConfig, load_scenario
from drilltwin.config.models import SurveyConfig
from drilltwin.physics.bit_rock import steady_state
from drilltwin.twin import RigSettings, VirtualRig
from drilltwin.twin.virtual_rig import REPORTED

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "thesis_8.5in.yaml"
# Exact unit definitions (NIST SP 811).
IN = 0.0254
LB_FT = 0.45359237 / 0.3048          # kg/m per lb/ft
GAL = 231 * IN ** 3
PSI = 0.45359237 * 9.80665 / IN ** 2
QUIET = {name: 0.0 for name in REPORTED}


@pytest.fixture(scope="module")
def scenario():
    return load_scenario(EXAMPLE)


def quiet_rig(scenario, **settings):
    return VirtualRig(scenario, RigSettings(noise=QUIET, **settings))


def thesis_steady(scenario):
    """Thesis Eq. 3-22 to 3-24 (drilltwin.physics.bit_rock.steady_state) at the scenario's set point."""
    case = build_case(scenario)
    s, sim = case.string, scenario.simulation
    return steady_state(case.bit, sim.wob, sim.rotary_speed, s.c_axial_ns_m, s.c_torsion_nms, s.k_torsion_nm_rad), s


def test_drilling_ahead_at_the_steady_rop_of_the_model(scenario):
    """The rig starts in steady drilling (thesis Eq. 3-23, V0 = d0 Ω0/2π with
    d0 = (W0 − σal)/(ξaε + C_a Ω0/2π); 150 kN, 15 rad/s: stable, Table 3-1): in 5 s the bit goes
    V0 · 5 s deeper, ROP reads V0 and the hole depth follows. Tolerance 1e-4 relative."""
    ss, _ = thesis_steady(scenario)
    rig = quiet_rig(scenario)
    start = rig.true_values()["bit_depth"]
    for _ in range(10):
        frame = rig.advance(0.5)
    assert frame.values["bit_depth"] - start == pytest.approx(ss.rop_m_s * 5.0, rel=1e-4)
    assert frame.values["rop"] == pytest.approx(ss.rop_m_s, rel=1e-4)
    assert frame.values["hole_depth"] == frame.values["bit_depth"]
    assert frame.time_s == pytest.approx(5.0, abs=1e-9)


def test_hook_load_torque_and_wob_at_steady_drilling(scenario):
    """At steady drilling the block and the bit move together (Z = U), so the surface WOB is
    W0 = 150 kN and the hook load is the string's weight in mud minus W0. By hand (API RP 7G
    weights): 250 m of 91 lb/ft collars + 1750 m of 19.5 lb/ft pipe = 84 640 kg, in 1.2 sg mud
    (buoyancy 1 − 1200/7850) 703.2 kN. Surface torque = string twist −K_t·Φs = T0 + C_t Ω0
    (Eq. 3-24). Tolerance 1e-6 relative."""
    ss, string = thesis_steady(scenario)
    rig = quiet_rig(scenario)
    frame = rig.advance(1.0)
    weight = 9.80665 * (250 * 91 + 1750 * 19.5) * LB_FT * (1 - 1200 / 7850)
    assert weight == pytest.approx(703.2e3, rel=1e-4)
    assert frame.values["wob"] == pytest.approx(150e3, rel=1e-6)
    assert frame.values["hook_load"] == pytest.approx(weight - 150e3, rel=1e-6)
    assert frame.values["surface_torque"] == pytest.approx(-string.k_torsion_nm_rad * ss.twist_rad, rel=1e-6)
    assert frame.values["surface_torque"] == pytest.approx(ss.torque_on_bit_nm + string.c_torsion_nms * 15.0, rel=1e-6)


@pytest.mark.parametrize("inclination_deg", [0.0, 30.0, 60.0])
def test_string_friction_torque_and_hook_load_in_a_straight_inclined_hole(scenario, inclination_deg):
    """A straight hole inclined at I from surface (survey md 0-2100 m, tvd = md·cos I), friction
    factor 0.25: the soft-string side force per metre is the buoyed weight's normal component
    w·sin I (no curvature, so tension adds none; Johancsik et al. 1984), so the string's friction
    torque is 0.25·sin I·(w_c·250 m·r_c + w_p·(z − 250 m)·r_p), r the OD/2 (6.5-in collars, 5-in
    pipe), and the hook load of the rotating string is cos I·(w_c·250 m + w_p·(z − 250 m)) − WOB.
    Surface torque = T0 + C_t·Ω0 (Eq. 3-24) + that friction. w from the API RP 7G weights in
    1.2 sg mud (buoyancy 1 − 1200/7850). Tolerance 1e-4 relative on the torque (the model's 10-m
    elements give the element across the collar/pipe joint one radius; its table is read
    between 5-m bit depths), 1e-6 on the hook load."""
    inc = math.radians(inclination_deg)
    survey = SurveyConfig(md=[0.0, 2100.0], tvd=[0.0, 2100.0 * math.cos(inc)], friction_factor=0.25)
    inclined = scenario.model_copy(update={"well": scenario.well.model_copy(update={"survey": survey})})
    ss, string = thesis_steady(scenario)
    frame = quiet_rig(inclined).advance(1.0)
    z = frame.values["bit_depth"]
    buoyancy = 9.80665 * LB_FT * (1 - 1200 / 7850)
    w_c, w_p = 91 * buoyancy, 19.5 * buoyancy
    friction = 0.25 * math.sin(inc) * (w_c * 250 * 3.25 * IN + w_p * (z - 250) * 2.5 * IN)
    assert frame.values["surface_torque"] == pytest.approx(
        ss.torque_on_bit_nm + string.c_torsion_nms * 15.0 + friction, rel=1e-4)
    assert frame.values["hook_load"] == pytest.approx(math.cos(inc) * (w_c * 250 + w_p * (z - 250)) - 150e3, rel=1e-6)


def test_standpipe_pressure_against_hand_calculation(scenario):
    """Bourgoyne et al. (1986) ch. 4 Bingham-plastic losses by hand in field units for the
    scenario: 500 gpm of 10.0145 ppg (1.2 sg) mud, PV 20 cP, YP 15 lbf/100 ft², 8.5-in hole.
    Collars 6.5 × 2.8125 in, 820.2 ft: bore v = 25.82 ft/s, Re 21 855, turbulent, 440.5 psi;
    annulus v = 6.808 ft/s, Re 2456, turbulent, 84.4 psi. Pipe 5 × 4.276 in, 5741.5 ft: bore
    v = 11.17 ft/s, Re 7622, turbulent, 421.5 psi; annulus v = 4.323 ft/s, Re 1421, laminar,
    163.6 psi. Bit, three 14/32-in nozzles (0.45099 in²), 8.311e-5 ρq²/(0.95² A²) = 1133.5 psi.
    Total 2243.5 psi. Tolerance 0.5 % (the field constants are rounded)."""
    area = 3 * math.pi / 4 * (14 / 32 * IN) ** 2
    rig = quiet_rig(scenario, flow_rate_m3_s=500 * GAL / 60, nozzle_area_m2=area)
    assert rig.hydraulics.bit_pa / PSI == pytest.approx(1133.5, rel=1e-3)
    assert rig.hydraulics.string_pa / PSI == pytest.approx(440.5 + 421.5, rel=5e-3)
    assert rig.hydraulics.annulus_pa / PSI == pytest.approx(84.4 + 163.6, rel=5e-3)
    assert rig.advance(0.1).values["standpipe_pressure"] / PSI == pytest.approx(2243.5, rel=5e-3)


def test_block_moves_down_a_stand_and_pits_fill_the_new_hole(scenario):
    """Block: top − (drilled mod stand); pit gain: −(π/4 · 8.5² in² − steel of 5 × 4.276-in pipe)
    × drilled; flow out = flow in − that area × ROP. Tolerance 1e-9 relative."""
    rig = quiet_rig(scenario, stand_length_m=0.5, block_top_m=30.0)
    frame = rig.advance(13.0)
    drilled = frame.values["bit_depth"] - scenario.simulation.start_depth
    assert 0.5 < drilled < 1.0
    assert frame.values["block_position"] == pytest.approx(30.0 - (drilled - 0.5), rel=1e-9)
    area = math.pi / 4 * ((8.5 * IN) ** 2 - (5 * IN) ** 2 + (4.276 * IN) ** 2)
    assert frame.values["pit_gain"] == pytest.approx(-area * drilled, rel=1e-6)
    assert frame.values["pit_volume"] == pytest.approx(60.0 - area * drilled, rel=1e-9)
    assert frame.values["flow_out"] == pytest.approx(0.0315 - area * frame.values["rop"], rel=1e-9)


def test_set_points_ramp_at_the_rig_rate(scenario):
    """Target 200 kN / 17 rad/s from 150 kN / 15 rad/s at 10 kN/s and 0.5 rad/s²: the active set
    point is min(150 kN + 10 kN/s · t, 200 kN) and min(15 + 0.5 t, 17) rad/s, never beyond."""
    slow = scenario.rig.with_values(wob_ramp="10 kN/s", rotary_ramp="0.5 rad/s^2")
    rig = quiet_rig(scenario.model_copy(update={"rig": slow}))
    rig.set_point(wob_n=200e3, rotary_speed_rad_s=17.0)
    for k in range(1, 13):
        frame = rig.advance(0.5)
        t = 0.5 * k
        assert rig.active[0] == pytest.approx(min(150e3 + 10e3 * t, 200e3), rel=1e-9)
        assert rig.active[1] == pytest.approx(min(15.0 + 0.5 * t, 17.0), rel=1e-9)
        assert frame.values["rotary_speed"] == rig.active[1]
    assert rig.target == (200e3, 17.0)
    rig.set_point(wob_n=190e3)
    rig.advance(0.5)
    assert rig.active[0] == pytest.approx(195e3, rel=1e-9)


def test_set_points_outside_the_rig_limits_are_refused(scenario):
    rig = quiet_rig(scenario)
    with pytest.raises(ValueError, match=r"wob_n = 400000\.0: valid range 0 < wob_n <= 300000"):
        rig.set_point(wob_n=400e3, rotary_speed_rad_s=16.0)
    with pytest.raises(ValueError, match=r"rotary_speed_rad_s = nan"):
        rig.set_point(rotary_speed_rad_s=math.nan)
    assert rig.target == (150e3, 15.0)
    with pytest.raises(ValueError, match="below the current target"):
        rig.set_limit_high("wob", 100e3)
    with pytest.raises(ValueError, match=r"wob limit = 400000"):
        rig.set_limit_high("wob", 400e3)
    rig.set_limit_high("wob", 250e3)
    with pytest.raises(ValueError, match=r"wob_n <= 250000"):
        rig.set_point(wob_n=260e3)
    assert rig.target == (150e3, 15.0)


def test_remote_set_points_need_the_auto_driller_and_override_drops_it_at_once(scenario):
    rig = quiet_rig(scenario)
    with pytest.raises(PermissionError, match="auto-driller is disengaged"):
        rig.set_point(wob_n=160e3, remote=True)
    rig.engage_auto_driller()
    rig.set_point(wob_n=160e3, remote=True)
    rig.driller_override()
    with pytest.raises(PermissionError, match="driller override"):
        rig.set_point(wob_n=170e3, remote=True)
    assert rig.target == (160e3, 15.0)
    rig.set_point(wob_n=170e3)            # the driller's own input still works
    assert rig.target == (170e3, 15.0)


def test_torque_alarm_when_above_the_operator_limit(scenario):
    rig = quiet_rig(scenario)
    rig.advance(0.5)
    assert rig.alarms == ()
    rig.set_limit_high("torque", 10e3)      # the steady torque is about 17.5 kN·m
    assert any("surface torque" in a for a in rig.alarms)


def test_dropouts_are_absent_never_zero(scenario):
    """p = 0.4: about 40 % of the values are missing (binomial, 750 draws: within 5σ); every value
    present is the true one."""
    rig = quiet_rig(scenario, dropout_probability=0.4, seed=3)
    missing = 0
    for _ in range(50):
        frame = rig.advance(0.02)
        truth = rig.true_values()
        missing += len(REPORTED) - len(frame.values)
        for name, value in frame.values.items():
            assert value == truth[name]
    n, p = 50 * len(REPORTED), 0.4
    assert abs(missing - n * p) < 5 * math.sqrt(n * p * (1 - p))


def test_noise_has_the_stated_standard_deviation(scenario):
    """WOB noise 2 kN (default): the sample std of 400 residuals is within 15 % (≈ 4σ of the
    sampling error σ/√(2n) = 3.5 %)."""
    rig = VirtualRig(scenario, RigSettings(seed=11))
    residuals = [rig.advance(0.01).values["wob"] - rig.true_values()["wob"] for _ in range(400)]
    assert np.std(residuals) == pytest.approx(2e3, rel=0.15)


def test_deterministic_with_a_seed(scenario):
    def run(seed):
        rig = VirtualRig(scenario, RigSettings(seed=seed, dropout_probability=0.2))
        return [rig.advance(0.3).values for _ in range(5)]
    assert run(7) == run(7)
    assert run(7) != run(8)


@pytest.mark.parametrize("settings, message", [
    ({"dropout_probability": 1.0}, "dropout_probability = 1.0"),
    ({"flow_rate_m3_s": 0.0}, "flow_rate_m3_s = 0.0"),
    ({"noise": {"bit_speed": 1.0}}, "unknown channels"),
    ({"noise": {"wob": -1.0}}, r"noise\['wob'\] = -1.0"),
    ({"stand_length_m": 40.0}, "block_top_m = 30.0"),
])
def test_bad_settings_name_the_field(settings, message):
    with pytest.raises(ValueError, match=message):
        RigSettings(**settings)


def test_hydraulics_need_a_bingham_mud(scenario):
    mud = MudConfig(density=1200.0, flow_index=0.7, consistency_index=0.3)
    power_law = scenario.model_copy(update={"well": scenario.well.model_copy(update={"mud": mud})})
    with pytest.raises(ValueError, match="plastic_viscosity and yield_point"):
        VirtualRig(power_law)


def test_advance_needs_at_least_one_step(scenario):
    with pytest.raises(ValueError, match="dt_s = 0.0001"):
        quiet_rig(scenario).advance(1e-4)
