"""Static set-point optimiser (control/setpoint.py) on the thesis case (Table 3-1, rig limits
of examples/thesis_8.5in.yaml: 300 kN, 200 rpm, 40 kN·m), margin 0.1."""

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from drilltwin.app import build_case
from drilltwin.cli import optimize as _optimize_cli  # noqa: F401  (registers `optimize` on the shared app)
from drilltwin.cli.common import cli
from drilltwin.config import load_scenario
from drilltwin.control.setpoint import InfeasibleSetpoint, SetpointLimits, optimize_setpoint, stability_table
from drilltwin.physics.bit_rock import contact_wob, steady_state
from drilltwin.physics.specific_energy import bit_area, mse, msi_from_mse
from drilltwin.sim.rgd import RGDSimulator
from drilltwin.sim.stability import critical_speed, rightmost_mode

SCENARIO = Path(__file__).resolve().parents[2] / "examples" / "thesis_8.5in.yaml"
MARGIN = 0.1


@pytest.fixture(scope="module")
def setup():
    sc = load_scenario(SCENARIO)
    case = build_case(sc)
    # the box these tests were set in: the rig's limits with a floor of 10 kN and 40 rpm
    limits = SetpointLimits.from_rig(sc.rig.with_values(min_wob="10 kN", min_rotary_speed="40 rpm"))
    return case, limits, stability_table(case.bit, case.string, limits, case.options)


def _dense_grid(case, limits, table, n=201):
    """Independent steady-state evaluation on a WOB × speed grid: physics.bit_rock.steady_state
    (Eq. 3-22 to 3-24) and physics.specific_energy.mse at the bit; constraints as documented."""
    bit, s, opt = case.bit, case.string, case.options
    c_a, c_t = s.c_axial_ns_m + opt.extra_c_axial_ns_m, s.c_torsion_nms + opt.extra_c_torsion_nms
    wobs = np.linspace(max(limits.wob_min_n, 1.001 * contact_wob(bit)), limits.wob_max_n, n)
    omegas = np.linspace(limits.omega_min_rad_s, limits.omega_max_rad_s, n)
    rop, mse_ = np.empty((n, n)), np.empty((n, n))
    feasible = np.empty((n, n), bool)
    lo = np.interp(wobs, table.wob_n, table.omega_lo_rad_s)
    hi = np.interp(wobs, table.wob_n, table.omega_hi_rad_s)
    for i, w in enumerate(wobs):
        for j, o in enumerate(omegas):
            ss = steady_state(bit, w, o, c_a, c_t, s.k_torsion_nm_rad)
            rop[i, j] = ss.rop_m_s
            mse_[i, j] = mse(ss.wob_on_bit_n, ss.torque_on_bit_nm, o, ss.rop_m_s, bit_area(2 * bit.radius_m))
            feasible[i, j] = (ss.torque_on_bit_nm + c_t * o <= limits.torque_max_nm
                              and ss.depth_of_cut_m / bit.blades <= opt.doc_cap_per_blade_m
                              and (1 + MARGIN) * lo[i] <= o <= hi[i] / (1 + MARGIN))
    return {"mse": mse_, "msi": msi_from_mse(mse_, rop), "rop": rop}, feasible


@pytest.fixture(scope="module")
def dense_grid(setup):
    return _dense_grid(*setup)


@pytest.mark.parametrize("objective", ["mse", "msi", "rop"])
def test_optimum_matches_dense_grid_search(setup, dense_grid, objective):
    """IPOPT's optimum is feasible, at least as good as the best of a 201 × 201 grid evaluated
    independently, and the grid's best is within 0.5 % of it (the grid step)."""
    case, limits, table = setup
    opt = optimize_setpoint(case.bit, case.string, limits, objective, MARGIN, case.options, table=table)
    values, feasible = dense_grid
    grid = values[objective][feasible]
    best = grid.max() if objective == "rop" else grid.min()
    assert all(c.slack >= -1e-6 * max(abs(c.limit), 1.0) for c in opt.constraints)
    if objective == "rop":
        assert best <= opt.objective_value * (1 + 1e-9) and best >= opt.objective_value * (1 - 5e-3)
    else:
        assert best >= opt.objective_value * (1 - 1e-7) and best <= opt.objective_value * (1 + 5e-3)


def test_minimum_mse_is_the_closed_form(setup):
    """Teale's MSE at the bit with Detournay's forces: MSE = (ξεad + F)/A + ε + μγF/(ad), so
    dMSE/dd = 0 at d* = √(μγFπ/(ξε)) whatever the damping, and W* = F + d*(ξεa + C_aΩ/2π).
    MSE hardly depends on Ω, the tie-break takes the fastest: Ω at the rig's limit."""
    case, limits, table = setup
    bit, s = case.bit, case.string
    opt = optimize_setpoint(bit, s, limits, "mse", MARGIN, case.options, table=table)
    f = contact_wob(bit)
    d_star = math.sqrt(bit.mu * bit.gamma * f * math.pi / (bit.xi * bit.epsilon_pa))
    w_star = f + d_star * (bit.xi * bit.epsilon_pa * bit.radius_m
                           + s.c_axial_ns_m * limits.omega_max_rad_s / (2 * math.pi))
    assert opt.depth_of_cut_m == pytest.approx(d_star, rel=5e-3)
    assert opt.wob_n == pytest.approx(w_star, rel=5e-3)
    assert opt.omega_rad_s == pytest.approx(limits.omega_max_rad_s, rel=1e-6)
    assert "rig max rotary speed" in opt.active


