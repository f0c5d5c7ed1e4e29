"""The `drilltwin` command line: one entry point, `--help` on every command, `--json` on every
command that reports figures, progress bars on long work. Each command lives in its own module,
which registers itself on the shared typer app."""

from . import advise, autodrill, estimate, heave, lab, lab_experiments, optimize, plan, simulate, solids, stability_map, train, twin, wellops  # noqa: F401  (registers the commands)
from .common import cli

app = cli
