"""Benchmark of the RGD drilling simulator (thesis Eq. 3-21) against a peer DDE solver.

    .venv/bin/python benchmarks/bench_rgd.py            # full run -> out/bench/rgd.json
    .venv/bin/python benchmarks/bench_rgd.py --quick    # smoke run -> out/bench/rgd_quick.json
    .venv/bin/python benchmarks/bench_rgd.py --only peer

Benchmarks (each a function registered in BENCHMARKS, returning a JSON-able dict):
  throughput  (a) simulated seconds per wall second of drilltwin at ACCEPTED_DT_S on the
              thesis stick-slip case (150 kN, 10 rad/s) and the stable case (150 kN, 15 rad/s),
              600 s simulated, record_every = 100, median of repeated runs on one core; the
              numba compile time (cold cache) and cache-load time are measured separately in
              fresh processes.
  peer        (b) the same equations in jitcdde's symbolic form (Ansmann 2018, Chaos 28,
              043116), with the delay t_n as a state (the delay form). Tolerances are tuned
              to drilltwin's accuracy at ACCEPTED_DT_S against a fine drilltwin reference
              (FINE_DT_S), then both are timed interleaved and the throughput ratio reported.
              Cases: a transient the delay form solves exactly (no stick, no bit lift-off),
              the stick-slip case with the regularised peer, and the stable case.

See benchmarks/README.md for what each figure means.
"""

from __future__ import annotations

# single-threaded on purpose (the comparison is one core against one core); must precede numba
import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse
import contextlib
import math
import subprocess
import sys
import tempfile
import textwrap
import time
import warnings
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any, Callable

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import (fmt_pct, fmt_range, fmt_x, machine_info, print_table, spread,  # noqa: E402
                     throughput, timed, write_results)
from _results import results_path  # noqa: E402

from drilltwin.physics.bit_rock import BitRock  # noqa: E402
from drilltwin.physics.drillstring import Lumping, Section, SectionKind, lump_string  # noqa: E402
from drilltwin.sim import rgd_kernel as K  # noqa: E402
from drilltwin.sim.rgd import RGDResult, RGDSimulator  # noqa: E402

# Accepted step of the RGD simulator. It comes from the lead's convergence study,
# tests/sim/test_convergence.py: over the 580-s window (600 s run, settle 20 s) mean ROP and
# stick-slip severity change by < 1 % from dt = 8 ms to 4 ms (8-run ensembles). Keep in sync with that test.
ACCEPTED_DT_S = 8e-3
# the fine drilltwin reference every accuracy figure is measured against
FINE_DT_S = 0.625e-3
CONVERGENCE_TEST = Path(__file__).resolve().parent.parent / "tests" / "sim" / "test_convergence.py"


def accepted_dt_in_test() -> float | None:
    """ACCEPTED_DT_S as written in the convergence test (None if absent), to flag drift."""
    import re

    try:
        m = re.search(r"^ACCEPTED_DT_S\s*=\s*([0-9.eE+-]+)", CONVERGENCE_TEST.read_text(), re.M)
    except OSError:
        return None
    return float(m.group(1)) if m else None

# ---------------------------------------------------------------------------------------------
# the thesis case (Table 3-1; NC 50 collars and 5-in S-135 pipe)
BIT = BitRock(0.1, 6, 0.001, 0.4, 1.3, 0.4, 170e6, 170e6)
STRING = lump_string([
    Section(SectionKind.COLLAR, 250, 6.5 * 0.0254, 2.8125 * 0.0254, 91 * 1.48816394, 209e9, 79.3e9, 7850),
    Section(SectionKind.PIPE, 1750, 5 * 0.0254, 4.276 * 0.0254, 19.5 * 1.48816394, 209e9, 79.3e9, 7850),
], 0.05, Lumping.BHA_THIRD_PIPE)


@dataclass(frozen=True)
class Case:
    """A set point and run: surface WOB [N], speed [rad/s], initial bit-speed perturbation [-],
    simulated span [s], settle time before the analysis window [s], output interval [s]."""

    name: str
    wob_n: float
    omega_rad_s: float
    perturbation: float
    duration_s: float
    settle_s: float
    sample_s: float


STICK_SLIP = Case("stick-slip", 150e3, 10.0, 0.05, 600.0, 20.0, 0.4)
STABLE = Case("stable", 150e3, 15.0, 0.05, 600.0, 20.0, 0.4)
# A set point near the stability boundary whose oscillation grows but, over these 20 s, never
# stops the bit nor lifts it off bottom (checked at run time), so the delay form is exact.
# 150 kN / 12 rad/s, as first suggested, lifts the bit off after 5-9 s even for δ = 0.001.
TRANSIENT = Case("smooth-transient", 150e3, 12.5, 0.05, 20.0, 0.0, 0.04)

# perturbations of the ensemble used for statistics of the chaotic case (k = 0 is the case)
ENSEMBLE_STEP = 1e-4


def ensemble_perturbations(case: Case, n: int) -> list[float]:
    return [case.perturbation + ENSEMBLE_STEP * k for k in range(n)]


def drilltwin_sim(case: Case, dt_s: float, perturbation: float | None = None) -> RGDSimulator:
    return RGDSimulator(BIT, STRING, case.wob_n, case.omega_rad_s, dt_s=dt_s,
                        perturbation=case.perturbation if perturbation is None else perturbation,
                        settle_s=case.settle_s, record_every=max(int(round(case.sample_s / dt_s)), 1))


