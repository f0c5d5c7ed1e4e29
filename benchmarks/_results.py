"""Where a benchmark writes its JSON: the committed benchmarks/results/ only when asked
(BENCH_SAVE=1, as `make bench-save` does), else the scratch folder out/bench/ (`make bench`),
so that a trial run never overwrites the committed figures."""

from __future__ import annotations

import os
from pathlib import Path

SAVED_DIR = Path(__file__).resolve().parent / "results"
SCRATCH_DIR = Path(__file__).resolve().parent.parent / "out" / "bench"


def saving() -> bool:
    """True when BENCH_SAVE is 1; unset, empty or 0: False; any other value is refused."""
    value = os.environ.get("BENCH_SAVE") or "0"
    if value not in ("0", "1"):
        raise SystemExit(f"BENCH_SAVE={value!r}: must be 1 (write benchmarks/results/) or 0 (out/bench/)")
    return value == "1"


def results_path(name: str) -> Path:
    """The JSON file `name` (e.g. 'rgd.json') in benchmarks/results/ when saving, else in out/bench/."""
    return (SAVED_DIR if saving() else SCRATCH_DIR) / name
