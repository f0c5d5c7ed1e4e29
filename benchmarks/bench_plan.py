"""Monte Carlo of a well plan: wall time of N samples of the example plan's chosen road map
(examples/plan_thesis.yaml, 5 layers, one full RGD run of 60 s simulated per layer and sample)
on two local worker processes, against the same samples on one worker (in this process: no
pool overhead, so the speed-up is a lower bound). Target: speed-up >= 1.7 from one to two
workers on >= 200 samples.

The machine has 2 cores shared with other jobs, so every configuration is repeated (the two
interleaved) and the median is used; the load average before and after each run, the CPU
time per sample (median over samples, measured inside the workers), the cores the run
obtained (sum of the samples' CPU time / wall time) and the results' equality across the
configurations are recorded. With Linux autogroup scheduling the CPU is shared between
sessions, so when other sessions keep both cores busy a second worker of this session gets
no more CPU: "cores obtained" shows whether the speed-up was limited by the code or by the
machine. Writes out/bench/plan.json and prints a table.

    .venv/bin/python benchmarks/bench_plan.py [--quick] [--samples 200] [--repeats 3]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import REPO_ROOT, machine_info, print_table, spread, write_results
from _results import results_path

from drilltwin.plan import load_plan, mc_case, monte_carlo, plan_section

EXAMPLE = REPO_ROOT / "examples" / "plan_thesis.yaml"
TARGET = 1.7


def _autogroup() -> str | None:
    """Linux CFS autogroup (1: CPU is shared fairly between sessions, so extra processes of
    this session get no more CPU while other sessions keep the cores busy)."""
    try:
        return Path("/proc/sys/kernel/sched_autogroup_enabled").read_text().strip()
    except OSError:
        return None


def _run(case, n: int, workers: int, seed: int) -> dict:
    load_before = os.getloadavg()
    t0 = time.perf_counter()
    result = monte_carlo(case, n, seed, workers=workers)
    wall = time.perf_counter() - t0
    cpu = sum(s["cpu_s"] for s in result.samples)
    return {"wall_s": wall, "load_before": list(load_before), "load_after": list(os.getloadavg()),
            "cpu_s_per_sample": result.summary["cpu_s_per_sample"], "cores_obtained": cpu / wall,
            "summary": result.summary,
            "samples": [{k: v for k, v in s.items() if k != "cpu_s"} for s in result.samples]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="40 samples, one repetition (smoke run)")
    parser.add_argument("--samples", type=int, default=200)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    n, reps = (40, 1) if args.quick else (args.samples, args.repeats)
    machine = machine_info(["numpy", "numba", "dask", "distributed"])
    plan = load_plan(EXAMPLE)
    t0 = time.perf_counter()
    result = plan_section(plan, workers=2)
    plan_wall = time.perf_counter() - t0
    case = mc_case(plan, result)
    monte_carlo(case, 2, 0, workers=1)            # load the compiled kernel in this process
    runs = {1: [], 2: []}
    for _ in range(reps):                         # interleaved, so that load changes hit both
        for workers in (1, 2):
            runs[workers].append(_run(case, n, workers, seed=1))
    identical = all(r["samples"] == runs[1][0]["samples"] for r in runs[1] + runs[2])
    walls = {w: [r["wall_s"] for r in rs] for w, rs in runs.items()}
    speed_up = statistics.median(walls[1]) / statistics.median(walls[2])
    cpu = statistics.median(r["cpu_s_per_sample"] for rs in runs.values() for r in rs)
    summary = runs[1][0]["summary"]
    bench = {
        "samples": n, "repeats": reps, "plan": plan.name, "chosen": f"{result.chosen.bit} + {result.chosen.string}",
        "layers": len(case.layers), "simulated_s_per_layer": plan.simulation.duration,
        "time_step_s": plan.simulation.time_step, "plan_wall_s_2_workers": plan_wall,
        "one_worker_s": spread(walls[1]), "two_workers_s": spread(walls[2]), "speed_up": speed_up,
        "target_speed_up": TARGET, "target_met": speed_up >= TARGET, "cpu_s_per_sample": cpu,
        "load_average": {w: [(r["load_before"], r["load_after"]) for r in rs] for w, rs in runs.items()},
        "cores_obtained": {w: spread([r["cores_obtained"] for r in rs]) for w, rs in runs.items()},
        "sched_autogroup_enabled": _autogroup(),
        "identical_samples_across_runs": identical,
        "p10_p50_p90_total_h": [summary["total_s"][q] / 3600 for q in ("p10", "p50", "p90")],
        "p10_p50_p90_cost_per_m": [summary["cost_per_m"][q] for q in ("p10", "p50", "p90")],
    }
    name = "plan_quick" if args.quick else "plan"
    out = results_path(f"{name}.json")
    write_results(out, machine, {"samples": n, "repeats": reps, "seed": 1}, {"monte_carlo": bench})
    rows = [[f"{n} samples, 1 worker (peer, in process)", f"{statistics.median(walls[1]):.2f}",
             ", ".join(f"{w:.2f}" for w in walls[1])],
            [f"{n} samples, 2 worker processes", f"{statistics.median(walls[2]):.2f}",
             ", ".join(f"{w:.2f}" for w in walls[2])]]
    print_table(f"Monte Carlo of {plan.name}", ["configuration", "median wall [s]", "runs [s]"], rows)
    loads = [r["load_before"][0] for rs in runs.values() for r in rs]
    cores = {w: statistics.median(r["cores_obtained"] for r in rs) for w, rs in runs.items()}
    print(f"speed-up {speed_up:.2f}x (target {TARGET}x: {'met' if speed_up >= TARGET else 'NOT met'}); "
          f"CPU {cpu * 1e3:.1f} ms per sample; cores obtained (sample CPU / wall) {cores[1]:.2f} with one "
          f"worker, {cores[2]:.2f} with two; 1-min load average before the runs {min(loads):.2f}-{max(loads):.2f} "
          f"on {os.cpu_count()} cores (autogroup {_autogroup()}); identical samples: {identical}; planning the "
          f"example took {plan_wall:.1f} s on 2 workers; wrote {out}")


if __name__ == "__main__":
    main()
