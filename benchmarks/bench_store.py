"""Benchmark of the time-series store: batched ingest rate in samples/s on SQLite and PostgreSQL,
against a naive peer measured in the same run.

    .venv/bin/python benchmarks/bench_store.py            # full run -> out/bench/store.json
    .venv/bin/python benchmarks/bench_store.py --quick    # smoke run -> out/bench/store_quick.json

Backends, both durable at commit:
  sqlite      a file on disk (same ext4 volume as the repository), WAL, synchronous=FULL
  postgresql  a private server that this script starts (initdb in a temporary directory,
              127.0.0.1, fsync=on, synchronous_commit=on, otherwise default settings)

Benchmarks (medians of >= 5 runs, batched and naive runs interleaved so both see the same load):
  ingest      drilltwin: Store.append + Store.flush of frames of 20 canonical channels, 500
              frames (10,000 samples) per flush, every run into a fresh well. Timed from the
              first append to the last flush's return: validation, buffering and the commits.
              peer: the naive way, one INSERT and one commit per sample, with the raw driver
              (sqlite3 / psycopg) into the same samples table, with the same durability settings.
              Also the read rate of Store.samples over the run just written.
  batch_sweep the store's ingest rate against the batch size (1 .. 1000 frames per flush).
  pg_write_paths
              the PostgreSQL write paths the backend chose between, on scratch tables with the
              store's samples layout, 10,000 rows per transaction, interleaved: COPY straight into
              the table (the store's common path), COPY into a staging table + INSERT ... ON
              CONFLICT DO UPDATE (its path when a batch rewrites stored indices), and that upsert
              with a foreign key series_id -> series(id) (left out of the schema).
Target: >= 100,000 samples/s batched on each backend.
"""

from __future__ import annotations

import argparse
import sqlite3
import sys
import tempfile
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import psycopg

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import machine_info, print_table, spread, timed, write_results  # noqa: E402
from _results import results_path  # noqa: E402

from drilltwin.io._pg_server import PrivatePostgres, find_bindir  # noqa: E402
from drilltwin.io.channels import CHANNELS, Frame  # noqa: E402
from drilltwin.io.store import UPSERT_SAMPLES, Store, open_store  # noqa: E402
from drilltwin.io.store_postgres import _copy  # noqa: E402

TARGET_SAMPLES_PER_S = 100_000
T0 = 1.7e9                          # s, UNIX time of frame 0
CHANNEL_SET = list(CHANNELS)[:20]   # a WITS0-like feed of 20 channels


@dataclass(frozen=True)
class Config:
    quick: bool = False
    repeats: int = 5
    frames: int = 10_000             # per batched run: 200,000 samples
    batch_frames: int = 500          # per flush: 10,000 samples
    naive_samples: int = 1_000       # per naive run
    sweep_batches: tuple[int, ...] = (1, 10, 100, 1000)
    sweep_flushes: int = 40          # flushes per sweep run (capped at `frames` frames)


QUICK = Config(quick=True, frames=2_000, batch_frames=250, naive_samples=200, sweep_batches=(1, 100),
               sweep_flushes=10)


def make_frames(n: int, first: int = 0) -> list[Frame]:
    """n frames at 1 Hz, every channel inside its valid range, values varying frame to frame."""
    out = []
    for i in range(first, first + n):
        values = {}
        for k, name in enumerate(CHANNEL_SET):
            c = CHANNELS[name]
            values[name] = c.low + (c.high - c.low) * (0.25 + 0.5 * ((7 * i + 13 * k) % 1000) / 1000)
        out.append(Frame(T0 + i, values))
    return out


class Backend:
    """One store under test plus a raw driver connection for the naive peer."""

    def __init__(self, name: str, url: str, raw: Callable[[], Any], placeholder: str):
        self.name, self.url, self.raw, self.placeholder = name, url, raw, placeholder
        self.store: Store = open_store(url)
        self.wells = 0

    def fresh_well(self) -> str:
        self.wells += 1
        well = f"bench-{self.wells}"
        self.store.add_well(well)
        return well

    def series_ids(self, well: str) -> list[int]:
        """Create the well's series (one frame flushed at T0 - 1, outside any timing) and return
        their ids in CHANNEL_SET order."""
        self.store.append(well, [Frame(T0 - 1, make_frames(1)[0].values)])
        self.store.flush()
        p = self.placeholder
        conn = self.raw()
        rows = conn.execute(f"SELECT channel, id FROM series WHERE kind = 'time' AND well_id = "
                            f"(SELECT id FROM wells WHERE name = {p})", (well,)).fetchall()
        conn.close()
        ids = dict(rows)
        return [ids[name] for name in CHANNEL_SET]


def batched_run(b: Backend, frames: list[Frame], batch: int) -> dict[str, Any]:
    well = b.fresh_well()

    def ingest() -> int:
        n = 0
        for j in range(0, len(frames), batch):
            b.store.append(well, frames[j:j + batch])
            n += b.store.flush()
        return n

    n, wall, cpu = timed(ingest)
    tracks, read_wall, _ = timed(lambda: b.store.samples(well, CHANNEL_SET))
    assert n == len(frames) * len(CHANNEL_SET) == sum(t.values.size for t in tracks.values())
    return {"samples": n, "wall_s": wall, "cpu_s": cpu, "read_wall_s": read_wall}