def drilltwin_run(case: Case, dt_s: float, perturbation: float | None = None) -> RGDResult:
    """Construct and run: what a user pays for one simulation (numba cache already loaded)."""
    return drilltwin_sim(case, dt_s, perturbation).run(case.duration_s)


def steady_rop(case: Case) -> float:
    sim = drilltwin_sim(case, ACCEPTED_DT_S)
    return float(K.steady_rop(sim.params, BIT.epsilon_pa, BIT.sigma_pa, case.wob_n, case.omega_rad_s))


# ---------------------------------------------------------------------------------------------
# the peer: jitcdde


@dataclass(frozen=True)
class PeerForm:
    """How the peer writes the parts of Eq. 3-21 the delay form cannot take exactly.

    regularised: False = the plain delay form, exact while the bit turns forward and cuts;
    True = the stick regularisation below is switched on.
    omega_eps_rad_s: scale of the smooth no-backward-rotation limit
        dω/dt = f − min(f, 0)·exp(−ω/ω_ε)   (f: the unconstrained angular acceleration),
        so a decelerating bit approaches ω = 0 exponentially instead of sticking exactly;
    omega_floor_rad_s: floor on Φ′(t − t_n) in the delay equation's denominator, max(·, ω_f);
    kappa_per_s: rate of the constraint stabilisation added to the delay equation,
        dt_n/dt = 1 − (Φ′(t) + κ·g)/Φ′(t − t_n),  g = Φ(t) − Φ(t − t_n) − 2π/n,
        which makes dg/dt = −κ·g (without it g drifts after every stick, the floor making the
        look-up lag, and the statistics go wrong by several per cent);
    off_bottom_width_m: the off-bottom switch of W and T at d_b = 0 as jitcdde's smooth
        conditional, (1 + tanh(d_b/w))/2 (always used; numerically 1 while d_b > ~20 w);
    jump_width_s: the initial bit-speed perturbation enters as two past anchors this far apart.
    """

    regularised: bool = False
    omega_eps_rad_s: float = 0.1
    omega_floor_rad_s: float = 0.1
    kappa_per_s: float = 0.0
    off_bottom_width_m: float = 1e-5
    jump_width_s: float = 1e-9


EXACT_FORM = PeerForm()
STICK_FORM = PeerForm(regularised=True, omega_eps_rad_s=0.1, omega_floor_rad_s=0.1, kappa_per_s=20.0)


@dataclass
class PeerRun:
    t_s: np.ndarray
    depth_m: np.ndarray
    rop_m_s: np.ndarray
    bit_speed_rad_s: np.ndarray
    delay_s: np.ndarray
    mean_rop_m_s: float
    mean_bit_speed_rad_s: float
    stick_slip_severity: float
    min_bit_speed_rad_s: float
    max_delay_seen_s: float
    steps: int
    attempts: int

    def summary(self) -> dict[str, float]:
        return {"mean_rop_m_s": self.mean_rop_m_s, "mean_bit_speed_rad_s": self.mean_bit_speed_rad_s,
                "stick_slip_severity": self.stick_slip_severity, "min_bit_speed_rad_s": self.min_bit_speed_rad_s,
                "max_delay_seen_s": self.max_delay_seen_s, "steps": self.steps, "attempted_steps": self.attempts}


