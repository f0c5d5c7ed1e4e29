"""`drilltwin train SCENARIO.yaml`: the virtual rig with scripted events (drilltwin.twin.training),
driven by a policy or by hand through the dashboard, scored: score.json and score.png in --out.

The runner is drilltwin.live.run_training.
"""

from __future__ import annotations

import asyncio
import json
from pathlib import Path
from typing import Optional

import typer

from ..config import ConfigError
from ..plan.report import json_safe
from .common import cli, console, error, json_record, table

BY_HAND_SPEEDUP = 3.0
"""Default rig time per wall time when a driller drives by hand (a person has to keep up)."""
def _rows(result: dict) -> dict[str, object]:
    m, s = result["metrics"], result["score"]
    kick = m["kick"]

    def num(x, fmt):
        return "n/a" if x is None else format(x, fmt)

    rows = {"driven by": result["driven_by"]["policy"] or "by hand", "ended": result["ended"],
            "time to depth (min)": num(m["time_to_depth_min"], ".1f"),
            "projected time to depth (min)": num(m["projected_time_to_depth_min"], ".1f"),
            "drilled (m)": m["drilled_m"], "mean ROP (m/h)": m["mean_rop_m_h"],
            "mean MSE (MPa)": m["mean_mse_mpa"], "mean ε (MPa)": m["mean_epsilon_mpa"],
            "dysfunction (s, %)": f"{m['dysfunction_s']:.1f}, {num(m['dysfunction_percent'], '.1f')}",
            "envelope refusals": m["envelope_refusals"]}
    if kick is not None:
        rows["kick: detection, response (s)"] = f"{num(kick['detection_s'], '.1f')}, {num(kick['response_s'], '.1f')}"
    rows |= {f"score: {k}": f"{v:.2f} (weight {s['weights'][k]:g})" for k, v in s["parts"].items()}
    rows["score (0-100)"] = f"{s['total']:.1f}"
    return rows


@cli.command("train")
def train_cmd(
    scenario_file: Path = typer.Argument(..., help="Training scenario YAML: a scenario with a training: section "
                                                   "(examples/training/)."),
    policy: str = typer.Option("nmpc", help="The auto-driller (a registered policy): nmpc, static, fixed, ..."),
    by_hand: bool = typer.Option(False, "--by-hand", help="No auto-driller: drive by hand from the dashboard "
                                                          "(take manual control there)."),
    speedup: Optional[float] = typer.Option(None, min=1.0, max=200.0, help="Rig time per wall time (default: 3 for "
                                                                           "the NMPC and by hand, 30 otherwise)."),
    port: int = typer.Option(8000, min=0, max=65535, help="Dashboard port on 127.0.0.1 (0: a free one)."),
    out: Path = typer.Option(Path("out/train"), help="Folder for score.json, score.png, the store and certificates."),
    as_json: bool = typer.Option(False, "--json", help="Print the score as JSON on stdout."),
) -> None:
    """Run a training scenario (scripted formation change, stick-slip, kick, washout, bit wear) and score it."""
    from ..live import DemoOptions, run_training
    from ..twin.training import load_training

    try:
        scenario, training = load_training(scenario_file)
    except (ConfigError, FileNotFoundError) as exc:
        error(str(exc))
    options = DemoOptions(policy=None if by_hand else policy, speedup=speedup or (BY_HAND_SPEEDUP if by_hand else None),
                          port=port, out=out)

    def show(demo) -> None:
        console.print(f"dashboard: {demo.url}  (log in as {demo.web_user} / {demo.web_password} to view"
                      f"{' and take manual control to drive' if by_hand else ''}); {demo.policy_note}; "
                      f"{demo.speedup:g}× real time, up to {training.time_limit / demo.speedup:.0f} s of wall time")

    try:
        with console.status(f"training run: {scenario.name} ..."):
            result = asyncio.run(run_training(scenario, training, options, on_start=show))
    except ValueError as exc:
        error(str(exc))
    if as_json:
        typer.echo(json.dumps(json_record(json_safe({k: v for k, v in result.score.items() if k != "timeline"}))))
        return
    from rich.console import Console

    Console().print(table(f"drilltwin train: {scenario.name}", _rows(result.score) | {
        "score.json": str(result.score_json), "score.png": str(result.plot_png)}))
