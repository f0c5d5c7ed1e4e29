"""The auto-driller's closed-loop benchmark: four drillers on the full RGD delay plant, through
noisy rig sensors and the safety envelope, with ±20 % model mismatch.

    .venv/bin/python benchmarks/autodriller.py              # full run (~1 h) -> out/bench/autodriller.json
    .venv/bin/python benchmarks/autodriller.py --quick      # smoke run -> out/bench/autodriller_quick.json
    .venv/bin/python benchmarks/autodriller.py --only thesis --policies nmpc,fixed

Cases:
  thesis   the thesis's MPC test (chapter 3): start at 100 kN and 10 rad/s (unstable: stick-slip)
           and drill a 30 m stand in the Table 3-1 rock (examples/thesis_8.5in.yaml, 1970-2000 m);
  section  examples/section_300m.yaml: 300 m through three layers (170, 255, 128 MPa) that no
           controller is told; the models start with the first layer's rock and rely on the
           online estimator.
The plant differs from every controller's model: friction μ +20 %, axial and torsional
damping −20 % (both make the plant less stable than the model thinks). Sensors: surface WOB,
torque, rotary speed, ROP and block depth at 10 Hz with seeded Gaussian noise.

Policies (drilltwin.control.policies): fixed (the start set point held), best-fixed (the best
set point found by a drill-off scan on the plant: 60-300 kN by 20 kN at 100-200 rpm by 20
rpm, 60 s per step, in every layer), static (static optimiser's advice every 5 min for the
estimated rock), nmpc. Scores per policy (drilltwin.sim.closed_loop): time to drill, mean ROP,
mean MSE at the bit, stuck time and fraction and stick-slip severity after the first torsional
period, bit-bounce fraction, input/rate violations (proposed and applied) and envelope
refusals from the command log; for the NMPC, solve time per step (median, p99, max), failed
solves, late solves and fallbacks, and beside them the NMPC benchmark's comparison with
do-mpc and plain CasADi+IPOPT on the same OCP (benchmarks/bench_nmpc.py, bench_replay,
called, not re-implemented; --no-peers skips it). The NMPC runs in real time: a solve over its 50-ms
deadline is discarded and the shifted previous plan is used (so its figures depend on the
machine's load, which is recorded).

Acceptance (reported, never weakened): zero input, rate or envelope violations by every
policy (input and rate: proposals and applied commands; envelope: applied commands that the
envelope, replayed on the logged readings, does not accept; the envelope runs in clamp mode,
and the proposals it refused or clamped are reported beside them); the time the plant's true
surface torque spends above the rig's limit is reported too (a state, not a command);
thesis case: the NMPC has no stuck time after the first torsional period while the fixed set
point sticks; the NMPC drills both cases faster than the best fixed set point; over
the section, NMPC mean ROP >= 1.10 × best-fixed at mean MSE <= 1.05 × best-fixed; >= 10,000
NMPC control steps in total.
"""

from __future__ import annotations

import argparse
import hashlib
import logging
import math
import os
import sys
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import REPO_ROOT, machine_info, print_table, write_results  # noqa: E402
from _results import results_path  # noqa: E402

from drilltwin.app import build_case  # noqa: E402
from drilltwin.config import load_scenario  # noqa: E402
from drilltwin.control.envelope import Command  # noqa: E402
from drilltwin.control.policies import (  # noqa: E402
    DEFAULT_SCAN_SPEEDS_RPM, DEFAULT_SCAN_WOBS_N, Setup, drill, make_policy)
from drilltwin.control.policy import policy_names  # noqa: E402
from drilltwin.control.sensors import SensorSpec  # noqa: E402
from drilltwin.sim.closed_loop import LoopSettings, Mismatch  # noqa: E402

MISMATCH = Mismatch(friction=0.2, damping=-0.2)
START = Command(100e3, 10.0)  # the thesis's unstable start [N, rad/s]
SEED = 2024
DT_S = 5e-3  # plant step [s]: finer than the 8 ms the convergence test accepts, divides the 0.1-s control step
KICK = 0.02  # bit-speed kick at t = 0 [-]: the unstable start shows its stick-slip at once
MAX_DURATION_S = 8 * 3600.0  # the fixed start set point needs ~5 h for the section
CASES = {
    "thesis": dict(scenario="examples/thesis_8.5in.yaml", start_depth_m=1970.0, stand_m=30.0),
    "section": dict(scenario="examples/section_300m.yaml", start_depth_m=2000.0, stand_m=300.0),
}
QUICK_STAND_M = {"thesis": 2.0, "section": 2.0}
VIOLATION_KEYS = ("input_violations_proposed", "rate_violations_proposed", "input_violations_applied",
                  "rate_violations_applied", "envelope_violations", "envelope_halts")