class JitcddeRGD:
    """Thesis Eq. 3-21 in jitcdde's symbolic form.

    States, in deviation coordinates about the steady feed (U − Z and Φ − θs stay O(1) while U
    and Φ grow without bound, which a relative tolerance needs):
        y0 = U − Z,  y1 = U′,  y2 = Φ − θs,  y3 = Φ′,  y4 = t_n,   Z = V0 t, θs = Ω0 t.
    Delayed values at t − t_n come from jitcdde's anchors (cubic Hermite):
        d_b = U(t) − U(t − t_n) = y0 − y0(t − t_n) + V0 t_n
        g   = Φ(t) − Φ(t − t_n) − 2π/n = y2 − y2(t − t_n) + Ω0 t_n − 2π/n
    and d = n·cap(d_b) with drilltwin's smooth cap. The set point and the PeerForm numbers
    are control parameters, so one compiled module serves every case.
    """

    N = 5

    def __init__(self, max_delay_s: float = 5.0):
        import symengine as se
        from jitcdde import jitcdde, t, y
        from jitcxde_common.symbolic import conditional

        p = drilltwin_sim(STICK_SLIP, ACCEPTED_DT_S).params  # string, bit and cap (rock: BIT)
        self.p = p
        self.max_delay_s = float(max_delay_s)
        m, inertia, ka, kt, ca, ct = (1.0 / p[K.P_INV_M], 1.0 / p[K.P_INV_I], p[K.P_KA], p[K.P_KT], p[K.P_CA], p[K.P_CT])
        a, n, wear, xi, gamma, mu = p[K.P_A], p[K.P_N], p[K.P_L], p[K.P_XI], p[K.P_GAMMA], p[K.P_MU]
        cap, wcap = p[K.P_CAP], p[K.P_WIDTH]
        eps, sig = BIT.epsilon_pa, BIT.sigma_pa
        if not math.isfinite(cap):
            raise ValueError("the peer is written for a finite depth-of-cut cap")
        self.pars = se.symbols("W0 Om0 V0 om_eps om_floor kappa w_off reg")
        w0, om0, v0, om_eps, om_floor, kappa, w_off, reg = self.pars
        tn = y(4)
        past = t - tn
        d_b, x, capd, on, g, den, f = se.symbols("d_b x capd on g den f")
        w_f = sig * a * wear
        helpers = [
            (d_b, y(0) - y(0, past) + v0 * tn),
            (x, (d_b - cap) / wcap),
            # drilltwin's capped_doc, d − w·ln(1 + e^x), written overflow-free
            (capd, d_b - wcap * (se.Max(x, 0) + se.log(1 + se.exp(-se.Abs(x))))),
            (on, conditional(d_b, 0, 0, 1, w_off)),
            (g, y(2) - y(2, past) + om0 * tn - 2 * math.pi / n),
            (den, reg * se.Max(y(3, past), om_floor) + (1 - reg) * y(3, past)),
            (f, (-kt * y(2) - ct * y(3) - on * (0.5 * a * a * eps * n * capd + 0.5 * mu * gamma * a * w_f)) / inertia),
        ]
        wob = on * (xi * eps * a * n * capd + w_f)
        rhs = [
            y(1) - v0,
            (w0 - ca * y(1) - ka * y(0) - wob) / m,
            y(3) - om0,
            f - reg * se.Min(f, 0) * se.exp(se.Min(-y(3) / om_eps, 50)),
            1 - (y(3) + kappa * g) / den,
        ]
        self.dde = jitcdde(rhs, helpers=helpers, delays=[tn], max_delay=self.max_delay_s,
                           automatic_anchor_helpers=True, control_pars=list(self.pars), verbose=False)
        self.compile_s: float | None = None

    def compile(self) -> float:
        """Generate and compile the C module (once); returns the seconds it took."""
        t0 = time.perf_counter()
        with tempfile.TemporaryDirectory() as tmp, contextlib.chdir(tmp), warnings.catch_warnings():
            warnings.simplefilter("ignore")  # setuptools' chatter about the working directory
            self.dde.compile_C(simplify=False)
        self.compile_s = time.perf_counter() - t0
        return self.compile_s

    def _anchors(self, case: Case, v0: float, delta: float, form: PeerForm):
        p = self.p
        n, a = p[K.P_N], p[K.P_A]
        om0 = case.omega_rad_s
        d_b = 2 * math.pi * v0 / (n * om0)
        from drilltwin.sim.rgd_model import capped_doc
        tob = (0.5 * a * a * BIT.epsilon_pa * n * capped_doc(d_b, p[K.P_CAP], p[K.P_WIDTH])
               + 0.5 * p[K.P_MU] * p[K.P_GAMMA] * a * BIT.sigma_pa * a * p[K.P_L])
        twist = -(tob + p[K.P_CT] * om0) / p[K.P_KT]
        steady = np.array([0.0, v0, twist, om0, 2 * math.pi / (n * om0)])
        start = steady.copy()
        start[3] = om0 * (1.0 + delta)
        # derivative at t = 0 from the equations (spring and bit forces balance at steady state)
        d_start = np.array([0.0, 0.0, om0 * delta, -p[K.P_CT] * om0 * delta * p[K.P_INV_I], -delta])
        zero = np.zeros(self.N)
        return [(-self.max_delay_s - 1.0, steady, zero), (-form.jump_width_s, steady, zero), (0.0, start, d_start)]

    def run(self, case: Case, rtol: float, atol: float, form: PeerForm, perturbation: float | None = None,
            v0: float | None = None, track_extremes: bool = True) -> PeerRun:
        """Integrate case.duration_s with jitcdde's adaptive Bogacki–Shampine scheme, sampling
        the state every case.sample_s from its dense output.

        track_extremes=False: stock jitcdde, one dde.integrate(t) per output point; the
        severity is then unknown (NaN).
        track_extremes=True: jitcdde.integrate's own loop (try_single_step / accept_step)
        with one addition: after each accepted step the bit speed is read to track its
        extremes over the window, as drilltwin does after each of its steps (the output
        points count too). Same steps, same results, a little Python work per step."""
        if self.compile_s is None:
            self.compile()
        dde = self.dde
        delta = case.perturbation if perturbation is None else perturbation
        v0 = steady_rop(case) if v0 is None else v0
        om0 = case.omega_rad_s
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            dde.purge_past()
            dde.add_past_points(self._anchors(case, v0, delta, form))
            dde.set_integration_parameters(rtol=rtol, atol=atol, first_step=1e-4, min_step=1e-12)
            dde.set_parameters(case.wob_n, om0, v0, form.omega_eps_rad_s, form.omega_floor_rad_s,
                               form.kappa_per_s, form.off_bottom_width_m, 1.0 if form.regularised else 0.0)
        dde.initial_discontinuities_handled = True  # the anchor at t = 0 carries the DDE's derivative
        core = dde.DDE
        times = np.arange(int(round(case.duration_s / case.sample_s)) + 1) * case.sample_s
        i_settle = int(round(case.settle_s / case.sample_s))
        if abs(times[i_settle] - case.settle_s) > 1e-12:
            raise ValueError("settle_s must be a multiple of sample_s")
        out = np.empty((times.size, self.N))
        out[0] = core.get_current_state()
        w_max, w_min, tn_max = -math.inf, math.inf, 0.0
        steps = attempts = 0
        if not track_extremes:
            integrate = dde.integrate
            for k in range(1, times.size):
                out[k] = integrate(times[k])
            w_max = w_min = math.nan
            tn_max = float(out[:, 4].max())
        else:
            in_window = case.settle_s <= 0.0
            try_step, accept, state = dde.try_single_step, core.accept_step, core.get_current_state
            for k in range(1, times.size):
                target = times[k]
                while core.get_t() < target:
                    attempts += 1
                    if try_step(dde.dt):
                        accept()
                        steps += 1
                        if in_window or core.get_t() >= case.settle_s:
                            in_window = True
                            s = state()
                            w = s[3]
                            if w > w_max:
                                w_max = w
                            if w < w_min:
                                w_min = w
                            if s[4] > tn_max:
                                tn_max = s[4]
                out[k] = core.get_recent_state(target)
                core.forget(self.max_delay_s)
            for k in range(i_settle, times.size):  # the output points, the window's first above all
                w_max, w_min = max(w_max, out[k, 3]), min(w_min, out[k, 3])
        span = times[-1] - times[i_settle]
        mean_w = om0 + (out[-1, 2] - out[i_settle, 2]) / span
        return PeerRun(
            t_s=times, depth_m=out[:, 0] + v0 * times, rop_m_s=out[:, 1], bit_speed_rad_s=out[:, 3],
            delay_s=out[:, 4], mean_rop_m_s=v0 + (out[-1, 0] - out[i_settle, 0]) / span,
            mean_bit_speed_rad_s=mean_w, stick_slip_severity=(w_max - w_min) / (2 * mean_w),
            min_bit_speed_rad_s=w_min, max_delay_seen_s=tn_max, steps=steps, attempts=attempts)


