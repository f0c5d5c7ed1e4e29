"""Shared helpers of the benchmark scripts: machine description, repeated timing with spread,
JSON output that merges benchmarks run separately, and a results table (rich if installed).

Nothing here knows about drilling; a benchmark script defines functions that return plain
dicts and registers them in its own BENCHMARKS mapping.
"""

from __future__ import annotations

import importlib.metadata
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any, Callable, Iterable, Sequence

REPO_ROOT = Path(__file__).resolve().parent.parent


def _version(package: str) -> str | None:
    try:
        return importlib.metadata.version(package)
    except importlib.metadata.PackageNotFoundError:
        return None


def _cpu_model() -> str | None:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or None


def _git(*args: str) -> str | None:
    """Read-only git query (rev-parse / status); None if git is unavailable."""
    try:
        out = subprocess.run(["git", *args], cwd=REPO_ROOT, capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() if out.returncode == 0 else None


def machine_info(packages: Iterable[str] = ()) -> dict[str, Any]:
    """Where and with what the benchmark ran: CPU count and model, Python, package versions,
    load average at the start (the machine may be shared), and the source revision."""
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:
        usable = os.cpu_count()
    status = _git("status", "--porcelain")
    return {
        "nproc": os.cpu_count(),
        "usable_cpus": usable,
        "cpu_model": _cpu_model(),
        "platform": platform.platform(),
        "python": sys.version.split()[0],
        "python_implementation": platform.python_implementation(),
        "packages": {name: _version(name) for name in packages},
        "load_average_at_start": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
        "git_commit": _git("rev-parse", "HEAD"),
        "git_dirty_files": None if status is None else len([l for l in status.splitlines() if l.strip()]),
        "started_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }


def spread(values: Sequence[float]) -> dict[str, Any]:
    """All values with their median, min, max and relative spread (max − min)/median."""
    vals = [float(v) for v in values]
    med = statistics.median(vals)
    return {
        "runs": vals,
        "median": med,
        "min": min(vals),
        "max": max(vals),
        "rel_spread": (max(vals) - min(vals)) / med if med else math.nan,
    }


def timed(fn: Callable[[], Any]) -> tuple[Any, float, float]:
    """(result, wall seconds, CPU seconds of this process) of one call."""
    c0, w0 = time.process_time(), time.perf_counter()
    out = fn()
    w1, c1 = time.perf_counter(), time.process_time()
    return out, w1 - w0, c1 - c0


def throughput(simulated_s: float, walls: Sequence[float], cpus: Sequence[float] | None = None) -> dict[str, Any]:
    """Simulated seconds per wall second (× real time) of repeated runs, with the raw times."""
    out = {
        "simulated_s": simulated_s,
        "wall_s": spread(walls),
        "x_real_time": spread([simulated_s / w for w in walls]),
    }
    if cpus is not None:
        out["cpu_s"] = spread(cpus)
        out["x_real_time_cpu"] = spread([simulated_s / c for c in cpus if c > 0] or [math.nan])
    return out


def load_results(path: Path) -> dict[str, Any]:
    if path.exists():
        try:
            return json.loads(path.read_text())
        except json.JSONDecodeError:
            return {}
    return {}


def _clean(obj: Any) -> Any:
    """JSON-safe copy: numpy scalars/arrays to Python, non-finite floats to strings."""
    if isinstance(obj, dict):
        return {str(k): _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if hasattr(obj, "tolist"):
        return _clean(obj.tolist())
    if isinstance(obj, float) and not math.isfinite(obj):
        return str(obj)
    return obj


def write_results(path: Path, machine: dict[str, Any], config: dict[str, Any],
                  results: dict[str, Any]) -> None:
    """Write results[name] for each benchmark run now, keeping other benchmarks already in
    the file (so benchmarks can be run one at a time with --only)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    old = load_results(path)
    benchmarks = old.get("benchmarks", {}) if isinstance(old.get("benchmarks"), dict) else {}
    runs = old.get("runs", {}) if isinstance(old.get("runs"), dict) else {}
    for name in results:
        benchmarks[name] = results[name]
        runs[name] = {"machine": machine, "config": config}
    payload = {"machine": machine, "config": config, "runs": runs, "benchmarks": benchmarks}
    path.write_text(json.dumps(_clean(payload), indent=2) + "\n")


def print_table(title: str, columns: Sequence[str], rows: Sequence[Sequence[Any]]) -> None:
    """Print a table with rich when available, else as aligned plain text."""
    cells = [[("" if c is None else str(c)) for c in row] for row in rows]
    try:
        from rich.console import Console
        from rich.table import Table
    except ImportError:
        widths = [max(len(h), *(len(r[i]) for r in cells)) if cells else len(h) for i, h in enumerate(columns)]
        print(f"\n{title}")
        print("  ".join(h.ljust(w) for h, w in zip(columns, widths)))
        print("  ".join("-" * w for w in widths))
        for r in cells:
            print("  ".join(c.ljust(w) for c, w in zip(r, widths)))
        return
    table = Table(title=title, show_lines=False)
    for h in columns:
        table.add_column(h, overflow="fold")
    for r in cells:
        table.add_row(*r)
    Console(width=max(100, min(200, sum(len(h) for h in columns) * 3))).print(table)


def fmt_x(value: float) -> str:
    """A throughput factor as '12,345×'."""
    return "n/a" if not math.isfinite(value) else f"{value:,.0f}×"


def fmt_range(d: dict[str, Any], fmt: Callable[[float], str] = lambda v: f"{v:,.0f}") -> str:
    return f"{fmt(d['min'])}–{fmt(d['max'])}"


def fmt_pct(value: float) -> str:
    return "n/a" if value is None or not math.isfinite(value) else f"{100 * value:.3g} %"
