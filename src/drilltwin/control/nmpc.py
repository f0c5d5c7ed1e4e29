"""NMPC auto-driller on the delay-free reduced RGD model (thesis chapter 3, its proposed cure).

The thesis's MATLAB NMPC (fmincon, single shooting on the delay model) was slower than real
time, failed with state constraints and settled at poor points because its horizon was
shorter than the string's dynamics. Here, following its conclusions:

* model: `ControlModel`, the reduced ODE (no delay, the depth of cut is a state), in scaled
  deviation coordinates; rock (ε, σ, μ) are run-time parameters;
* transcription: direct multiple shooting, one RK4 map (several sub-steps) per 0.1-s interval,
  horizon 50 intervals = 5 s > the ~3.8-s torsional period;
* stage variables z_k = (q_k, u_{k−1}) / scales (the applied input is a state, so that rate
  limits are stage constraints) and v_k = (W0, Ω0, one slack);
* cost, per stage: depth tracking ((r − ΔU)/stand)² + energy (MSI/MSI_ref)² (or MSE) of
  steady drilling at the commanded set point + vibration (the bit's departure from that
  steady drilling) + move suppression (Δu/(rate·dt))², all least squares, plus an exact L1
  penalty ρ·s on the one slack per stage, shared by the four soft constraints (each scaled to
  its own unit, so s is the largest scaled violation: an exact penalty all the same, and a
  stage of 3 rather than 6 inputs makes the QP about a third cheaper). The energy term is taken at the set point, not from the predicted
  bit state: the instantaneous MSI ∝ 1/ROP² makes the QP ill-conditioned (hpipm failed)
  whenever an estimate puts the ROP near zero;
* constraints: input bounds and rate limits (hard, linear), bit speed between a floor and a
  ceiling (no backward rotation, no overspeed), depth of cut per blade ≤ limit, surface
  torque ≤ limit (soft: slack ≥ 0 with the L1 penalty, so that no state bound can make a
  solve infeasible).

Solvers (`NMPCOptions.solver`): "rti" (default: one Gauss–Newton SQP step per control step
with a short merit line search, the QP by `casadi.conic`, hpipm by default; the functions
compiled with gcc and cached), "ipopt" and "fatrop" (warm started from the shifted solution,
or plain with warm_start=False). benchmarks/bench_nmpc.py compares them on the same states.
Every step is timed. A warm-started solve that fails (the shifted plan can be a bad
linearisation point when the estimate jumps: gaps and Jacobians of 1e8 and more) is tried
again in the same step from the measured state held over the horizon (counted as retried).
A failed solve or one past its deadline falls back to the shifted previous plan, then to a safe hold (`NMPC.safe_point`, e.g. the static optimum, approached at
the rate limits), and is counted in `NMPC.stats` and logged. After `restart_after` failures
in a row the next solve starts afresh from the state.

    nmpc = NMPC(ControlModel(case.bit, case.string, case.options), Limits(), NMPCOptions(),
                u_start=(100e3, 10.0))               # the rig's current command
    nmpc.warm_up(q_hat, target_depth_m=2020.0)       # start-up solve, before the loop closes
    plan = nmpc.step(q_hat, target_depth_m=2020.0, rock=Rock(170e6, 170e6, 0.4))
    wob_n, omega_rad_s = plan.u0
"""

from __future__ import annotations

import contextlib
import gc
import logging
import math
import time
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from . import _solvers
from .ocp_model import I_DEPTH, I_ROP, I_SPEED, ControlModel, Rock

if TYPE_CHECKING:
    from ..config.models import RigLimits

log = logging.getLogger(__name__)

NU_INPUT = 2
N_SLACK = 1
SOFT_SCALES = (1.0, 1.0, 1e-3, 1e3)  # one slack unit: bit speed floor/ceiling [rad/s], depth of cut [m], torque [N·m]
VIB_SPEED, VIB_ROP = 10.0, 0.05  # [rad/s], [m/s]: scales of the vibration residuals


