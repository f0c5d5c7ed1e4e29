"""`drilltwin plan`: drill a planned section in the twin (road map verified by the full RGD
simulator, stick-slip risk, margins, cost, trip-speed envelope), compare what-if plans, run a
seeded Monte Carlo on local cores or a dask cluster, and write an HTML + JSON report.
`drilltwin calibrate`: the USROP benchmark protocols (continuous, one-for-all, all-for-one) on any
number of depth logs, ROP models beside the training mean and GradientBoostingRegressor."""

from __future__ import annotations

import json
from pathlib import Path

import typer
from rich.console import Console
from rich.table import Table

from ..config import ConfigError
from ..plan import load_plan, mc_case, monte_carlo, plan_section
from ..estimate import rop_protocols as protocols
from ..plan.report import json_safe, report_data, write_report
from .common import cli, console, error, escape, grid, json_record, progress, shown


def _load(path: Path):
    try:
        return load_plan(path)
    except ConfigError as exc:
        error(str(exc))


def _summary(results, mc) -> Table:
    per, length = shown(1.0, "m", "m")          # metres (or feet) in a metre
    rows = []
    for r in results:
        if r.best is None:
            rows.append((r.name, "none drills every layer", *[None] * 6))
            continue
        c, s = r.chosen, r.chosen.schedule
        risky = sum(1 for layer in c.layers if layer.risk != "low")
        p = mc[r.name].summary["total_s"] if r.name in mc else None
        rows.append((r.name, f"{c.bit} + {c.string}", s.drilling_s / 3600, s.trip_s / 3600,
                     f"{s.cost:,.0f} {r.currency}", f"{s.cost_per_m / per:,.1f}", f"{risky} of {len(c.layers)}",
                     None if p is None else tuple(p[k] / 3600 for k in ("p10", "p50", "p90"))))
    hours = lambda v: "" if v is None else f"{v:.2f}"  # noqa: E731
    return grid(f"Plans (chosen candidate: least cost per {length})", {
        "plan": None, "bit + string": None, "on bottom (h)": hours, "trips (h)": hours, "cost": None,
        f"cost/{length}": None, "layers at stick-slip risk": None,
        "MC time P10/P50/P90 (h)": lambda v: "" if v is None else " / ".join(f"{x:.2f}" for x in v)}, rows)


def _road_maps(results, mc, out: Path) -> list[Path]:
    """out/road_map.png of the plan (road_map_1.png, ... of the what-ifs): the chosen candidate
    per layer (plots.plot_road_map), for each plan with a candidate that drills every layer."""
    from ..plots import plot_road_map

    plans = report_data(results, mc)["plans"]
    return [plot_road_map(entry, out / ("road_map.png" if k == 0 else f"road_map_{k}.png"))
            for k, (r, entry) in enumerate(zip(results, plans)) if r.best is not None]


@cli.command("plan")
def plan_cmd(
    plan_file: Path = typer.Argument(..., help="Plan YAML, e.g. examples/plan_thesis.yaml."),
    compare: list[Path] = typer.Option([], "--compare", help="What-if plan YAML to compare (repeatable)."),
    samples: int = typer.Option(0, "--monte-carlo", min=0, help="Monte Carlo samples of the chosen road map "
                                                              "(0: none)."),
    seed: int = typer.Option(0, "--seed", min=0, help="Seed of the Monte Carlo (a sample depends only on seed "
                                                       "and its index)."),
    scheduler: str | None = typer.Option(None, "--scheduler", help="dask scheduler address, e.g. "
                                                                      "tcp://127.0.0.1:8786 (default: local cores)."),
    workers: int | None = typer.Option(None, "--workers", min=1, help="Local worker processes (default: all cores)."),
    out: Path = typer.Option(Path("out/plan"), "--out", help="Folder for plan.html and plan.json."),
    as_json: bool = typer.Option(False, "--json", help="Print the report data as JSON on stdout."),
) -> None:
    """Plan a section: per layer the optimal WOB/RPM (static optimiser) verified by the full RGD
    simulator, stick-slip margin to the critical speed, torque and hook-load margins, depth
    against time, cost per metre and the trip-speed envelope; what-if plans and Monte Carlo."""
    plans = [_load(p) for p in [plan_file, *compare]]
    names = [p.name for p in plans]
    if len(set(names)) < len(names):
        error(f"the plans need distinct names to be compared; got {names}")
    results, mc, notes = [], {}, []
    try:
        with progress() as bar:
            for plan in plans:
                n = len(plan.bits) * len(plan.strings) * len(plan.layers())
                task = bar.add_task(f"planning {plan.name} ({n} layer runs)", total=n)
                results.append(plan_section(plan, workers=workers, scheduler=scheduler,
                                            progress=lambda k, total, task=task: bar.update(task, completed=k)))
            for k, (plan, result) in enumerate(zip(plans, results)):
                if not samples:
                    break
                try:
                    case = mc_case(plan, result)
                except ValueError as exc:
                    if k == 0:
                        raise
                    notes.append(f"Monte Carlo of {plan.name!r} skipped: {exc}")
                    continue
                task = bar.add_task(f"Monte Carlo {plan.name} ({samples} samples)", total=samples)
                mc[plan.name] = monte_carlo(case, samples, seed, workers=workers, scheduler=scheduler,
                                            progress=lambda d, total, task=task: bar.update(task, completed=d))
    except (ValueError, RuntimeError, OSError) as exc:
        error(str(exc))
    html_path, json_path = write_report(results, mc, out, notes)
    maps = _road_maps(results, mc, out)
    if as_json:
        typer.echo(json.dumps(json_record(report_data(results, mc))))
        return
    Console().print(_summary(results, mc))
    for note in notes:
        console.print(f"[yellow]note:[/yellow] {escape(note)}")
    console.print(escape(f"wrote {html_path}, {json_path}" + "".join(f", {m}" for m in maps)))
    if any(r.best is None for r in results):
        raise typer.Exit(3)


