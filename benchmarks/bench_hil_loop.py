"""Benchmark of the lab rig's simulation-driven (HIL) loop: rate, jitter and missed deadlines.

    .venv/bin/python benchmarks/bench_hil_loop.py            # full run, ~2.5 min -> out/bench/hil_loop.json
    .venv/bin/python benchmarks/bench_hil_loop.py --quick    # 5-s runs -> out/bench/hil_loop_quick.json

Benchmarks (registered in BENCHMARKS, each returning a JSON-able dict):
  loop    the full loop (plant read, compiled model step, commands, plant write) against the
          in-memory plant with ideal actuators, default model (Figure 4-23: 500-m rod, five
          segments, hook-load top), at 1 kHz and 5 kHz (the thesis's cRIO rate), in runs of
          RUN_S seconds interleaved 1 kHz / 5 kHz (full: 6 runs of 10 s per rate = 60 s each).
          Per run and pooled over the runs: sustained rate, start jitter (start − release)
          p50/p99/max, compute time per step p50/p99/max, missed deadlines, skipped releases.
  peer    the same model step run as plain Python (numba's py_func of the same kernel):
          (a) per-call time of the kernel alone and of the whole controller step, compiled and
          plain, timed interleaved, median of repeats, and their ratio; (b) the loop itself with
          the plain-Python step at both rates (full: 10 s each), to show whether it keeps up.

The machine is shared (2 cores, several agents): figures are medians with their runs listed,
and the load average is recorded. The loop busy-waits the last 0.25 ms before each release (at
most half the period: 0.1 ms at 5 kHz), so it keeps a core partly busy; the process CPU time is
recorded next to the wall time.
"""

from __future__ import annotations

import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any, Callable  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import machine_info, print_table, spread, write_results  # noqa: E402
from _results import results_path  # noqa: E402

from drilltwin.lab.fsm import Event, StateMachine  # noqa: E402
from drilltwin.lab.hil_loop import HILConfig, Setpoints, SimulationDriven, run_hil  # noqa: E402
from drilltwin.lab.plant_io import MemoryPlant  # noqa: E402

RATES_HZ = (1000.0, 5000.0)
WOB_N, TORQUE_N_M, SPEED_RAD_S = 2000.0, 50.0, 10.0


def hil_run(rate_hz: float, duration_s: float, compiled: bool = True) -> dict[str, Any]:
    """One loop run through the state machine; its summary, CPU time and load."""
    controller = SimulationDriven(HILConfig(rate_hz=rate_hz),
                                  Setpoints(axial_input=WOB_N, top_drive_speed_rad_s=SPEED_RAD_S,
                                            torque_limit_n_m=2 * TORQUE_N_M), compiled=compiled)
    plant = MemoryPlant({"surface_torque": TORQUE_N_M},
                        source=lambda t: {"wob": WOB_N if t >= 0.5 else 0.0}, ideal_actuators=True)
    fsm = StateMachine(plant)
    fsm.fire(Event.SAFETY_OK)
    fsm.fire(Event.SELECT_SIMULATION)
    load = os.getloadavg()[0]
    cpu0 = time.process_time()
    run = run_hil(plant, controller, duration_s)
    cpu = time.process_time() - cpu0
    fsm.fire(Event.SHUTDOWN)
    out = run.stats.summary()
    out.update({"cpu_s": cpu, "load_1min_at_start": load})
    return {"summary": out, "lateness_ns": run.stats.lateness_ns, "compute_ns": run.stats.compute_ns}