# ---------------------------------------------------------------------------------------------
# accuracy measures

STATS = ("mean_rop_m_s", "stick_slip_severity")


def stats_of(run: Any) -> dict[str, float]:
    return {s: float(getattr(run, s)) for s in STATS}


def stats_error(values: dict[str, float], ref: dict[str, float]) -> dict[str, float]:
    """Relative error of each window statistic against the reference, and their maximum."""
    err = {s: abs(values[s] - ref[s]) / abs(ref[s]) for s in STATS}
    err["max"] = max(err[s] for s in STATS)
    return err


def ensemble_stats(runs: list[Any]) -> dict[str, Any]:
    out = {}
    for s in STATS:
        v = np.array([getattr(r, s) for r in runs], float)
        out[s] = {"values": v.tolist(), "mean": float(v.mean()),
                  "std": float(v.std(ddof=1)) if v.size > 1 else math.nan}
    return out


def trajectory_error(t_s, depth_m, bit_speed, ref: RGDResult, case: Case, v0: float) -> dict[str, float]:
    """Max |error| of U(t) and Φ′(t) on the common output grid (t = sample, 2·sample, ...),
    each relative to the amplitude of the reference's vibration about steady drilling,
    max |U_ref − V0 t| and max |Φ′_ref − Ω0|. t_s, depth_m, bit_speed start at t = 0."""
    m = min(len(t_s) - 1, ref.t_s.size)
    if np.max(np.abs(np.asarray(t_s[1:m + 1]) - ref.t_s[:m])) > 1e-6:  # float sums of many steps
        raise ValueError("the output grids differ")
    u, w = np.asarray(depth_m[1:m + 1]), np.asarray(bit_speed[1:m + 1])
    ru, rw, rt = ref.depth_m[:m], ref.bit_speed_rad_s[:m], ref.t_s[:m]
    e_u = float(np.max(np.abs(u - ru)) / np.max(np.abs(ru - v0 * rt)))
    e_w = float(np.max(np.abs(w - rw)) / np.max(np.abs(rw - case.omega_rad_s)))
    return {"U": e_u, "bit_speed": e_w, "max": max(e_u, e_w)}


def drilltwin_traj(run: RGDResult) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """drilltwin's recorded grid with a leading t = 0 row, to line up with the peer's."""
    return (np.concatenate([[0.0], run.t_s]), np.concatenate([[math.nan], run.depth_m]),
            np.concatenate([[math.nan], run.bit_speed_rad_s]))


# ---------------------------------------------------------------------------------------------
# configuration


@dataclass(frozen=True)
class Config:
    quick: bool
    repeats: int                 # timed runs per measurement (median reported)
    repeats_short: int           # timed runs for the 20-s transient
    repeats_curve: int           # timed runs per point of the stick-slip cost-accuracy curve
    ensemble: int                # runs per statistic in the chaotic case
    compile_probe: bool          # measure numba's cold compile in a fresh process
    transient_rtols: tuple[float, ...]
    stick_rtols: tuple[float, ...]
    stable_rtols: tuple[float, ...]
    atol_per_rtol: tuple[float, ...]   # atol = ratio · rtol (SI units of the states)
    sensitivity: bool            # vary the stick regularisation at the matched tolerance


FULL = Config(False, 11, 21, 5, 8, True,
              (1e-5, 3e-6, 1e-6, 5e-7, 3e-7, 2e-7, 1e-7, 3e-8),
              (1e-3, 1e-4, 3e-5, 1e-5, 3e-6, 1e-6, 1e-7),
              (1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10),
              (1e-2, 1e-3, 1e-4),
              True)
QUICK = Config(True, 3, 5, 2, 2, False, (1e-6, 3e-7, 1e-7), (1e-4, 1e-6), (1e-6, 1e-8), (1e-3,), False)


# ---------------------------------------------------------------------------------------------
# (a) throughput of drilltwin


_PROBE = textwrap.dedent("""
    import time
    t0 = time.perf_counter()
    from drilltwin.sim.rgd import RGDSimulator
    from drilltwin.physics.bit_rock import BitRock
    from drilltwin.physics.drillstring import LumpedString
    t1 = time.perf_counter()
    bit = BitRock(0.1, 6, 0.001, 0.4, 1.3, 0.4, 170e6, 170e6)
    s = LumpedString(5.08e4, 192.5, 3.95e5, 525.6, 1.42e4, 31.8)
    RGDSimulator(bit, s, 150e3, 10.0, dt_s=5e-3, perturbation=0.05).run(0.1)
    t2 = time.perf_counter()
    print(t1 - t0, t2 - t1)
""")


