"""The stick-slip suite (issue 13): top-drive controllers and the NMPC on the RGD plant with a
lumped torsional chain and a top drive, over strings of 1-6 km, rocks and bit friction.

    .venv/bin/python benchmarks/bench_stick_slip.py            # full run -> out/bench/stick_slip.json
    .venv/bin/python benchmarks/bench_stick_slip.py --quick    # a few short cases, nothing written
    .venv/bin/python benchmarks/bench_stick_slip.py --only 11,13,55   # those cases of the grid, nothing written
    .venv/bin/python benchmarks/bench_stick_slip.py --cases 20 --duration 60 --workers 2

Plant (drilltwin.sim.rgd with chain= and top_drive=): the thesis's string with its pipe
lengthened to L − 250 m (collars 250 m, rigid BHA), the pipe a chain whose first two torsional
frequencies are within 1 % of the exact string's (physics.torsional_chain), the RGD bit-rock law
with its delay and the axial lump; the top a 2900 kg·m² rotor with a 40 kN·m motor limit
under one of three drives (sim.top_drive): a stiff speed PI, SoftSpeed tuned to the chain's
first mode, Z-Torque. The controllers' model stays the thesis's lumped RGD string.

Cases: L ∈ {1, 2, 3, 4.5, 6} km × rock (ε, σ) ∈ {(120, 120), (170, 170), (240, 240),
(170, 100)} MPa × μ ∈ {0.3, 0.4, 0.6} × WOB ∈ {120, 200} kN = 120 points, of which the full run
takes 100 spread evenly (--cases), each controller drilling 40 s (--duration). Each case's speed is
0.6 × the critical speed of the lumped model at that WOB (linear stability, sim.stability),
at least 6 rad/s, halved toward 6 rad/s until the stiff drive holding it sticks (at most
twice): every case is shown to stick-slip in open loop, and a case that does not is flagged.

Controllers per case, each from the set point through the safety envelope, rig sensors
(seeded noise) and drill() of control.policies: "stiff", "soft", "ztorque": the drive
holding the set point (policy "fixed"); "nmpc": the NMPC over the stiff drive; "nmpc+ztorque":
the NMPC's set points go to the Z-Torque drive (control.policies.Setup.with_drive puts the drive
and the torsional chain in the plant).
Scores (sim.closed_loop): stuck fraction after the first torsional period, mean ROP.

Targets (reported, never weakened): NMPC cuts the stick-slip time by >= 90 % on average
against the stiff drive; NMPC matches or beats Z-Torque's mean ROP at no more stick-slip.
"""

from __future__ import annotations

import argparse
import itertools
import logging
import math
import os
import statistics
import sys
import time
from multiprocessing import get_context
from pathlib import Path
from typing import Any

import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import REPO_ROOT, machine_info, print_table, write_results  # noqa: E402
from _results import results_path  # noqa: E402

from drilltwin.app import build_case  # noqa: E402
from drilltwin.config import Scenario  # noqa: E402
from drilltwin.control.envelope import Command  # noqa: E402
from drilltwin.control.policies import Setup, drill, make_policy  # noqa: E402
from drilltwin.control.sensors import SensorSpec  # noqa: E402
from drilltwin.sim.closed_loop import LoopSettings  # noqa: E402
from drilltwin.sim.rgd_chain import torsional_modes  # noqa: E402
from drilltwin.sim.stability import critical_speed  # noqa: E402

SCENARIO = REPO_ROOT / "examples" / "thesis_8.5in.yaml"
RESULT = results_path("stick_slip.json")
LENGTHS_M = (1000.0, 2000.0, 3000.0, 4500.0, 6000.0)
ROCKS_MPA = ((120.0, 120.0), (170.0, 170.0), (240.0, 240.0), (170.0, 100.0))
FRICTIONS = (0.3, 0.4, 0.6)
WOBS_N = (120e3, 200e3)
SPEED_FRACTION = 0.6   # of the lumped model's critical speed
SPEED_FLOOR = 6.0      # [rad/s], above the rig's 5 rad/s operating floor
CONTROLLERS = ("stiff", "soft", "ztorque", "nmpc", "nmpc+ztorque")
DT_S = 5e-3            # plant step [s], divides the 0.1-s control interval
KICK = 0.05            # bit-speed kick at t = 0 [-]
STAND_M = 50.0         # interval longer than any run drills: every run lasts `duration`
SEED = 2026
FULL_CASES = 100       # spread over the 120-point grid
FULL_DURATION_S = 40.0  # per run: 200 NMPC runs must fit ~30 min on 2 cores under a shared load


