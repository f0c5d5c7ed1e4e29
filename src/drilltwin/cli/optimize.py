"""`drilltwin optimize`: the static set point (WOB, rotary speed) of least MSE or MSI, or of most
ROP, inside the rig limits, the founder point and the stability band, for one formation."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from enum import Enum
from pathlib import Path
from typing import Optional

import typer
from rich.console import Console

from .. import app as core
from ..control.setpoint import InfeasibleSetpoint, SetpointLimits, optimize_setpoint
from ..display import in_unit
from .common import (DEFAULT_SCENARIO, cli, console, error, escape, grid, json_record, load, quantity, said, set_point,
                     shown, table)

RPM = 60 / (2 * math.pi)
SHOWN_AS = {"N": "kN", "N*m": "kN·m", "m": "mm", "rad/s": "rpm", "Pa": "MPa", "Pa*s/m": "MPa·s/m", "m/s": "m/h"}
"""The unit a constraint or objective held in an SI unit (control.setpoint's spelling) is shown in."""


class Objective(str, Enum):
    mse = "mse"
    msi = "msi"
    rop = "rop"


@cli.command("optimize")
def optimize_cmd(
    scenario: Path = typer.Argument(DEFAULT_SCENARIO, help="Scenario YAML (default: the thesis case)."),
    objective: Objective = typer.Option(Objective.mse, help="Minimise MSE or MSI, or maximise ROP."),
    margin: float = typer.Option(0.1, min=0.0, max=1.0, help="Stability margin m: (1+m)·Ω_lo <= Ω <= Ω_hi/(1+m)."),
    depth: Optional[str] = typer.Option(None, help="Depth whose formation layer to use (default: the start depth)."),
    epsilon: Optional[str] = typer.Option(None, help="Override the intrinsic specific energy ε, e.g. '250 MPa'."),
    sigma: Optional[str] = typer.Option(None, help="Override the contact strength σ, e.g. '170 MPa'."),
    wear_flat: Optional[str] = typer.Option(None, help="Override the bit's wear-flat length l, e.g. '2 mm'."),
    wob_min: Optional[str] = typer.Option(None, help="Lowest surface WOB to consider (default: the rig's min_wob)."),
    speed_min: Optional[str] = typer.Option(None, help="Lowest surface rotary speed to consider (default: the "
                                                       "rig's min_rotary_speed)."),
    as_json: bool = typer.Option(False, "--json", help="Print the result as JSON on stdout."),
) -> None:
    """Static set-point optimiser (advisory, and the auto-driller's fallback): steady drilling of
    the RGD model, rig limits, founder point and linear stability band with a margin."""
    sc = load(scenario)
    case = core.build_case(sc)
    at = quantity(depth, "length", "--depth", sc.simulation.start_depth)
    try:
        bit = sc.bit_rock(at)
    except ValueError as exc:
        error(f"--depth: {exc}")
    bit = bit.with_rock(quantity(epsilon, "pressure", "--epsilon", bit.epsilon_pa),
                        quantity(sigma, "pressure", "--sigma", bit.sigma_pa))
    bit = replace(bit, wear_flat_m=quantity(wear_flat, "length", "--wear-flat", bit.wear_flat_m))
    try:
        low_wob, low_speed = set_point(sc, quantity(wob_min, "force", "--wob-min", sc.rig.min_wob),
                                       quantity(speed_min, "angular_speed", "--speed-min", sc.rig.min_rotary_speed),
                                       "--wob-min", "--speed-min")
        limits = SetpointLimits.from_rig(sc.rig.with_values(min_wob=low_wob, min_rotary_speed=low_speed))
        with console.status("stability band of the string and bit (cached per case) ..."):
            opt = optimize_setpoint(bit, case.string, limits, objective.value, margin, case.options)
    except InfeasibleSetpoint as exc:
        console.print(f"[red]infeasible:[/red] {escape(str(exc))}")
        raise typer.Exit(3)
    except (ValueError, RuntimeError) as exc:
        error(str(exc))
    report = {"scenario": sc.name, "depth_m": at, "epsilon_pa": bit.epsilon_pa, "sigma_pa": bit.sigma_pa,
              "wear_flat_m": bit.wear_flat_m} | opt.to_dict()
    if as_json:
        typer.echo(json.dumps(json_record(report), indent=2))
        return
    c = Console()
    unit = SHOWN_AS[opt.objective_unit]
    c.print(table(f"Optimum ({objective.value}, margin {margin:g}): {sc.name}, "
                  f"ε = {said(bit.epsilon_pa, 'Pa', 'MPa')}, σ = {said(bit.sigma_pa, 'Pa', 'MPa')}, "
                  f"l = {said(bit.wear_flat_m, 'm', 'mm')}", {
                      "surface WOB (kN)": opt.wob_n / 1e3,
                      "rotary speed (rpm)": opt.omega_rad_s * RPM, "rotary speed (rad/s)": opt.omega_rad_s,
                      f"objective {objective.value} ({unit})":
                          in_unit(opt.objective_value, opt.objective_unit, unit, "si")[0]}))
    top = ", its top the top of the scan" if opt.stable_band_hi_rad_s >= 2 * limits.omega_max_rad_s else ""
    c.print(table("Steady drilling there", {
        "ROP (m/h)": opt.rop_m_s * 3600, "MSE (MPa)": opt.mse_pa / 1e6, "MSI (MPa·s/m)": opt.msi_pa_s_m / 1e6,
        "torque on bit (kN·m)": opt.torque_on_bit_nm / 1e3, "surface torque (kN·m)": opt.surface_torque_nm / 1e3,
        "depth of cut (mm/rev)": opt.depth_of_cut_m * 1e3,
        "depth of cut (mm/blade)": opt.depth_of_cut_per_blade_m * 1e3,
        f"stable band at this WOB{top} (rpm)": (opt.stable_band_lo_rad_s * RPM, opt.stable_band_hi_rad_s * RPM)}))
    c.print(grid("Constraints (value, limit and slack in the unit of the row; multiplier: objective gained per "
                 "unit the limit is relaxed)", dict.fromkeys(("constraint", "value", "limit", "slack", "multiplier",
                                                              "active")), [_constraint_row(con, opt) for con in
                                                                           opt.constraints]))


def _constraint_row(con, opt) -> tuple[str, ...]:
    """A constraint's cells with its value, limit, slack and multiplier in the --units system."""
    unit, goal = SHOWN_AS[con.unit], SHOWN_AS[opt.objective_unit]
    (value, label), (limit, _), (slack, _) = (shown(x, con.unit, unit) for x in (con.value, con.limit, con.slack))
    per, goal_label = shown(con.multiplier, opt.objective_unit, goal)
    per /= shown(1.0, con.unit, unit)[0]
    return (con.name, f"{value:.6g} {label}", f"{limit:.6g} {label}", f"{slack:.3g} {label}",
            f"{per:.3g} {goal_label} per {label}" if con.active else "", "ACTIVE" if con.active else "")