NMPC_SOURCES = ("nmpc.py", "ocp_model.py", "observer.py", "_solvers.py")


def _source_hash() -> str:
    """Hash of the NMPC sources the results come from (they are still being worked on)."""
    h = hashlib.sha256()
    for name in NMPC_SOURCES:
        h.update((REPO_ROOT / "src" / "drilltwin" / "control" / name).read_bytes())
    return h.hexdigest()[:16]


def _setup(case: str, quick: bool) -> Setup:
    spec = CASES[case]
    sc = load_scenario(REPO_ROOT / spec["scenario"])
    stand = QUICK_STAND_M[case] if quick else spec["stand_m"]
    return Setup.create(sc, build_case(sc), stand_m=stand, start_depth_m=spec["start_depth_m"], start=START,
                        mismatch=MISMATCH, sensors=SensorSpec(seed=SEED), dt_s=DT_S, perturbation=KICK,
                        settings=LoopSettings(max_duration_s=MAX_DURATION_S))


def run_case(case: str, policies: list[str], quick: bool, plots: Path | None) -> dict[str, Any]:
    setup = _setup(case, quick)
    rpm = 2 * math.pi / 60
    out: dict[str, Any] = {"interval_m": [setup.start_depth_m, setup.target_depth_m],
                           "layers": [{"thickness_m": h, "epsilon_pa": e, "sigma_pa": s}
                                      for h, e, s in setup.interval_layers()],
                           "start": {"wob_n": START.wob_n, "omega_rad_s": START.rotary_speed_rad_s},
                           "mismatch": vars(MISMATCH), "policies": {}}
    runs = []
    for kind in policies:
        t0 = time.perf_counter()
        scan = None
        if kind == "best-fixed":
            speeds = [s * rpm for s in DEFAULT_SCAN_SPEEDS_RPM]
            wobs = DEFAULT_SCAN_WOBS_N if not quick else DEFAULT_SCAN_WOBS_N[::3]
            scan = setup.scan(wobs, speeds[-2:] if quick else speeds, hold_s=30.0 if quick else 60.0)
            out["scan"] = scan.to_dict()
        policy = make_policy(kind, setup, scan=scan)
        build_s = time.perf_counter() - t0
        print(f"[{case}] {kind}: built in {build_s:.1f} s, drilling {setup.stand_m:g} m ...", flush=True)
        result = drill(setup, policy)
        runs.append(result)
        m = result.metrics
        print(f"[{case}] {kind}: {m['drilled_m']:.1f} m in {m['duration_s'] / 60:.1f} min simulated, "
              f"{m['wall_s']:.0f} s wall", flush=True)
        out["policies"][kind] = {"metrics": m, "policy": result.policy, "build_s": build_s,
                                 "windows": {k: v.tolist() for k, v in result.windows.items()}}
    if plots is not None and runs:
        from drilltwin.plots_closed_loop import plot_depth, plot_stability_path, plot_time

        plots.mkdir(parents=True, exist_ok=True)
        title = f"{setup.scenario.name}: {setup.start_depth_m:g}-{setup.target_depth_m:g} m, μ +20 %, damping −20 %"
        tops = [float(t) for t in setup.layers.tops_m if setup.start_depth_m < t < setup.target_depth_m]
        out["plots"] = [str(p) for p in (plot_time(runs, plots / f"{case}_time.png", title),
                                         plot_depth(runs, plots / f"{case}_depth.png", title, tops),
                                         plot_stability_path(runs, setup.stability_bands(),
                                                             plots / f"{case}_stability_path.png", title))]
    return out