def numba_compile_times() -> dict[str, Any]:
    """First-call cost of the kernel in fresh processes with an empty numba cache (cold: JIT
    compile and cache write) and then with that cache filled (warm: load from cache). A
    private NUMBA_CACHE_DIR keeps the project's own cache untouched."""
    out: dict[str, Any] = {}
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        for label in ("cold", "warm"):
            res = subprocess.run([sys.executable, "-c", _PROBE], env=env, capture_output=True, text=True, timeout=600)
            if res.returncode != 0:
                out[label] = {"error": res.stderr[-2000:]}
                continue
            imp, first = map(float, res.stdout.split()[-2:])
            out[label] = {"import_s": imp, "first_run_s": first}
    return out


def _repeat(fn: Callable[[], Any], n: int) -> tuple[Any, list[float], list[float]]:
    walls, cpus, first = [], [], None
    for _ in range(n):
        res, w, c = timed(fn)
        first = res if first is None else first
        walls.append(w)
        cpus.append(c)
    return first, walls, cpus


def bench_throughput(cfg: Config) -> dict[str, Any]:
    """(a) drilltwin at ACCEPTED_DT_S: × real time on the stick-slip and stable cases."""
    out: dict[str, Any] = {"dt_s": ACCEPTED_DT_S, "record_every": int(round(STICK_SLIP.sample_s / ACCEPTED_DT_S)),
                           "target_x_real_time": 5000.0}
    out["numba_compile"] = numba_compile_times() if cfg.compile_probe else "skipped (--quick)"
    drilltwin_run(replace(STICK_SLIP, duration_s=0.5), ACCEPTED_DT_S)  # load the kernel from cache
    for case in (STICK_SLIP, STABLE):
        first, walls, cpus = _repeat(lambda: drilltwin_run(case, ACCEPTED_DT_S), cfg.repeats)
        out[case.name] = {"case": asdict(case), "steps": first.steps, "summary": first.summary(),
                          **throughput(case.duration_s, walls, cpus)}
    out["meets_target"] = out[STICK_SLIP.name]["x_real_time"]["median"] >= out["target_x_real_time"]
    return out


# ---------------------------------------------------------------------------------------------
# (b) the peer


def _interleaved(fns: dict[str, Callable[[], Any]], n: int) -> dict[str, tuple[list[float], list[float]]]:
    """Time the callables alternately n times so that both see the same machine load."""
    res = {k: ([], []) for k in fns}
    for _ in range(n):
        for k, fn in fns.items():
            _, w, c = timed(fn)
            res[k][0].append(w)
            res[k][1].append(c)
    return res


def _ratio_block(case: Case, times: dict[str, tuple[list[float], list[float]]]) -> dict[str, Any]:
    dt_w, dt_c = times["drilltwin"]
    pe_w, pe_c = times["jitcdde"]
    out = {"drilltwin": throughput(case.duration_s, dt_w, dt_c),
           "jitcdde": throughput(case.duration_s, pe_w, pe_c)}
    out["ratio_drilltwin_over_jitcdde"] = {
        "of_medians": float(np.median(pe_w) / np.median(dt_w)),
        "per_pair": spread([p / d for p, d in zip(pe_w, dt_w)]),
        "of_cpu_medians": float(np.median(pe_c) / np.median(dt_c)),
        # load on a shared machine only ever adds time: the best runs are the least disturbed
        "of_best_runs": float(np.min(pe_w) / np.min(dt_w)),
    }
    out["target_ratio"] = 2.0
    return out


def _pick(grid: list[dict[str, Any]], target: float) -> tuple[dict[str, Any], str]:
    """The cheapest tolerance (fewest attempted steps) whose error meets the target, or, if
    none does, the one with the smallest error."""
    ok = [g for g in grid if g.get("error") is not None and g["error"]["max"] <= target]
    if ok:
        return min(ok, key=lambda g: g["attempted_steps"]), "matched"
    valid = [g for g in grid if g.get("error") is not None]
    return min(valid, key=lambda g: g["error"]["max"]), "closest (target not reached)"


def _peer_point(peer: JitcddeRGD, case: Case, rtol: float, atol: float, form: PeerForm,
                perturbations: list[float], v0: float) -> tuple[dict[str, Any], list[PeerRun]]:
    from jitcdde import UnsuccessfulIntegration

    runs, walls = [], []
    try:
        for d in perturbations:
            r, w, _ = timed(lambda: peer.run(case, rtol, atol, form, perturbation=d, v0=v0))
            runs.append(r)
            walls.append(w)
    except UnsuccessfulIntegration as exc:
        return {"rtol": rtol, "atol": atol, "error": None, "failed": str(exc).splitlines()[1:3]}, []
    if any(r.max_delay_seen_s >= peer.max_delay_s for r in runs):
        raise RuntimeError("the delay reached jitcdde's max_delay: raise max_delay_s")
    first = runs[0]
    return {"rtol": rtol, "atol": atol, "steps": first.steps, "attempted_steps": first.attempts,
            "wall_s_single": walls[0], "summary": first.summary()}, runs


def _exact_check(ref: RGDResult) -> dict[str, Any]:
    return {"stuck_fraction": ref.stuck_fraction, "off_bottom_fraction": ref.off_bottom_fraction,
            "regime_switches": ref.regime_switches,
            "ok": ref.stuck_fraction == 0 and ref.off_bottom_fraction == 0 and ref.regime_switches == 0}


