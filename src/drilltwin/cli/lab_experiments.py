"""`drilltwin lab drill-off | bit-bounce | heave | kick | hil-string`: the chapter-4 experiments
on the virtual lab rig, each writing a PNG, the record (CSV) and a summary (JSON)."""

from __future__ import annotations

import json
import math
from enum import Enum
from pathlib import Path
from typing import Optional

import typer
from rich.console import Console

from .common import error, escape, json_record, quantity, table
from .lab import lab_app


class RockName(str, Enum):
    concrete = "concrete"
    granite = "granite"


def _report(experiment, out: Path, stem: str, as_json: bool, rows: dict) -> None:
    from ..lab._experiment_plots import save

    report = save(experiment, out, stem)
    if as_json:
        typer.echo(json.dumps(json_record(report), indent=2))
        return
    c = Console()
    c.print(table(experiment.name, rows))
    c.print(escape(f"wrote {', '.join(report['files'].values())}"))


def _run(function, **kwargs):
    try:
        return function(**kwargs)
    except ValueError as exc:
        error(str(exc))


def _rpm(text: Optional[str]) -> float:
    """--speed in rpm (default 300 rpm)."""
    return quantity(text, "angular_speed", "--speed", 300 * math.pi / 30) * 30 / math.pi


def _rock(name: RockName):
    from ..lab.virtual_rig import ROCKS

    return ROCKS[name.value]


OUT = typer.Option(Path("out/lab"), help="Folder for the PNG, CSV and JSON.")
JSON = typer.Option(False, "--json", help="Print the summary as JSON on stdout.")
SEED = typer.Option(0, help="Seed of the sensor noise.")


@lab_app.command("drill-off")
def drill_off(
    rock: RockName = typer.Option(RockName.concrete, help="Rock sample."),
    wobs: str = typer.Option("0.5,1,1.5,2,2.5,3", help="WOB levels in kN, comma-separated (>= 3)."),
    speed: Optional[str] = typer.Option(None, help="Rotary speed, e.g. '300 rpm' (default 300 rpm)."),
    level: Optional[str] = typer.Option(None, help="Time at each level, e.g. '1.5 s' (default)."),
    seed: int = SEED, out: Path = OUT, as_json: bool = JSON,
) -> None:
    """Drill-off test (thesis Figure 4-13): ROP at each WOB, Maurer's quadratic fitted (R²)."""
    from ..lab.experiments import drill_off_test

    try:
        levels = tuple(float(w) * 1e3 for w in wobs.split(","))
    except ValueError:
        error(f"--wobs = {wobs!r}: give kN values separated by commas")
    exp = _run(drill_off_test, rock=_rock(rock), wobs_n=levels, rpm=_rpm(speed),
               level_s=quantity(level, "time", "--level", 1.5), seed=seed)
    s = exp.summary
    _report(exp, out, "drill_off", as_json, {"rock": s["rock"], "Maurer K (1/m)": s["maurer"]["k_per_m"],
                                              "Maurer threshold W0 (N)": s["maurer"]["threshold_wob_n"],
                                              "Maurer R²": s["maurer"]["r_squared"],
                                              "straight line R²": s["straight_line_r_squared"]})


@lab_app.command("bit-bounce")
def bit_bounce(
    rock: RockName = typer.Option(RockName.granite, help="Rock sample."),
    wob: Optional[str] = typer.Option(None, help="WOB set point, e.g. '4 kN' (default)."),
    speed: Optional[str] = typer.Option(None, help="Rotary speed, e.g. '300 rpm' (default)."),
    duration: Optional[str] = typer.Option(None, help="Simulated time, e.g. '2 s' (default)."),
    seed: int = SEED, out: Path = OUT, as_json: bool = JSON,
) -> None:
    """The unstable case of chapter 4 (Figure 4-14): 50 mm bit, 300 rpm, 4 kN in granite."""
    from ..lab import experiments

    exp = _run(experiments.bit_bounce, rock=_rock(rock), wob_n=quantity(wob, "force", "--wob", 4e3), rpm=_rpm(speed),
               duration_s=quantity(duration, "time", "--duration", 2.0), seed=seed)
    s = exp.summary
    _report(exp, out, "bit_bounce", as_json, {k: s[k] for k in ("rock", "wob_set_n", "wob_min_n", "wob_max_n",
                                                                "off_bottom_fraction", "bouncing")})