def acceptance(results: dict[str, Any]) -> dict[str, Any]:
    """The brief's targets, each with the figures it rests on and pass/fail (None: not run)."""
    acc: dict[str, Any] = {}

    def pol(case, kind):
        return results.get(case, {}).get("policies", {}).get(kind, {}).get("metrics")

    viol = {f"{c}/{k}": {key: pol(c, k)[key] for key in VIOLATION_KEYS}
            for c in results for k in results[c]["policies"]}
    acc["zero_violations"] = {"figures": viol, "pass": all(v == 0 for d in viol.values() for v in d.values()),
                              "total": sum(v for d in viol.values() for v in d.values()),
                              "envelope_refused_clamped": {f"{c}/{k}": (pol(c, k)["envelope_refusals"],
                                                                        pol(c, k)["envelope_modified"])
                                                           for c in results for k in results[c]["policies"]}}
    nmpc, fixed = pol("thesis", "nmpc"), pol("thesis", "fixed")
    if nmpc and fixed:
        acc["thesis_no_stuck_after_first_period"] = {
            "nmpc_stuck_s": nmpc["stuck_s"], "fixed_stuck_s": fixed["stuck_s"], "settle_s": nmpc["settle_s"],
            "nmpc_severity_max": nmpc["severity_max"], "fixed_severity_max": fixed["severity_max"],
            "pass": nmpc["stuck_s"] == 0 and fixed["stuck_s"] > 0}
    for case in ("thesis", "section"):
        n, b = pol(case, "nmpc"), pol(case, "best-fixed")
        if n and b:
            entry = {"nmpc_time_s": n["time_to_drill_s"], "best_fixed_time_s": b["time_to_drill_s"],
                     "rop_ratio": n["mean_rop_m_s"] / b["mean_rop_m_s"],
                     "mse_ratio": n["mean_mse_pa"] / b["mean_mse_pa"]}
            entry["pass"] = bool(n["reached"] and b["reached"] and n["time_to_drill_s"] < b["time_to_drill_s"])
            acc[f"{case}_nmpc_faster_than_best_fixed"] = entry
    sec = acc.get("section_nmpc_faster_than_best_fixed")
    if sec:
        acc["section_rop_gain_10pct_at_mse_5pct"] = {
            "rop_ratio": sec["rop_ratio"], "mse_ratio": sec["mse_ratio"],
            "pass": sec["rop_ratio"] >= 1.10 and sec["mse_ratio"] <= 1.05}
    steps = sum(pol(c, "nmpc")["control_steps"] for c in results if pol(c, "nmpc"))
    acc["nmpc_steps_at_least_10000"] = {"steps": steps, "pass": steps >= 10_000}
    return acc


def solve_times(results: dict[str, Any]) -> dict[str, Any]:
    """The NMPC's solve statistics per case (from its own counters, all steps it solved)."""
    return {c: results[c]["policies"]["nmpc"]["policy"]["solver"] for c in results if "nmpc" in results[c]["policies"]}


def peer_comparison(quick: bool) -> dict[str, Any]:
    """do-mpc and plain CasADi+IPOPT against the NMPC on the same OCP and recorded states:
    the NMPC benchmark's own `bench_replay` (benchmarks/bench_nmpc.py, its thesis-case
    configuration), called here, never re-implemented."""
    try:
        import bench_nmpc  # the NMPC's benchmark script, next to this one
    except ImportError as exc:
        return {"available": False, "reason": f"benchmarks/bench_nmpc.py not importable: {exc}"}
    if not callable(getattr(bench_nmpc, "bench_replay", None)):
        return {"available": False, "reason": "benchmarks/bench_nmpc.py has no bench_replay"}
    cfg = bench_nmpc.QUICK if quick else bench_nmpc.FULL
    try:
        results = bench_nmpc.bench_replay(cfg)
    except Exception as exc:  # noqa: BLE001  (another module's benchmark: record why, keep ours)
        return {"available": False, "reason": f"bench_nmpc.bench_replay failed: {exc!r}"}
    return {"available": True, "function": "bench_nmpc.bench_replay", "config": vars(cfg), "results": results}


def _fmt(v: float, scale: float = 1.0, digits: int = 3) -> str:
    return "n/a" if v is None or not math.isfinite(v) else f"{v * scale:.{digits}g}"


