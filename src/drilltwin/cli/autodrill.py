"""`drilltwin autodrill`: drill a stand (or a section) of a scenario in closed loop with one of the
four driller policies, on the full RGD plant through noisy rig sensors and the safety
envelope; print the scores and write plots."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Optional

import numpy as np
import typer
from rich.console import Console

from .. import app as core
from ..control.envelope import Command
from ..control.policies import Setup, drill, make_policy
from ..control.policy import load_plugin, policy_names
from ..control.sensors import SensorSpec
from ..plan.report import json_safe
from ..sim.closed_loop import Mismatch
from ..io.folders import output_folder
from .common import (DEFAULT_SCENARIO, cli, console, csv_columns, error, escape, json_record, load, progress,
                     quantity, set_point, table)

RPM = 60 / (2 * math.pi)


SHOWN = (("time to drill (min)", "time_to_drill_s", 1 / 60), ("mean ROP (m/h)", "mean_rop_m_s", 3600),
         ("mean MSE at the bit (MPa)", "mean_mse_pa", 1e-6), ("stuck time after settling (s)", "stuck_s", 1),
         ("stuck fraction", "stuck_fraction", 1), ("stick-slip severity, window mean", "severity_mean", 1),
         ("stick-slip severity, window max", "severity_max", 1), ("bit-bounce fraction", "bit_bounce_fraction", 1),
         ("input violations (proposed / applied)", ("input_violations_proposed", "input_violations_applied"), 1),
         ("rate violations (proposed / applied)", ("rate_violations_proposed", "rate_violations_applied"), 1),
         ("envelope violations (applied, replayed) / refused / clamped",
          ("envelope_violations", "envelope_refusals", "envelope_modified"), 1),
         ("time above the rig torque (s)", "torque_over_limit_s", 1),
         ("max surface torque (kN·m)", "max_surface_torque_nm", 1e-3),
         ("max depth of cut per blade (mm)", "max_doc_per_blade_m", 1e3), ("control steps", "control_steps", 1))


def _rows(metrics: dict) -> dict[str, object]:
    out = {}
    for label, key, scale in SHOWN:
        out[label] = " / ".join(str(metrics[k]) for k in key) if isinstance(key, tuple) else metrics[key] * scale
    return out


def _default_start(sc, stand_m: float) -> float:
    """The scenario's start depth [m], moved up (and said so) when the stand would drill past
    the formation's base (kept if the stand is longer than the formation: then refused)."""
    depth, base = sc.simulation.start_depth, sc.formation.base_m
    if depth + stand_m > base and base - stand_m >= sc.formation.top_m:
        console.print(f"start depth {base - stand_m:g} m, not the scenario's {depth:g} m: the {stand_m:g} m stand "
                      f"must end at the formation's base ({base:g} m); --start-depth sets it")
        return base - stand_m
    return depth


