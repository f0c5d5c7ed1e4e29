"""Kick-detection study speed: one simulated day of drilling (1 Hz, connections, noise) through
the detector, against the same detector with its compiled loops run as plain Python (numba's
`py_func`, the identical source) measured in the same run, interleaved.

Timed per run: (a) `simulate_drilling(24 h)`, (b) `detect_kicks` compiled, (c) `detect_kicks`
with `_vote` and `_gated_mean` swapped for their plain-Python originals. Reported: medians of
the runs, × real time (simulated seconds per wall second of (a) + (b)), and the ratio (c)/(b).
The numba compile (first call) is done before timing and reported separately. Writes
out/bench/kick.json (kick_quick.json with --quick) and prints a table.

    .venv/bin/python benchmarks/bench_kick.py [--quick] [--runs 5]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import machine_info, print_table, spread, timed, write_results  # noqa: E402
from _results import results_path  # noqa: E402

from drilltwin.estimate import kick  # noqa: E402
from drilltwin.sim.kick_scenarios import DrillingPlan, simulate_drilling  # noqa: E402


def detect_plain(rec, cfg):
    """detect_kicks with the compiled loops replaced by their plain-Python source."""
    compiled = kick._vote, kick._gated_mean
    kick._vote, kick._gated_mean = kick._vote.py_func, kick._gated_mean.py_func
    try:
        return kick.detect_kicks(rec.time_s, rec.channels, cfg)
    finally:
        kick._vote, kick._gated_mean = compiled


def bench(cfg: argparse.Namespace) -> dict[str, Any]:
    settings = kick.settings_for(DrillingPlan())
    t0 = time.perf_counter()
    warm = simulate_drilling(1.0, 0)
    kick.detect_kicks(warm.time_s, warm.channels, settings)
    compile_s = time.perf_counter() - t0
    sims, dets, plains, alarms = [], [], [], []
    for i in range(cfg.runs):                       # interleaved: compiled and plain see the same load
        rec, w_sim, _ = timed(lambda: simulate_drilling(cfg.hours, 100 + i))
        det, w_det, _ = timed(lambda: kick.detect_kicks(rec.time_s, rec.channels, settings))
        plain, w_plain, _ = timed(lambda: detect_plain(rec, settings))
        assert (plain.alarm_s == det.alarm_s).all()
        sims.append(w_sim)
        dets.append(w_det)
        plains.append(w_plain)
        alarms.append(int(det.alarm_s.size))
        print(f"  run {i + 1}/{cfg.runs}: simulate {w_sim:.3f} s, detect {w_det:.3f} s, plain {w_plain:.2f} s", flush=True)
    total = [s + d for s, d in zip(sims, dets)]
    simulated = cfg.hours * 3600.0
    return {
        "hours_per_run": cfg.hours, "compile_and_first_call_s": compile_s,
        "simulate_s": spread(sims), "detect_compiled_s": spread(dets), "detect_plain_python_s": spread(plains),
        "x_real_time": spread([simulated / t for t in total]),
        "ratio_plain_over_compiled": spread([p / d for p, d in zip(plains, dets)]),
        "false_alarms_per_run": alarms,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="2 runs of 6 h (smoke test)")
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--hours", type=float, default=24.0)
    cfg = parser.parse_args()
    if cfg.quick:
        cfg.runs, cfg.hours = 2, 6.0
    out = bench(cfg)
    path = results_path("kick_quick.json" if cfg.quick else "kick.json")
    write_results(path, machine_info(("numpy", "scipy", "numba")), vars(cfg), {"kick_day": out})
    def row(label: str, key: str, f: str) -> list[str]:
        d = out[key]
        return [label, format(d["median"], f), f"{format(d['min'], f)}–{format(d['max'], f)}"]

    print_table(f"Kick study speed: {cfg.hours:g} h of drilling per run, medians of {cfg.runs}",
                ["what", "median", "range"],
                [row("simulate (s)", "simulate_s", ".3f"), row("detect, compiled (s)", "detect_compiled_s", ".3f"),
                 row("detect, plain Python (s)", "detect_plain_python_s", ".2f"),
                 row("× real time (simulate + detect)", "x_real_time", ",.0f"),
                 row("plain / compiled", "ratio_plain_over_compiled", ".1f"),
                 ["compile + first call (s)", f"{out['compile_and_first_call_s']:.2f}", ""]])
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
