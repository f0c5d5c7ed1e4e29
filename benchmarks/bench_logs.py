"""Read times of the well-log file readers (drilltwin.io.logs / drilltwin.io.witsml), each
against a peer that parses the same file without mapping, unit conversion or row accounting:

- `usrop_csv`: the 2 MB Volve USROP CSV (13,746 rows) with read_csv(..., "volve-usrop"),
  peer pandas.read_csv. Target: well under 1 s.
- `witsml_pits`, `witsml_gentime`: the Volve Pits (1.7 MB, 46 curves) and GenTime (1.6 MB,
  79 curves) WITSML logs with read_witsml, peer xml.etree.ElementTree.parse of the whole file
  plus splitting every <data> row.
- `las`: a LAS 2.0 file of 50,000 rows x 8 curves written here with lasio, read_las against
  lasio.read (which read_las calls: the ratio is its overhead).
- `usrop_cold`: a fresh interpreter that imports the reader and reads the USROP file once
  (imports and the pint registry included), peer a fresh interpreter running pandas.read_csv.

Warm timings are in one process after one untimed call; drilltwin and the peer run
interleaved, and every figure is a median with its runs. Writes out/bench/logs.json.

    .venv/bin/python benchmarks/bench_logs.py [--quick] [--only NAME ...]
"""

from __future__ import annotations

import argparse
import resource
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from collections.abc import Callable
from pathlib import Path
from typing import Any

import lasio
import numpy as np
import pandas as pd
from _common import REPO_ROOT, machine_info, print_table, spread, timed, write_results
from _results import results_path

from drilltwin.io.logs import read_csv, read_las
from drilltwin.io.witsml import NAMESPACE, read_witsml

DATA = REPO_ROOT / ".." / "shared" / "data"
USROP = DATA / "volve-usrop" / "USROP_A_0_N-NA_F-9_Ad.csv"
WITSML = {"witsml_pits": DATA / "volve-witsml" / "F-9" / "log1" / "00001.xml",
          "witsml_gentime": DATA / "volve-witsml" / "F-9" / "log9" / "00005.xml"}


def etree_peer(path: Path) -> list[list[str]]:
    root = ET.parse(path).getroot()
    return [d.text.split(",") for d in root.iter(f"{{{NAMESPACE}}}data")]


def timed_child(fn: Callable[[], Any]) -> tuple[Any, float, float]:
    """(result, wall seconds, CPU seconds of the child processes) of one call."""
    before, w0 = resource.getrusage(resource.RUSAGE_CHILDREN), time.perf_counter()
    out = fn()
    w1, after = time.perf_counter(), resource.getrusage(resource.RUSAGE_CHILDREN)
    return out, w1 - w0, (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)


def pair(ours: Callable[[], Any], peer: Callable[[], Any], runs: int, timer=timed) -> dict[str, Any]:
    """Interleaved wall and CPU times of ours and the peer after one untimed call of each."""
    ours(), peer()
    times: dict[str, dict[str, list[float]]] = {k: {"wall": [], "cpu": []} for k in ("drilltwin", "peer")}
    for _ in range(runs):
        for key, fn in (("drilltwin", ours), ("peer", peer)):
            _, wall, cpu = timer(fn)
            times[key]["wall"].append(wall)
            times[key]["cpu"].append(cpu)
    out = {k: {"wall_s": spread(v["wall"]), "cpu_s": spread(v["cpu"])} for k, v in times.items()}
    out["ratio_wall"] = out["drilltwin"]["wall_s"]["median"] / out["peer"]["wall_s"]["median"]
    out["ratio_cpu"] = out["drilltwin"]["cpu_s"]["median"] / out["peer"]["cpu_s"]["median"]
    return out


def bench_usrop_csv(runs: int) -> dict[str, Any]:
    log = read_csv(USROP, "volve-usrop")
    result = pair(lambda: read_csv(USROP, "volve-usrop"), lambda: pd.read_csv(USROP), runs)
    return {**result, "file": USROP.name, "bytes": USROP.stat().st_size, "rows": log.report.rows,
            "target_wall_s": 1.0}