def _positive(name: str, value: float) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise ValueError(f"{name} = {value!r}: must be a finite number > 0")


OWN_LIMITS = ("bit_speed_min_rad_s", "bit_speed_max_rad_s", "doc_max_m")
"""The fields of Limits that are the NMPC's, not the rig's."""


@dataclass(frozen=True)
class Limits:
    """Operating envelope [SI]. From the rig (`from_rig`, config RigLimits): surface WOB W0 [N]
    and rotary speed Ω0 [rad/s] ranges with their rate limits [N/s, rad/s²] and the surface
    torque [N·m] (the rig's less a margin). The NMPC's own: bit speed floor and ceiling [rad/s]
    (no backward rotation, no overspeed) and depth of cut per blade [m]. Defaults, for the
    controller on its own: `Limits.from_rig` of examples/thesis_8.5in.yaml (rig 300 kN, 200 rpm,
    40 kN·m, RigLimits' default ramps and floor; tests/control/test_one_source_of_limits.py
    holds them equal)."""

    wob_min_n: float = 50e3
    wob_max_n: float = 300e3
    speed_min_rad_s: float = 5.0
    speed_max_rad_s: float = 200 * 2 * math.pi / 60
    wob_rate_n_s: float = 20e3
    speed_rate_rad_s2: float = 2.0
    bit_speed_min_rad_s: float = 1.0
    bit_speed_max_rad_s: float = 30.0
    doc_max_m: float = 8e-3
    torque_max_nm: float = 40e3

    def __post_init__(self) -> None:
        for f in fields(self):
            _positive(f.name, getattr(self, f.name))
        for lo, hi in (("wob_min_n", "wob_max_n"), ("speed_min_rad_s", "speed_max_rad_s"),
                       ("bit_speed_min_rad_s", "bit_speed_max_rad_s")):
            if not getattr(self, lo) < getattr(self, hi):
                raise ValueError(f"{lo} = {getattr(self, lo)!r} must be < {hi} = {getattr(self, hi)!r}")

    @classmethod
    def from_rig(cls, rig: RigLimits, *, torque_margin: float = 0.0, **own: float) -> Limits:
        """The NMPC's view of the rig's limits (a `config` RigLimits): its WOB and rotary-speed
        ranges [N, rad/s] and ramps [N/s, rad/s²], its torque less torque_margin [-]; own: the
        NMPC's own bounds (OWN_LIMITS), default or as given."""
        rig_fields = set(own) - set(OWN_LIMITS)
        if rig_fields:
            raise ValueError(f"{', '.join(sorted(rig_fields))}: not the NMPC's own limits ({', '.join(OWN_LIMITS)}); "
                             "the rig's numbers come from the scenario's rig limits")
        return cls(rig.min_wob, rig.max_wob, rig.min_rotary_speed, rig.max_rotary_speed, rig.wob_ramp,
                   rig.rotary_ramp, torque_max_nm=rig.torque_limit(torque_margin), **own)

    def rates(self) -> np.ndarray:
        """(WOB rate [N/s], speed rate [rad/s²])."""
        return np.array([self.wob_rate_n_s, self.speed_rate_rad_s2])

    def clip_input(self, u, u_prev, dt_s: float) -> np.ndarray:
        """The input nearest u within the bounds and reachable from u_prev in dt_s [s]."""
        lo = np.maximum([self.wob_min_n, self.speed_min_rad_s], np.asarray(u_prev) - dt_s * self.rates())
        hi = np.minimum([self.wob_max_n, self.speed_max_rad_s], np.asarray(u_prev) + dt_s * self.rates())
        return np.minimum(np.maximum(np.asarray(u, float), lo), hi)


