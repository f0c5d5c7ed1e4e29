"""`drilltwin lab ...`: the lab rig's operating software (state machine, signal generator,
simulation-driven loop). Other lab commands register on `lab_app` too."""

from __future__ import annotations

import json
import math
from enum import Enum
from pathlib import Path
from typing import Optional

import numpy as np
import typer
from rich.console import Console
from rich.table import Table

from .common import cli, error, json_record, quantity, table

lab_app = typer.Typer(help="The HIL lab rig's operating software: state machine, signals, HIL loop.",
                      no_args_is_help=True)
cli.add_typer(lab_app, name="lab")


class SignalKind(str, Enum):
    sine = "sine"
    square = "square"
    hammer = "hammer"


class PlantKind(str, Enum):
    memory = "memory"
    virtual = "virtual"


def _fail(exc: Exception) -> None:
    error(str(exc))


@lab_app.command("fsm-table")
def fsm_table(as_json: bool = typer.Option(False, "--json", help="Print states and transitions as JSON.")) -> None:
    """The operating system's states (with their entry actions) and its transition table."""
    from ..lab.fsm import DESCRIPTIONS, ENTRY_ACTIONS, TRANSITIONS, State

    report = {
        "states": [{"name": s.value, "description": DESCRIPTIONS[s], "entry_actions": list(ENTRY_ACTIONS[s])}
                   for s in State],
        "transitions": [{"source": s.value, "event": e.value, "target": t.value}
                        for (s, e), t in TRANSITIONS.items()],
    }
    if as_json:
        typer.echo(json.dumps(json_record(report), indent=2))
        return
    c = Console()
    states = Table(title="States")
    for col in ("state", "on entry", "description"):
        states.add_column(col)
    for s in report["states"]:
        states.add_row(s["name"], ", ".join(s["entry_actions"]), s["description"])
    moves = Table(title=f"Transitions ({len(report['transitions'])}; any other pair is refused)")
    for col in ("from", "event", "to"):
        moves.add_column(col)
    for t in report["transitions"]:
        moves.add_row(t["source"], t["event"], t["target"])
    c.print(states)
    c.print(moves)


@lab_app.command("signal")
def signal_cmd(
    kind: SignalKind = typer.Option(SignalKind.sine, help="Waveform."),
    amplitude: float = typer.Option(1.0, help="Amplitude, in the unit of the driven channel."),
    frequency: float = typer.Option(1.0, help="Frequency [Hz]."),
    offset: float = typer.Option(0.0, help="Offset, in the unit of the driven channel."),
    phase: float = typer.Option(0.0, help="Phase [rad]."),
    duty: float = typer.Option(0.5, help="Square wave: fraction of the period at +amplitude."),
    width: str = typer.Option("10 ms", help="Hammer blow: pulse width."),
    duration: str = typer.Option("2 s", help="Length of the generated record."),
    rate: float = typer.Option(10_000.0, help="Sample rate [Hz]."),
    plot: Optional[Path] = typer.Option(None, help="Write a PNG of the signal here."),
    as_json: bool = typer.Option(False, "--json", help="Print the figures as JSON."),
) -> None:
    """Generate a driver signal and report its mean, RMS and extremes (optionally plot it)."""
    from ..lab.signals import Hammer, Sine, Square

    dur = quantity(duration, "time", "--duration", 2.0)
    if not (math.isfinite(rate) and rate > 0 and dur > 0 and dur * rate >= 2):
        _fail(ValueError(f"--rate = {rate!r} Hz, --duration = {dur!r} s: need a positive rate and at least two samples"))
    common = dict(amplitude=amplitude, frequency_hz=frequency, offset=offset, phase_rad=phase)
    try:
        if kind is SignalKind.sine:
            signal = Sine(**common)
        elif kind is SignalKind.square:
            signal = Square(**common, duty=duty)
        else:
            signal = Hammer(**common, width_s=quantity(width, "time", "--width", 0.01))
    except ValueError as exc:
        _fail(exc)
    t = np.arange(round(dur * rate)) / rate
    y = signal(t)
    report = {"kind": kind.value, "parameters": {k: getattr(signal, k) for k in signal.__dataclass_fields__},
              "samples": int(t.size), "rate_hz": rate, "mean": float(y.mean()),
              "rms": float(np.sqrt(np.mean(y ** 2))), "min": float(y.min()), "max": float(y.max())}
    if plot is not None:
        report["plot"] = str(_plot_signal(t, y, plot, f"{kind.value}: {signal}"))
    if as_json:
        typer.echo(json.dumps(json_record(report), indent=2))
        return
    Console().print(table(f"{kind.value} signal", {k: v for k, v in report.items() if k != "parameters"}))


def _plot_signal(t: np.ndarray, y: np.ndarray, path: Path, title: str) -> Path:
    from .._mpl import plt, save

    fig, ax = plt.subplots(figsize=(10, 3.5))
    ax.plot(t, y, lw=0.8)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("value [unit of the driven channel]")
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    return save(fig, path, dpi=120)


