"""The live twin driven by the NMPC against the same twin driven by the static optimum (issue 13):
the whole demo loop on this machine (drilltwin.live.demo_twin: virtual rig → OPC UA 10-Hz
samples and 1-Hz WITS0 → twin → policy → envelope → OPC UA set points), on the default well
(examples/demo_well.yaml), both at the same speedup and for the same wall time, runs interleaved
(nmpc, static, nmpc, ...), medians of the runs.

Per run, from the plant's own account (the virtual rig's simulator, never seen by the twin):
stick-slip time as a share of on-bottom time, hole drilled and mean ROP over the engaged rig
time; from the twin: proposals, envelope refusals, alarms, the latency from a sample's (or a
frame's) arrival to its set point written over OPC UA (p50/p99, wall); from the policy: the
NMPC's solve time per step inside the twin process (wall and CPU, p50/p99).

Targets (issue 13): NMPC stuck < 1 % of on-bottom time, 0 envelope refusals, mean ROP >= the
static optimum's, latency p99 < 100 ms, NMPC solve p99 <= 25 ms.

    .venv/bin/python benchmarks/bench_demo.py [--quick] [--runs 3] [--seconds 120] [--speedup 3]
Writes out/bench/demo.json (demo_quick.json with --quick).
"""

from __future__ import annotations

import argparse
import asyncio
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import REPO_ROOT, machine_info, print_table, spread, write_results  # noqa: E402
from _results import results_path  # noqa: E402

from drilltwin.config import load_scenario  # noqa: E402
from drilltwin.live import DemoOptions, demo_twin  # noqa: E402

WELL = REPO_ROOT / "examples" / "demo_well.yaml"
POLICIES = ("nmpc", "static")


async def one_run(policy: str, seconds: float, speedup: float, out: Path) -> dict:
    scenario = load_scenario(WELL)
    async with demo_twin(scenario, DemoOptions(policy=policy, speedup=speedup, port=0, out=out)) as demo:
        await demo.first_frames()
        decision = await demo.engage("bench")
        if not decision.accepted:
            raise RuntimeError(f"{policy}: engage refused: {decision.reasons}")
        await asyncio.sleep(seconds)
    s = demo.summary()      # after the twin stopped and flushed
    solver = s["solver"] or {}
    return {"policy": s["policy"], "policy_note": s["policy_note"], "rig_time_s": s["rig_time_s"],
            "stuck_fraction_on_bottom": s["plant"]["stuck_fraction_on_bottom"],
            "mean_rop_m_h": s["plant"]["mean_rop_m_s"] * 3600, "drilled_m": s["plant"]["drilled_m"],
            "proposals": s["proposals"], "refused": s["refused"], "alarms": s["alarms"],
            "latency_p50_ms": None if s["latency_p50_s"] is None else s["latency_p50_s"] * 1e3,
            "latency_p99_ms": None if s["latency_p99_s"] is None else s["latency_p99_s"] * 1e3,
            "solve_p50_ms": solver.get("median_ms"), "solve_p99_ms": solver.get("p99_ms"),
            "solve_cpu_p99_ms": solver.get("cpu_p99_ms"), "late_steps": solver.get("late")}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="1 run of 20 s each (writes demo_quick.json)")
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--seconds", type=float, default=120.0, help="wall seconds engaged per run")
    ap.add_argument("--speedup", type=float, default=3.0)
    args = ap.parse_args()
    runs, seconds = (1, 20.0) if args.quick else (args.runs, args.seconds)
    machine = machine_info(["casadi", "asyncua", "numpy"])
    results: dict[str, list[dict]] = {p: [] for p in POLICIES}
    with tempfile.TemporaryDirectory() as work:
        for i in range(runs):
            for policy in POLICIES:
                r = asyncio.run(one_run(policy, seconds, args.speedup, Path(work) / f"{policy}-{i}"))
                results[policy].append(r)
                print(f"  run {i + 1}/{runs} {policy}: stuck {r['stuck_fraction_on_bottom']:.2%}, ROP "
                      f"{r['mean_rop_m_h']:.1f} m/h, latency p99 {r['latency_p99_ms'] or float('nan'):.1f} ms, "
                      f"solve p99 {r['solve_p99_ms'] or float('nan'):.1f} ms", flush=True)

    def med(policy: str, key: str):
        vals = [r[key] for r in results[policy] if r[key] is not None]
        return spread(vals) if vals else None

    keys = ("stuck_fraction_on_bottom", "mean_rop_m_h", "refused", "latency_p50_ms", "latency_p99_ms",
            "solve_p50_ms", "solve_p99_ms", "solve_cpu_p99_ms")
    summary = {p: {k: med(p, k) for k in keys} | {"runs": results[p]} for p in POLICIES}
    nmpc, static = summary["nmpc"], summary["static"]
    summary["targets"] = {
        "nmpc_stuck_under_1pct": nmpc["stuck_fraction_on_bottom"]["median"] < 0.01,
        "nmpc_refusals_zero": all(r["refused"] == 0 for r in results["nmpc"]),
        "nmpc_rop_at_least_static": nmpc["mean_rop_m_h"]["median"] >= static["mean_rop_m_h"]["median"],
        "latency_p99_under_100ms": nmpc["latency_p99_ms"]["median"] < 100.0,
        "solve_p99_at_most_25ms": nmpc["solve_p99_ms"]["median"] <= 25.0}
    config = {"well": str(WELL.relative_to(REPO_ROOT)), "runs": runs, "seconds": seconds, "speedup": args.speedup}
    name = "demo_quick.json" if args.quick else "demo.json"
    write_results(results_path(name), machine, config, {"demo": summary})

    def f(d, scale=1.0, fmt="{:.1f}"):
        return "n/a" if d is None else fmt.format(d["median"] * scale)

    print_table(f"live twin, {WELL.name}, {seconds:g} s wall at {args.speedup:g}× ({runs} runs, medians)",
                ["policy", "stuck (% on bottom)", "ROP (m/h)", "refused", "latency p99 (ms)", "solve p99 (ms)",
                 "solve CPU p99 (ms)"],
                [[p, f(summary[p]["stuck_fraction_on_bottom"], 100, "{:.2f}"), f(summary[p]["mean_rop_m_h"]),
                  f(summary[p]["refused"], 1, "{:.0f}"), f(summary[p]["latency_p99_ms"]), f(summary[p]["solve_p99_ms"]),
                  f(summary[p]["solve_cpu_p99_ms"])] for p in POLICIES])
    print("targets:", ", ".join(f"{k} {'met' if v else 'NOT met'}" for k, v in summary["targets"].items()))
    print(f"mean ROP, NMPC over static: {nmpc['mean_rop_m_h']['median'] / static['mean_rop_m_h']['median']:.3f}")


if __name__ == "__main__":
    main()