@cli.command("autodrill")
def autodrill_cmd(
    scenario: Path = typer.Argument(DEFAULT_SCENARIO, help="Scenario YAML (default: the thesis case)."),
    policy: str = typer.Option("nmpc", help="The driller (a registered policy): nmpc, static (advice every 5 min), "
                                            "fixed (the start set point held), best-fixed, or one of a --plugin."),
    plugin: Optional[list[Path]] = typer.Option(None, "--plugin", help="Python file registering a policy "
                                                                       "(drilltwin.control.policy.register)."),
    top_drive: Optional[str] = typer.Option(None, "--top-drive", help="A top drive in the plant on the string's "
                                            "torsional chain: stiff (speed PI), soft (SoftSpeed) or ztorque "
                                            "(impedance matching); default: the thesis's imposed speed."),
    stand: str = typer.Option("30 m", help="Length to drill, e.g. '30 m' (a stand) or '300 m'."),
    out: Path = typer.Option(Path("out/autodrill"), help="Folder for plots, command log and summary JSON."),
    start_depth: Optional[str] = typer.Option(None, help="Bit depth at the start (default: the scenario's, or "
                                                         "higher so that the stand ends at the formation's base)."),
    wob: Optional[str] = typer.Option(None, help="Start surface WOB, e.g. '100 kN' (default: scenario)."),
    speed: Optional[str] = typer.Option(None, help="Start surface rotary speed, e.g. '10 rad/s' (default: scenario)."),
    mismatch: float = typer.Option(0.0, min=-0.9, max=0.9, help="Model error m: the plant has (1+m)·μ and "
                                                                "(1−m)·damping of the controllers' model."),
    sensor_rate: Optional[float] = typer.Option(None, min=0.01, help="Sensor rate [Hz] (default: every control "
                                                                     "step, 10 Hz)."),
    seed: int = typer.Option(0, help="Seed of the sensor noise."),
    as_json: bool = typer.Option(False, "--json", help="Print the scores as JSON on stdout."),
) -> None:
    """Closed-loop auto-driller run: one policy against the full RGD delay plant (never the
    controller's own model), through seeded noisy sensors and the safety envelope."""
    sc = load(scenario)
    length = quantity(stand, "length", "--stand", 30.0)
    depth = quantity(start_depth, "length", "--start-depth", _default_start(sc, length))
    start = Command(*set_point(sc, quantity(wob, "force", "--wob", sc.simulation.wob),
                               quantity(speed, "angular_speed", "--speed", sc.simulation.rotary_speed)))
    spec = SensorSpec(sample_interval_s=None if sensor_rate is None else 1.0 / sensor_rate, seed=seed)
    try:
        for path in plugin or ():
            load_plugin(path)
        if policy not in policy_names():
            raise ValueError(f"--policy {policy!r}: valid are {', '.join(policy_names())}")
        setup = Setup.create(sc, core.build_case(sc), stand_m=length, start_depth_m=depth, start=start,
                             mismatch=Mismatch(mismatch, -mismatch), sensors=spec)
        if top_drive is not None:
            setup = setup.with_drive(top_drive)
        with progress() as bar:
            build = bar.add_task(f"building the {policy} policy"
                                 + (" (drill-off scan)" if policy == "best-fixed" else ""), total=1.0)
            driller = make_policy(policy, setup, progress=lambda f: bar.update(build, completed=f))
            bar.update(build, completed=1.0)
            task = bar.add_task(f"drilling {length:g} m ({policy})", total=1.0)
            result = drill(setup, driller, progress=lambda f: bar.update(task, completed=f))
    except (ValueError, RuntimeError) as exc:
        error(str(exc))
    output_folder(out)
    from ..plots_closed_loop import plot_depth, plot_stability_path, plot_time

    title = f"{sc.name}: {policy}, {depth:g}-{depth + length:g} m"
    tops = [float(t) for t in setup.layers.tops_m if depth < t < depth + length]
    files = {"time": plot_time([result], out / "time.png", title),
             "depth": plot_depth([result], out / "depth.png", title, tops),
             "stability_path": plot_stability_path([result], setup.stability_bands(), out / "stability_path.png",
                                                   title)}
    log = csv_columns(result.log)
    np.savetxt(out / "commands.csv", np.column_stack(list(log.values())), delimiter=",", header=",".join(log),
               comments="")
    report = {"scenario": sc.name, "policy": policy, "start_depth_m": depth, "stand_m": length,
              "start_command": {"wob_n": start.wob_n, "omega_rad_s": start.rotary_speed_rad_s},
              "mismatch": {"friction": mismatch, "damping": -mismatch}, "metrics": result.metrics,
              "policy_report": result.policy,
              "files": {k: str(v) for k, v in files.items()} | {"commands": str(out / "commands.csv")}}
    text = json.dumps(json_safe(report), indent=2)
    (out / "summary.json").write_text(text)
    if as_json:
        typer.echo(json.dumps(json_record(json_safe(report)), indent=2))
        return
    c = Console()
    c.print(table(f"{title} ({'reached' if result.metrics['reached'] else 'NOT reached'})", _rows(result.metrics)))
    solver = result.policy.get("solver")
    if solver:
        c.print(table("NMPC solves", solver))
    c.print(escape(f"wrote {', '.join(str(v) for v in files.values())}, {out / 'commands.csv'}, "
                   f"{out / 'summary.json'}"))