def case_grid(count: int | None) -> list[dict[str, float]]:
    grid = [dict(length_m=L, epsilon_mpa=e, sigma_mpa=s, mu=mu, wob_n=w)
            for L, (e, s), mu, w in itertools.product(LENGTHS_M, ROCKS_MPA, FRICTIONS, WOBS_N)]
    if count is None or count >= len(grid):
        return grid
    step = len(grid) / count  # spread a subset over the whole grid
    return [grid[int(i * step)] for i in range(count)]


def scenario_for(case: dict[str, float]) -> Scenario:
    """The thesis scenario with the pipe, well, formation and bit friction of the case; the bit
    starts at depth L, the string's length."""
    data = yaml.safe_load(SCENARIO.read_text())
    length = case["length_m"]
    collars, pipe = data["drill_string"]["sections"]
    pipe["length"] = f"{length - 250.0} m"
    data["well"]["depth"] = f"{length + STAND_M} m"
    layer = data["formation"]["layers"][0]
    layer.update(base=f"{length + STAND_M} m", epsilon=f"{case['epsilon_mpa']} MPa", sigma=f"{case['sigma_mpa']} MPa")
    data["bit"]["mu"] = case["mu"]
    data["simulation"]["start_depth"] = f"{length} m"
    return Scenario.model_validate(data)


def setups(case: dict[str, float], speed: float, duration_s: float) -> dict[str, Setup]:
    """One Setup per drive (Setup.with_drive), all starting at (WOB, speed) at depth L."""
    sc = scenario_for(case)
    base = Setup.create(sc, build_case(sc), stand_m=STAND_M, start=Command(case["wob_n"], speed),
                        sensors=SensorSpec(seed=SEED), dt_s=DT_S, perturbation=KICK,
                        settings=LoopSettings(max_duration_s=duration_s))
    return {k: base.with_drive(k) for k in ("stiff", "soft", "ztorque")}


def _scores(result) -> dict[str, float]:
    m = result.metrics
    keys = ("stuck_fraction", "stuck_s", "mean_rop_m_s", "severity_mean", "bit_bounce_fraction", "mean_mse_pa",
            "duration_s", "wall_s", "envelope_violations", "envelope_modified", "max_surface_torque_nm")
    out = {k: float(m[k]) for k in keys}
    applied = result.log["speed_applied_rad_s"], result.log["wob_applied_n"]
    out["final_speed_rad_s"], out["final_wob_n"] = float(applied[0][-1]), float(applied[1][-1])
    if "observer_resets" in result.policy:
        out["observer_resets"] = int(result.policy["observer_resets"])
    if "guard_events" in result.policy:  # the NMPC's stick-slip guard: WOB cuts by cause
        out["guard_events"] = dict(result.policy["guard_events"])
    return out