@dataclass(frozen=True)
class Weights:
    """Cost weights, all on squared residuals. depth: ((r − ΔU)/stand_m)²; energy: (E/E_ref)²
    with E the MSI (energy_kind="msi") or MSE ("mse") of steady drilling at the commanded set
    point and E_ref its value at `reference` (W0 [N], Ω0 [rad/s]); vibration: the bit's
    departure from steady drilling at the set point, ((ω − Ω0)/10 rad/s)² + ((V − V_b)/0.05
    m/s)²; move_wob/move_speed: (Δu/(rate·dt))²; slack: L1 penalty per slack unit (1 rad/s,
    1 mm, 1 kN·m)."""

    depth: float = 20.0
    energy: float = 0.05
    vibration: float = 1.0
    move_wob: float = 0.02
    move_speed: float = 0.02
    slack: float = 50.0
    stand_m: float = 30.0
    energy_kind: str = "msi"
    reference: tuple[float, float] = (150e3, 15.0)

    def __post_init__(self) -> None:
        for name in ("depth", "energy", "vibration", "move_wob", "move_speed", "slack"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} = {value!r}: must be a finite number >= 0")
        _positive("stand_m", self.stand_m)
        if self.energy_kind not in ("msi", "mse"):
            raise ValueError(f"energy_kind = {self.energy_kind!r}: valid values are 'msi', 'mse'")


@dataclass(frozen=True)
class NMPCOptions:
    """horizon: intervals of the model's dt_s; solver: "rti" | "ipopt" | "fatrop";
    qp_solver (rti): a casadi conic plugin ("hpipm", "piqp", "osqp", "qrqp", "qpoases", ...),
    qp_options merged over its defaults (e.g. {"hpipm": {"mode": "speed_abs"}});
    hessian (ipopt): "exact" | "limited-memory"; warm_start (ipopt/fatrop): start from the
    shifted solution and multipliers (False: from the measured state held constant, solver
    defaults); max_iter (ipopt/fatrop); deadline_s: a step that takes longer is rejected [s];
    startup_iterations: SQP steps of the first rti solve; line_search_halvings (rti, 0: full
    steps); restart_after: failed solves in a row after which the next starts afresh;
    codegen: compile the solver's functions with gcc (compiler_flags) into cache_dir (None:
    $DRILLTWIN_CACHE/nmpc or ~/.cache/drilltwin/nmpc), keyed by the hash of the code."""

    horizon: int = 50
    solver: str = "rti"
    qp_solver: str = "hpipm"
    qp_options: dict = field(default_factory=dict)
    hessian: str = "exact"
    warm_start: bool = True
    max_iter: int = 500
    deadline_s: float = 0.05
    startup_iterations: int = 30
    line_search_halvings: int = 4
    restart_after: int = 3
    codegen: bool = True
    compiler_flags: tuple[str, ...] = ("-O1",)
    cache_dir: Path | None = None

    def __post_init__(self) -> None:
        if int(self.horizon) < 2:
            raise ValueError(f"horizon = {self.horizon!r}: must be an integer >= 2")
        if self.solver not in _solvers.SOLVERS:
            raise ValueError(f"solver = {self.solver!r}: valid values are {sorted(_solvers.SOLVERS)}")
        if self.hessian not in ("exact", "limited-memory"):
            raise ValueError(f"hessian = {self.hessian!r}: valid values are 'exact', 'limited-memory'")
        _positive("deadline_s", self.deadline_s)
        for name in ("max_iter", "startup_iterations", "restart_after"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"{name} = {getattr(self, name)!r}: must be an integer >= 1")
        if int(self.line_search_halvings) < 0:
            raise ValueError(f"line_search_halvings = {self.line_search_halvings!r}: must be an integer >= 0")


@dataclass(frozen=True)
class Plan:
    """One NMPC step. u0: the command to apply now (W0 [N], Ω0 [rad/s]); inputs (N×2) and
    states (N+1 × nq, depth absolute [m]) of the plan; solve_time_s; status: the solver's
    word ("ok", or why it failed); fallback: None, "shifted" (previous plan used) or "hold"."""

    u0: tuple[float, float]
    inputs: np.ndarray
    states: np.ndarray
    solve_time_s: float
    status: str
    fallback: str | None
    iterations: int

    def path(self, now_s: float, dt_s: float) -> tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...]]:
        """The planned inputs over the horizon as (t [s] from now_s every dt_s, W0 [N], Ω0 [rad/s])."""
        n = len(self.inputs)
        return (tuple(now_s + dt_s * k for k in range(n)), tuple(float(u[0]) for u in self.inputs),
                tuple(float(u[1]) for u in self.inputs))