@lab_app.command("heave")
def heave(
    amplitude: Optional[str] = typer.Option(None, help="Heave amplitude, e.g. '50 mm' (default)."),
    frequency: float = typer.Option(2.0, help="Heave frequency [Hz]."),
    cycles: int = typer.Option(4, help="Number of cycles (>= 2)."),
    seed: int = SEED, out: Path = OUT, as_json: bool = JSON,
) -> None:
    """Heave superposition (Figure 4-16): sealed pre-charged pneumatics, hydraulic sinusoid."""
    from ..lab.experiments import heave_superposition

    if cycles < 2:
        error(f"--cycles = {cycles!r}: must be >= 2")
    exp = _run(heave_superposition, amplitude_m=quantity(amplitude, "length", "--amplitude", 0.05),
               frequency_hz=frequency, cycles=cycles, seed=seed)
    s = exp.summary
    _report(exp, out, "heave", as_json, {k: s[k] for k in ("bit_amplitude_m", "tracking_gain", "air_spring_n_m",
                                                           "air_spring_isothermal_n_m", "air_spring_adiabatic_n_m",
                                                           "hydraulic_force_amplitude_n")})


@lab_app.command("kick")
def kick(
    wob: Optional[str] = typer.Option(None, help="WOB set point, e.g. '1.5 kN' (default)."),
    pump: Optional[str] = typer.Option(None, help="Pump flow, e.g. '5 gpm' (default)."),
    back_pressure: Optional[str] = typer.Option(None, help="Choke back pressure, e.g. '10 bar' (default)."),
    duration: Optional[str] = typer.Option(None, help="Simulated time, e.g. '6 s' (default)."),
    seed: int = SEED, out: Path = OUT, as_json: bool = JSON,
) -> None:
    """Kick experiment (Figures 4-17, 4-18): drill into the pocket; the four kick indicators."""
    from ..lab.experiments import USGPM, kick_experiment

    exp = _run(kick_experiment, wob_n=quantity(wob, "force", "--wob", 1500.0),
               pump_flow_m3_s=quantity(pump, "flow_rate", "--pump", 5 * USGPM),
               back_pressure_pa=quantity(back_pressure, "pressure", "--back-pressure", 1e6),
               duration_s=quantity(duration, "time", "--duration", 6.0), seed=seed)
    s = exp.summary
    rows = {"breach at (s)": s["breach_s"] if s["breach_s"] is not None else "not reached",
            "all four detected": s["all_four_detected"]}
    for name, item in (s["indicators"] or {}).items():
        rows[f"{name} change"] = item["relative_change"]
    _report(exp, out, "kick", as_json, rows)


@lab_app.command("hil-string")
def hil_string(
    duration: Optional[str] = typer.Option(None, help="Simulated time, e.g. '3 s' (default)."),
    wob: Optional[str] = typer.Option(None, help="WOB set point at the top, e.g. '2 kN' (default)."),
    seed: int = SEED, out: Path = OUT, as_json: bool = JSON,
) -> None:
    """The 5-segment 500 m string bond graph (Figure 4-23) driven by a synthetic WOB, its bit
    motion driving the rig's hydraulics (Figures 4-26, 4-27)."""
    from ..lab.experiments import hil_string_drive

    exp = _run(hil_string_drive, duration_s=quantity(duration, "time", "--duration", 3.0),
               wob_set_n=quantity(wob, "force", "--wob", 2000.0), seed=seed)
    s = exp.summary
    _report(exp, out, "hil_string", as_json, {k: s[k] for k in ("string_bit_velocity_rms_m_s", "target_rms_m",
                                                                "tracking_rms_m")})
