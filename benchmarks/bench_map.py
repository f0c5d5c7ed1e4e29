"""Wall time of a 40 × 40 stability map of 30-s simulations (thesis case, default lumping).

Measured in one run: the map on all local cores (the default) and, as the peer, the same map
on one worker process; the ratio is the parallel speed-up. Target: under 60 s on 2 cores.
Writes out/bench/stability_map.json and prints a table.

    .venv/bin/python benchmarks/bench_map.py [--quick]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time

import numpy as np
from _results import results_path

from drilltwin.physics.bit_rock import BitRock
from drilltwin.physics.drillstring import Lumping, Section, SectionKind, lump_string
from drilltwin.sim.rgd_model import RGDOptions
from drilltwin.sim.stability_map import MapCase, classify_point, stability_map

IN, LB_FT = 0.0254, 1.48816394
RPM = 2 * np.pi / 60


def thesis_case() -> MapCase:
    sections = [Section(SectionKind.COLLAR, 250, 6.5 * IN, 2.8125 * IN, 91 * LB_FT, 209e9, 79.3e9, 7850),
                Section(SectionKind.PIPE, 1750, 5 * IN, 4.276 * IN, 19.5 * LB_FT, 209e9, 79.3e9, 7850)]
    bit = BitRock(0.1, 6, 0.001, 0.4, 1.3, 0.4, 170e6, 170e6)
    return MapCase(bit, lump_string(sections, 0.05, Lumping.BHA_THIRD_PIPE), RGDOptions(), duration_s=30.0, dt_s=5e-3)


def timed(case, wobs, omegas, workers) -> float:
    t0 = time.perf_counter()
    stability_map(case, wobs, omegas, workers=workers)
    return time.perf_counter() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="10 × 10 grid, one repetition")
    args = parser.parse_args()
    n = 10 if args.quick else 40
    reps = 1 if args.quick else 3
    case = thesis_case()
    wobs = np.linspace(5, 30, n) * 9806.65
    omegas = np.linspace(40, 200, n) * RPM
    classify_point(case, 150e3, 15.0)  # compile / load the kernel cache once
    cores = os.cpu_count() or 1
    parallel = [timed(case, wobs, omegas, cores) for _ in range(reps)]
    serial = [timed(case, wobs, omegas, 1) for _ in range(max(1, reps - 2))]
    result = {
        "benchmark": "stability_map", "grid": [n, n], "simulated_s_per_point": case.duration_s, "dt_s": case.dt_s,
        "machine": {"nproc": cores, "python": platform.python_version()},
        "parallel_workers": cores, "parallel_runs_s": parallel, "parallel_median_s": statistics.median(parallel),
        "serial_runs_s": serial, "serial_median_s": statistics.median(serial),
        "speed_up": statistics.median(serial) / statistics.median(parallel), "target_s": 60.0,
    }
    out = results_path("stability_map.json")
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=2))
    print(f"{'measurement':38s} {'median [s]':>10s} {'runs [s]':>30s}")
    print(f"{f'{n}x{n} map, {cores} worker processes':38s} {result['parallel_median_s']:10.2f} "
          f"{', '.join(f'{x:.2f}' for x in parallel):>30s}")
    print(f"{f'{n}x{n} map, 1 worker (peer)':38s} {result['serial_median_s']:10.2f} "
          f"{', '.join(f'{x:.2f}' for x in serial):>30s}")
    print(f"parallel speed-up {result['speed_up']:.2f}x; target under {result['target_s']:.0f} s -> "
          f"{'met' if result['parallel_median_s'] < 60 else 'NOT met'}; wrote {out}")


if __name__ == "__main__":
    main()