@dataclass
class NMPCStats:
    """Counts over the NMPC's life: steps, solved (accepted), failed (solver failure or
    non-finite result, after the retry), late (over the deadline), retried (warm solves that
    failed and were tried again from the state), shifted/held (fallbacks used), and every
    step's wall-clock and process CPU time [s] (on a loaded machine wall > CPU)."""

    steps: int = 0
    solved: int = 0
    failed: int = 0
    late: int = 0
    retried: int = 0
    shifted: int = 0
    held: int = 0
    solve_times_s: list[float] = field(default_factory=list)
    cpu_times_s: list[float] = field(default_factory=list)

    @property
    def rejected_fraction(self) -> float:
        """(failed + late) / steps."""
        return (self.failed + self.late) / self.steps if self.steps else 0.0

    def summary(self) -> dict[str, float]:
        out = {k: v for k, v in asdict(self).items() if not k.endswith("_times_s")}
        for prefix, times in (("", self.solve_times_s), ("cpu_", self.cpu_times_s)):
            t = np.asarray(times) * 1e3
            if t.size:
                out |= {f"{prefix}median_ms": float(np.median(t)), f"{prefix}p99_ms": float(np.percentile(t, 99)),
                        f"{prefix}max_ms": float(t.max())}
        return out | {"rejected_fraction": self.rejected_fraction}


