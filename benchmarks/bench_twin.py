"""The real-time twin: latency from a WITS0 frame arriving to the resulting set point written
over OPC UA, against the bare transport loop in the same run, and how many 1-Hz rig streams
one machine serves before the p99 of that latency passes 1 s.

Two processes on this machine. The rig farm (this script, `--farm`, started as a subprocess):
N virtual rigs, each a drilltwin.twin.rig_side.RigSide (VirtualRig + OPC UA RigServer with
Basic256Sha256 SignAndEncrypt and a password user + a WITS0 TCP server on 127.0.0.1). The
twins (this process, one event loop): per rig a drilltwin.twin.runtime.Twin with its own SQLite
store (WAL, synchronous=FULL), a Wits0Client, a RigClient, the EKF, the safety envelope and
the static optimiser as the auto-driller (all twins share one optimiser worker process);
control at every frame.

Latency of one write = time.perf_counter() after RigClient.write_set_point returns (both the
WOB and the RPM requests) − time.perf_counter() when Wits0Client.frames() yielded the frame
(right after the socket read that completed it and the decode of that chunk).

- latency: one rig at 10× real time (a frame every 0.1 s of wall time, 1 s of rig time), runs
  of `frames` frames, interleaved: twin, peer, twin, peer, ... The peer is the bare loop over
  the same sockets and servers: frame → write_set_point, with no store, no derived tracks, no
  estimator, no envelope and no audit log: the floor set by WITS0 + OPC UA. Target: twin p99
  < 100 ms.
- scaling: N rigs at 1× (1 Hz each), N twins for `seconds`; p50/p99 over all writes of all
  twins, for N = 1, 2, 4, ... until p99 passes 1 s (or the largest N asked for).

Writes out/bench/twin.json (twin_quick.json with --quick) and prints tables.

    .venv/bin/python benchmarks/bench_twin.py [--quick] [--runs 5] [--max-streams 32] [--only latency|scaling]
"""

from __future__ import annotations

import argparse
import asyncio
import concurrent.futures
import contextlib
import json
import multiprocessing
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
from _common import machine_info, print_table, spread, write_results
from _results import results_path

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "thesis_layers.yaml"
USER, PASSWORD = "twin", "bench-password-not-secret"
TARGET_P99_S = 0.100
SCALING_LIMIT_P99_S = 1.0
RUN_TIMEOUT_S = 120.0
"""Longest wait for one latency run [wall s]."""
CONTROL_PERIOD_S = 0.5
"""Rig seconds between proposals: below the 1-s frame interval, so every frame is controlled."""


@dataclass(frozen=True)
class Config:
    quick: bool = False
    runs: int = 5                    # latency: repeats of each of twin and peer
    frames: int = 150                # latency: frames per run (10 Hz)
    latency_speedup: float = 10.0
    streams: tuple[int, ...] = (1, 2, 4, 8, 16, 32)
    seconds: float = 40.0            # scaling: per N


QUICK = Config(quick=True, runs=2, frames=50, streams=(1, 2, 4), seconds=15.0)


# --- the rig farm (subprocess) -------------------------------------------------------------------

async def farm(n: int, speedup: float, certs_dir: Path) -> None:
    """Start n rig sides, print their ports as one JSON line, run until stdin closes."""
    from drilltwin.config import load_scenario
    from drilltwin.io.opcua_rig import make_certificates
    from drilltwin.twin import RigSettings
    from drilltwin.twin.rig_side import RigSide, RigSideSettings

    scenario = load_scenario(EXAMPLE)
    certs = make_certificates(certs_dir)
    epoch = float(int(time.time()))
    sides = [RigSide(scenario, certs, {USER: PASSWORD}, RigSideSettings(speedup=speedup, heartbeat_timeout_s=5.0),
                     RigSettings(epoch_s=epoch, seed=i)) for i in range(n)]
    for side in sides:
        await side.start()
    print(json.dumps({"rigs": [{"wits_port": s.wits_port, "endpoint": s.endpoint} for s in sides],
                      "epoch": epoch}), flush=True)
    await asyncio.get_running_loop().run_in_executor(None, sys.stdin.read)
    for side in sides:
        await side.stop()


