"""The RGD drilling simulator: thesis Eq. 3-21 with the state-dependent delay, solved by a
compiled fixed-step RK4 scheme with an angle-indexed history (see `rgd_kernel`).

    sim = RGDSimulator(bit, string, wob_n=150e3, omega_rad_s=15.0)
    result = sim.run(30.0)
    result.mean_rop_m_s, result.stick_slip_severity

Surface inputs may be constants, functions of time [s] or a controller called at a fixed
interval with the latest measurements. The formation may change with bit depth.

Optionally the string above the bit is a torsional chain (`chain=`, a
`physics.torsional_chain.TorsionalString`) and its top a top drive under its controller
(`top_drive=`, a `top_drive.TopDrive`); the speed input is then the drive's set point. The
axial part, the bit-rock law and the delay are unchanged, and so is the public state `y`
(U, V, Φ, ω, Z, θ_top): y[5] is the top's angle, `string.k_torsion_nm_rad` the whole string's
stiffness.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..physics.bit_rock import BitRock
from ..physics.drillstring import LumpedString
from ..physics.torsional_chain import TorsionalString
from . import rgd_chain as C
from . import rgd_kernel as K
from .rgd_model import RGDOptions
from .top_drive import TopDrive

Schedule = float | Callable[[np.ndarray], np.ndarray]
Controller = Callable[["Measurement"], tuple[float, float]]


@dataclass(frozen=True)
class Layers:
    """Piecewise-constant rock by depth: tops_m sorted [m], epsilon_pa and sigma_pa [Pa]."""

    tops_m: np.ndarray
    epsilon_pa: np.ndarray
    sigma_pa: np.ndarray

    @classmethod
    def uniform(cls, bit: BitRock) -> "Layers":
        return cls(np.array([-math.inf]), np.array([bit.epsilon_pa]), np.array([bit.sigma_pa]))

    def __post_init__(self) -> None:
        tops = np.asarray(self.tops_m, float)
        if tops.ndim != 1 or tops.size == 0 or np.any(np.diff(tops) <= 0):
            raise ValueError(f"tops_m = {self.tops_m!r}: must be a non-empty strictly increasing list of depths")
        for name in ("epsilon_pa", "sigma_pa"):
            values = np.asarray(getattr(self, name), float)
            if values.shape != tops.shape or not np.all(values > 0):
                raise ValueError(f"{name} = {values!r}: one positive value [Pa] per layer top is needed")

    def at(self, depth_m: float) -> tuple[float, float]:
        """(ε, σ) [Pa] of the layer holding depth_m."""
        i = max(int(np.searchsorted(self.tops_m, depth_m, side="right")) - 1, 0)
        return float(self.epsilon_pa[i]), float(self.sigma_pa[i])


@dataclass(frozen=True)
class Measurement:
    """What a controller sees at time t_s: bit depth [m], ROP [m/s], bit speed [rad/s],
    WOB [N] and TOB [N·m] at the bit, and the current surface set points."""

    t_s: float
    depth_m: float
    rop_m_s: float
    bit_speed_rad_s: float
    wob_n: float
    tob_nm: float
    surface_wob_n: float
    surface_speed_rad_s: float


@dataclass(frozen=True)
class RGDResult:
    """Time series [SI] and summary indicators of one run (over t >= settle_s); top_speed_rad_s,
    motor_torque_nm (NaN without a top drive) and top_torque_nm: the top of the string."""

    t_s: np.ndarray
    depth_m: np.ndarray
    rop_m_s: np.ndarray
    bit_angle_rad: np.ndarray
    bit_speed_rad_s: np.ndarray
    surface_speed_rad_s: np.ndarray
    surface_wob_n: np.ndarray
    wob_n: np.ndarray
    tob_nm: np.ndarray
    depth_of_cut_m: np.ndarray
    delay_s: np.ndarray
    bit_area_m2: float
    settle_s: float
    mean_rop_m_s: float
    mean_bit_speed_rad_s: float
    stick_slip_severity: float
    stuck_fraction: float
    off_bottom_fraction: float
    regime_switches: int
    steps: int
    top_speed_rad_s: np.ndarray | None = None
    motor_torque_nm: np.ndarray | None = None
    top_torque_nm: np.ndarray | None = None

    @property
    def mse_pa(self) -> np.ndarray:
        """Teale MSE at the bit, W/A + ωT/(A·ROP) [Pa]; NaN where the bit does not advance."""
        with np.errstate(divide="ignore", invalid="ignore"):
            mse = self.wob_n / self.bit_area_m2 + self.bit_speed_rad_s * self.tob_nm / (self.bit_area_m2 * self.rop_m_s)
        return np.where(self.rop_m_s > 0, mse, np.nan)

    @property
    def msi_pa_s_m(self) -> np.ndarray:
        """Mechanical specific impulse MSE/ROP [N·s/m³]; NaN where the bit does not advance."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(self.rop_m_s > 0, self.mse_pa / self.rop_m_s, np.nan)

    def summary(self) -> dict[str, float]:
        return {
            "mean_rop_m_s": self.mean_rop_m_s,
            "mean_rop_m_h": self.mean_rop_m_s * 3600.0,
            "mean_bit_speed_rad_s": self.mean_bit_speed_rad_s,
            "stick_slip_severity": self.stick_slip_severity,
            "stuck_fraction": self.stuck_fraction,
            "off_bottom_fraction": self.off_bottom_fraction,
            "regime_switches": float(self.regime_switches),
            "depth_drilled_m": float(self.depth_m[-1] - self.depth_m[0]) if self.depth_m.size else 0.0,
        }

    def to_frame(self):
        """The time series as a pandas DataFrame (pandas imported on demand)."""
        import pandas as pd

        return pd.DataFrame({
            "t_s": self.t_s, "depth_m": self.depth_m, "rop_m_s": self.rop_m_s,
            "bit_speed_rad_s": self.bit_speed_rad_s, "surface_speed_rad_s": self.surface_speed_rad_s,
            "surface_wob_n": self.surface_wob_n, "wob_n": self.wob_n, "tob_nm": self.tob_nm,
            "depth_of_cut_m": self.depth_of_cut_m, "delay_s": self.delay_s,
            "mse_pa": self.mse_pa, "msi_pa_s_m": self.msi_pa_s_m,
        })