def peer_trajectory(cfg: Config, peer: JitcddeRGD, case: Case, rtols: tuple[float, ...]) -> dict[str, Any]:
    """A case the plain delay form solves exactly (checked: the fine reference never sticks
    nor lifts off, over the whole run): accuracy of the trajectories U(t), Φ′(t) against the
    fine reference, tolerance tuning, then interleaved timing (stock jitcdde.integrate)."""
    v0 = steady_rop(case)
    whole = replace(case, settle_s=0.0)
    check = _exact_check(drilltwin_run(whole, FINE_DT_S))
    if not check["ok"]:
        raise RuntimeError(f"{case.name}: the bit sticks or lifts off ({check}); the delay form is not exact here")
    ref = drilltwin_run(case, FINE_DT_S)
    mine = drilltwin_run(case, ACCEPTED_DT_S)
    target = trajectory_error(*drilltwin_traj(mine), ref, case, v0)
    grid = []
    for rtol in rtols:
        for ratio in cfg.atol_per_rtol:
            point, runs = _peer_point(peer, case, rtol, rtol * ratio, EXACT_FORM, [case.perturbation], v0)
            if runs:
                r = runs[0]
                point["error"] = trajectory_error(r.t_s, r.depth_m, r.bit_speed_rad_s, ref, case, v0)
                point["stats_error"] = stats_error(stats_of(r), stats_of(ref))
            grid.append(point)
    best, how = _pick(grid, target["max"])
    times = _interleaved({
        "drilltwin": lambda: drilltwin_run(case, ACCEPTED_DT_S),
        "jitcdde": lambda: peer.run(case, best["rtol"], best["atol"], EXACT_FORM, v0=v0, track_extremes=False),
    }, cfg.repeats_short if case.duration_s <= 60 else cfg.repeats)
    return {"case": asdict(case), "form": asdict(EXACT_FORM), "exactness_check_fine_reference": check,
            "accuracy_measure": "max over the output grid of |U − U_ref| / max|U_ref − V0 t| and "
                                "|Φ′ − Φ′_ref| / max|Φ′_ref − Ω0| (the larger is the figure); "
                                f"reference drilltwin at dt = {FINE_DT_S} s",
            "drilltwin_error": target, "drilltwin_stats_error": stats_error(stats_of(mine), stats_of(ref)),
            "target_error": target["max"], "tolerance_grid": grid,
            "chosen": {"rtol": best["rtol"], "atol": best["atol"], "how": how, "error": best["error"]},
            "timed_peer_loop": "stock jitcdde.integrate at each output point",
            **_ratio_block(case, times)}


