"""`python -m drilltwin`: the same command line as `drilltwin`."""

from .cli import app

app(prog_name="drilltwin")
