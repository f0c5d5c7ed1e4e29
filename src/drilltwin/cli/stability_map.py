"""`drilltwin stability-map`: regimes over a WOB x rotary-speed grid by simulation."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Optional

import numpy as np
import typer
from rich.console import Console

from .. import app as core
from ..display import amount
from ..physics.drillstring import Lumping
from .common import DEFAULT_SCENARIO, cli, error, escape, json_record, load, progress, quantity, table
from ..io.folders import output_folder


@cli.command("stability-map")
def stability_map_cmd(
    scenario: Path = typer.Argument(DEFAULT_SCENARIO, help="Scenario YAML (default: the thesis case)."),
    out: Path = typer.Option(Path("out/stability_map"), help="Folder for the PNG, HTML and JSON."),
    wob_min: str = typer.Option("5 t", help="Lowest surface WOB."),
    wob_max: str = typer.Option("30 t", help="Highest surface WOB."),
    speed_min: str = typer.Option("40 rpm", help="Lowest surface rotary speed."),
    speed_max: str = typer.Option("200 rpm", help="Highest surface rotary speed."),
    n_wob: int = typer.Option(21, min=2, max=400, help="Grid points in WOB."),
    n_speed: int = typer.Option(21, min=2, max=400, help="Grid points in speed."),
    duration: str = typer.Option("30 s", help="Simulated time per point."),
    step: str = typer.Option("5 ms", help="Integration step."),
    lumping: Optional[Lumping] = typer.Option(None, help="String lumping (default: scenario)."),
    scheduler: Optional[str] = typer.Option(None, help="dask.distributed scheduler address (tcp://host:port)."),
    workers: Optional[int] = typer.Option(None, min=1, help="Local worker processes (default: all cores)."),
    as_json: bool = typer.Option(False, "--json", help="Print the map as JSON on stdout."),
) -> None:
    """Classify a WOB × rotary-speed grid into stable, torsional oscillation, stick-slip and bit
    bounce by simulation; draw it with the linear stability boundary and the thesis's points."""
    from ..sim.stability import stability_boundary
    from ..sim.stability_map import REGIMES, MapCase, stability_map

    sc = load(scenario)
    case = core.build_case(sc, lumping)
    w_lo, w_hi = (quantity(v, "force", f, 0) for v, f in ((wob_min, "--wob-min"), (wob_max, "--wob-max")))
    o_lo, o_hi = (quantity(v, "angular_speed", f, 0) for v, f in ((speed_min, "--speed-min"), (speed_max, "--speed-max")))
    if not (0 < w_lo < w_hi and 0 < o_lo < o_hi):
        error(f"need 0 < --wob-min < --wob-max and 0 < --speed-min < --speed-max (got {amount(w_lo, 'force')} .. "
              f"{amount(w_hi, 'force')}, {amount(o_lo, 'angular_speed')} .. {amount(o_hi, 'angular_speed')})")
    mcase = MapCase(case.bit, case.string, case.options, quantity(duration, "time", "--duration", 0),
                    quantity(step, "time", "--step", 0))
    wobs = np.linspace(w_lo, w_hi, n_wob)
    omegas = np.linspace(o_lo, o_hi, n_speed)
    try:
        with progress() as bar:
            task = bar.add_task(f"{n_wob}×{n_speed} map", total=n_wob)
            smap = stability_map(mcase, wobs, omegas, scheduler=scheduler, workers=workers,
                                 progress=lambda k, n: bar.update(task, completed=k))
        boundary_w = np.linspace(w_lo, w_hi, min(n_wob, 12))
        boundary = list(zip(boundary_w, stability_boundary(case.bit, case.string, boundary_w, case.options,
                                                           omega_range=(0.5 * o_lo, 1.5 * o_hi))))
    except (ValueError, ConnectionError) as exc:
        error(str(exc))
    output_folder(out)
    from ..plots import plot_stability_map

    title = f"{sc.name}: regimes by simulation ({case.lumping.value})"
    png, html = plot_stability_map(smap, out / "stability_map.png", out / "stability_map.html", title, boundary)
    data = smap.to_dict() | {"lumping": case.lumping.value,
                             "linear_boundary": [{"wob_n": float(w), "omega_c_rad_s": float(o)} for w, o in boundary],
                             "files": {"png": str(png), "html": str(html)}}
    (out / "stability_map.json").write_text(json.dumps(data))
    if as_json:
        typer.echo(json.dumps(json_record(data)))
        return
    counts = {name: int(np.sum(smap.regime == code)) for code, name in enumerate(REGIMES)}
    Console().print(table("Grid points per regime", counts))
    Console().print(escape(f"wrote {png}, {html}, {out / 'stability_map.json'}"))