def peer_statistics(cfg: Config, peer: JitcddeRGD, case: Case, form: PeerForm, rtols: tuple[float, ...],
                    ensemble: int) -> dict[str, Any]:
    """The chaotic stick-slip case: window statistics (ensemble means over `ensemble`
    perturbations) against the fine reference, tolerance tuning, interleaved timing at the
    chosen tolerance and at every tolerance of the grid (the cost-accuracy curve)."""
    v0 = steady_rop(case)
    perts = ensemble_perturbations(case, ensemble)
    ref_runs = [drilltwin_run(case, FINE_DT_S, d) for d in perts]
    dt_runs = [drilltwin_run(case, ACCEPTED_DT_S, d) for d in perts]
    ref_e, dt_e = ensemble_stats(ref_runs), ensemble_stats(dt_runs)
    ref_mean = {s: ref_e[s]["mean"] for s in STATS}
    dt_err = {"single_run": stats_error(stats_of(dt_runs[0]), stats_of(ref_runs[0])),
              "ensemble_mean": stats_error({s: dt_e[s]["mean"] for s in STATS}, ref_mean)}
    key = "ensemble_mean" if ensemble > 1 else "single_run"
    target = dt_err[key]["max"]
    grid = []
    for rtol in rtols:
        for ratio in cfg.atol_per_rtol[:2]:
            point, runs = _peer_point(peer, case, rtol, rtol * ratio, form, perts, v0)
            if runs:
                pe = ensemble_stats(runs)
                point["ensemble"] = pe
                point["error_single_run"] = stats_error(stats_of(runs[0]), stats_of(ref_runs[0]))
                point["error_ensemble_mean"] = stats_error({s: pe[s]["mean"] for s in STATS}, ref_mean)
                point["error"] = point[f"error_{key}"]
            grid.append(point)
    best, how = _pick(grid, target)
    out: dict[str, Any] = {
        "case": asdict(case), "form": asdict(form), "ensemble_perturbations": perts,
        "accuracy_measure": (f"relative error of mean ROP and stick-slip severity over the window "
                             f"({'ensemble means over the perturbations' if ensemble > 1 else 'single run'}); "
                             f"reference drilltwin at dt = {FINE_DT_S} s; the figure is the larger of the two"),
        "reference_fine": ref_e, "drilltwin_accepted": dt_e, "drilltwin_error": dt_err,
        "target_error": target, "target_error_basis": key,
        "reference_summary": ref_runs[0].summary(),
    }
    if ensemble > 1:
        out["statistical_noise"] = {
            s: {"run_to_run_cv": ref_e[s]["std"] / abs(ref_e[s]["mean"]),
                "std_error_of_mean_difference": math.sqrt(ref_e[s]["std"] ** 2 + dt_e[s]["std"] ** 2)
                / math.sqrt(ensemble) / abs(ref_e[s]["mean"])} for s in STATS}
    out["tolerance_grid"] = grid
    out["chosen"] = {"rtol": best["rtol"], "atol": best["atol"], "how": how, "error": best["error"],
                     "error_single_run": best.get("error_single_run")}
    if cfg.sensitivity and form.regularised:
        sens = []
        for label, variant in (("omega_eps = omega_floor = 0.03", replace(form, omega_eps_rad_s=0.03, omega_floor_rad_s=0.03)),
                               ("omega_eps = omega_floor = 0.3", replace(form, omega_eps_rad_s=0.3, omega_floor_rad_s=0.3)),
                               ("kappa = 5", replace(form, kappa_per_s=5.0)),
                               ("kappa = 80", replace(form, kappa_per_s=80.0)),
                               ("kappa = 0 (plain delay equation)", replace(form, kappa_per_s=0.0)),
                               ("off_bottom_width = 1e-6 m", replace(form, off_bottom_width_m=1e-6))):
            point, runs = _peer_point(peer, case, best["rtol"], best["atol"], variant, perts, v0)
            if runs:
                pe = ensemble_stats(runs)
                point["error"] = stats_error({s: pe[s]["mean"] for s in STATS}, ref_mean) if ensemble > 1 \
                    else stats_error(stats_of(runs[0]), stats_of(ref_runs[0]))
            point["variant"] = label
            point["form"] = asdict(variant)
            sens.append(point)
        out["regularisation_sensitivity"] = sens
    # headline: the chosen tolerance, with the extremes tracked (the severity needs them)
    times = _interleaved({
        "drilltwin": lambda: drilltwin_run(case, ACCEPTED_DT_S),
        "jitcdde": lambda: peer.run(case, best["rtol"], best["atol"], form, v0=v0),
    }, cfg.repeats)
    out.update(_ratio_block(case, times))
    out["timed_peer_loop"] = "jitcdde.integrate's loop plus a state read per accepted step (extremes)"
    # what the per-step extreme tracking costs the peer (stock integrate, no severity)
    stock = _interleaved({
        "tracked": lambda: peer.run(case, best["rtol"], best["atol"], form, v0=v0),
        "stock": lambda: peer.run(case, best["rtol"], best["atol"], form, v0=v0, track_extremes=False),
    }, cfg.repeats_curve)
    overhead = float(np.median(stock["tracked"][0]) / np.median(stock["stock"][0]))
    out["tracking_overhead"] = {
        "tracked_wall_s": spread(stock["tracked"][0]), "stock_wall_s": spread(stock["stock"][0]),
        "ratio_tracked_over_stock": overhead,
        # drilltwin/jitcdde if the peer were charged nothing for the extremes (it then has no severity)
        "ratio_drilltwin_over_stock_jitcdde": out["ratio_drilltwin_over_jitcdde"]["of_medians"] / overhead}
    # the cost-accuracy curve: every tolerance of the grid against drilltwin, interleaved
    curve = []
    for point in grid:
        if point.get("error") is None:
            continue
        t = _interleaved({
            "drilltwin": lambda: drilltwin_run(case, ACCEPTED_DT_S),
            "jitcdde": lambda: peer.run(case, point["rtol"], point["atol"], form, v0=v0),
        }, cfg.repeats_curve)
        blk = _ratio_block(case, t)
        curve.append({"rtol": point["rtol"], "atol": point["atol"], "error": point["error"],
                      "error_single_run": point["error_single_run"],
                      "jitcdde_x_real_time": blk["jitcdde"]["x_real_time"],
                      "drilltwin_x_real_time": blk["drilltwin"]["x_real_time"],
                      "ratio_drilltwin_over_jitcdde": blk["ratio_drilltwin_over_jitcdde"]["of_medians"]})
    out["cost_accuracy_curve"] = curve
    return out


def bench_peer(cfg: Config) -> dict[str, Any]:
    """(b) jitcdde on the same equations at matched accuracy."""
    drilltwin_run(replace(STICK_SLIP, duration_s=0.5), ACCEPTED_DT_S)  # load the kernel from cache
    peer = JitcddeRGD()
    out: dict[str, Any] = {"solver": "jitcdde (adaptive Bogacki–Shampine, cubic Hermite anchors), C module via gcc",
                           "compile_s": peer.compile(), "max_delay_s": peer.max_delay_s}
    out[TRANSIENT.name] = peer_trajectory(cfg, peer, TRANSIENT, cfg.transient_rtols)
    out[STICK_SLIP.name] = peer_statistics(cfg, peer, STICK_SLIP, STICK_FORM, cfg.stick_rtols, cfg.ensemble)
    out[STABLE.name] = peer_trajectory(cfg, peer, STABLE, cfg.stable_rtols)
    return out


# ---------------------------------------------------------------------------------------------
# registry and report

BENCHMARKS: dict[str, Callable[[Config], dict[str, Any]]] = {
    "throughput": bench_throughput,
    "peer": bench_peer,
}


def _row_throughput(res: dict[str, Any]) -> list[list[Any]]:
    rows = []
    for name in (STICK_SLIP.name, STABLE.name):
        m = res[name]
        rows.append([f"(a) {name}", f"drilltwin dt={res['dt_s'] * 1e3:g} ms", fmt_x(m["x_real_time"]["median"]),
                     fmt_range(m["x_real_time"]), len(m["wall_s"]["runs"]),
                     f"ROP {m['summary']['mean_rop_m_h']:.2f} m/h, sev {m['summary']['stick_slip_severity']:.3f}",
                     ("target ≥ 5,000×" if name == STICK_SLIP.name else "reference")
                     + f"; CPU-time {fmt_x(m['x_real_time_cpu']['median'])}"])
    nc = res.get("numba_compile")
    if isinstance(nc, dict) and "first_run_s" in nc.get("cold", {}):
        rows.append(["(a) compile", "numba kernel", f"{nc['cold']['first_run_s']:.1f} s cold",
                     f"{nc['warm']['first_run_s']:.2f} s from cache", 1, "", "excluded from timings"])
    return rows


