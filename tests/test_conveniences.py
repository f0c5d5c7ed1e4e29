"""The usual conveniences (issue 14): `drilltwin --version`, `python -m drilltwin`, a LICENSE
that matches pyproject.toml."""

import subprocess
import sys
import tomllib
from importlib.metadata import version
from pathlib import Path

from typer.testing import CliRunner

ROOT = Path(__file__).resolve().parents[1]


def test_version_flag_prints_the_installed_version():
    from drilltwin.cli import cli

    out = CliRunner().invoke(cli, ["--version"])
    assert out.exit_code == 0 and out.stdout.strip() == f"drilltwin {version('drilltwin')}"


def test_python_dash_m_runs_the_same_command_line():
    out = subprocess.run([sys.executable, "-m", "drilltwin", "--version"], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0 and out.stdout.strip() == f"drilltwin {version('drilltwin')}"


def test_the_license_file_matches_pyproject():
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert meta["license"] == "MIT"
    assert (ROOT / "LICENSE").read_text().startswith("MIT License")