def _pack(bit: BitRock, string: LumpedString, options: RGDOptions, start_depth_m: float,
          chain: TorsionalString | None = None, top_drive: TopDrive | None = None) -> np.ndarray:
    """The kernel's parameters; with a chain, its block follows and the bit's inertia, damper and
    spring are the chain's bottom node and element."""
    p = np.empty(K.N_PARAMS)
    p[K.P_INV_M] = 1.0 / string.mass_kg
    p[K.P_INV_I] = 1.0 / string.inertia_kg_m2
    p[K.P_KA] = string.k_axial_n_m
    p[K.P_KT] = string.k_torsion_nm_rad
    p[K.P_CA] = string.c_axial_ns_m + options.extra_c_axial_ns_m
    p[K.P_CT] = string.c_torsion_nms + options.extra_c_torsion_nms
    if chain is not None:
        p[K.P_INV_I] = 1.0 / chain.inertia_kg_m2[0]
        p[K.P_KT] = chain.stiffness_nm_rad[0]
        p[K.P_CT] = chain.damping_nms[0] + options.extra_c_torsion_nms
    p[K.P_A] = bit.radius_m
    p[K.P_N] = bit.blades
    p[K.P_L] = bit.wear_flat_m
    p[K.P_XI] = bit.xi
    p[K.P_GAMMA] = bit.gamma
    p[K.P_MU] = bit.mu
    p[K.P_CAP] = options.cap_m
    p[K.P_WIDTH] = options.doc_cap_width_m
    p[K.P_DEPTH0] = start_depth_m
    return p if chain is None else np.concatenate([p, C.pack(chain, top_drive)])


def _lumped_chain(string: LumpedString) -> TorsionalString:
    """The one-lump string as a chain of one node (for a top drive over the RGD string)."""
    return TorsionalString(np.array([string.inertia_kg_m2]), np.array([string.k_torsion_nm_rad]),
                           np.array([string.c_torsion_nms]), 0.0)


def _check_positive(name: str, value: float) -> float:
    value = float(value)
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name} = {value!r}: must be a finite number > 0")
    return value


