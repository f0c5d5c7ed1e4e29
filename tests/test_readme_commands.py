"""Every `.venv/bin/drilltwin ...` command in README.md works as written (issue 14).

ROWS maps each README command (its text after `.venv/bin/drilltwin`, the trailing comment
dropped) to how it is run here. "run": the README's own arguments, then the options that
shorten it (for an option given twice the last value wins), as a real subprocess. "help":
`--help` of the subcommand, and every option the README gives must be in it (a rig that is
not on loopback). A README command with no row fails, so a new command needs one; a row whose
command left the README fails too. Commands on ../shared/data skip when it is missing.
"""

from __future__ import annotations

import glob
import json
import os
import re
import shlex
import socket
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
README = REPO / "README.md"
DATA = REPO / ".." / "shared" / "data"
PREFIX = ".venv/bin/drilltwin "


@dataclass(frozen=True)
class Row:
    extra: str = ""           # appended options; {tmp}: this test's folder, {scheduler}: a loopback dask scheduler
    how: str = "run"          # run | help
    why: str = ""             # what the short form changes, or why it is not run
    in_tmp: bool = False      # run in {tmp} (the stand-in files the README names are written there)


TIMEOUT_S = 300.0
"""A bound on one command (a hang), not its speed: on an idle 2-core machine each takes 3-40 s."""