def naive_run(b: Backend, frames: list[Frame], n_samples: int) -> dict[str, Any]:
    """One INSERT and one commit (autocommit) per sample, with the raw driver."""
    well = b.fresh_well()
    ids = b.series_ids(well)
    rows = [(sid, f.time_s, f.values[name])
            for f in frames for sid, name in zip(ids, CHANNEL_SET, strict=True)][:n_samples]
    p = b.placeholder
    sql = f"INSERT INTO samples (series_id, idx, value) VALUES ({p}, {p}, {p})"
    conn = b.raw()

    def ingest() -> int:
        for row in rows:
            conn.execute(sql, row)
        return len(rows)

    n, wall, cpu = timed(ingest)
    conn.close()
    return {"samples": n, "wall_s": wall, "cpu_s": cpu}


def rates(runs: list[dict[str, Any]], key: str = "wall_s") -> dict[str, Any]:
    return spread([r["samples"] / r[key] for r in runs])


def bench_ingest(b: Backend, cfg: Config) -> dict[str, Any]:
    frames = make_frames(cfg.frames)
    batched, naive = [], []
    batched_run(b, frames[:cfg.batch_frames], cfg.batch_frames)          # warm-up, not recorded
    for _ in range(cfg.repeats):
        batched.append(batched_run(b, frames, cfg.batch_frames))
        naive.append(naive_run(b, frames, cfg.naive_samples))
    batched_rate, naive_rate = rates(batched), rates(naive)
    pair_ratios = [(x["samples"] / x["wall_s"]) / (y["samples"] / y["wall_s"])
                   for x, y in zip(batched, naive, strict=True)]
    return {
        "batched": {"samples_per_run": batched[0]["samples"], "samples_per_flush": cfg.batch_frames * len(CHANNEL_SET),
                    "wall_s": spread([r["wall_s"] for r in batched]), "cpu_s": spread([r["cpu_s"] for r in batched]),
                    "samples_per_s": batched_rate,
                    "read_samples_per_s": spread([r["samples"] / r["read_wall_s"] for r in batched])},
        "naive_peer": {"samples_per_run": naive[0]["samples"], "what": "one INSERT + one commit per sample, raw driver",
                       "wall_s": spread([r["wall_s"] for r in naive]), "samples_per_s": naive_rate},
        "ratio_batched_over_naive": {"of_medians": batched_rate["median"] / naive_rate["median"],
                                     "per_pair": spread(pair_ratios)},
        "target_samples_per_s": TARGET_SAMPLES_PER_S,
        "meets_target": batched_rate["median"] >= TARGET_SAMPLES_PER_S,
    }


def bench_sweep(b: Backend, cfg: Config) -> dict[str, Any]:
    out = {}
    for batch in cfg.sweep_batches:
        frames = make_frames(min(cfg.frames, batch * cfg.sweep_flushes))
        runs = [batched_run(b, frames, batch) for _ in range(cfg.repeats)]
        out[str(batch)] = {"frames_per_flush": batch, "samples_per_flush": batch * len(CHANNEL_SET),
                           "samples_per_run": runs[0]["samples"], "samples_per_s": rates(runs)}
    return out