def print_results(results: dict[str, Any], acc: dict[str, Any]) -> None:
    cols = ("policy", "reached", "time [min]", "ROP [m/h]", "MSE [MPa]", "stuck [s]", "stuck frac",
            "severity mean/max", "bounce frac", "viol. in/rate/env", "env. refused/clamped", "T>max [s]",
            "solve med/p99/max [ms]",
            "failed/late/fallback")
    for case, res in results.items():
        rows = []
        for kind, r in res["policies"].items():
            m, s = r["metrics"], r["policy"].get("solver")
            viol = (f"{m['input_violations_proposed'] + m['input_violations_applied']}/"
                    f"{m['rate_violations_proposed'] + m['rate_violations_applied']}/{m['envelope_violations']}")
            acted = f"{m['envelope_refusals']}/{m['envelope_modified']}"
            solve = (f"{s['median_ms']:.1f}/{s['p99_ms']:.1f}/{s['max_ms']:.0f}" if s and "median_ms" in s else "")
            fails = f"{s['failed']}/{s['late']}/{s['shifted'] + s['held']}" if s else ""
            rows.append((kind, "yes" if m["reached"] else "NO", _fmt(m["duration_s"], 1 / 60),
                         _fmt(m["mean_rop_m_s"], 3600), _fmt(m["mean_mse_pa"], 1e-6), _fmt(m["stuck_s"]),
                         _fmt(m["stuck_fraction"], 1, 2),
                         f"{_fmt(m['severity_mean'], 1, 2)}/{_fmt(m['severity_max'], 1, 2)}",
                         _fmt(m["bit_bounce_fraction"], 1, 2), viol, acted, _fmt(m["torque_over_limit_s"]), solve,
                         fails))
        lo, hi = res["interval_m"]
        print_table(f"{case}: {lo:g}-{hi:g} m, start 100 kN / 10 rad/s, plant μ +20 %, damping −20 %", cols, rows)
    print_table("acceptance", ("target", "pass", "figures"),
                [(k, {True: "PASS", False: "FAIL"}[v["pass"]], {kk: vv for kk, vv in v.items()
                                                                if kk not in ("pass", "figures")})
                 for k, v in acc.items()])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="2-m intervals and a coarse scan (smoke run)")
    ap.add_argument("--only", choices=sorted(CASES), action="append", help="run only this case (repeatable)")
    ap.add_argument("--policies", default=",".join(policy_names()), help=f"comma-separated subset of {','.join(policy_names())}")
    ap.add_argument("--plots", type=Path, default=None,
                    help="folder for the figures (default out/autodriller, out/autodriller_quick with --quick)")
    ap.add_argument("--no-peers", action="store_true", help="skip the do-mpc / plain IPOPT comparison")
    ap.add_argument("--output", type=Path, default=None)
    args = ap.parse_args()
    logging.basicConfig(level=logging.ERROR, format="%(levelname)s %(name)s: %(message)s")
    policies = [p for p in args.policies.split(",") if p]
    unknown = sorted(set(policies) - set(policy_names()))
    if unknown:
        ap.error(f"unknown policies {unknown}; valid: {', '.join(policy_names())}")
    machine = machine_info(("numpy", "numba", "casadi", "do-mpc"))
    machine["nmpc_source_sha256_16"] = _source_hash()
    plots = args.plots or REPO_ROOT / "out" / ("autodriller_quick" if args.quick else "autodriller")
    results = {case: run_case(case, policies, args.quick, plots) for case in (args.only or CASES)}
    acc = acceptance(results)
    machine["load_average_at_end"] = list(os.getloadavg())
    payload = {"cases": results, "acceptance": acc, "nmpc_solve_times": solve_times(results),
               "peer_comparison": {"available": False, "reason": "not run yet"}}
    name = "autodriller_quick" if args.quick else "autodriller"
    out = args.output or results_path(f"{name}.json")
    config = {"mismatch": vars(MISMATCH), "start": vars(START), "seed": SEED, "plant_dt_s": DT_S,
              "perturbation": KICK, "quick": args.quick,
              "cases": {c: CASES[c] for c in results}, "policies": policies}
    write_results(out, machine, config, {"autodriller": payload})  # the closed loops are kept whatever follows
    print_results(results, acc)
    peers = peer_comparison(args.quick) if not args.no_peers else {"available": False, "reason": "--no-peers"}
    payload["peer_comparison"] = peers
    if peers["available"]:
        import bench_nmpc

        bench_nmpc.report({"replay": peers["results"]})
    else:
        print(f"peer comparison: {peers['reason']}")
    write_results(out, machine, config, {"autodriller": payload})
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