DEMO = "--duration 8 --port 0 --out {tmp}/demo --json"
ROWS: dict[str, Row] = {
    # Real-time twin
    "demo --duration 120": Row(DEMO, why="8 s of wall time"),
    "demo --policy static --speedup 30 --duration 60": Row(DEMO, why="8 s of wall time"),
    "demo --no-autodriller --port 8001": Row(DEMO, why="8 s of wall time, a free port"),
    "train examples/training/kick_and_washout.yaml --out out/train":
        Row("--policy static --speedup 100 --port 0 --out {tmp}/train",
            why="the static optimum at 100x (the NMPC cannot keep up beyond about 5x)"),
    "train examples/training/hard_streak_stick_slip_wear.yaml --by-hand":
        Row("--speedup 100 --port 0 --out {tmp}/train-hand", why="nobody drives: 100x to the time limit"),
    "serve --wits 10.0.0.5:5000 --opcua opc.tcp://rig:4840/drilltwin/rig --user driller --password-env RIG_PW":
        Row(how="help", why="needs a real rig's WITS0 feed and OPC UA server (loopback runs: tests/twin/test_serve*)"),
    "replay ../shared/data/volve-usrop/USROP_A_1_N-S_F-7d.csv --out out/replay-f7": Row("--out {tmp}/r"),
    "replay ../shared/data/wits0/capture_ZZ-A2.wits --out out/replay-wits0": Row("--out {tmp}/r"),
    # Real wells
    'replay ../shared/data/forge-16b/pason_trial_1min.csv --bit-size "8.75 in" --out out/replay-forge':
        Row("--out {tmp}/r"),
    "replay ../shared/data/volve-witsml/F-9/log3/00001.xml --out out/replay-trip": Row("--out {tmp}/r"),
    'replay my_well.csv --channels map.yaml --bit-size "12.25 in" --out out/my-well':
        Row("--out {tmp}/r", in_tmp=True, why="a stand-in my_well.csv read with the README's map.yaml"),
    "estimate ../shared/data/volve-usrop/USROP_A_1_N-S_F-7d.csv --out out/es-f7": Row("--out {tmp}/es"),
    "pore-pressure ../shared/data/volve-usrop/USROP_A_1_N-S_F-7d.csv --json": Row(),
    "calibrate ../shared/data/volve-usrop/USROP_A_*.csv --protocol one-for-all --json":
        Row("--model mean --model warren --out {tmp}/cal", why="two of the models"),
    "calibrate ../shared/data/volve-usrop/USROP_A_*.csv --json":
        Row("--protocol continuous --model warren --folds 1 --out {tmp}/cal", why="one model, one fold"),
    # Drilling simulation and stability
    "simulate examples/thesis_8.5in.yaml": Row('--duration "2 s" --out {tmp}/sim', why="2 s simulated"),
    'simulate --wob "150 kN" --speed "10 rad/s" --perturbation 0.05 --duration "60 s"':
        Row('--duration "2 s" --out {tmp}/sim', why="2 s simulated"),
    'simulate examples/thesis_layers.yaml --speed "20 rad/s"': Row('--duration "2 s" --out {tmp}/sim'),
    'simulate --lumping bha --wob "100 kN" --json': Row('--duration "2 s" --out {tmp}/sim'),
    "stability-map --n-wob 40 --n-speed 40":
        Row('--n-wob 2 --n-speed 2 --duration "2 s" --out {tmp}/map', why="2 x 2 points of 2 s"),
    "stability-map --scheduler tcp://127.0.0.1:8786":
        Row('--scheduler {scheduler} --n-wob 2 --n-speed 2 --duration "2 s" --out {tmp}/map',
            why="on a loopback `dask scheduler` with one `dask worker`, started here"),
    # Auto-driller
    "optimize --objective msi --margin 0.1": Row(),
    'optimize --objective mse --epsilon "340 MPa" --json': Row(),
    "autodrill --policy nmpc --out out/autodrill":
        Row('--stand "11 m" --out {tmp}/ad', why="11 m of the 30 m stand (past the scenario start's 10 m to the base)"),
    'autodrill --plugin my_policy.py --policy my-policy --stand "5 m"':
        Row('--stand "2 m" --out {tmp}/ad', in_tmp=True, why="the README's my_policy.py, 2 m"),
    # Well operations
    "pore-pressure --synthetic --plot out/pore.png": Row("--plot {tmp}/pore.png"),
    "trip-envelope --plot out/trip.png": Row("--plot {tmp}/trip.png"),
    "kick-study --hours 24": Row("--hours 1 --seeds 1 --rates 400", why="1 h, one seed, one rate"),
    "mpd-demo --plot out/mpd.png": Row("--plot {tmp}/mpd.png"),
    'heave --hs "3 m" --tp "10 s" --plot out/heave.png': Row("--plot {tmp}/heave.png"),
    'solids --rop "20 m/h" --bit "8.5 in" --efficiency 0.6': Row(),
    "advise evaluate": Row("--seeds 1", why="one noise seed"),
    "advise rules": Row(),
    # Lab rig
    "lab fsm-table": Row(),
    "lab signal --kind sine --amplitude 1000 --frequency 2 --plot out/signal.png": Row("--plot {tmp}/signal.png"),
    "lab hil --rate 1000 --duration 5": Row("--duration 0.5", why="0.5 s"),
    "lab hil --plant virtual --duration 0.3": Row(),
    "lab drill-off --out out/lab": Row("--wobs 1,2,3 --level 0.5s --out {tmp}/lab", why="three levels of 0.5 s"),
    # Well planning
    "plan examples/plan_thesis.yaml --out out/plan": Row("--out {tmp}/plan"),
    "plan examples/plan_thesis.yaml --compare examples/plan_thesis_fixed.yaml --out out/plan-compare":
        Row("--out {tmp}/plan"),
    "plan examples/plan_thesis.yaml --monte-carlo 200 --seed 1 --out out/plan-mc":
        Row("--monte-carlo 4 --workers 1 --out {tmp}/plan", why="4 samples"),
}


def readme_commands() -> list[str]:
    """The drilltwin commands of README.md's code blocks, in order, each once, comments dropped."""
    blocks = re.findall(r"^```[a-z]*\n(.*?)^```", README.read_text(encoding="utf-8"), re.S | re.M)
    found: list[str] = []
    for line in (line.strip() for block in blocks for line in block.splitlines()):
        if line.startswith(PREFIX):
            command = shlex.join(shlex.split(line[len(PREFIX):], comments=True))
            if command not in found:
                found.append(command)
    return found