def pooled(runs: list[dict[str, Any]]) -> dict[str, Any]:
    """Percentiles over every step of every run, and totals."""
    lateness = np.concatenate([r["lateness_ns"] for r in runs]) / 1e3
    compute = np.concatenate([r["compute_ns"] for r in runs]) / 1e3
    s = [r["summary"] for r in runs]
    steps = sum(x["steps"] for x in s)
    elapsed = sum(x["elapsed_s"] for x in s)
    return {
        "steps": steps, "elapsed_s": elapsed, "sustained_rate_hz": steps / elapsed,
        "missed_deadlines": sum(x["missed_deadlines"] for x in s),
        "skipped_releases": sum(x["skipped_releases"] for x in s),
        "missed_fraction": sum(x["missed_deadlines"] for x in s) / steps,
        **{f"jitter_{k}_us": float(v) for k, v in zip(("p50", "p99", "p999"), np.percentile(lateness, [50, 99, 99.9]))},
        "jitter_max_us": float(lateness.max()),
        **{f"compute_{k}_us": float(v) for k, v in zip(("p50", "p99", "p999"), np.percentile(compute, [50, 99, 99.9]))},
        "compute_max_us": float(compute.max()),
    }


def bench_loop(cfg: argparse.Namespace) -> dict[str, Any]:
    runs: dict[float, list[dict[str, Any]]] = {rate: [] for rate in RATES_HZ}
    for i in range(cfg.runs):
        for rate in RATES_HZ:                           # interleaved: both rates see the same load
            runs[rate].append(hil_run(rate, cfg.run_s))
            print(f"  loop run {i + 1}/{cfg.runs} at {rate:g} Hz: "
                  f"{runs[rate][-1]['summary']['sustained_rate_hz']:.1f} Hz", flush=True)
    out: dict[str, Any] = {}
    for rate, rs in runs.items():
        per_run = [r["summary"] for r in rs]
        out[f"{rate:g}Hz"] = {
            "runs": per_run,
            "median_of_runs": {k: spread([r[k] for r in per_run]) for k in
                               ("sustained_rate_hz", "missed_deadlines", "skipped_releases", "jitter_p50_us",
                                "jitter_p99_us", "jitter_max_us", "compute_p50_us", "compute_p99_us",
                                "cpu_s", "load_1min_at_start")},
            "pooled": pooled(rs),
        }
    return {"rates": out}


def per_call_s(fn: Callable[[], Any], calls: int) -> float:
    t0 = time.perf_counter()
    for _ in range(calls):
        fn()
    return (time.perf_counter() - t0) / calls


def bench_peer(cfg: argparse.Namespace) -> dict[str, Any]:
    fast = SimulationDriven(HILConfig(), Setpoints(axial_input=WOB_N, top_drive_speed_rad_s=SPEED_RAD_S))
    slow = SimulationDriven(HILConfig(), Setpoints(axial_input=WOB_N, top_drive_speed_rad_s=SPEED_RAD_S),
                            compiled=False)
    sensors = {"wob": WOB_N, "surface_torque": TORQUE_N_M, "bit_position": 0.0}

    def kernel(c: SimulationDriven) -> Callable[[], Any]:
        args = (c._phi, c._gamma, c._x, c._sizes, c._u, 0.0, 20.0, c._scratch, c._out)
        return lambda: c.kernel(*args)

    timings: dict[str, dict[str, list[float]]] = {
        "kernel": {"compiled": [], "plain_python": []}, "controller_step": {"compiled": [], "plain_python": []}}
    for _ in range(cfg.repeats):                        # interleaved A, B, A, B
        timings["kernel"]["compiled"].append(per_call_s(kernel(fast), 20_000))
        timings["kernel"]["plain_python"].append(per_call_s(kernel(slow), 500))
        timings["controller_step"]["compiled"].append(per_call_s(lambda: fast.step(sensors), 20_000))
        timings["controller_step"]["plain_python"].append(per_call_s(lambda: slow.step(sensors), 500))
    out: dict[str, Any] = {"state_sizes": fast._sizes.tolist()}
    for what, t in timings.items():
        c, p = spread([v * 1e6 for v in t["compiled"]]), spread([v * 1e6 for v in t["plain_python"]])
        out[what] = {"compiled_us": c, "plain_python_us": p, "ratio_plain_over_compiled": p["median"] / c["median"],
                     "ratio_of_best_runs": p["min"] / c["min"]}
    out["plain_python_loop"] = {f"{rate:g}Hz": hil_run(rate, cfg.peer_loop_s, compiled=False)["summary"]
                                for rate in RATES_HZ}
    return out