@contextlib.contextmanager
def rig_farm(n: int, speedup: float, work: Path):
    certs = work / f"pki-{n}-{speedup:g}"
    proc = subprocess.Popen([sys.executable, __file__, "--farm", str(n), "--farm-speedup", str(speedup),
                             "--farm-certs", str(certs)], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        line = proc.stdout.readline()
        if not line:
            raise RuntimeError("the rig farm did not start")
        info = json.loads(line)
        from drilltwin.io.opcua_rig import RigCertificates

        info["certs"] = RigCertificates(certs / "server_cert.der", certs / "server_key.pem", certs / "client_cert.der",
                                        certs / "client_key.pem", certs / "trusted_clients")
        yield info
    finally:
        with contextlib.suppress(OSError):
            proc.stdin.close()
        try:
            proc.wait(60)
        except subprocess.TimeoutExpired:
            proc.kill()


# --- one twin, and the bare peer -------------------------------------------------------------------

def _limits(scenario, case, speedup):
    from drilltwin.control.envelope import EnvelopeLimits
    from drilltwin.twin.runtime import scaled_timing

    timing = scaled_timing(speedup, 1.0)
    return EnvelopeLimits.from_scenario(scenario, data_deadline_s=timing["data_deadline_s"],
                                        control_deadline_s=timing["control_deadline_s"], options=case.options)


class TwinRun:
    """A twin on one rig: connect, engage, ingest until stopped; latencies in twin.latencies_s."""

    def __init__(self, rig: dict, certs, speedup: float, store_dir: Path, executor, name: str):
        self.rig, self.certs, self.speedup = rig, certs, speedup
        self.store_dir, self.executor, self.name = store_dir, executor, name

    async def __aenter__(self):
        from drilltwin.app import build_case
        from drilltwin.config import load_scenario
        from drilltwin.control.setpoint import SetpointLimits
        from drilltwin.io.opcua_rig import RigClient
        from drilltwin.io.store import open_store
        from drilltwin.io.wits0_net import Wits0Client
        from drilltwin.control.static_optimum import StaticController
        from drilltwin.twin.hub import TwinHub
        from drilltwin.twin.runtime import ScaledClock, Twin, TwinSettings, running

        scenario = load_scenario(EXAMPLE)
        case = build_case(scenario)
        limits = _limits(scenario, case, self.speedup)
        self.client = RigClient(self.rig["endpoint"], username=USER, password=PASSWORD, certificates=self.certs)
        await self.client.connect()
        self.store = open_store(f"sqlite:///{self.store_dir / (self.name + '.db')}")
        controller = StaticController(case.bit, case.string, SetpointLimits.from_rig(scenario.rig),
                                      (limits.wob_ramp_n_s, limits.rotary_ramp_rad_s2), options=case.options,
                                      executor=self.executor)
        clock = ScaledClock(self.speedup, time.time())
        self.twin = Twin(scenario, self.store, TwinHub(), TwinSettings(self.name, control_period_s=CONTROL_PERIOD_S),
                         rig=self.client, controller=controller, limits=limits, clock=clock)
        self.feed = Wits0Client("127.0.0.1", self.rig["wits_port"], wall_clock=clock, idle_timeout_s=30.0)
        self._ctx = running(self.twin, self.feed)
        await self._ctx.__aenter__()
        for _ in range(600):
            if self.twin.frames >= 2:
                break
            await asyncio.sleep(0.05)
        else:
            raise RuntimeError(f"{self.name}: no frames from {self.rig['wits_port']} within 30 s")
        decision = await self.twin.engage("bench")
        if not decision.accepted:
            raise RuntimeError(f"engage refused: {decision.reasons}")
        return self

    async def __aexit__(self, *exc):
        await self._ctx.__aexit__(None, None, None)
        await self.client.disconnect()
        self.store.close()


async def peer_run(rig: dict, certs, frames: int) -> list[float]:
    """The bare loop: every frame's WOB + RPM written back (alternating 150/151 kN, 15 rad/s)."""
    from drilltwin.io.opcua_rig import RigClient
    from drilltwin.io.wits0_net import Wits0Client

    client = RigClient(rig["endpoint"], username=USER, password=PASSWORD, certificates=certs)
    await client.connect()
    await client.engage()
    feed = Wits0Client("127.0.0.1", rig["wits_port"], idle_timeout_s=30.0)
    latencies: list[float] = []

    async def beat():
        while True:
            await asyncio.sleep(0.5)
            await client.heartbeat()

    beats = asyncio.create_task(beat())
    try:
        async for frame in feed.frames():
            t0 = time.perf_counter()
            await client.write_set_point(150e3 + 1e3 * (len(latencies) % 2), 15.0)
            latencies.append(time.perf_counter() - t0)
            if len(latencies) >= frames:
                break
    finally:
        feed.stop()
        beats.cancel()
        with contextlib.suppress(asyncio.CancelledError):
            await beats
        await client.disconnect()
    return latencies


def _pct(values: list[float]) -> dict[str, float]:
    a = np.asarray(values)
    return {"n": int(a.size), "p50_s": float(np.median(a)), "p99_s": float(np.percentile(a, 99)),
            "max_s": float(a.max())}


# --- the benchmarks ------------------------------------------------------------------------------

async def latency(cfg: Config, work: Path, executor) -> dict:
    twin_runs, peer_runs = [], []
    with rig_farm(1, cfg.latency_speedup, work) as info:
        rig = info["rigs"][0]
        for i in range(cfg.runs):
            async with TwinRun(rig, info["certs"], cfg.latency_speedup, work, executor, f"lat-{i}") as run:
                deadline = time.monotonic() + RUN_TIMEOUT_S
                while (len(run.twin.latencies_s) < cfg.frames and run.twin.engaged
                       and time.monotonic() < deadline):
                    await asyncio.sleep(0.1)
                if len(run.twin.latencies_s) < cfg.frames:
                    raise RuntimeError(f"twin run {i}: {len(run.twin.latencies_s)} writes of {cfg.frames} "
                                       f"(engaged: {run.twin.engaged}; alarms: {run.twin.summary().alarms})")
                twin_runs.append(_pct(run.twin.latencies_s[:cfg.frames]) | {
                    "accepted": run.twin.accepted, "refused": run.twin.refused,
                    "optimisations": run.twin.controller.optimisations, "alarms": run.twin.summary().alarms})
            peer_runs.append(_pct(await asyncio.wait_for(peer_run(rig, info["certs"], cfg.frames), RUN_TIMEOUT_S)))
            print(f"  latency run {i + 1}/{cfg.runs}: twin p50 {twin_runs[-1]['p50_s'] * 1e3:.1f} ms, "
                  f"p99 {twin_runs[-1]['p99_s'] * 1e3:.1f} ms; peer p50 {peer_runs[-1]['p50_s'] * 1e3:.1f} ms, "
                  f"p99 {peer_runs[-1]['p99_s'] * 1e3:.1f} ms", flush=True)
    out = {}
    for name, runs in (("twin", twin_runs), ("peer", peer_runs)):
        out[name] = {"p50_ms": spread([r["p50_s"] * 1e3 for r in runs]), "p99_ms": spread([r["p99_s"] * 1e3 for r in runs]),
                     "max_ms": spread([r["max_s"] * 1e3 for r in runs]), "runs": runs}
    out["twin_over_peer_p50"] = out["twin"]["p50_ms"]["median"] / out["peer"]["p50_ms"]["median"]
    out["twin_over_peer_p99"] = out["twin"]["p99_ms"]["median"] / out["peer"]["p99_ms"]["median"]
    out["target_p99_ms"] = TARGET_P99_S * 1e3
    out["target_met"] = out["twin"]["p99_ms"]["median"] < TARGET_P99_S * 1e3
    return out


async def scaling(cfg: Config, work: Path, executor) -> dict:
    points = []
    with rig_farm(max(cfg.streams), 1.0, work) as info:
        for n in cfg.streams:
            runs = [TwinRun(rig, info["certs"], 1.0, work, executor, f"s{n}-{i}")
                    for i, rig in enumerate(info["rigs"][:n])]
            t0 = time.perf_counter()
            async with contextlib.AsyncExitStack() as stack:
                for r in runs:
                    await stack.enter_async_context(r)
                start = [len(r.twin.latencies_s) for r in runs]
                cpu1, t1 = time.process_time(), time.perf_counter()
                await asyncio.sleep(cfg.seconds)
                lat = [x for r, s in zip(runs, start) for x in r.twin.latencies_s[s:]]
                cpu2, t2 = time.process_time(), time.perf_counter()
                alarms = [a for r in runs for a in r.twin.summary().alarms]
            point = {"streams": n, **_pct(lat), "writes_per_s": len(lat) / (t2 - t1),
                     "twin_process_cpu_share": (cpu2 - cpu1) / (t2 - t1), "setup_s": t1 - t0, "alarms": alarms}
            points.append(point)
            print(f"  {n} streams: p50 {point['p50_s'] * 1e3:.1f} ms, p99 {point['p99_s'] * 1e3:.1f} ms, "
                  f"{point['writes_per_s']:.1f} writes/s, CPU {point['twin_process_cpu_share']:.2f}", flush=True)
            if point["p99_s"] > SCALING_LIMIT_P99_S:
                break
    under = [p["streams"] for p in points if p["p99_s"] <= SCALING_LIMIT_P99_S]
    return {"points": points, "max_streams_p99_under_1s": max(under) if under else 0,
            "limit_reached": any(p["p99_s"] > SCALING_LIMIT_P99_S for p in points), "seconds_per_point": cfg.seconds}


async def main_async(cfg: Config, only: list[str]) -> dict:
    results = {}
    executor = concurrent.futures.ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("spawn"))
    try:
        with tempfile.TemporaryDirectory(prefix="bench_twin_") as tmp:
            work = Path(tmp)
            if "latency" in only:
                print("latency (twin vs bare loop, interleaved) ...", flush=True)
                results["latency"] = await latency(cfg, work, executor)
            if "scaling" in only:
                print("scaling (N rigs at 1 Hz) ...", flush=True)
                results["scaling"] = await scaling(cfg, work, executor)
    finally:
        executor.shutdown(cancel_futures=True)
    return results