@lab_app.command("hil")
def hil_cmd(
    rate: float = typer.Option(1000.0, help="Loop rate [Hz] (the thesis's cRIO: 5000)."),
    duration: float = typer.Option(5.0, help="Run time [s] (virtual plant: of simulated time)."),
    segments: int = typer.Option(5, min=1, max=200, help="Segments of the 500-m rod model (Figure 4-23)."),
    wob: str = typer.Option("2 kN", help="Desired WOB; the in-memory rig measures it from 10 % of the run on."),
    speed: str = typer.Option("100 rpm", help="Top-drive speed."),
    torque: str = typer.Option("50 N*m", help="Torque the in-memory rig measures (memory plant only)."),
    torque_limit: str = typer.Option("200 N*m", help="VFD torque limit passed to the drive."),
    plant_kind: PlantKind = typer.Option(
        PlantKind.memory, "--plant",
        help="memory: in-memory rig with ideal actuators, in real time. virtual: the virtual lab rig (concrete, "
             "hydraulic actuation) behind the safety PLC, in simulated time (slower than real time)."),
    log: Optional[Path] = typer.Option(None, help="Log sensors and model outputs (loop rate) into this new folder."),
    as_json: bool = typer.Option(False, "--json", help="Print the figures as JSON."),
) -> None:
    """Run the simulation-driven loop: init -> idle -> simulation-driven -> idle -> shutdown;
    report rate, jitter and missed deadlines (memory plant) or the real-time factor (virtual)."""
    from ..lab.fsm import Event, State, StateMachine
    from ..lab.hil_loop import HIL_OUTPUTS, HILConfig, Setpoints, SimulationDriven, run_hil, run_hil_stepped
    from ..lab.logger import ChannelSpec, DataLogger
    from ..lab.plant_io import SENSORS, MemoryPlant
    from ..lab.supervisor import Supervisor
    from ..lab.virtual_plant_io import VirtualLabPlant

    wob_n = quantity(wob, "force", "--wob", 2e3)
    omega = quantity(speed, "angular_speed", "--speed", 0.0)
    torque_nm = quantity(torque, "torque", "--torque", 0.0)
    limit_nm = quantity(torque_limit, "torque", "--torque-limit", 0.0)
    try:
        controller = SimulationDriven(HILConfig(segments=segments, rate_hz=rate),
                                      Setpoints(axial_input=wob_n, top_drive_speed_rad_s=omega,
                                                torque_limit_n_m=limit_nm))
        if not (math.isfinite(duration) and duration > 0):
            raise ValueError(f"--duration = {duration!r}: must be a finite number > 0 s")
    except ValueError as exc:
        _fail(exc)
    supervisor = None
    if plant_kind is PlantKind.memory:
        plant = MemoryPlant({"surface_torque": torque_nm},
                            source=lambda t: {"wob": wob_n if t >= 0.1 * duration else 0.0}, ideal_actuators=True)
        fsm = StateMachine(plant)
    else:
        plant = VirtualLabPlant(actuation="hydraulic")
        supervisor = Supervisor(plant, clock=plant.clock)
        supervisor.arm(plant.clock.tick)
        fsm = supervisor.fsm
    logger = None
    if log is not None:
        units = {name: unit for name, (unit, _) in SENSORS.items()} | HIL_OUTPUTS
        logger = DataLogger([ChannelSpec(name, unit, rate) for name, unit in units.items()])
        logger.start(log, {"command": "drilltwin lab hil", "plant": plant_kind.value, "rate_hz": rate,
                           "duration_s": duration, "wob_n": wob_n, "top_drive_speed_rad_s": omega})
        fsm.listeners.append(logger.record_transition)
    fsm.fire(Event.SAFETY_OK)
    fsm.fire(Event.SELECT_SIMULATION)
    try:
        if supervisor is None:
            run = run_hil(plant, controller, duration, logger=logger)
            loop = run.stats.summary()
        else:
            run = run_hil_stepped(supervisor.plant, controller, max(round(duration * rate), 1), plant.advance,
                                  logger=logger, supervisor=supervisor)
            loop = {"steps": run.steps, "model_time_s": run.model_time_s, "wall_s": run.wall_s,
                    "real_time_factor": run.real_time_factor}
    finally:
        if fsm.state is State.SIMULATION_DRIVEN:
            fsm.fire(Event.STOP)
        fsm.fire(Event.SHUTDOWN)
        summary = logger.stop() if logger is not None else None
    position = plant.sensors["bit_position"] if supervisor is None else plant.rig.bit_position_m
    report = {"plant": plant_kind.value, "loop": loop, "stop_reason": run.stop_reason, "model": run.final,
              "plant_bit_position_m": position, "transitions": [t.as_dict() for t in fsm.log]}
    if supervisor is not None:
        report["plc"] = supervisor.outputs.reason
    if summary is not None:
        report["log"] = {"directory": str(summary.directory), "rows": sum(summary.rows.values())}
    if as_json:
        typer.echo(json.dumps(json_record(report), indent=2))
        return
    c = Console()
    where = "in real time" if supervisor is None else "in simulated time"
    c.print(table(f"HIL loop at {rate:g} Hz for {duration:g} s {where} ({run.stop_reason})", loop))
    c.print(table("Model bit motion at the end", {f"{k} ({HIL_OUTPUTS[k]})": v for k, v in run.final.items()}))