@cli.command("calibrate")
def calibrate_cmd(
    wells: list[Path] = typer.Argument(..., help="Depth logs with ROP (e.g. the USROP CSV files) to calibrate on."),
    test: list[Path] = typer.Option([], "--test", help="A well only to be predicted (repeatable): one-for-all "
                                                       "and all-for-one then train on WELLS and test on it."),
    protocol: list[str] = typer.Option(list(protocols.PROTOCOLS), "--protocol",
                                       help=f"Protocol(s) to run: {', '.join(protocols.PROTOCOLS)}."),
    model: list[str] = typer.Option(list(protocols.MODELS), "--model",
                                    help=f"Model(s) to score: {', '.join(protocols.MODELS)}."),
    increment: int = typer.Option(protocols.INCREMENT, "--increment", min=10,
                                  help="Rows per step of the continuous protocol (USROP: 577)."),
    folds: int = typer.Option(0, "--folds", min=0, help="At most this many continuous folds per well (0: all)."),
    out: Path = typer.Option(Path("out/calibrate"), "--out", help="Folder for the continuous-protocol PNG plots."),
    as_json: bool = typer.Option(False, "--json", help="Print the results as JSON on stdout."),
) -> None:
    """The USROP ROP benchmark (Tunkiel, Sui & Wiktorski 2021) on any depth logs: MAE [m/h] of the
    training mean, GradientBoostingRegressor (the paper's best), the physics ROP models and the
    ROP forecaster, per protocol split, with the share of flagged predictions."""
    try:
        train = [protocols.read_well(p) for p in wells]
        held = [protocols.read_well(p) for p in test]
        plan = protocols.plan_splits(train, held, protocol)
        protocols.check_models(model)
        total = protocols.steps(plan, model, increment, folds or None)
    except (ValueError, OSError) as exc:
        error(str(exc))
    if not plan:
        error(f"nothing to run: {', '.join(protocol)} need(s) more wells than {len(train) + len(held)} "
              "(one-for-all: 2, all-for-one: 3)")
    with progress() as bar:
        task = bar.add_task(f"{len(plan)} splits, {total} fits", total=total)
        splits = protocols.run(plan, model, increment, folds or None,
                               lambda step: bar.update(task, advance=1, description=step))
    plots = [str(protocols.plot_continuous(s, out / f"continuous_{s.test[0]}.png"))
             for s in splits if s.protocol == "continuous"]
    if as_json:
        typer.echo(json.dumps(json_record(json_safe({"publication": protocols.PUBLICATION,
                                                     "splits": [s.to_dict() for s in splits], "plots": plots})),
                              indent=2))
        return
    per, rate = shown(1.0, "m/h", "m/h")
    t = Table(title=f"ROP MAE in {rate} per protocol split (⚑ share of predictions flagged; cov: 90 % interval "
                    "coverage; 'on n rows': folds refused)")
    t.add_column("split", no_wrap=True)
    for col in ("rows", *model):
        t.add_column(col)
    notes: dict[str, list[str]] = {}
    for s in splits:
        cells = []
        for name in model:
            sc = s.scores[name]
            if sc.note:
                notes.setdefault(f"{name}: {sc.note}", []).append(s.label)
            cell = "—" if sc.mae_m_h is None else f"{sc.mae_m_h * per:.2f}"
            if sc.mae_m_h is not None and sc.rows < s.truth_m_s.size:
                cell += f" on {sc.rows} rows"
            if sc.flagged_share:
                cell += f" ⚑{100 * sc.flagged_share:.0f}%"
            if sc.coverage is not None:
                cell += f" cov {100 * sc.coverage:.0f}%"
            cells.append(cell)
        t.add_row(s.label, str(s.truth_m_s.size), *cells)
    Console(width=max(120, 14 * len(model) + max(len(s.label) for s in splits) + 12)).print(t)
    for note, labels in notes.items():
        console.print(f"[yellow]note:[/yellow] {escape(note)} ({escape(', '.join(labels))})", highlight=False)
    if plots:
        console.print(escape(f"plots: {', '.join(plots)}"))