def bench_pg_write_paths(url: str, cfg: Config) -> dict[str, Any]:
    layout = "idx DOUBLE PRECISION NOT NULL, value DOUBLE PRECISION NOT NULL, PRIMARY KEY (series_id, idx)"
    paths = {"copy_direct": ("", False), "copy_then_upsert": ("", True),
             "copy_then_upsert_with_fk": (" REFERENCES wp_series (id)", True)}
    batch = cfg.batch_frames * len(CHANNEL_SET)
    flushes = max(1, cfg.frames // cfg.batch_frames // 2)
    runs: dict[str, list[float]] = {name: [] for name in paths}
    with psycopg.connect(url, autocommit=True) as conn:
        conn.execute("SET synchronous_commit = on")
        conn.execute("CREATE TABLE wp_series (id BIGINT PRIMARY KEY)")
        conn.execute(f"INSERT INTO wp_series SELECT generate_series(1, {len(CHANNEL_SET)})")
        conn.execute("CREATE TEMP TABLE wp_stage (series_id BIGINT, idx DOUBLE PRECISION, value DOUBLE PRECISION) "
                     "ON COMMIT DELETE ROWS")
        for name, (fk, _) in paths.items():
            conn.execute(f"CREATE TABLE wp_{name} (series_id BIGINT NOT NULL{fk}, {layout})")
        first = 0
        for _ in range(cfg.repeats):
            for name, (_, upsert) in paths.items():
                chunks = [[(1 + k % len(CHANNEL_SET), T0 + (first + k // len(CHANNEL_SET)), float(k))
                           for k in range(f * batch, (f + 1) * batch)] for f in range(flushes)]

                def write(chunks=chunks, name=name, upsert=upsert) -> None:
                    for rows in chunks:
                        with conn.transaction(), conn.cursor() as cur:
                            _copy(cur, "wp_stage" if upsert else f"wp_{name}", rows)
                            if upsert:
                                cur.execute(f"INSERT INTO wp_{name} (series_id, idx, value) SELECT series_id, idx, "
                                            f"value FROM wp_stage {UPSERT_SAMPLES}")

                _, wall, _ = timed(write)
                runs[name].append(batch * flushes / wall)
            first += flushes * batch // len(CHANNEL_SET)
    out: dict[str, Any] = {name: {"samples_per_s": spread(r)} for name, r in runs.items()}
    out["samples_per_transaction"] = batch
    out["samples_per_run"] = batch * flushes
    return out


def sqlite_backend(folder: Path) -> Backend:
    path = folder / "bench.db"

    def raw() -> sqlite3.Connection:
        conn = sqlite3.connect(path, isolation_level=None)       # autocommit: one transaction per INSERT
        conn.execute("PRAGMA synchronous = FULL")                 # as the store (WAL is set in the file)
        return conn

    return Backend("sqlite", f"sqlite:///{path}", raw, "?")


def postgres_backend(server: PrivatePostgres) -> Backend:
    url = server.create_database("bench")

    def raw() -> psycopg.Connection:
        conn = psycopg.connect(url, autocommit=True)              # one transaction per INSERT
        conn.execute("SET synchronous_commit = on")
        return conn

    return Backend("postgresql", url, raw, "%s")


def report(results: dict[str, Any]) -> None:
    rows = []
    for name, r in results["ingest"].items():
        bt, nv = r["batched"], r["naive_peer"]
        rows.append([name, "store batched", f"{bt['samples_per_flush']:,}", f"{bt['samples_per_s']['median']:,.0f}",
                     f"{bt['samples_per_s']['min']:,.0f}–{bt['samples_per_s']['max']:,.0f}",
                     f"{r['ratio_batched_over_naive']['of_medians']:,.0f}×",
                     "met" if r["meets_target"] else "NOT met"])
        rows.append([name, "naive peer", "1", f"{nv['samples_per_s']['median']:,.0f}",
                     f"{nv['samples_per_s']['min']:,.0f}–{nv['samples_per_s']['max']:,.0f}", "1×", ""])
        rows.append([name, "store read (samples)", "", f"{bt['read_samples_per_s']['median']:,.0f}",
                     f"{bt['read_samples_per_s']['min']:,.0f}–{bt['read_samples_per_s']['max']:,.0f}", "", ""])
    print_table("Store ingest (samples/s, medians of runs)", ["backend", "what", "samples/commit", "median",
                                                               "range", "vs naive", "target ≥ 100k"], rows)
    sweep_rows = [[name, v["samples_per_flush"], f"{v['samples_per_s']['median']:,.0f}",
                   f"{v['samples_per_s']['min']:,.0f}–{v['samples_per_s']['max']:,.0f}"]
                  for name, sweep in results["batch_sweep"].items() for v in sweep.values()]
    print_table("Store ingest against batch size", ["backend", "samples/flush", "median samples/s", "range"],
                sweep_rows)
    paths = results["pg_write_paths"]
    print_table(f"PostgreSQL write paths ({paths['samples_per_transaction']:,} samples per transaction)",
                ["path", "median samples/s", "range"],
                [[name, f"{v['samples_per_s']['median']:,.0f}", f"{v['samples_per_s']['min']:,.0f}–"
                  f"{v['samples_per_s']['max']:,.0f}"] for name, v in paths.items() if isinstance(v, dict)])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smaller runs; writes store_quick.json")
    parser.add_argument("--output", type=Path, help="JSON path (default out/bench/store[_quick].json)")
    args = parser.parse_args()
    cfg = QUICK if args.quick else Config()
    out = args.output or results_path("store_quick.json" if cfg.quick else "store.json")
    bindir = find_bindir()
    if bindir is None:
        sys.exit("PostgreSQL server binaries not found (install Debian's 'postgresql'); see tests/io/conftest.py")
    machine = machine_info(["numpy", "psycopg", "psycopg-binary", "drilltwin"])
    machine["sqlite_version"] = sqlite3.sqlite_version
    results: dict[str, Any] = {"ingest": {}, "batch_sweep": {}, "pg_write_paths": {}}
    with tempfile.TemporaryDirectory(prefix="drilltwin-bench-store-") as folder, PrivatePostgres(bindir) as server:
        for backend in (sqlite_backend(Path(folder)), postgres_backend(server)):
            results["ingest"][backend.name] = bench_ingest(backend, cfg)
            results["batch_sweep"][backend.name] = bench_sweep(backend, cfg)
            backend.store.close()
        results["pg_write_paths"] = bench_pg_write_paths(server.create_database("write_paths"), cfg)
        with psycopg.connect(server.url()) as conn:
            machine["postgresql_server"] = conn.execute("SHOW server_version").fetchone()[0]
    report(results)
    write_results(out, machine, asdict(cfg), results)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