def run_case(args: tuple[int, dict[str, float], float]) -> dict[str, Any]:
    """Choose the open-loop stick-slip set point of the case and run the five controllers."""
    index, case, duration_s = args
    logging.getLogger("drilltwin").setLevel(logging.ERROR)  # the NMPC's per-step notices: counted in its report
    t0 = time.perf_counter()
    sc = scenario_for(case)
    model = build_case(sc)
    crit = critical_speed(sc.bit_rock(case["length_m"]), model.string, case["wob_n"], model.options).omega_c_rad_s
    speed = max(SPEED_FRACTION * crit, SPEED_FLOOR) if math.isfinite(crit) else SPEED_FLOOR
    out: dict[str, Any] = {"index": index, "case": case, "critical_speed_rad_s": crit, "controllers": {}}
    try:
        for _ in range(3):
            drive_setups = setups(case, speed, duration_s)
            stiff = drill(drive_setups["stiff"], make_policy("fixed", drive_setups["stiff"]))
            if stiff.metrics["stuck_fraction"] > 0 or speed <= SPEED_FLOOR:
                break
            speed = max(0.5 * (speed + SPEED_FLOOR), SPEED_FLOOR)
        out["speed_rad_s"] = speed
        out["open_loop_sticks"] = bool(stiff.metrics["stuck_fraction"] > 0)
        chain = drive_setups["stiff"].chain
        out["chain_nodes"] = chain.nodes
        out["first_mode"] = {k: torsional_modes(chain, s.top_drive, speed)[0].tolist() for k, s in drive_setups.items()}
        out["controllers"]["stiff"] = _scores(stiff)
    except (FloatingPointError, ValueError) as exc:  # a failed case is recorded, never dropped silently
        out["error"] = repr(exc)
    for name, (drive, kind) in {"soft": ("soft", "fixed"), "ztorque": ("ztorque", "fixed"),
                                "nmpc": ("stiff", "nmpc"), "nmpc+ztorque": ("ztorque", "nmpc")}.items():
        if "error" in out:
            break
        try:
            s = drive_setups[drive]
            out["controllers"][name] = _scores(drill(s, make_policy(kind, s)))
        except (FloatingPointError, ValueError) as exc:  # one controller's failure, recorded
            out.setdefault("controller_errors", {})[name] = repr(exc)
    out["wall_s"] = time.perf_counter() - t0
    return out


def summarize(cases: list[dict[str, Any]]) -> dict[str, Any]:
    """Median and mean stuck fraction and ROP per controller over the cases where all five ran,
    and the targets; the cases where any failed are counted (and listed in the cases)."""
    ok = [c for c in cases if "error" not in c and len(c["controllers"]) == len(CONTROLLERS)]
    counts = {"cases_run": len(ok), "cases_failed": len(cases) - len(ok),
              "open_loop_sticks": sum(c.get("open_loop_sticks", False) for c in ok)}
    if not ok:
        return counts | {"table": {}, "targets": {}}
    table = {}
    for name in CONTROLLERS:
        stuck = [c["controllers"][name]["stuck_fraction"] for c in ok]
        rop = [c["controllers"][name]["mean_rop_m_s"] for c in ok]
        table[name] = {"stuck_median": statistics.median(stuck), "stuck_mean": statistics.fmean(stuck),
                       "rop_median_m_s": statistics.median(rop), "rop_mean_m_s": statistics.fmean(rop)}
    stiff_mean = table["stiff"]["stuck_mean"]
    per_case = [1 - c["controllers"]["nmpc"]["stuck_fraction"] / c["controllers"]["stiff"]["stuck_fraction"]
                for c in ok if c["controllers"]["stiff"]["stuck_fraction"] > 0]
    cut = 1 - table["nmpc"]["stuck_mean"] / stiff_mean if stiff_mean > 0 else math.nan
    beats = [c["controllers"]["nmpc"]["mean_rop_m_s"] >= c["controllers"]["ztorque"]["mean_rop_m_s"]
             and c["controllers"]["nmpc"]["stuck_fraction"] <= c["controllers"]["ztorque"]["stuck_fraction"] for c in ok]
    targets = {
        "nmpc_cuts_stick_slip_90pct": {
            "cut_of_mean_stuck_fraction": cut,
            "mean_of_per_case_cuts": statistics.fmean(per_case) if per_case else math.nan,
            "pass": bool(cut >= 0.9 and per_case and statistics.fmean(per_case) >= 0.9)},
        "nmpc_matches_ztorque_rop_at_no_more_stick_slip": {
            "nmpc_rop_over_ztorque_rop_mean": table["nmpc"]["rop_mean_m_s"] / table["ztorque"]["rop_mean_m_s"],
            "nmpc_stuck_mean": table["nmpc"]["stuck_mean"], "ztorque_stuck_mean": table["ztorque"]["stuck_mean"],
            "cases_where_nmpc_matches_or_beats": sum(beats), "cases": len(ok),
            "pass": bool(table["nmpc"]["rop_mean_m_s"] >= table["ztorque"]["rop_mean_m_s"]
                         and table["nmpc"]["stuck_mean"] <= table["ztorque"]["stuck_mean"])},
    }
    return counts | {"table": table, "targets": targets}


