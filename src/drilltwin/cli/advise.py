"""`drilltwin advise`: the expert-system advisor's knowledge base and its evaluation on the
labelled scenarios (precision and recall per advisory type)."""

from __future__ import annotations

import json
from pathlib import Path

import typer
from rich.console import Console
from rich.table import Table

from ..advisory import RULES_PATH, RuleFileError, knowledge_base
from ..advisory.engine import premise_text
from .common import cli, error

advise_app = typer.Typer(help="The advisor: rules with certainty factors, evaluated on labelled scenarios.",
                         no_args_is_help=True)
cli.add_typer(advise_app, name="advise")


def _kb(rules: Path):
    try:
        return knowledge_base(rules)
    except (RuleFileError, FileNotFoundError) as exc:
        error(str(exc))


def _pct(x: float | None) -> str:
    return "n/a" if x is None else f"{100 * x:.0f} %"


@advise_app.command("evaluate")
def evaluate_cmd(
    seeds: int = typer.Option(3, min=1, max=20, help="Noise seeds; each builds the full scenario set."),
    rules: Path = typer.Option(RULES_PATH, help="Knowledge-base YAML."),
    as_json: bool = typer.Option(False, "--json", help="Print the scores as JSON on stdout."),
) -> None:
    """Run the advisor on the labelled scenarios and print precision and recall per advisory type."""
    from ..advisory.scenarios import Evaluation, Score, evaluate, labelled_scenarios

    kb = _kb(rules)
    runs = [evaluate(kb, labelled_scenarios(seed)) for seed in range(seeds)]
    scores = {k: Score(sum(r.scores[k].tp for r in runs), sum(r.scores[k].fp for r in runs),
                       sum(r.scores[k].fn for r in runs)) for k in kb.advisories}
    total = Evaluation(scores, tuple(c for r in runs for c in r.cases))
    if as_json:
        typer.echo(json.dumps({"seeds": seeds, "scenarios_per_seed": len(runs[0].cases)} | total.to_dict(), indent=2))
        return
    t = Table(title=f"Advisor on {len(runs[0].cases)} labelled scenarios x {seeds} noise seeds")
    for col in ("advisory", "TP", "FP", "FN", "precision", "recall"):
        t.add_column(col, justify="left" if col == "advisory" else "right")
    for name, s in scores.items():
        t.add_row(name, str(s.tp), str(s.fp), str(s.fn), _pct(s.precision), _pct(s.recall))
    Console().print(t)
    missed = sorted({n for n, labels, said in total.cases if set(labels) != set(said)})
    Console().print(f"scenarios with a miss or a false alarm: {', '.join(missed) or 'none'}")


@advise_app.command("rules")
def rules_cmd(
    rules: Path = typer.Option(RULES_PATH, help="Knowledge-base YAML."),
    as_json: bool = typer.Option(False, "--json", help="Print the knowledge base as JSON on stdout."),
) -> None:
    """List the knowledge base: advisory types with their actions, and every rule."""
    kb = _kb(rules)
    if as_json:
        typer.echo(json.dumps({
            "threshold": kb.threshold, "report": kb.report,
            "advisories": {a.name: {"title": a.title, "action": a.action} for a in kb.advisories.values()},
            "hypotheses": dict(kb.hypotheses),
            "rules": [{"id": r.id, "if": premise_text(r.premise), "then": r.conclusion, "cf": r.cf, "why": r.why,
                       "line": r.line} for r in kb.rules]}, indent=2))
        return
    c = Console()
    t = Table(title=f"{len(kb.rules)} rules (fire above CF {kb.threshold:g}, report from {kb.report:g})")
    for col in ("id", "if", "then", "cf", "why"):
        t.add_column(col, overflow="fold")
    for r in kb.rules:
        t.add_row(r.id, premise_text(r.premise), r.conclusion, f"{r.cf:+.2f}", r.why)
    c.print(t)
    a = Table(title="Advisory types")
    a.add_column("type")
    a.add_column("action", overflow="fold")
    for adv in kb.advisories.values():
        a.add_row(adv.title, adv.action)
    c.print(a)