class OCP:
    """The multiple-shooting NLP in stage order w = (z_0, v_0, z_1, v_1, ..., z_N) and
    g = (gap_0, h_0, gap_1, h_1, ...), the layout hpipm and fatrop detect. Parameters
    p = (remaining depth r [m], ε [Pa], σ [Pa], μ [-])."""

    N_PARAM = 4

    def __init__(self, model: ControlModel, limits: Limits, weights: Weights, horizon: int):
        cap = model.options.cap_m
        if not limits.doc_max_m < cap:
            raise ValueError(f"doc_max_m = {limits.doc_max_m!r}: must be below the depth-of-cut cap {cap!r} m "
                             "(the model's block feed is the uncapped steady ROP)")
        self.model, self.limits, self.weights = model, limits, weights
        self.n = int(horizon)
        self.nq = model.nq
        self.nx = model.nq + NU_INPUT
        self.nu = NU_INPUT + N_SLACK
        self.sx = np.concatenate([model.scale_q, model.scale_u])
        self.su = np.concatenate([model.scale_u, np.ones(N_SLACK)])
        self._build_stage()
        self._build_nlp()

    # -- stage functions (SX) ------------------------------------------------------------------
    def _build_stage(self) -> None:
        m, lim, wt = self.model, self.limits, self.weights
        z, v, p = ca.SX.sym("z", self.nx), ca.SX.sym("v", self.nu), ca.SX.sym("p", self.N_PARAM)
        q, u_prev = z[:self.nq] * self.sx[:self.nq], z[self.nq:] * self.sx[self.nq:]
        u, s = v[:NU_INPUT] * self.su[:NU_INPUT], v[NU_INPUT:]
        rock = p[1:]
        dt = m.dt_s
        z_next = ca.vertcat(m.step(q, u, rock) / self.sx[:self.nq], v[:NU_INPUT])
        y = dict(zip(m.outputs.name_out(), m.outputs(q, u, rock)))
        du = (u - u_prev) / (lim.rates() * dt)
        h = ca.vertcat(du,
                       (q[I_SPEED] - lim.bit_speed_min_rad_s) / SOFT_SCALES[0] + s[0],
                       (lim.bit_speed_max_rad_s - q[I_SPEED]) / SOFT_SCALES[1] + s[0],
                       (lim.doc_max_m - y["doc_per_blade_m"]) / SOFT_SCALES[2] + s[0],
                       (lim.torque_max_nm - y["surface_torque_nm"]) / SOFT_SCALES[3] + s[0])
        self.h_lb = np.array([-1.0, -1.0, 0, 0, 0, 0])
        self.h_ub = np.array([1.0, 1.0, np.inf, np.inf, np.inf, np.inf])
        kind = 0 if wt.energy_kind == "mse" else 1
        e_ref = float(m.steady_energy(wt.reference, m.rock0.vector())[kind])
        track = (p[0] - q[I_DEPTH]) / wt.stand_m

        def vibration(u_set):
            return ca.vertcat((q[I_SPEED] - u_set[1]) / VIB_SPEED, (q[I_ROP] - m.block_speed(u_set[0], u_set[1], rock)) / VIB_ROP)

        r_stage = ca.vertcat(math.sqrt(wt.depth) * track, math.sqrt(wt.energy) * m.steady_energy(u, rock)[kind] / e_ref,
                             math.sqrt(wt.vibration) * vibration(u),
                             math.sqrt(wt.move_wob) * du[0], math.sqrt(wt.move_speed) * du[1])
        r_term = ca.vertcat(math.sqrt(wt.depth) * track, math.sqrt(wt.vibration) * vibration(u_prev))
        lin = wt.slack * ca.sum1(s)
        self.stage_F = ca.Function("stage_F", [z, v, p], [z_next])
        self.stage_h = ca.Function("stage_h", [z, v, p], [h])
        self.stage_r = ca.Function("stage_r", [z, v, p], [r_stage])
        self.stage_lin = ca.Function("stage_lin", [z, v, p], [lin])
        self.term_r = ca.Function("term_r", [z, v, p], [r_term])  # v unused at the last node
        self.ng = h.shape[0]

    # -- the NLP (MX over mapped stages) ---------------------------------------------------------
    def _build_nlp(self) -> None:
        n, nx, nu = self.n, self.nx, self.nu
        self.n_w = n * (nx + nu) + nx
        w = ca.MX.sym("w", self.n_w)
        p = ca.MX.sym("p", self.N_PARAM)
        stages = ca.reshape(w[:n * (nx + nu)], nx + nu, n)
        zs, vs = stages[:nx, :], stages[nx:, :]
        z_last = w[n * (nx + nu):]
        z_next = ca.horzcat(zs[:, 1:], z_last)
        pp = ca.repmat(p, 1, n)
        gaps = z_next - self.stage_F.map(n)(zs, vs, pp)  # x_{k+1} − F(x_k, u_k): the sign fatrop requires
        hs = self.stage_h.map(n)(zs, vs, pp)
        self.g = ca.vec(ca.vertcat(gaps, hs))
        self.residual = ca.vertcat(ca.vec(self.stage_r.map(n)(zs, vs, pp)),
                                   self.term_r(z_last, ca.DM.zeros(nu), p))
        self.linear = ca.sum2(self.stage_lin.map(n)(zs, vs, pp))
        self.f = 0.5 * ca.sumsqr(self.residual) + self.linear
        self.w, self.p = w, p
        self.lbg = np.tile(np.concatenate([np.zeros(nx), self.h_lb]), n)
        self.ubg = np.tile(np.concatenate([np.zeros(nx), self.h_ub]), n)
        v_lb, v_ub = self.input_bounds()
        self._lbw = np.concatenate([np.tile(np.concatenate([np.full(nx, -np.inf), v_lb]), n), np.full(nx, -np.inf)])
        self._ubw = np.concatenate([np.tile(np.concatenate([np.full(nx, np.inf), v_ub]), n), np.full(nx, np.inf)])

    # -- numbers -------------------------------------------------------------------------------
    def input_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Bounds of a stage's scaled v = (W0, Ω0, slacks)."""
        lim = self.limits
        v_lb = np.concatenate([[lim.wob_min_n, lim.speed_min_rad_s] / self.su[:NU_INPUT], np.zeros(N_SLACK)])
        v_ub = np.concatenate([[lim.wob_max_n, lim.speed_max_rad_s] / self.su[:NU_INPUT], np.full(N_SLACK, np.inf)])
        return v_lb, v_ub

    def scaled_state(self, q: np.ndarray, u_prev) -> np.ndarray:
        """z_0 for control state q (depth shifted to 0) and the input applied last."""
        q = np.array(q, float)
        q[I_DEPTH] = 0.0
        return np.concatenate([q, u_prev]) / self.sx

    def bounds(self, z0: np.ndarray, wob_ceiling_n: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Bounds of w with the first state fixed at z0; wob_ceiling_n [N] (a supervisor's,
        below the rig's maximum) caps every stage's W0, each stage's cap no lower than the
        WOB the rate limit reaches from z0's last input by then (so the ceiling never makes
        the plan infeasible, it is approached at the ramp)."""
        lbw, ubw = self._lbw.copy(), self._ubw.copy()
        lbw[:self.nx] = ubw[:self.nx] = z0
        if wob_ceiling_n is not None:
            w_prev = z0[self.nq] * self.sx[self.nq]
            reach = w_prev - self.limits.wob_rate_n_s * self.model.dt_s * np.arange(1, self.n + 1)
            cap = np.minimum(np.maximum(wob_ceiling_n, reach), self.limits.wob_max_n) / self.su[0]
            ubw[self.nx:self.n * (self.nx + self.nu):self.nx + self.nu] = cap
        return lbw, ubw

    def initial_guess(self, z0: np.ndarray) -> np.ndarray:
        """The measured state held over the horizon, inputs held at the last command."""
        v0 = np.concatenate([z0[self.nq:] * self.sx[self.nq:] / self.su[:NU_INPUT], np.zeros(N_SLACK)])
        return np.concatenate([np.tile(np.concatenate([z0, v0]), self.n), z0])

    def shift(self, w: np.ndarray) -> np.ndarray:
        """The previous solution one interval on (the last interval repeated from z_N)."""
        k = self.nx + self.nu
        out = _shift(w, k, self.nx)
        out[(self.n - 1) * k:(self.n - 1) * k + self.nx] = w[-self.nx:]
        return out

    def shift_multipliers(self, lam: tuple[np.ndarray, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
        """(λ_g, λ_w) one interval on, as `shift`."""
        return _shift(lam[0], self.nx + self.ng, 0), _shift(lam[1], self.nx + self.nu, self.nx)

    def unpack(self, w: np.ndarray, depth0: float) -> tuple[np.ndarray, np.ndarray]:
        """(inputs N×2 [N, rad/s], states N+1 × nq [SI], depth from depth0) of a solution."""
        k = self.nx + self.nu
        stages = w[:self.n * k].reshape(self.n, k)
        z = np.vstack([stages[:, :self.nx], w[-self.nx:]]) * self.sx
        states = z[:, :self.nq].copy()
        states[:, I_DEPTH] += depth0
        return stages[:, self.nx:self.nx + NU_INPUT] * self.su[:NU_INPUT], states

    def parameters(self, remaining_m: float, rock: Rock) -> np.ndarray:
        return np.concatenate([[remaining_m], rock.vector()])


class NMPC:
    """Receding-horizon auto-driller. `step(q_hat, target_depth_m, rock)` returns a Plan;
    `stats` counts solves and fallbacks; `safe_point` (W0 [N], Ω0 [rad/s]) is where a hold
    goes (None: hold the last command); `wob_ceiling_n` [N], a supervisor's WOB cap below the
    rig's maximum (control.stick_slip_guard; None: the rig's), reaches the plan's bounds and
    the fallbacks without rebuilding the OCP."""

    def __init__(self, model: ControlModel, limits: Limits = Limits(), options: NMPCOptions = NMPCOptions(),
                 weights: Weights = Weights(), u_start: tuple[float, float] | None = None):
        self.model, self.limits, self.options, self.weights = model, limits, options, weights
        self.ocp = OCP(model, limits, weights, options.horizon)
        t0 = time.perf_counter()
        self.solver = _solvers.make(self.ocp, options)
        self.startup_s = time.perf_counter() - t0
        self.stats = NMPCStats()
        self.safe_point: tuple[float, float] | None = None
        self.wob_ceiling_n: float | None = None
        self._w: np.ndarray | None = None
        self._lam = None
        self._plan_inputs: np.ndarray | None = None
        self._since_plan = 0
        self._fresh = False
        self._failures = 0
        self._u_prev = None if u_start is None else np.asarray(u_start, float)

    def reset(self, u_applied: tuple[float, float]) -> None:
        """Forget the plan; the rig currently runs at u_applied (W0 [N], Ω0 [rad/s])."""
        self._w = self._lam = self._plan_inputs = None
        self._fresh = False
        self.note_applied(u_applied)

    def note_applied(self, u_applied: tuple[float, float]) -> None:
        """The rig runs u_applied (W0 [N], Ω0 [rad/s]), e.g. after the safety envelope changed
        the last command; the next plan's rate limits start from it."""
        u = np.asarray(u_applied, float)
        if u.shape != (2,) or not np.all(np.isfinite(u)):
            raise ValueError(f"u_applied = {u_applied!r}: expected (W0 [N], Ω0 [rad/s]), finite")
        self._u_prev = u

    def warm_up(self, q_hat: np.ndarray, target_depth_m: float, rock: Rock | None = None) -> Plan:
        """Start-up: converge the plan from q_hat before the loop closes (rti: line-search SQP;
        untimed against the deadline, not counted in `stats`). The next `step` starts from it
        without shifting. Without warm_up the first step does this inside its deadline."""
        t0 = time.perf_counter()
        res, q_hat = self._solve(q_hat, target_depth_m, rock, shift=False)
        if not (res.ok and np.all(np.isfinite(res.w))):
            raise RuntimeError(f"NMPC warm-up failed: {res.status}")
        self._w, self._lam, self._fresh = res.w, res.lam, True
        inputs, states = self.ocp.unpack(res.w, q_hat[I_DEPTH])
        return Plan(tuple(map(float, inputs[0])), inputs, states, time.perf_counter() - t0, res.status, None,
                    res.iterations)

    def step(self, q_hat: np.ndarray, target_depth_m: float, rock: Rock | None = None) -> Plan:
        """Plan from the estimated control state q_hat (see `ocp_model`) toward the target
        bit depth [m] with the rock parameters (default: the model's). solve_time_s covers
        all of this call's work except logging. Python's garbage collector is held off while
        the solver runs: a collection of the whole program's objects (tens of ms) would land
        in the solve's deadline; it runs between steps instead, in the control period's slack."""
        t0, c0 = time.perf_counter(), time.process_time()
        with _collector_paused():
            res, q_hat = self._solve(q_hat, target_depth_m, rock, shift=not self._fresh)
        self._fresh = False
        ocp, st = self.ocp, self.stats
        ok = res.ok and bool(np.all(np.isfinite(res.w)))
        late = ok and time.perf_counter() - t0 > self.options.deadline_s
        self._failures = 0 if ok else self._failures + 1
        restart = not ok and self._failures >= self.options.restart_after
        if ok:  # a late solution still seeds the next solve
            self._w, self._lam = res.w, res.lam
        elif restart:  # lost track: the next solve starts afresh from the state
            self._w = self._lam = None
        elif self._w is not None:
            self._w = ocp.shift(self._w)
            self._lam = None if self._lam is None else ocp.shift_multipliers(self._lam)
        if ok and not late:
            inputs, states = ocp.unpack(res.w, q_hat[I_DEPTH])
            self._plan_inputs, self._since_plan = inputs, 0
            u0, fallback = self.limits.clip_input(inputs[0], self._u_prev, self.model.dt_s), None
        else:
            u0, fallback = self._fallback()
            inputs, states = np.tile(u0, (ocp.n, 1)), np.full((ocp.n + 1, ocp.nq), np.nan)
        elapsed = time.perf_counter() - t0
        st.steps += 1
        st.solve_times_s.append(elapsed)
        st.cpu_times_s.append(time.process_time() - c0)
        st.solved += ok and not late
        st.late += late
        st.failed += not ok
        if fallback is None and np.any(np.abs(u0 - inputs[0]) > 1e-6 * self.limits.rates() * self.model.dt_s):
            log.warning("NMPC step %d: the plan's first input %s broke a bound or rate limit beyond the solver "
                        "tolerance; applying %s", st.steps, inputs[0], u0)
        if fallback is not None:
            log.warning("NMPC step %d: %s after %.1f ms; using the %s%s", st.steps,
                        "late" if late else f"solver failed ({res.status})", 1e3 * elapsed,
                        "shifted previous plan" if fallback == "shifted" else "safe hold",
                        "; restarting from the state next step" if restart else "")
        self._u_prev = np.asarray(u0, float)
        return Plan((float(u0[0]), float(u0[1])), inputs, states, elapsed, "late" if late else res.status,
                    fallback, res.iterations)

    def _solve(self, q_hat, target_depth_m, rock, shift: bool):
        q_hat = np.asarray(q_hat, float)
        if q_hat.shape != (self.ocp.nq,) or not np.all(np.isfinite(q_hat)):
            raise ValueError(f"q_hat = {q_hat!r}: expected {self.ocp.nq} finite numbers")
        if not (isinstance(target_depth_m, (int, float)) and math.isfinite(target_depth_m)):
            raise ValueError(f"target_depth_m = {target_depth_m!r}: must be a finite depth [m]")
        if self._u_prev is None:
            raise ValueError("the last applied input is unknown: pass u_start or call reset(u_applied)")
        rock = rock or self.model.rock0
        ocp = self.ocp
        z0 = ocp.scaled_state(q_hat, self._u_prev)
        p = ocp.parameters(target_depth_m - q_hat[I_DEPTH], rock)
        warm = self.options.warm_start and self._w is not None
        lam = None
        if warm:
            guess = ocp.shift(self._w) if shift else self._w.copy()
            if self._lam is not None:
                lam = ocp.shift_multipliers(self._lam) if shift else self._lam
        else:
            guess = ocp.initial_guess(z0)
        guess[:ocp.nx] = z0
        lbw, ubw = ocp.bounds(z0, self.wob_ceiling_n)
        res = self.solver.solve(guess, lbw, ubw, p, lam, first=self._w is None)
        if not res.ok and warm:  # the shifted plan is a bad linearisation point: try from the state held
            self.stats.retried += 1
            res = self.solver.solve(ocp.initial_guess(z0), lbw, ubw, p, None, first=False)
        return res, q_hat

    def _fallback(self) -> tuple[np.ndarray, str]:
        self._since_plan += 1
        if self._plan_inputs is not None and self._since_plan < len(self._plan_inputs):
            self.stats.shifted += 1
            u = self._plan_inputs[self._since_plan]
            return self.limits.clip_input(self._capped(u), self._u_prev, self.model.dt_s), "shifted"
        self.stats.held += 1
        target = self._u_prev if self.safe_point is None else np.asarray(self.safe_point, float)
        return self.limits.clip_input(self._capped(target), self._u_prev, self.model.dt_s), "hold"

    def _capped(self, u) -> np.ndarray:
        """u (W0 [N], Ω0 [rad/s]) with W0 at most wob_ceiling_n."""
        u = np.array(u, float)
        if self.wob_ceiling_n is not None:
            u[0] = min(u[0], self.wob_ceiling_n)
        return u


@contextlib.contextmanager
def _collector_paused():
    """Python's cyclic garbage collector off for the body (as it was after)."""
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()


def _shift(vec: np.ndarray, block: int, tail: int) -> np.ndarray:
    """Stage blocks of `block` entries moved one stage earlier, the last stage repeated; the
    final `tail` entries kept."""
    out = vec.copy()
    body = vec.size - tail
    out[:body - block] = vec[block:body]
    return out