def normalised(command: str) -> str:
    return shlex.join(shlex.split(command))


COMMANDS = readme_commands()
TABLE = {normalised(k): v for k, v in ROWS.items()}


def test_every_readme_command_has_a_row():
    missing = [c for c in COMMANDS if c not in TABLE]
    stale = [c for c in TABLE if c not in COMMANDS]
    assert not missing, "README commands without a row in ROWS (add their short form): " + "; ".join(missing)
    assert not stale, "rows of ROWS whose command is no longer in README.md: " + "; ".join(stale)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def scheduler():
    """A loopback dask cluster as the README starts one: `dask scheduler` and one `dask worker`."""
    from dask.distributed import Client

    dask = str(Path(sys.executable).parent / "dask")
    address = f"tcp://127.0.0.1:{free_port()}"
    procs = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", address.rsplit(":", 1)[1],
                               "--no-dashboard"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        procs.append(subprocess.Popen([dask, "worker", address, "--nworkers", "1", "--nthreads", "1",
                                       "--no-dashboard"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        with Client(address, timeout="30s") as client:
            client.wait_for_workers(1, timeout=60)
        yield address
    finally:
        for p in procs:
            p.terminate()
        for p in procs:
            p.wait(10)


def stand_ins(folder: Path) -> None:
    """The files the README's "your own" commands name: my_well.csv (columns only its map.yaml
    explains) with the README's map.yaml, and the README's my_policy.py."""
    text = README.read_text(encoding="utf-8")
    (folder / "map.yaml").write_text(re.search(r"^```yaml\n(.*?)^```", text, re.S | re.M).group(1))
    policy = [b for b in re.findall(r"^```python\n(.*?)^```", text, re.S | re.M) if '@register("my-policy")' in b]
    (folder / "my_policy.py").write_text(policy[0])
    rows = ["MyDepth,Bit Weight (klb),Average Rotary Speed rpm,Average Surface Torque kN.m,"
            "Rate of Penetration m/h,junk col"]
    rows += [f"{5000 + 0.5 * i:.1f},{25 + 3 * (i % 7) / 6:.2f},{120 + i % 11},{12 + 0.1 * (i % 5):.2f},"
             f"{15 + i % 9},x{i}" for i in range(600)]
    (folder / "my_well.csv").write_text("\n".join(rows) + "\n")


def argv_of(command: str) -> list[str]:
    """The README command's arguments as a shell gives them (globs expanded, sorted)."""
    out = []
    for arg in shlex.split(command):
        out += sorted(glob.glob(str(REPO / arg))) if "*" in arg else [arg]
    return out


def subcommand(args: list[str]) -> list[str]:
    words = []
    for a in args:
        if a.startswith("-") or "/" in a or "." in a:
            break
        words.append(a)
    return words


def run(args: list[str], cwd: Path) -> subprocess.CompletedProcess:
    env = os.environ | {"COLUMNS": "200"}
    return subprocess.run([sys.executable, "-m", "drilltwin", *args], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=TIMEOUT_S)


@pytest.mark.parametrize("command", COMMANDS)
def test_readme_command(command, tmp_path, request):
    row = TABLE.get(command)
    if row is None:
        pytest.fail(f"no row in ROWS for the README command {command!r}")
    if "../shared/data" in command and not DATA.is_dir():
        pytest.skip(f"shared data not found at {DATA} (../shared/data beside the repository)")
    args = argv_of(command)
    if row.how == "help":
        proc = run([*subcommand(args), "--help"], REPO)
        assert proc.returncode == 0, proc.stderr
        given = [a.split("=")[0] for a in args if a.startswith("--")]
        assert [o for o in given if o not in proc.stdout] == [], f"README options missing from --help: {command}"
        return
    fill = {"tmp": str(tmp_path)}
    if "{scheduler}" in row.extra:
        fill["scheduler"] = request.getfixturevalue("scheduler")
    if row.in_tmp:
        stand_ins(tmp_path)
    extra = shlex.split(row.extra.format(**fill))
    proc = run([*args, *extra], tmp_path if row.in_tmp else REPO)
    assert "Traceback" not in proc.stderr, proc.stderr[-3000:]
    assert proc.returncode == 0, f"{command} (+ {row.extra}) exit {proc.returncode}:\n{proc.stderr[-3000:]}"
    if "--json" in args + extra:
        result = json.loads(proc.stdout)
        if subcommand(args) == ["demo"]:
            ends_before_td(args, result)


def ends_before_td(args: list[str], summary: dict) -> None:
    """The README's demo run, at the ROP of its short form, ends before TD: a demo that drills
    out its well within seconds is no demo."""
    import typer

    from drilltwin.cli import cli
    from drilltwin.config import load_scenario

    command = typer.main.get_command(cli).commands["demo"]
    params = command.make_context("demo", list(args[1:])).params
    sc = load_scenario(params["well"])
    left_m = min(sc.well.depth, sc.formation.base_m) - sc.simulation.start_depth
    rig_time_s = params["duration"] * summary["speedup"]
    drilled_m = summary["plant"]["mean_rop_m_s"] * rig_time_s
    assert drilled_m < left_m, (f"demo {' '.join(args[1:])}: {drilled_m:.0f} m in {rig_time_s / 60:.0f} min of rig "
                                f"time at {summary['plant']['mean_rop_m_s'] * 3600:.0f} m/h, the hole has {left_m:.0f} m")


def test_stability_map_without_a_scheduler_fails_fast(tmp_path):
    """`stability-map --scheduler` with nothing listening: exit 2 within seconds of the same
    command on a malformed address (which fails before any connect), one error line saying how
    to start a scheduler and a worker, no traceback."""
    def timed(address: str) -> tuple[float, subprocess.CompletedProcess]:
        started = time.monotonic()
        proc = run(["stability-map", "--scheduler", address, "--n-wob", "2", "--n-speed", "2", "--out",
                    str(tmp_path)], REPO)
        return time.monotonic() - started, proc

    baseline, malformed = timed("no-port-here")
    assert malformed.returncode == 2 and "Traceback" not in malformed.stderr, malformed.stderr[-3000:]
    address = f"tcp://127.0.0.1:{free_port()}"
    took, proc = timed(address)
    errors = [line for line in proc.stderr.splitlines() if "error" in line.lower()]
    assert proc.returncode == 2, proc.stderr[-3000:]
    assert "Traceback" not in proc.stderr and len(errors) == 1, proc.stderr[-3000:]
    assert "dask scheduler --port" in errors[0] and f"dask worker {address}" in errors[0], errors[0]
    assert took - baseline < 15, f"took {took:.1f} s, {took - baseline:.1f} s more than a malformed address"


def test_a_plain_benchmark_run_keeps_the_committed_results():
    """`make bench` (BENCH_SAVE unset) writes out/bench/, never the committed benchmarks/results/."""
    committed = REPO / "benchmarks" / "results" / "kick_quick.json"
    scratch = REPO / "out" / "bench" / "kick_quick.json"
    before = committed.read_bytes()
    started = time.time()
    env = {k: v for k, v in os.environ.items() if k != "BENCH_SAVE"}
    proc = subprocess.run([sys.executable, str(REPO / "benchmarks" / "bench_kick.py"), "--quick"], cwd=REPO, env=env,
                          capture_output=True, text=True, timeout=TIMEOUT_S)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert committed.read_bytes() == before, "a plain benchmark run overwrote benchmarks/results/kick_quick.json"
    assert scratch.is_file() and scratch.stat().st_mtime >= started - 1, f"{scratch} not written"