def bench_witsml(name: str) -> Callable[[int], dict[str, Any]]:
    def run(runs: int) -> dict[str, Any]:
        path = WITSML[name]
        log = read_witsml(path)
        result = pair(lambda: read_witsml(path), lambda: etree_peer(path), runs)
        return {**result, "file": str(path.relative_to(DATA)), "bytes": path.stat().st_size,
                "rows": log.report.rows, "channels": len(log.channels)}
    return run


def bench_las(runs: int) -> dict[str, Any]:
    rng = np.random.default_rng(1)
    n = 50_000
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.las"
        las = lasio.LASFile()
        las.append_curve("DEPT", 500.0 + 0.1 * np.arange(n), unit="M")
        for mnemonic, unit in (("ROP", "M/HR"), ("WOB", "KLBF"), ("RPM", "RPM"), ("SPP", "KPA"),
                               ("HKLD", "KLBF"), ("GR", "GAPI"), ("CALI", "IN")):
            las.append_curve(mnemonic, rng.uniform(1.0, 100.0, n), unit=unit)
        las.write(str(path), version=2.0)
        result = pair(lambda: read_las(path), lambda: lasio.read(str(path)), runs)
        return {**result, "rows": n, "curves": 8, "bytes": path.stat().st_size}


def bench_usrop_cold(runs: int) -> dict[str, Any]:
    ours = f"from drilltwin.io.logs import read_csv; read_csv({str(USROP)!r}, 'volve-usrop')"
    peer = f"import pandas; pandas.read_csv({str(USROP)!r})"

    def fresh(code: str) -> Callable[[], None]:
        return lambda: subprocess.run([sys.executable, "-c", code], check=True, cwd=REPO_ROOT)
    return {**pair(fresh(ours), fresh(peer), runs, timer=timed_child),
            "note": "fresh interpreter per run, imports included; cpu_s is the child process's"}


BENCHMARKS: dict[str, Callable[[int], dict[str, Any]]] = {
    "usrop_csv": bench_usrop_csv, "witsml_pits": bench_witsml("witsml_pits"),
    "witsml_gentime": bench_witsml("witsml_gentime"), "las": bench_las, "usrop_cold": bench_usrop_cold,
}
NEEDS = {"usrop_csv": USROP, "usrop_cold": USROP, **WITSML}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="3 runs each, results to logs_quick.json")
    parser.add_argument("--only", nargs="+", choices=list(BENCHMARKS), help="run these only")
    parser.add_argument("--output", type=Path, help="JSON file (default out/bench/logs[_quick].json)")
    args = parser.parse_args()
    runs = 3 if args.quick else 9
    results, rows = {}, []
    for name in args.only or BENCHMARKS:
        if name in NEEDS and not NEEDS[name].is_file():
            print(f"skip {name}: {NEEDS[name]} not found (shared data expected at <repo>/../shared/data)")
            continue
        r = results[name] = BENCHMARKS[name](3 if name == "usrop_cold" and not args.quick else runs)
        ours, peer = r["drilltwin"], r["peer"]
        rows.append([name, f"{ours['wall_s']['median'] * 1e3:,.1f}", f"{ours['cpu_s']['median'] * 1e3:,.1f}",
                     f"{peer['wall_s']['median'] * 1e3:,.1f}", f"{peer['cpu_s']['median'] * 1e3:,.1f}",
                     f"{r['ratio_wall']:.2f}", f"{r['ratio_cpu']:.2f}", len(ours["wall_s"]["runs"])])
    out = args.output or results_path("logs_quick.json" if args.quick else "logs.json")
    write_results(out, machine_info(["numpy", "pandas", "pint", "lasio"]), {"runs": runs}, results)
    print_table("well-log readers: median over runs (drilltwin vs peer)",
                ["benchmark", "drilltwin wall ms", "cpu ms", "peer wall ms", "cpu ms", "ratio wall", "ratio cpu",
                 "runs"], rows)
    if "usrop_csv" in results:
        med = results["usrop_csv"]["drilltwin"]["wall_s"]["median"]
        print(f"USROP CSV warm read: median {med:.3f} s, target under 1 s -> {'met' if med < 1.0 else 'NOT met'}")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