def test_fastest_set_point_is_limited_by_torsional_stability_and_rig_speed(setup):
    """MSI and ROP agree on the thesis case: full speed, and the WOB up to where a torsional
    mode turns unstable below (1 + m)·Ω_max; both limits are active with positive multipliers."""
    case, limits, table = setup
    msi_opt = optimize_setpoint(case.bit, case.string, limits, "msi", MARGIN, case.options, table=table)
    rop_opt = optimize_setpoint(case.bit, case.string, limits, "rop", MARGIN, case.options, table=table)
    assert msi_opt.wob_n == pytest.approx(rop_opt.wob_n, rel=1e-6)
    active = {c.name: c for c in rop_opt.constraints if c.active}
    assert set(active) == {"stability: upper speed limit (torsional mode)", "rig max rotary speed"}
    assert all(c.multiplier > 0 for c in active.values())
    assert rop_opt.omega_rad_s * (1 + MARGIN) == pytest.approx(rop_opt.stable_band_hi_rad_s, rel=1e-6)


def test_optimum_drills_steadily_in_the_full_model(setup):
    """At the ROP optimum the RGD delay model (not the steady formulas) drills steadily: the
    mean ROP is the optimiser's steady ROP within 0.5 %, and a 5 % bit-speed kick decays at
    the rate of the linearised model's rightmost eigenvalue (sim.stability): the peak-to-peak
    bit speed over 35 s shrinks by exp(Re λ·35 s) within 0.1. (Near the band's edge that
    decay is slow: the margin is on speed, not on damping.)"""
    case, limits, table = setup
    opt = optimize_setpoint(case.bit, case.string, limits, "rop", MARGIN, case.options, table=table)
    r = RGDSimulator(case.bit, case.string, opt.wob_n, opt.omega_rad_s, dt_s=2e-3, options=case.options,
                     perturbation=0.05, settle_s=20.0).run(40.0)
    assert r.stuck_fraction == 0.0 and r.off_bottom_fraction == 0.0
    assert r.mean_rop_m_s == pytest.approx(opt.rop_m_s, rel=5e-3)
    ratio = np.ptp(r.bit_speed_rad_s[r.t_s > 35]) / np.ptp(r.bit_speed_rad_s[r.t_s < 5])
    rate = rightmost_mode(case.bit, case.string, opt.wob_n, opt.omega_rad_s, case.options).growth_rate_1_s
    assert rate < 0 and ratio < 1
    assert ratio == pytest.approx(math.exp(rate * 35.0), abs=0.1)


def test_stability_table_nodes_are_the_critical_speeds(setup):
    """The table's lower edge at a node is sim.stability's critical speed there (20 against 40
    collocation nodes: within 1e-4 relative)."""
    case, limits, table = setup
    k = 4
    crit = critical_speed(case.bit, case.string, float(table.wob_n[k]), case.options,
                          (0.5 * limits.omega_min_rad_s, 2 * limits.omega_max_rad_s), n_scan=16)
    assert table.omega_lo_rad_s[k] == pytest.approx(crit.omega_c_rad_s, rel=1e-4)
    assert np.all(np.diff(table.wob_n) > 0)


def test_empty_feasible_set_names_the_conflicting_limits(setup):
    """With 0.8 kN·m of torque the string's damping torque C_t·Ω at the lowest stable speed
    and the friction torque leave nothing: the torque limit conflicts with stability."""
    case, limits, table = setup
    tight = replace(limits, torque_max_nm=800.0)
    with pytest.raises(InfeasibleSetpoint) as err:
        optimize_setpoint(case.bit, case.string, tight, "rop", MARGIN, case.options, table=table)
    assert "rig max torque (surface)" in err.value.conflicts
    assert "stability: lower speed limit" in err.value.conflicts
    assert "rig max torque (surface) conflicts with stability: lower speed limit" in str(err.value)


def test_bad_arguments_are_refused(setup):
    case, limits, table = setup
    with pytest.raises(ValueError, match="objective = 'cost'"):
        optimize_setpoint(case.bit, case.string, limits, "cost", table=table)
    with pytest.raises(ValueError, match="margin = 1.5"):
        optimize_setpoint(case.bit, case.string, limits, "mse", 1.5, table=table)
    with pytest.raises(ValueError, match="wob_min_n = 400000.0 N must be below"):
        replace(limits, wob_min_n=400e3)
    with pytest.raises(ValueError, match="limits.torque_max_nm = nan"):
        replace(limits, torque_max_nm=float("nan"))


def test_cli_optimize_reports_the_optimum_and_its_active_limits(setup):
    """`drilltwin optimize --objective rop --json` on the thesis scenario gives the function's
    optimum (same table, cached) and names its active limits."""
    case, limits, table = setup
    result = CliRunner().invoke(cli, ["optimize", str(SCENARIO), "--objective", "rop", "--json",
                                      "--wob-min", "10 kN", "--speed-min", "40 rpm"])
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    direct = optimize_setpoint(case.bit, case.string, limits, "rop", MARGIN, case.options, table=table)
    assert report["wob_n"] == pytest.approx(direct.wob_n, rel=1e-9)
    assert set(report["active"]) == set(direct.active)


def test_cli_optimize_exits_3_when_nothing_is_admissible(setup):
    """Margin 1: (1 + m)·Ω_lo >= 2 × 11.8 rad/s exceeds the rig's 20.9 rad/s at every WOB."""
    result = CliRunner().invoke(cli, ["optimize", str(SCENARIO), "--margin", "1.0"])
    assert result.exit_code == 3
    assert "stability: lower speed limit" in " ".join(result.output.split())