def report(results: dict) -> None:
    if "latency" in results:
        lat = results["latency"]
        rows = [[name, f"{lat[name]['p50_ms']['median']:.1f}", f"{lat[name]['p99_ms']['median']:.1f}",
                 f"{lat[name]['p99_ms']['min']:.1f}–{lat[name]['p99_ms']['max']:.1f}",
                 f"{lat[name]['max_ms']['median']:.1f}"] for name in ("twin", "peer")]
        print_table(f"Frame arrival → set point written over OPC UA (medians of {len(lat['twin']['runs'])} runs; "
                    f"target twin p99 < {lat['target_p99_ms']:.0f} ms: {'met' if lat['target_met'] else 'NOT met'})",
                    ["loop", "p50 [ms]", "p99 [ms]", "p99 range [ms]", "max [ms]"], rows)
        print(f"twin / peer: p50 {lat['twin_over_peer_p50']:.2f}×, p99 {lat['twin_over_peer_p99']:.2f}×")
    if "scaling" in results:
        sc = results["scaling"]
        rows = [[p["streams"], p["n"], f"{p['p50_s'] * 1e3:.1f}", f"{p['p99_s'] * 1e3:.1f}", f"{p['max_s'] * 1e3:.0f}",
                 f"{p['writes_per_s']:.1f}", f"{p['twin_process_cpu_share']:.2f}", len(p["alarms"])]
                for p in sc["points"]]
        print_table(f"1-Hz rig streams served by one twin process ({sc['seconds_per_point']:g} s each); largest N with "
                    f"p99 <= 1 s: {sc['max_streams_p99_under_1s']}"
                    + ("" if sc["limit_reached"] else " (the limit was not reached)"),
                    ["streams", "writes", "p50 [ms]", "p99 [ms]", "max [ms]", "writes/s", "CPU share", "alarms"], rows)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer, shorter runs; writes twin_quick.json")
    parser.add_argument("--runs", type=int, help="latency repeats of each loop")
    parser.add_argument("--max-streams", type=int, help="largest N of the scaling ladder (powers of 2)")
    parser.add_argument("--only", choices=("latency", "scaling"), action="append")
    parser.add_argument("--output", type=Path)
    parser.add_argument("--farm", type=int, help=argparse.SUPPRESS)
    parser.add_argument("--farm-speedup", type=float, help=argparse.SUPPRESS)
    parser.add_argument("--farm-certs", type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.farm:
        asyncio.run(farm(args.farm, args.farm_speedup, args.farm_certs))
        return
    cfg = QUICK if args.quick else Config()
    if args.runs:
        cfg = Config(**(asdict(cfg) | {"runs": args.runs}))
    if args.max_streams:
        ladder = tuple(n for n in (1, 2, 4, 8, 16, 32, 64) if n <= args.max_streams)
        cfg = Config(**(asdict(cfg) | {"streams": ladder}))
    only = args.only or ["latency", "scaling"]
    machine = machine_info(["asyncua", "numpy", "casadi"])
    results = asyncio.run(main_async(cfg, only))
    path = args.output or results_path("twin_quick.json" if cfg.quick else "twin.json")
    write_results(path, machine, asdict(cfg), results)
    report(results)
    print(f"wrote {path}")


if __name__ == "__main__":
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    main()