class RGDSimulator:
    """Fixed-step simulator of the coupled axial-torsional RGD model (thesis Eq. 3-21).

    It starts from steady drilling at (wob_n [N], omega_rad_s [rad/s]) with a steady history
    before t = 0 (Eq. 3-22 to 3-24, with the depth-of-cut cap), optionally perturbing the bit
    speed by the fraction `perturbation`. The block is fed at the steady ROP of the current
    set point and rock, so that at steady state the bit carries the surface WOB.

    chain: the torsional string above the bit (default: the lumped string's single spring);
    its series stiffness must be the string's K_t within 1e-6 (the surface-torque reading
    K_t·(θ_top − Φ) stays the whole string's twist). top_drive: the drive at its top (default:
    the imposed speed of the thesis); without a chain it drives the lumped string.
    """

    def __init__(self, bit: BitRock, string: LumpedString, wob_n: float, omega_rad_s: float, *,
                 dt_s: float = 1e-3, options: RGDOptions = RGDOptions(), layers: Layers | None = None,
                 start_depth_m: float = 0.0, perturbation: float = 0.0, settle_s: float = 0.0,
                 record_every: int = 1, chain: TorsionalString | None = None, top_drive: TopDrive | None = None):
        self.bit, self.string, self.options = bit, string, options
        if top_drive is not None and chain is None:
            chain = _lumped_chain(string)
        if chain is not None and not math.isclose(chain.series_stiffness_nm_rad, string.k_torsion_nm_rad, rel_tol=1e-6):
            raise ValueError(f"chain: its series stiffness {chain.series_stiffness_nm_rad:.9g} N·m/rad must equal the "
                             f"string's k_torsion_nm_rad = {string.k_torsion_nm_rad:.9g} N·m/rad (rel. 1e-6)")
        self.chain, self.top_drive = chain, top_drive
        self.dt_s = _check_positive("dt_s", dt_s)
        if not 1 <= int(record_every):
            raise ValueError(f"record_every = {record_every!r}: must be an integer >= 1")
        if not (math.isfinite(perturbation) and -1.0 < perturbation < 1.0):
            raise ValueError(f"perturbation = {perturbation!r}: valid range is -1 < δ < 1 (fraction of bit speed)")
        self.record_every = int(record_every)
        self.settle_s = float(settle_s)
        self.layers = layers or Layers.uniform(bit)
        self.params = _pack(bit, string, options, start_depth_m, chain, top_drive)
        self.start_depth_m = float(start_depth_m)
        self.t_s = 0.0
        self._wob = _check_positive("wob_n", wob_n)
        self._omega = _check_positive("omega_rad_s", omega_rad_s)
        self._init_state(perturbation)

    def _steady(self) -> tuple[float, float, float, np.ndarray]:
        """(V0 [m/s], twist [rad], delay [s], state entries from y[5] on) of steady drilling at
        the initial set point."""
        eps, sig = self.layers.at(self.start_depth_m)
        v0 = K.steady_rop(self.params, eps, sig, self._wob, self._omega)
        if v0 <= 0:
            raise ValueError(f"wob_n = {self._wob!r} N: no steady cutting, the contact force σal = "
                             f"{sig * self.bit.radius_m * self.bit.wear_flat_m:.6g} N must be exceeded")
        p = self.params
        d = 2 * math.pi * v0 / self._omega
        tob = 0.5 * p[K.P_A] ** 2 * eps * d + 0.5 * p[K.P_MU] * p[K.P_GAMMA] * p[K.P_A] ** 2 * sig * p[K.P_L]
        if self.chain is None:
            twist, tail = -(tob + p[K.P_CT] * self._omega) / p[K.P_KT], np.array([0.0])
        else:
            tail = C.steady_state(p[K.N_PARAMS:], p[K.P_CT], tob, self._omega)
            twist, tail = float(tail[-1]), tail[:-1]
        return v0, twist, 2 * math.pi / (self.bit.blades * self._omega), tail

    def _init_state(self, perturbation: float) -> None:
        v0, twist, delay, tail = self._steady()
        h = self.dt_s
        n_pre = int(math.ceil(1.5 * delay / h)) + 4
        capacity = max(4 * n_pre, 4096)
        t_pre = np.arange(-n_pre, 1) * h
        self.h_t = np.zeros(capacity)
        self.h_u = np.zeros(capacity)
        self.h_v = np.zeros(capacity)
        self.h_phi = np.zeros(capacity)
        self.h_w = np.zeros(capacity)
        m = t_pre.size
        self.h_t[:m] = t_pre
        self.h_u[:m] = v0 * t_pre
        self.h_v[:m] = v0
        self.h_phi[:m] = self._omega * t_pre + twist
        self.h_w[:m] = self._omega
        self.status = np.zeros(6, np.int64)
        self.status[K.S_HLEN] = m
        self.status[K.S_PTR] = 0
        self.status[K.S_ON] = 1
        self.state = np.concatenate([[0.0, v0, twist, self._omega * (1.0 + perturbation), 0.0], tail])
        self.acc = np.zeros(8)

    @property
    def y(self) -> np.ndarray:
        """(U, V, Φ, ω, Z, θ_top) [m, m/s, rad, rad/s, m, rad]: a view of the first entries of
        the kernel state (all of it without a chain)."""
        return self.state[:6]

    @property
    def top_speed_rad_s(self) -> float:
        """The top's rotary speed now [rad/s]: the drive's rotor, or the imposed set point."""
        return float(self.state[C.Y_TOP_W]) if self.top_drive is not None else self._omega

    @property
    def surface_torque_nm(self) -> float:
        """Torque in the top string element now [N·m] (the lumped string: K_t·(θ_top − Φ))."""
        if self.chain is None:
            return float(self.string.k_torsion_nm_rad * (self.state[5] - self.state[2]))
        n = self.chain.nodes
        below = self.state[2] if n == 1 else self.state[C.Y_NODES + 2 * (n - 2)]
        return float(self.chain.stiffness_nm_rad[-1] * (self.state[5] - below))

    def measurement(self) -> Measurement:
        """The plant's current outputs (bit forces from the latest recorded row)."""
        last = getattr(self, "_last_row", None)
        wob, tob = (last[K.R_WOB], last[K.R_TOB]) if last is not None else (self._wob, math.nan)
        return Measurement(self.t_s, self.start_depth_m + self.y[0], self.y[1], self.y[3], wob, tob,
                           self._wob, self._omega)

    def _advance(self, n_steps: int, wob: Schedule, omega: Schedule, block: Schedule | None,
                 rec: np.ndarray, row: int) -> int:
        """Run n_steps with the given schedules, recording from row; returns rows written."""
        h = self.dt_s
        times = self.t_s + np.arange(2 * n_steps + 1) * (0.5 * h)
        wob_in = _sample("wob_n", wob, times)
        omega_in = _sample("omega_rad_s", omega, times)
        block_in = wob_in if block is None else _sample("block_speed_m_s", block, times, allow_zero=True)
        t_end, n_rec, self.h_t, self.h_u, self.h_v, self.h_phi, self.h_w = K.integrate(
            self.state, self.t_s, n_steps, h, wob_in, omega_in, block_in, (times[0], 0.5 * h), block is None, self.params,
            self.layers.tops_m, self.layers.epsilon_pa, self.layers.sigma_pa,
            self.h_t, self.h_u, self.h_v, self.h_phi, self.h_w, self.status, self.acc,
            self.settle_s, rec, self.record_every, row)
        self.t_s = t_end
        self._wob, self._omega = float(wob_in[-1]), float(omega_in[-1])
        if n_rec:
            self._last_row = rec[row + n_rec - 1].copy()
        if not np.all(np.isfinite(self.state)):
            raise FloatingPointError(f"the simulation diverged near t = {self.t_s:.6g} s (state {self.state})")
        return n_rec

    def run(self, duration_s: float, wob_n: Schedule | None = None, omega_rad_s: Schedule | None = None,
            controller: Controller | None = None, control_interval_s: float = 1.0,
            block_speed_m_s: Schedule | None = None,
            progress: Callable[[float], None] | None = None) -> RGDResult:
        """Simulate duration_s [s] further and return the result of this run.

        wob_n, omega_rad_s: constants or functions of an array of times [s] (default: hold the
        current set point). controller: called every control_interval_s with a Measurement,
        returns the next (wob_n, omega_rad_s), held until its next call.
        block_speed_m_s: the block's feed velocity (default: the steady ROP of the current
        set point and rock, i.e. the driller holds the WOB).
        progress: called with the fraction done after each chunk."""
        duration_s = _check_positive("duration_s", duration_s)
        n_total = int(round(duration_s / self.dt_s))
        if controller is not None:
            chunk = max(int(round(_check_positive("control_interval_s", control_interval_s) / self.dt_s)), 1)
        else:
            chunk = max(int(round(1.0 / self.dt_s)), 1) if progress else n_total
        wob = self._wob if wob_n is None else wob_n
        omega = self._omega if omega_rad_s is None else omega_rad_s
        rec = np.full((n_total // self.record_every + 1, K.N_CHANNELS), np.nan)
        acc_before = self.acc.copy()
        events_before = int(self.status[K.S_EVENTS])
        rows, done = 0, 0
        while done < n_total:
            if controller is not None:
                wob, omega = controller(self.measurement())
                _check_positive("controller wob_n", wob)
                _check_positive("controller omega_rad_s", omega)
            n = min(chunk, n_total - done)
            rows += self._advance(n, wob, omega, block_speed_m_s, rec, rows)
            done += n
            if progress:
                progress(done / n_total)
        return self._result(rec[:rows], acc_before, events_before, n_total)

    def _result(self, rec: np.ndarray, acc_before: np.ndarray, events_before: int, steps: int) -> RGDResult:
        acc = self.acc
        window = acc[K.A_T] - (acc_before[K.A_T] if acc_before[K.A_STARTED] else 0.0)
        if acc[K.A_STARTED] and window > 0:
            phi0 = acc[K.A_PHI0] if not acc_before[K.A_STARTED] else acc_before[K.A_PHI0]
            u0 = acc[K.A_U0] if not acc_before[K.A_STARTED] else acc_before[K.A_U0]
            mean_w = (self.y[2] - phi0) / acc[K.A_T]
            mean_rop = (self.y[0] - u0) / acc[K.A_T]
            severity = (acc[K.A_WMAX] - acc[K.A_WMIN]) / (2 * mean_w) if mean_w > 0 else math.inf
            stuck = acc[K.A_STUCK_T] / acc[K.A_T]
            off = acc[K.A_OFF_T] / acc[K.A_T]
        else:
            mean_w = mean_rop = severity = stuck = off = math.nan
        c = rec.T
        return RGDResult(
            t_s=c[K.R_T], depth_m=self.start_depth_m + c[K.R_U], rop_m_s=c[K.R_V], bit_angle_rad=c[K.R_PHI],
            bit_speed_rad_s=c[K.R_W], surface_speed_rad_s=c[K.R_OMEGA0], surface_wob_n=c[K.R_WOB0],
            wob_n=c[K.R_WOB], tob_nm=c[K.R_TOB], depth_of_cut_m=c[K.R_D], delay_s=c[K.R_DELAY],
            bit_area_m2=math.pi * self.bit.radius_m ** 2, settle_s=self.settle_s,
            mean_rop_m_s=float(mean_rop), mean_bit_speed_rad_s=float(mean_w),
            stick_slip_severity=float(severity), stuck_fraction=float(stuck), off_bottom_fraction=float(off),
            regime_switches=int(self.status[K.S_EVENTS]) - events_before, steps=steps,
            top_speed_rad_s=c[K.R_TOP_W], motor_torque_nm=c[K.R_MOTOR], top_torque_nm=c[K.R_TOP_TORQUE])


def _sample(name: str, schedule: Schedule, times: np.ndarray, allow_zero: bool = False) -> np.ndarray:
    """Sample a constant or a function of time on the kernel's half-step grid, refusing NaN
    and non-positive (or, with allow_zero, negative) values."""
    if callable(schedule):
        values = np.asarray(schedule(times), float)
        if values.shape == ():
            values = np.full(times.shape, float(values))
    else:
        values = np.full(times.shape, float(schedule))
    if values.shape != times.shape:
        raise ValueError(f"{name}: the schedule returned shape {values.shape}, expected {times.shape}")
    bad = ~(np.isfinite(values) & ((values >= 0) if allow_zero else (values > 0)))
    if bad.any():
        i = int(np.argmax(bad))
        bound = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"{name} = {values[i]!r} at t = {times[i]:.6g} s: must be a finite number {bound}")
    return values
