"""Benchmark of the NMPC auto-driller (drilltwin.control.nmpc) against do-mpc and plain
CasADi+IPOPT on the same OCP.

    .venv/bin/python benchmarks/bench_nmpc.py            # full run -> out/bench/nmpc.json
    .venv/bin/python benchmarks/bench_nmpc.py --quick    # smoke run -> out/bench/nmpc_quick.json
    .venv/bin/python benchmarks/bench_nmpc.py --only replay

Benchmarks (each a function registered in BENCHMARKS, returning a JSON-able dict):
  startup      building the default NMPC (RTI + hpipm, functions compiled with gcc) in fresh
               processes: cold (empty cache: code generation + compile) once, warm (cache
               hit) three times. Target: cold <= 60 s.
  closed_loop  the NMPC with the full RGD delay simulator as the plant (dt 1 ms), thesis case
               (examples/thesis_8.5in.yaml via drilltwin.app.build_case), start at 100 kN and
               10 rad/s with a 5 % bit-speed kick, 0.1-s control step, 10,000 steps (1000 s),
               state from an EKF on noisy surface sensors at 100 Hz, a new 30-m stand each
               time the bit reaches the last one. Per-step solve time (median, p99, max: the
               whole NMPC.step call), failed and late solves, and the drilling outcome (bit
               speed after 4 s, limits, ROP). Targets: median <= 15 ms, p99 <= 25 ms,
               failed <= 0.1 %.
  replay       the same OCP (model, horizon, discretisation, cost, constraints) solved from
               the same recorded states (the first REPLAY steps of a closed loop, each with
               the previous applied command) by every solver variant, interleaved state by
               state so that all see the same machine load: RTI + hpipm (the default), RTI +
               piqp, IPOPT warm started (exact and limited-memory Hessian), fatrop warm
               started, plain CasADi+IPOPT (no warm start, default options, interpreted SX)
               and do-mpc 5.1 (see DoMPC). The first state of each variant is an untimed
               warm-up. Ratios of medians and of p99 against the default. Target: >= 3x
               faster than do-mpc.

The machine is shared (2 cores); the JSON records the load average at the start, every
timing is a wall-clock perf_counter measurement of one call, and the tables give medians.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one core per solver, as in the other benchmarks; before numpy

import argparse
import json
import logging
import math
import subprocess
import sys
import tempfile
import time
import warnings
from collections.abc import Callable
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import REPO_ROOT, machine_info, print_table, write_results
from _results import results_path

from drilltwin.app import build_case
from drilltwin.config import load_scenario
from drilltwin.control._loop import run_closed_loop
from drilltwin.control.nmpc import NMPC, OCP, Limits, NMPCOptions, Weights
from drilltwin.control.observer import EKF
from drilltwin.control.ocp_model import I_DEPTH, ControlModel
from drilltwin.sim.rgd import RGDSimulator

SCENARIO = REPO_ROOT / "examples" / "thesis_8.5in.yaml"
START = (100e3, 10.0)
DEPTH0 = 1990.0
NOISE = (500.0, 50.0, 1e-3)  # hook-load WOB [N], surface torque [N·m], block depth [m]
TARGET_MEDIAN_MS, TARGET_P99_MS, TARGET_FAILED, TARGET_VS_DOMPC, TARGET_COLD_S = 15.0, 25.0, 1e-3, 3.0, 60.0


@dataclass(frozen=True)
class Config:
    steps: int = 10_000
    replay_steps: int = 200
    warm_startup_runs: int = 3
    seed: int = 7


FULL = Config()
QUICK = Config(steps=600, replay_steps=30, warm_startup_runs=1)


def _case():
    return build_case(load_scenario(SCENARIO))


def _plant(case) -> RGDSimulator:
    return RGDSimulator(case.bit, case.string, *START, dt_s=1e-3, options=case.options, layers=case.layers,
                        start_depth_m=DEPTH0, perturbation=0.05)


def _ms(times_s) -> dict[str, float]:
    t = 1e3 * np.asarray(times_s)
    return {"median_ms": float(np.median(t)), "p99_ms": float(np.percentile(t, 99)), "max_ms": float(t.max()),
            "mean_ms": float(t.mean()), "n": int(t.size)}


def _closed_loop(case, steps: int, seed: int):
    model = ControlModel(case.bit, case.string, case.options)
    nmpc = NMPC(model, Limits(), NMPCOptions())
    obs_model = ControlModel(case.bit, case.string, case.options, dt_s=0.01)
    ekf = EKF(obs_model, obs_model.steady_state(*START, depth_m=DEPTH0))
    t0 = time.perf_counter()
    result, log = run_closed_loop(_plant(case), nmpc, steps, observer=ekf, noise_std=NOISE, seed=seed)
    return model, nmpc, result, log, time.perf_counter() - t0


# -- startup -----------------------------------------------------------------------------------
_STARTUP_CHILD = """
import json, sys, time
t0 = time.perf_counter()
from drilltwin.app import build_case
from drilltwin.config import load_scenario
from drilltwin.control.nmpc import NMPC, NMPCOptions
from drilltwin.control.ocp_model import ControlModel
t1 = time.perf_counter()
case = build_case(load_scenario(sys.argv[1]))
model = ControlModel(case.bit, case.string, case.options)
nmpc = NMPC(model, options=NMPCOptions(cache_dir=sys.argv[2]))
print(json.dumps({"import_s": t1 - t0, "build_s": time.perf_counter() - t1, "solver_s": nmpc.startup_s}))
"""


def bench_startup(cfg: Config) -> dict[str, Any]:
    def child(cache: str) -> dict[str, float]:
        out = subprocess.run([sys.executable, "-c", _STARTUP_CHILD, str(SCENARIO), cache], capture_output=True,
                             text=True, timeout=900, check=True)
        return json.loads(out.stdout.strip().splitlines()[-1])

    with tempfile.TemporaryDirectory() as cache:
        cold = child(cache)
        warm = [child(cache) for _ in range(cfg.warm_startup_runs)]
    return {"cold": cold, "warm": warm, "warm_median_build_s": float(np.median([w["build_s"] for w in warm])),
            "meets_target": cold["build_s"] <= TARGET_COLD_S,
            "note": "build_s: scenario, control model and NMPC (CasADi graphs, C generation, gcc -O1, load)"}


# -- closed loop -------------------------------------------------------------------------------
def bench_closed_loop(cfg: Config) -> dict[str, Any]:
    case = _case()
    _closed_loop(case, 2, cfg.seed)  # compile or load the cached solver and the numba kernel
    model, nmpc, result, log, wall = _closed_loop(case, cfg.steps, cfg.seed)
    lim, st = nmpc.limits, nmpc.stats
    after = result.t_s > 4.0
    steps_u = np.abs(np.diff(np.vstack([START, log.commands]), axis=0)) / (lim.rates() * model.dt_s)
    err = np.abs(log.q_hat - log.q_true)
    timing = _ms(st.solve_times_s)
    failed = st.failed / st.steps
    return {
        "steps": st.steps, "simulated_s": st.steps * model.dt_s, "loop_wall_s": wall,
        "solve_time": timing, "solve_cpu_time": _ms(st.cpu_times_s), "stats": st.summary(), "failed_fraction": failed, "late_fraction": st.late / st.steps,
        "fallback_steps_at_s": [float(t) for t, f in zip(log.t_s, log.fallback) if f is not None][:50],
        "drilling": {
            "depth_drilled_m": float(result.depth_m[-1] - DEPTH0),
            "mean_rop_m_h": float((result.depth_m[-1] - DEPTH0) / result.t_s[-1] * 3600),
            "stands_started": int(round((log.target_m[-1] - DEPTH0) / 30.0)),
            "min_bit_speed_after_4s_rad_s": float(result.bit_speed_rad_s[after].min()),
            "samples_stuck_after_4s": int(np.sum(result.bit_speed_rad_s[after] <= 0.0)),
            "max_bit_speed_rad_s": float(result.bit_speed_rad_s.max()),
            "max_doc_per_blade_after_4s_m": float(np.nanmax(result.depth_of_cut_m[after]) / case.bit.blades),
            "max_surface_torque_nm": float(np.max(-case.string.k_torsion_nm_rad * log.q_true[:, 3])),
            "final_command": [float(v) for v in log.commands[-1]],
        },
        "limits": asdict(lim),
        "commands": {"wob_range_n": [float(log.commands[:, 0].min()), float(log.commands[:, 0].max())],
                     "speed_range_rad_s": [float(log.commands[:, 1].min()), float(log.commands[:, 1].max())],
                     "max_step_over_rate_limit": [float(v) for v in steps_u.max(axis=0)]},
        "estimator_mean_abs_error": {"rop_m_s": float(err[:, 2].mean()), "bit_speed_rad_s": float(err[:, 4].mean()),
                                     "depth_of_cut_m": float(err[:, -1].mean())},
        "meets_target": {"median": timing["median_ms"] <= TARGET_MEDIAN_MS, "p99": timing["p99_ms"] <= TARGET_P99_MS,
                         "failed": failed <= TARGET_FAILED},
    }


# -- replay: every solver on the same states -------------------------------------------------------
class DoMPC:
    """The same OCP in do-mpc 5.1: a discrete-time model whose map is the NMPC's stage map
    (the same RK4 sub-steps, so the same discretisation as the multiple shooting; do-mpc's
    default, orthogonal collocation, would discretise differently), the same scaled states
    z = (q, u_prev) and inputs v = (W0, Ω0, slacks), the same least-squares stage cost plus
    L1 slack penalty (lterm) and terminal cost (mterm), the same bounds, and the path
    constraints lb <= h <= ub as do-mpc's one-sided nl_cons (h <= ub, -h <= -lb) at the
    stage start, as in the NMPC. Parameters (remaining depth, rock) are a time-varying
    parameter. Solver: do-mpc's own IPOPT call with its defaults (warm start from the last
    solution with its multipliers, not shifted; MX graph, no code generation) and only the
    printing switched off."""

    def __init__(self, ocp: OCP, n_horizon: int, t_step: float):
        import casadi as ca

        with warnings.catch_warnings():  # do-mpc warns at import about optional extras (ONNX, torch)
            warnings.simplefilter("ignore", UserWarning)
            import do_mpc

        model = do_mpc.model.Model("discrete", "SX")
        z = model.set_variable("_x", "z", (ocp.nx, 1))
        v = model.set_variable("_u", "v", (ocp.nu, 1))
        p = model.set_variable("_tvp", "p", (ocp.N_PARAM, 1))
        model.set_rhs("z", ocp.stage_F(z, v, p))
        model.setup()
        mpc = do_mpc.controller.MPC(model)
        mpc.settings.n_horizon = n_horizon
        mpc.settings.t_step = t_step
        mpc.settings.store_full_solution = False
        mpc.settings.nlpsol_opts = {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False}
        lterm = 0.5 * ca.sumsqr(ocp.stage_r(z, v, p)) + ocp.stage_lin(z, v, p)
        mterm = 0.5 * ca.sumsqr(ocp.term_r(z, ca.DM.zeros(ocp.nu), p))
        mpc.set_objective(lterm=lterm, mterm=mterm)
        mpc.set_rterm(v=np.zeros(ocp.nu))
        v_lb, v_ub = ocp.input_bounds()
        mpc.bounds["lower", "_u", "v"] = v_lb
        mpc.bounds["upper", "_u", "v"] = v_ub
        h = ocp.stage_h(z, v, p)
        for i in range(ocp.ng):
            if math.isfinite(ocp.h_ub[i]):
                mpc.set_nl_cons(f"h{i}_ub", h[i], ub=ocp.h_ub[i])
            if math.isfinite(ocp.h_lb[i]):
                mpc.set_nl_cons(f"h{i}_lb", -h[i], ub=-ocp.h_lb[i])
        self._p = np.zeros(ocp.N_PARAM)
        template = mpc.get_tvp_template()

        def tvp_fun(_t):
            for k in range(n_horizon + 1):
                template["_tvp", k, "p"] = self._p
            return template

        mpc.set_tvp_fun(tvp_fun)
        with warnings.catch_warnings():  # casadi's notice on numpy calls inside do-mpc's own checks
            warnings.simplefilter("ignore", FutureWarning)
            mpc.setup()
        self.mpc, self.ocp = mpc, ocp

    def solve(self, z0: np.ndarray, p: np.ndarray, first: bool) -> tuple[np.ndarray, bool]:
        self._p = p
        if first:
            self.mpc.x0 = z0
            self.mpc.set_initial_guess()
        v0 = self.mpc.make_step(z0).ravel()
        return v0[:2] * self.ocp.su[:2], bool(self.mpc.solver_stats["success"])


VARIANTS: dict[str, dict[str, Any] | None] = {
    "rti-hpipm (default)": {},
    "rti-hpipm-speed_abs": {"qp_options": {"hpipm": {"mode": "speed_abs"}}},
    "rti-piqp": {"qp_solver": "piqp"},
    "ipopt-warm-exact": {"solver": "ipopt"},
    "ipopt-warm-limited-memory": {"solver": "ipopt", "hessian": "limited-memory", "max_iter": 100},
    "fatrop-warm": {"solver": "fatrop"},
    "ipopt-plain": {"solver": "ipopt", "warm_start": False, "codegen": False, "max_iter": 3000},
    "do-mpc": None,
}


def bench_replay(cfg: Config) -> dict[str, Any]:
    case = _case()
    model, _, _, log, _ = _closed_loop(case, cfg.replay_steps, cfg.seed)
    u_prev = np.vstack([START, log.commands[:-1]])
    solvers: dict[str, Callable[[int], tuple[np.ndarray, bool]]] = {}
    build_s: dict[str, float] = {}
    for name, opts in VARIANTS.items():
        t0 = time.perf_counter()
        if opts is None:
            ocp = OCP(model, Limits(), Weights(), 50)
            peer = DoMPC(ocp, 50, model.dt_s)

            def solve(k, peer=peer, ocp=ocp):
                z0 = ocp.scaled_state(log.q_hat[k], u_prev[k])
                return peer.solve(z0, ocp.parameters(log.target_m[k] - log.q_hat[k][I_DEPTH], model.rock0), k == 0)
        else:
            nmpc = NMPC(model, Limits(), replace(NMPCOptions(deadline_s=1e9), **opts), u_start=START)

            def solve(k, nmpc=nmpc):
                nmpc.note_applied(u_prev[k])
                if k == 0:
                    try:
                        return np.asarray(nmpc.warm_up(log.q_hat[k], log.target_m[k]).u0), True
                    except RuntimeError:  # not converged: the variant starts its timed solves cold
                        return np.full(2, np.nan), False
                plan = nmpc.step(log.q_hat[k], log.target_m[k])
                return np.asarray(plan.u0), plan.fallback is None
        solvers[name] = solve
        build_s[name] = time.perf_counter() - t0
    times = {name: [] for name in solvers}
    cpu = {name: [] for name in solvers}
    failed = {name: 0 for name in solvers}
    warm_up_ok: dict[str, bool] = {}
    u0s = {name: [] for name in solvers}
    for k in range(cfg.replay_steps):
        for name, solve in solvers.items():
            t0, c0 = time.perf_counter(), time.process_time()
            u0, ok = solve(k)
            dt, dc = time.perf_counter() - t0, time.process_time() - c0
            if k == 0:
                warm_up_ok[name] = ok
                continue  # untimed warm-up of every variant
            times[name].append(dt)
            cpu[name].append(dc)
            failed[name] += not ok
            u0s[name].append(u0)
    lim = Limits()
    span = np.array([lim.wob_max_n - lim.wob_min_n, lim.speed_max_rad_s - lim.speed_min_rad_s])
    default = "rti-hpipm (default)"
    out = {"states": cfg.replay_steps - 1, "build_s": build_s, "variants": {}}
    ref = _ms(times[default])
    for name in solvers:
        t = _ms(times[name])
        dev = np.max(np.abs(np.array(u0s[name]) - np.array(u0s[default])) / span)
        out["variants"][name] = t | {"cpu": _ms(cpu[name]), "failed": failed[name], "warm_up_converged": warm_up_ok[name],
                                     "max_u0_deviation_of_range": float(dev),
                                     "median_ratio_vs_default": t["median_ms"] / ref["median_ms"],
                                     "p99_ratio_vs_default": t["p99_ms"] / ref["p99_ms"]}
    out["default_vs_dompc"] = out["variants"]["do-mpc"]["median_ratio_vs_default"]
    out["meets_target"] = out["default_vs_dompc"] >= TARGET_VS_DOMPC
    out["note"] = ("max_u0_deviation_of_range: largest |u0 − the default's u0| over the states, as a fraction "
                   "of the input range; cpu: process CPU time of the same calls")
    return out


BENCHMARKS: dict[str, Callable[[Config], dict[str, Any]]] = {
    "startup": bench_startup,
    "closed_loop": bench_closed_loop,
    "replay": bench_replay,
}


def report(results: dict[str, Any]) -> None:
    if "startup" in results:
        s = results["startup"]
        print_table("NMPC start-up", ["cache", "build [s]", "of which solver [s]"],
                    [["cold", f"{s['cold']['build_s']:.1f}", f"{s['cold']['solver_s']:.1f}"],
                     ["warm (median)", f"{s['warm_median_build_s']:.2f}", ""]])
    if "closed_loop" in results:
        c = results["closed_loop"]
        t, d = c["solve_time"], c["drilling"]
        cpu = c["solve_cpu_time"]
        print_table(f"Closed loop with the RGD plant, {c['steps']} steps of 0.1 s",
                    ["median [ms]", "p99 [ms]", "max [ms]", "CPU median/p99 [ms]", "failed", "late", "min ω after 4 s",
                     "ROP [m/h]", "drilled [m]"],
                    [[f"{t['median_ms']:.2f}", f"{t['p99_ms']:.2f}", f"{t['max_ms']:.1f}",
                      f"{cpu['median_ms']:.2f} / {cpu['p99_ms']:.2f}", f"{100 * c['failed_fraction']:.3f} %",
                      f"{100 * c['late_fraction']:.3f} %", f"{d['min_bit_speed_after_4s_rad_s']:.2f} rad/s",
                      f"{d['mean_rop_m_h']:.0f}", f"{d['depth_drilled_m']:.1f}"]])
    if "replay" in results:
        r = results["replay"]
        rows = [[name, f"{v['median_ms']:.2f}", f"{v['p99_ms']:.2f}", f"{v['cpu']['median_ms']:.2f}",
                 f"{v['median_ratio_vs_default']:.1f}×", f"{v['p99_ratio_vs_default']:.1f}×", str(v["failed"]),
                 f"{v['max_u0_deviation_of_range']:.2e}"] for name, v in r["variants"].items()]
        print_table(f"Same OCP, same {r['states']} states", ["solver", "median [ms]", "p99 [ms]", "CPU median [ms]",
                                                              "median / default", "p99 / default", "failed",
                                                              "max |Δu0| / range"], rows)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="short runs (smoke test of the code paths)")
    ap.add_argument("--only", choices=sorted(BENCHMARKS), action="append", help="run only these benchmarks")
    ap.add_argument("--output", type=Path, help="JSON path (default out/bench/nmpc.json, out/bench/nmpc_quick.json with --quick)")
    args = ap.parse_args(argv)
    logging.getLogger("drilltwin.control.nmpc").setLevel(logging.ERROR)  # fallbacks are counted in the JSON
    cfg = QUICK if args.quick else FULL
    path = args.output or results_path("nmpc_quick.json" if args.quick else "nmpc.json")
    machine = machine_info(["numpy", "casadi", "do-mpc", "numba"])
    results: dict[str, Any] = {}
    for name in args.only or list(BENCHMARKS):
        t0 = time.perf_counter()
        print(f"running {name} ...", flush=True)
        results[name] = BENCHMARKS[name](cfg)
        results[name]["benchmark_wall_s"] = time.perf_counter() - t0
        write_results(path, machine, asdict(cfg), results)
    report(results)
    print(f"\nwrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