def _rows_peer(res: dict[str, Any]) -> list[list[Any]]:
    rows = [["(b) compile", "jitcdde C module", f"{res['compile_s']:.1f} s", "", 1, "", "excluded from timings"]]
    for name in (TRANSIENT.name, STICK_SLIP.name, STABLE.name):
        m = res[name]
        ch = m["chosen"]
        for solver, label, err in (("drilltwin", f"dt={ACCEPTED_DT_S * 1e3:g} ms", m["target_error"]),
                                   ("jitcdde", f"rtol={ch['rtol']:g} atol={ch['atol']:g}", ch["error"]["max"])):
            t = m[solver]
            rows.append([f"(b) {name}", f"{solver} {label}", fmt_x(t["x_real_time"]["median"]),
                         fmt_range(t["x_real_time"]), len(t["wall_s"]["runs"]), f"err {fmt_pct(err)}",
                         "" if solver == "drilltwin" else ch["how"]])
        r = m["ratio_drilltwin_over_jitcdde"]
        note = "target ≥ 2×"
        if "tracking_overhead" in m:
            note += f"; {m['tracking_overhead']['ratio_drilltwin_over_stock_jitcdde']:.2f}× if the peer's extreme tracking were free"
        rows.append([f"(b) {name}", "ratio drilltwin/jitcdde", f"{r['of_medians']:.2f}×",
                     fmt_range(r["per_pair"], lambda v: f"{v:.2f}"), len(r["per_pair"]["runs"]),
                     f"best runs {r['of_best_runs']:.2f}×, CPU time {r['of_cpu_medians']:.2f}×", note])
    return rows


def _rows_curve(res: dict[str, Any]) -> list[list[Any]]:
    m = res[STICK_SLIP.name]
    rows = []
    for c in m.get("cost_accuracy_curve", []):
        rows.append([f"{c['rtol']:g}", f"{c['atol']:g}", fmt_pct(c["error"]["max"]),
                     fmt_pct(c["error"]["mean_rop_m_s"]), fmt_pct(c["error"]["stick_slip_severity"]),
                     fmt_x(c["jitcdde_x_real_time"]["median"]), f"{c['ratio_drilltwin_over_jitcdde']:.2f}×"])
    return rows


def report(results: dict[str, Any]) -> None:
    rows: list[list[Any]] = []
    if "throughput" in results:
        rows += _row_throughput(results["throughput"])
    if "peer" in results:
        rows += _rows_peer(results["peer"])
    print_table("RGD simulator benchmark (simulated s per wall s; median, min–max over runs)",
                ["measurement", "solver / setting", "median", "min–max", "runs", "accuracy", "note"], rows)
    if "peer" in results and results["peer"][STICK_SLIP.name].get("cost_accuracy_curve"):
        m = results["peer"][STICK_SLIP.name]
        print_table(f"stick-slip: jitcdde at each tolerance (ensemble-mean error; drilltwin {fmt_pct(m['target_error'])}, "
                    f"noise σ: ROP {fmt_pct(m['statistical_noise']['mean_rop_m_s']['std_error_of_mean_difference'])}, "
                    f"severity {fmt_pct(m['statistical_noise']['stick_slip_severity']['std_error_of_mean_difference'])})"
                    if "statistical_noise" in m else "stick-slip: jitcdde at each tolerance",
                    ["rtol", "atol", "err", "err ROP", "err severity", "jitcdde ×RT", "drilltwin/jitcdde"],
                    _rows_curve(results["peer"]))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer repetitions and tolerances (smoke run)")
    ap.add_argument("--only", choices=sorted(BENCHMARKS), action="append", help="run only these benchmarks")
    ap.add_argument("--output", type=Path, help="JSON path (default out/bench/rgd.json, out/bench/rgd_quick.json with --quick)")
    args = ap.parse_args(argv)
    cfg = QUICK if args.quick else FULL
    path = args.output or results_path("rgd_quick.json" if args.quick else "rgd.json")
    machine = machine_info(("numpy", "numba", "jitcdde", "jitcxde_common", "symengine", "drilltwin"))
    config = {**asdict(cfg), "accepted_dt_s": ACCEPTED_DT_S, "fine_dt_s": FINE_DT_S,
              "threads": {k: os.environ.get(k) for k in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS")}}
    config["accepted_dt_s_in_convergence_test"] = in_test = accepted_dt_in_test()
    if in_test is not None and in_test != ACCEPTED_DT_S:
        print(f"warning: ACCEPTED_DT_S = {ACCEPTED_DT_S} here but {in_test} in {CONVERGENCE_TEST}", file=sys.stderr)
    results: dict[str, Any] = {}
    for name in args.only or list(BENCHMARKS):
        t0 = time.perf_counter()
        print(f"running {name} ...", flush=True)
        results[name] = BENCHMARKS[name](cfg)
        results[name]["benchmark_wall_s"] = time.perf_counter() - t0
        write_results(path, machine, config, results)
    report(results)
    print(f"\nwritten: {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
