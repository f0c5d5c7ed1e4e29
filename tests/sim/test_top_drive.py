"""Top-drive models on the RGD plant: the stiff drive against the thesis's imposed speed, wave
reflection and modal damping of the soft drives, the motor torque limit, bad parameters."""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from drilltwin.config import load_scenario
from drilltwin.physics.torsional_chain import characteristic_impedance_nms, torsional_string
from drilltwin.sim.rgd import RGDSimulator
from drilltwin.sim.rgd_chain import torsional_modes
from drilltwin.sim.top_drive import DriveKind, TopDrive, reflection_coefficient

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "thesis_8.5in.yaml"
T_MAX = 40e3  # the example rig's torque limit [N·m]


@pytest.fixture(scope="module")
def chain_case():
    """The thesis string as a chain (rigid BHA), its pipe impedance, first mode and the three drives."""
    sections = load_scenario(EXAMPLE).drill_string.sections_si()
    chain = torsional_string(sections, 0.05)
    z = characteristic_impedance_nms(sections[-1])
    w1 = float(chain.frequencies_rad_s(1)[0])
    drives = {"stiff": TopDrive.stiff(T_MAX), "soft": TopDrive.soft(T_MAX, z, w1),
              "ztorque": TopDrive.z_torque(T_MAX, z, chain.series_stiffness_nm_rad)}
    return chain, z, w1, drives


def _plant(bit, string, chain, drive, omega, **kw):
    string = replace(string, k_torsion_nm_rad=chain.series_stiffness_nm_rad)
    return RGDSimulator(bit, string, 150e3, omega, dt_s=1e-3, perturbation=0.05, chain=chain, top_drive=drive, **kw)


def test_stiff_drive_reproduces_the_imposed_speed(thesis_bit, thesis_string):
    """The stiff speed PI (J = 2900 kg·m², 20 rad/s loop) on the lumped RGD string against the
    thesis's imposed speed, 150 kN: in stick-slip at 6 rad/s (stuck 22 % of the time) the mean
    ROP within 2 %, the stuck fraction within 0.01 and the severity within 2 % over 60 s after a
    30-s transient (measured: 0.5 %, 0.0003, 0.06 %); at the stable 15 rad/s the ROP within 1e-5."""
    for omega, rop_tol in ((6.0, 0.02), (15.0, 1e-5)):
        imposed = RGDSimulator(thesis_bit, thesis_string, 150e3, omega, dt_s=1e-3, perturbation=0.05,
                               settle_s=30.0).run(90.0)
        driven = RGDSimulator(thesis_bit, thesis_string, 150e3, omega, dt_s=1e-3, perturbation=0.05, settle_s=30.0,
                              top_drive=TopDrive.stiff(T_MAX)).run(90.0)
        assert driven.mean_rop_m_s == pytest.approx(imposed.mean_rop_m_s, rel=rop_tol)
        assert abs(driven.stuck_fraction - imposed.stuck_fraction) <= 0.01
        if omega == 6.0:
            assert imposed.stuck_fraction > 0.1
            assert driven.stick_slip_severity == pytest.approx(imposed.stick_slip_severity, rel=0.02)
        assert np.nanmax(driven.motor_torque_nm) <= T_MAX and np.all(np.isnan(imposed.motor_torque_nm))


def test_reflection_at_the_top(chain_case):
    """r = (Z − Z_d)/(Z + Z_d) of an upward wave at the first mode ω₁: the tuned SoftSpeed drive
    has Z_d(iω_s) = K_p = Z exactly (r = 0 to rounding); the stiff drive reflects as a fixed end
    (|r| > 0.99); Z-Torque with the low-frequency spring equal to K_t absorbs partly (|r| < 0.5,
    closed form ≈ 1.1/|2 − 1.1i| = 0.48 as K_t/(Zω₁) ≈ 1.1) and fully as τ → ∞ (|r| < 0.02)."""
    chain, z, w1, drives = chain_case
    r = {k: complex(reflection_coefficient(d.impedance(w1), z)) for k, d in drives.items()}
    assert abs(r["soft"]) < 1e-12
    assert abs(r["stiff"]) > 0.99 and r["stiff"].real < 0
    assert abs(r["ztorque"]) < 0.5
    matched = TopDrive.z_torque(T_MAX, z, chain.series_stiffness_nm_rad, stiffness_ratio=0.01)
    assert abs(reflection_coefficient(matched.impedance(w1), z)) < 0.02
    assert reflection_coefficient(0.0, z) == pytest.approx(1.0)  # free top