def print_summary(summary: dict[str, Any]) -> None:
    rows = [(name, f"{t['stuck_median']:.3f}", f"{t['stuck_mean']:.3f}", f"{t['rop_median_m_s'] * 3600:.1f}",
             f"{t['rop_mean_m_s'] * 3600:.1f}") for name, t in summary["table"].items()]
    print_table(f"Stick-slip suite: {summary['cases_run']} cases ({summary['open_loop_sticks']} stick in open loop, "
                f"{summary['cases_failed']} failed)",
                ("controller", "stuck median", "stuck mean", "ROP median [m/h]", "ROP mean [m/h]"), rows)
    for name, t in summary["targets"].items():
        print(f"{name}: {'PASS' if t['pass'] else 'FAIL'}  {t}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="4 cases of 40 s; nothing is written")
    parser.add_argument("--cases", type=int, default=FULL_CASES,
                        help=f"number of cases spread over the 120-point grid (default {FULL_CASES})")
    parser.add_argument("--duration", type=float, default=FULL_DURATION_S,
                        help=f"simulated seconds per run (default {FULL_DURATION_S:g})")
    parser.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1))
    parser.add_argument("--only", type=str, default=None,
                        help="comma-separated indices of the --cases grid to run (e.g. 11,13,55); nothing is written")
    a = parser.parse_args()
    count, duration = (4, 40.0) if a.quick else (a.cases, a.duration)
    if count is not None and count < 1 or not (math.isfinite(duration) and duration > 0) or a.workers < 1:
        parser.error(f"--cases {count!r}, --duration {duration!r}, --workers {a.workers!r}: need >= 1, > 0 s, >= 1")
    grid = case_grid(count)
    indices = range(len(grid))
    if a.only is not None:
        try:
            indices = sorted({int(i) for i in a.only.split(",")})
        except ValueError:
            parser.error(f"--only {a.only!r}: need comma-separated integer case indices")
        if not indices or not all(0 <= i < len(grid) for i in indices):
            parser.error(f"--only {a.only!r}: indices must be in 0..{len(grid) - 1}")
    machine = machine_info(("numpy", "numba", "casadi"))
    t0 = time.perf_counter()
    jobs = [(i, grid[i], duration) for i in indices]
    with get_context("spawn").Pool(a.workers) as pool:
        cases = []
        for r in pool.imap_unordered(run_case, jobs):
            cases.append(r)
            c = r["case"]
            status = r.get("error") or " ".join(
                f"{k} {v['stuck_fraction']:.2f}/{v['mean_rop_m_s'] * 3600:.0f}"
                + (f" (guard {sum(v['guard_events'].values())})" if "guard_events" in v else "")
                for k, v in r["controllers"].items())
            status += "".join(f" {k} FAILED {e}" for k, e in r.get("controller_errors", {}).items())
            print(f"[{len(cases)}/{len(jobs)}] #{r['index']} L {c['length_m']:.0f} ε {c['epsilon_mpa']:.0f} "
                  f"σ {c['sigma_mpa']:.0f} μ {c['mu']} W {c['wob_n'] / 1e3:.0f} kN "
                  f"Ω {r.get('speed_rad_s', math.nan):.1f}: {status} ({r['wall_s']:.0f} s)", flush=True)
    cases.sort(key=lambda r: r["index"])
    summary = summarize(cases)
    summary["wall_s"] = time.perf_counter() - t0
    print_summary(summary)
    print(f"wall {summary['wall_s']:.0f} s")
    full = count == FULL_CASES and duration == FULL_DURATION_S and a.only is None
    if full:
        config = {"cases": len(grid), "duration_s": duration, "workers": a.workers, "dt_s": DT_S, "kick": KICK,
                  "speed_fraction": SPEED_FRACTION, "speed_floor_rad_s": SPEED_FLOOR}
        write_results(RESULT, machine, config, {"stick_slip": {"summary": summary, "cases": cases}})
        print(f"wrote {RESULT}")


if __name__ == "__main__":
    main()