BENCHMARKS: dict[str, Callable[[argparse.Namespace], dict[str, Any]]] = {"loop": bench_loop, "peer": bench_peer}


def report(results: dict[str, Any]) -> None:
    def cpu_share(runs: list[dict[str, Any]]) -> str:
        """CPU time the process got per wall second of loop, in %."""
        return f"{100 * sum(r['cpu_s'] for r in runs) / sum(r['elapsed_s'] for r in runs):.0f} %"

    rows = []
    if "loop" in results:
        for rate, r in results["loop"]["rates"].items():
            p, m = r["pooled"], r["median_of_runs"]
            rows.append([f"compiled {rate}", f"{p['sustained_rate_hz']:,.1f}", f"{p['steps']:,}",
                         f"{p['missed_deadlines']:,} ({100 * p['missed_fraction']:.3g} %)", f"{p['skipped_releases']:,}",
                         f"{p['jitter_p50_us']:.1f} / {p['jitter_p99_us']:.1f} / {p['jitter_max_us']:,.0f}",
                         f"{p['compute_p50_us']:.1f} / {p['compute_p99_us']:.1f}", cpu_share(r["runs"]),
                         f"{m['load_1min_at_start']['median']:.2f}"])
    if "peer" in results:
        for rate, s in results["peer"]["plain_python_loop"].items():
            rows.append([f"plain Python {rate}", f"{s['sustained_rate_hz']:,.1f}", f"{s['steps']:,}",
                         f"{s['missed_deadlines']:,}", f"{s['skipped_releases']:,}",
                         f"{s['jitter_p50_us']:.1f} / {s['jitter_p99_us']:.1f} / {s['jitter_max_us']:,.0f}",
                         f"{s['compute_p50_us']:.1f} / {s['compute_p99_us']:.1f}", cpu_share([s]),
                         f"{s['load_1min_at_start']:.2f}"])
    print_table("HIL loop (pooled over runs)", ["case", "sustained Hz", "steps", "missed", "skipped",
                                                "jitter p50/p99/max µs", "compute p50/p99 µs", "CPU", "load"], rows)
    if "peer" in results:
        print_table("Model step: compiled vs the same code as plain Python (median per call)",
                    ["what", "compiled µs", "plain Python µs", "ratio (medians)", "ratio (best runs)"],
                    [[what, f"{r['compiled_us']['median']:.2f}", f"{r['plain_python_us']['median']:.1f}",
                      f"{r['ratio_plain_over_compiled']:.0f}×", f"{r['ratio_of_best_runs']:.0f}×"]
                     for what, r in results["peer"].items() if isinstance(r, dict) and "compiled_us" in r])


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="one 5-s run per rate, short peer loops")
    ap.add_argument("--only", choices=sorted(BENCHMARKS), action="append", help="run only these")
    ap.add_argument("--output", type=Path, help="JSON path (default out/bench/hil_loop[_quick].json)")
    ap.add_argument("--report", action="store_true", help="print the tables of the existing JSON, run nothing")
    args = ap.parse_args(argv)
    cfg = argparse.Namespace(quick=args.quick, runs=1 if args.quick else 6, run_s=5.0 if args.quick else 10.0,
                             peer_loop_s=2.0 if args.quick else 10.0, repeats=3 if args.quick else 7)
    path = args.output or results_path("hil_loop_quick.json" if args.quick else "hil_loop.json")
    if args.report:
        report(json.loads(path.read_text())["benchmarks"])
        return
    machine = machine_info(["numpy", "numba", "scipy"])
    results = {}
    for name in args.only or list(BENCHMARKS):
        print(f"running {name} ...", flush=True)
        t0 = time.perf_counter()
        results[name] = BENCHMARKS[name](cfg)
        results[name]["benchmark_wall_s"] = time.perf_counter() - t0
    write_results(path, machine, vars(cfg), results)
    report(results)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