def test_soft_drives_damp_the_first_mode(chain_case):
    """Linearised plant (bit off bottom): under the stiff drive the string's first mode keeps
    the structural damping ratio 0.05 (± 0.005); SoftSpeed and Z-Torque raise it above 0.2."""
    chain, _, _, drives = chain_case
    zeta = {k: torsional_modes(chain, d, 10.0)[0, 1] for k, d in drives.items()}
    assert zeta["stiff"] == pytest.approx(0.05, abs=0.005)
    assert zeta["soft"] > 0.2 and zeta["ztorque"] > 0.2


def test_soft_drives_damp_a_kicked_oscillation(thesis_bit, thesis_string, chain_case):
    """On the full plant (chain, RGD bit, 150 kN, 16 rad/s) a 5 % bit-speed kick: the bit-speed
    swing over 20-25 s relative to 0-5 s is below a third of the stiff drive's with SoftSpeed
    and Z-Torque (measured: 0.18 stiff, 0.023 soft, 0.006 Z-Torque)."""
    chain, _, _, drives = chain_case
    decay = {}
    for k, d in drives.items():
        r = _plant(thesis_bit, thesis_string, chain, d, 16.0).run(25.0)
        early = np.ptp(r.bit_speed_rad_s[r.t_s < 5.0])
        late = np.ptp(r.bit_speed_rad_s[r.t_s > 20.0])
        decay[k] = late / early
    assert decay["soft"] < decay["stiff"] / 3 and decay["ztorque"] < decay["stiff"] / 3


@pytest.mark.parametrize("kind", ["soft", "ztorque"])
def test_motor_torque_stays_within_its_limit(thesis_bit, thesis_string, chain_case, kind):
    """In stick-slip (150 kN, 8 rad/s) the motor torque reaches the drive's 40 kN·m limit and
    never leaves [0, T_max]."""
    chain, _, _, drives = chain_case
    r = _plant(thesis_bit, thesis_string, chain, drives[kind], 8.0).run(40.0)
    assert np.all(np.isfinite(r.motor_torque_nm))
    assert r.motor_torque_nm.min() >= 0.0 and r.motor_torque_nm.max() <= T_MAX
    assert r.motor_torque_nm.max() == T_MAX
    assert r.stuck_fraction > 0


def test_surface_readings_at_steady_drilling(thesis_bit, thesis_string, chain_case):
    """Steady start under the stiff drive (150 kN, 15 rad/s): the top element carries the torque
    on bit plus every node's damper torque, T0 + Ω0·Σc_i (closed form, 1e-9), the rotor turns at
    Ω0, and both hold after 10 s (1e-3)."""
    from drilltwin.physics.bit_rock import steady_state

    chain, _, _, drives = chain_case
    sim = RGDSimulator(thesis_bit, replace(thesis_string, k_torsion_nm_rad=chain.series_stiffness_nm_rad),
                       150e3, 15.0, dt_s=1e-3, chain=chain, top_drive=drives["stiff"])
    s = sim.string
    t0 = steady_state(thesis_bit, 150e3, 15.0, s.c_axial_ns_m, s.c_torsion_nms, s.k_torsion_nm_rad).torque_on_bit_nm
    expected = t0 + 15.0 * float(np.sum(chain.damping_nms))
    assert sim.surface_torque_nm == pytest.approx(expected, rel=1e-9) and sim.top_speed_rad_s == 15.0
    sim.run(10.0)
    assert sim.surface_torque_nm == pytest.approx(expected, rel=1e-3)
    assert sim.top_speed_rad_s == pytest.approx(15.0, rel=1e-3)


def test_steady_torque_above_the_limit_is_refused(thesis_bit, thesis_string, chain_case):
    chain, _, _, _ = chain_case
    with pytest.raises(ValueError, match="max_torque_nm"):
        _plant(thesis_bit, thesis_string, chain, TopDrive.stiff(5e3), 15.0)


def test_bad_drive_parameters_are_refused():
    with pytest.raises(ValueError, match="inertia_kg_m2"):
        TopDrive.stiff(T_MAX, inertia_kg_m2=-1.0)
    with pytest.raises(ValueError, match="bandwidth_rad_s"):
        TopDrive.stiff(T_MAX, bandwidth_rad_s=float("nan"))
    with pytest.raises(ValueError, match="max_torque_nm"):
        TopDrive.stiff(0.0)
    with pytest.raises(ValueError, match="Z-Torque"):
        TopDrive(DriveKind.ZTORQUE, 2900.0, T_MAX, 1e4, 1e4)
    with pytest.raises(ValueError, match="inertia_compensation"):
        TopDrive(DriveKind.SOFT, 2900.0, T_MAX, 300.0, 500.0, inertia_compensation_kg_m2=2900.0)
    with pytest.raises(ValueError, match="kind"):
        TopDrive("stiff", 2900.0, T_MAX, 1e4, 1e4)
    with pytest.raises(ValueError, match="pipe_impedance_nms"):
        reflection_coefficient(1.0, 0.0)
