"""Shared pieces of the command line: the typer app, console, progress bar, input parsing."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn
from rich.table import Table

from ..config import ConfigError, load_scenario
from ..units import QuantityError, parse_quantity

cli = typer.Typer(help="drilltwin: a digital twin for rotary drilling (RGD simulator, stability maps).",
                  no_args_is_help=True, add_completion=False)


def _version(shown: bool) -> None:
    if shown:
        from importlib.metadata import version

        typer.echo(f"drilltwin {version('drilltwin')}")
        raise typer.Exit()


@cli.callback()
def _main(show_version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                            help="Print the version and exit.")) -> None:
    """drilltwin: a digital twin for rotary drilling."""
console = Console(stderr=True)
DEFAULT_SCENARIO = Path(__file__).resolve().parents[3] / "examples" / "thesis_8.5in.yaml"


def progress() -> Progress:
    return Progress(TextColumn("{task.description}"), BarColumn(), TextColumn("{task.percentage:>3.0f}%"),
                    TimeElapsedColumn(), TimeRemainingColumn(), console=console, transient=False)


def load(path: Path):
    try:
        return load_scenario(path)
    except (ConfigError, FileNotFoundError) as exc:
        console.print(f"[red]error:[/red] {exc}")
        raise typer.Exit(2)


def quantity(text: Optional[str], kind: str, field: str, default: float) -> float:
    """A command-line quantity in SI: "150 kN" with a unit, or a bare number taken as SI."""
    if text is None:
        return default
    try:
        return parse_quantity(_bare_number(text), kind, field)
    except QuantityError as exc:
        console.print(f"[red]error:[/red] {exc}")
        raise typer.Exit(2)


def _bare_number(text: str) -> str | float:
    """A bare number on the command line is SI (as in a YAML config); anything else stays text."""
    try:
        return float(text)
    except ValueError:
        return text


def table(title: str, rows: dict[str, object]) -> Table:
    table = Table(title=title, show_header=False)
    for key, value in rows.items():
        table.add_row(key, f"{value:.6g}" if isinstance(value, float) else str(value))
    return table


