"""Compiled inner loop of the RGD simulator: fixed-step RK4 on thesis Eq. 3-21 with an
angle-indexed history, cubic Hermite history interpolation and located regime switches.

State y = (U, V, Φ, ω, Z, θs): bit displacement [m], bit axial speed [m/s], bit angle [rad],
bit speed [rad/s], block position [m], surface angle [rad]. The delay is never stepped as a
state: the depth of cut per blade is U(t) − U(t*) where Φ(t*) = Φ(t) − 2π/n, found in the
stored history by angle. When the bit sticks Φ stops, so the look-up angle stops too: the
stick phase is exact (the delay form dt_n/dt = 1 − Φ′(t)/Φ′(t − t_n) is singular there).

Regimes (modes): slip/stuck (no backward rotation: the bit stays at rest while the string
torque does not exceed the torque the rock resists with) and on/off bottom (d ≤ 0: no
cutting and no contact force). A switch inside a step is located by regula falsi on the
switching function and the step is split there, so the scheme keeps its order through
stick-slip cycles.

Everything here is SI. Parameters are packed in a float array (see P_* indices) so that one
compiled function serves every run. A longer array carries a torsional chain and a top drive
after the first N_PARAMS entries, and the state grows with it (`rgd_chain`); y[5] is then the
top's angle and the string above the bit is the chain's.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .rgd_model import capped_doc

# indices of the packed parameter array
P_INV_M, P_INV_I, P_KA, P_KT, P_CA, P_CT, P_A, P_N, P_L, P_XI, P_GAMMA, P_MU, P_CAP, P_WIDTH, P_DEPTH0 = range(15)
N_PARAMS = 15
# indices of the integer status array
S_HLEN, S_PTR, S_STUCK, S_ON, S_LAYER, S_EVENTS = range(6)
# indices of the accumulator array (summary indicators over the analysis window)
A_T, A_STUCK_T, A_OFF_T, A_WMAX, A_WMIN, A_PHI0, A_U0, A_STARTED = range(8)
# recorded channels (the last three: top speed [rad/s], motor torque [N·m] (NaN without a top
# drive) and the torque of the top string element [N·m])
R_T, R_U, R_V, R_PHI, R_W, R_D, R_WOB, R_TOB, R_DELAY, R_OMEGA0, R_WOB0, R_TOP_W, R_MOTOR, R_TOP_TORQUE = range(14)
N_CHANNELS = 14
# the torsional chain's parameter block after N_PARAMS and its state entries (see `rgd_chain`)
C_NODES, C_DRIVE, C_INV_J, C_TMAX, C_KP, C_KI, C_ZINV, C_TAU_INV, C_COMP, C_ARRAYS = range(10)
Y_TOP, Y_TOP_W, Y_INT, Y_TLP, Y_NODES = 5, 6, 7, 8, 9


@njit(cache=True, inline="always", error_model="numpy")
def node_angle(y, j, n):
    """Angle of node j (0: the bit, n: the top) [rad]."""
    if j == 0:
        return y[2]
    if j == n:
        return y[Y_TOP]
    return y[Y_NODES + 2 * (j - 1)]


@njit(cache=True, inline="always", error_model="numpy")
def bit_spring_torque(y, p, base):
    """Torque of the element above the bit [N·m] (drives the bit)."""
    n = int(p[base + C_NODES])
    return p[base + C_ARRAYS + n] * (node_angle(y, 1, n) - y[2])


@njit(cache=True, inline="always", error_model="numpy")
def top_torque(y, p, base):
    """Torque of the top element, what the top drive carries [N·m]."""
    n = int(p[base + C_NODES])
    return p[base + C_ARRAYS + 2 * n - 1] * (y[Y_TOP] - node_angle(y, n - 1, n))


@njit(cache=True, inline="always", error_model="numpy")
def motor_torque(y, p, base, omega0, t_top):
    """Motor torque [N·m] of the drive controller, clipped to [0, T_max], and the rate of its
    integral (0 while clipped in the error's direction: anti-windup). The reference is
    Ω0 − (T − T̄)/Z (Z-Torque; 1/Z = 0 for the other drives). With inertia compensation
    (fraction q = J_c/J of the rotor, C_COMP) the drive adds J_c·ω̇ to the PI's output u; with
    ω̇ = (T_m − T)/J that is T_m = (u − q·T)/(1 − q), and the rotor moves as one of inertia
    J − J_c under u − T."""
    ref = omega0 - (t_top - y[Y_TLP]) * p[base + C_ZINV]
    e = ref - y[Y_TOP_W]
    q = p[base + C_COMP]
    u = (p[base + C_KP] * e + p[base + C_KI] * y[Y_INT] - q * t_top) / (1.0 - q)
    t_max = p[base + C_TMAX]
    if u >= t_max:
        return t_max, (0.0 if e > 0.0 else e)
    if u <= 0.0:
        return 0.0, (0.0 if e < 0.0 else e)
    return u, e


@njit(cache=True, inline="always", error_model="numpy")
def chain_torsion(y, dy, p, base, omega0):
    """Rates of the chain nodes and the top (imposed speed or drive) into dy; returns the
    torque of the element above the bit [N·m] (the bit's own rates stay the kernel's)."""
    n = int(p[base + C_NODES])
    inv = base + C_ARRAYS
    k = inv + n
    c = k + n
    below = p[k] * (node_angle(y, 1, n) - y[2])
    bit_torque = below
    for j in range(1, n):
        i = Y_NODES + 2 * (j - 1)
        above = p[k + j] * (node_angle(y, j + 1, n) - y[i])
        dy[i] = y[i + 1]
        dy[i + 1] = (above - below - p[c + j] * y[i + 1]) * p[inv + j]
        below = above
    if p[base + C_DRIVE] == 0.0:
        dy[Y_TOP] = omega0
        dy[Y_TOP_W] = 0.0
        dy[Y_INT] = 0.0
        dy[Y_TLP] = 0.0
    else:
        u, rate = motor_torque(y, p, base, omega0, below)
        dy[Y_TOP] = y[Y_TOP_W]
        dy[Y_TOP_W] = (u - below) * p[base + C_INV_J]
        dy[Y_INT] = rate
        dy[Y_TLP] = (below - y[Y_TLP]) * p[base + C_TAU_INV]
    return bit_torque


@njit(cache=True, error_model="numpy")
def layer_index(depth_m, tops_m, hint):
    """Index of the formation layer holding depth_m (layers contiguous, sorted by top)."""
    i = hint
    while i + 1 < tops_m.size and depth_m >= tops_m[i + 1]:
        i += 1
    while i > 0 and depth_m < tops_m[i]:
        i -= 1
    return i


@njit(cache=True, error_model="numpy")
def steady_rop(p, eps, sig, wob0, omega0):
    """Steady ROP [m/s] at surface WOB wob0 [N] and speed omega0 [rad/s] with the capped
    depth of cut: solves W0 = C_a V + ξεa·n·cap(2πV/(nΩ0)) + σal (monotone in V)."""
    a = p[P_A]
    n = p[P_N]
    excess = wob0 - sig * a * p[P_L]
    if excess <= 0.0 or omega0 <= 0.0:
        return 0.0
    kc = p[P_XI] * eps * a
    # bracket: V such that the residual changes sign
    lo = 0.0
    hi = excess / (kc * 2.0 * math.pi / omega0 + p[P_CA])
    if p[P_CAP] < math.inf:
        hi = max(hi, excess / p[P_CA] if p[P_CA] > 0 else hi)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        db = 2.0 * math.pi * mid / (n * omega0)
        r = p[P_CA] * mid + kc * n * capped_doc(db, p[P_CAP], p[P_WIDTH]) - excess
        if r > 0.0:
            hi = mid
        else:
            lo = mid
        if hi - lo <= 1e-15 * hi:
            break
    return 0.5 * (lo + hi)


@njit(cache=True, inline="always", error_model="numpy")
def history_lookup(theta, h_t, h_u, h_v, h_phi, h_w, hlen, ptr):
    """U and t at the latest time the bit angle was theta: cubic Hermite in time on the
    bracketing step. Returns (u, t, ptr)."""
    j = ptr
    if j > hlen - 2:
        j = hlen - 2
    while j > 0 and h_phi[j] > theta:
        j -= 1
    while j < hlen - 2 and h_phi[j + 1] <= theta:
        j += 1
    dt = h_t[j + 1] - h_t[j]
    p0 = h_phi[j]
    p1 = h_phi[j + 1]
    m0 = h_w[j] * dt
    m1 = h_w[j + 1] * dt
    if p1 > p0:
        s = (theta - p0) / (p1 - p0)
    else:
        s = 1.0
    if s < 0.0:
        s = 0.0
    elif s > 1.0:
        s = 1.0
    for _ in range(4):  # Newton on the Hermite cubic Φ(s) = theta
        s2 = s * s
        s3 = s2 * s
        f = (2 * s3 - 3 * s2 + 1) * p0 + (s3 - 2 * s2 + s) * m0 + (-2 * s3 + 3 * s2) * p1 + (s3 - s2) * m1 - theta
        df = (6 * s2 - 6 * s) * p0 + (3 * s2 - 4 * s + 1) * m0 + (-6 * s2 + 6 * s) * p1 + (3 * s2 - 2 * s) * m1
        if df <= 0.0:
            break
        s_new = s - f / df
        if s_new < 0.0:
            s_new = 0.0
        elif s_new > 1.0:
            s_new = 1.0
        if abs(s_new - s) < 1e-14:
            s = s_new
            break
        s = s_new
    s2 = s * s
    s3 = s2 * s
    u = ((2 * s3 - 3 * s2 + 1) * h_u[j] + (s3 - 2 * s2 + s) * h_v[j] * dt
         + (-2 * s3 + 3 * s2) * h_u[j + 1] + (s3 - s2) * h_v[j + 1] * dt)
    return u, h_t[j] + s * dt, j


@njit(cache=True, inline="always", error_model="numpy")
def bit_forces(y, p, eps, sig, stuck, on_bottom, h_t, h_u, h_v, h_phi, h_w, hlen, ptr):
    """Depth of cut per blade, WOB and TOB at the bit, and the resisting torque limit.

    Returns (d_blade [m], wob [N], tob [N·m], t_star [s], ptr). In the stuck mode tob is the
    torque the rock can resist (the slip threshold)."""
    a = p[P_A]
    n = p[P_N]
    u_star, t_star, ptr = history_lookup(y[2] - 2.0 * math.pi / n, h_t, h_u, h_v, h_phi, h_w, hlen, ptr)
    d_blade = y[0] - u_star
    if not on_bottom:
        return d_blade, 0.0, 0.0, t_star, ptr
    d = n * capped_doc(d_blade, p[P_CAP], p[P_WIDTH])
    w_f = sig * a * p[P_L]
    wob = p[P_XI] * eps * a * d + w_f
    tob = 0.5 * a * a * eps * d + 0.5 * p[P_MU] * p[P_GAMMA] * a * w_f
    return d_blade, wob, tob, t_star, ptr


@njit(cache=True, inline="always", error_model="numpy")
def rhs(y, dy, wob0, omega0, vb, p, eps, sig, stuck, on_bottom, h_t, h_u, h_v, h_phi, h_w, hlen, ptr):
    """Right-hand side of Eq. 3-21 in the given mode; returns (d_blade, wob, tob, t_star,
    slip_margin, ptr) where slip_margin = string torque − rock torque at rest."""
    d_blade, wob, tob, t_star, ptr = bit_forces(y, p, eps, sig, stuck, on_bottom, h_t, h_u, h_v, h_phi, h_w, hlen, ptr)
    dy[0] = y[1]
    dy[1] = (wob0 - p[P_CA] * y[1] - p[P_KA] * (y[0] - y[4]) - wob) * p[P_INV_M]
    if p.size > N_PARAMS:
        drive = chain_torsion(y, dy, p, N_PARAMS, omega0)
    else:
        drive = -p[P_KT] * (y[2] - y[5])
        dy[5] = omega0
    if stuck:
        dy[2] = 0.0
        dy[3] = 0.0
    else:
        dy[2] = y[3]
        dy[3] = (drive - p[P_CT] * y[3] - tob) * p[P_INV_I]
    dy[4] = vb
    return d_blade, wob, tob, t_star, drive - tob, ptr


@njit(cache=True, inline="always", error_model="numpy")
def input_at(values, grid, t):
    """Linear interpolation at time t [s] of an input sampled on grid = (t_first, spacing) [s]."""
    x = (t - grid[0]) / grid[1]
    i = int(math.floor(x))
    if i < 0:
        return values[0]
    if i >= values.size - 1:
        return values[values.size - 1]
    f = x - i
    return values[i] + f * (values[i + 1] - values[i])



@njit(cache=True, inline="always", error_model="numpy")
def _surface(t, wob_in, omega_in, vb_in, grid, feed_steady, p, eps, sig, cache):
    """Surface WOB [N], speed [rad/s] and block feed velocity [m/s] at time t.
    cache = (wob0, omega0, layer-eps, vb) of the last steady-feed evaluation."""
    wob0 = input_at(wob_in, grid, t)
    omega0 = input_at(omega_in, grid, t)
    if not feed_steady:
        return wob0, omega0, input_at(vb_in, grid, t)
    if wob0 != cache[0] or omega0 != cache[1] or eps != cache[2]:
        cache[0] = wob0
        cache[1] = omega0
        cache[2] = eps
        cache[3] = steady_rop(p, eps, sig, wob0, omega0)
    return wob0, omega0, cache[3]


@njit(cache=True, error_model="numpy")
def _rk4(y0, t0, h, out, g_out, wob_in, omega_in, vb_in, grid, feed_steady, p, eps, sig, cache,
         stuck, on_bottom, h_t, h_u, h_v, h_phi, h_w, hlen, ptr, k1, k2, k3, k4, ytmp):
    """One RK4 step of length h from (t0, y0) with k1 given; writes y(t0+h) to out and the
    end-point evaluation (k1 of the next step) to g_out's slots; returns end diagnostics."""
    w0, o0, vb = _surface(t0 + 0.5 * h, wob_in, omega_in, vb_in, grid, feed_steady, p, eps, sig, cache)
    for i in range(y0.size):
        ytmp[i] = y0[i] + 0.5 * h * k1[i]
    _, _, _, _, _, ptr = rhs(ytmp, k2, w0, o0, vb, p, eps, sig, stuck, on_bottom, h_t, h_u, h_v, h_phi, h_w, hlen, ptr)
    for i in range(y0.size):
        ytmp[i] = y0[i] + 0.5 * h * k2[i]
    _, _, _, _, _, ptr = rhs(ytmp, k3, w0, o0, vb, p, eps, sig, stuck, on_bottom, h_t, h_u, h_v, h_phi, h_w, hlen, ptr)
    w1, o1, vb1 = _surface(t0 + h, wob_in, omega_in, vb_in, grid, feed_steady, p, eps, sig, cache)
    for i in range(y0.size):
        ytmp[i] = y0[i] + h * k3[i]
    _, _, _, _, _, ptr = rhs(ytmp, k4, w1, o1, vb1, p, eps, sig, stuck, on_bottom, h_t, h_u, h_v, h_phi, h_w, hlen, ptr)
    for i in range(y0.size):
        out[i] = y0[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    if stuck:
        out[3] = 0.0
    d_blade, wob, tob, t_star, margin, ptr = rhs(out, g_out, w1, o1, vb1, p, eps, sig, stuck, on_bottom,
                                                  h_t, h_u, h_v, h_phi, h_w, hlen, ptr)
    return d_blade, wob, tob, t_star, margin, w1, o1, ptr


@njit(cache=True, inline="always", error_model="numpy")
def _switch_values(y, d_blade, margin, stuck, on_bottom, g):
    """Switching functions, each positive while its mode holds: g[0] rotation, g[1] contact."""
    g[0] = -margin if stuck else y[3]
    g[1] = -d_blade if not on_bottom else d_blade


@njit(cache=True, error_model="numpy")
def _append(t, y, h_t, h_u, h_v, h_phi, h_w, status):
    """Append a point to the angle-indexed history, compacting it when full and doubling it when
    compaction frees less than a quarter (a stuck bit appends at one angle while the look-up
    stays before the stick). Returns the history arrays (new ones after growth)."""
    hlen = status[S_HLEN]
    if hlen == h_t.size:
        keep_from = max(status[S_PTR] - 2, 0)
        m = hlen - keep_from
        if 4 * m > 3 * hlen:
            size = 2 * hlen
            h_t = _grown(h_t, keep_from, m, size)
            h_u = _grown(h_u, keep_from, m, size)
            h_v = _grown(h_v, keep_from, m, size)
            h_phi = _grown(h_phi, keep_from, m, size)
            h_w = _grown(h_w, keep_from, m, size)
        else:
            h_t[:m] = h_t[keep_from:hlen]
            h_u[:m] = h_u[keep_from:hlen]
            h_v[:m] = h_v[keep_from:hlen]
            h_phi[:m] = h_phi[keep_from:hlen]
            h_w[:m] = h_w[keep_from:hlen]
        status[S_PTR] -= keep_from
        hlen = m
    h_t[hlen] = t
    h_u[hlen] = y[0]
    h_v[hlen] = y[1]
    h_phi[hlen] = y[2]
    h_w[hlen] = y[3]
    status[S_HLEN] = hlen + 1
    return h_t, h_u, h_v, h_phi, h_w


@njit(cache=True, error_model="numpy")
def _grown(a, keep_from, m, size):
    """a[keep_from:keep_from + m] at the start of a new zero array of length size."""
    out = np.zeros(size)
    out[:m] = a[keep_from:keep_from + m]
    return out


@njit(cache=True, error_model="numpy")
def integrate(y, t, n_steps, h, wob_in, omega_in, vb_in, grid, feed_steady, p, tops, eps_l, sig_l,
              h_t, h_u, h_v, h_phi, h_w, status, acc, t_settle, rec, rec_every, rec_start):
    """Advance the state y at time t by n_steps fixed steps of h [s].

    Mutates y, the history arrays, status and the accumulators; records every rec_every-th
    step into rec[rec_start:]. Returns (t, number of rows recorded, the history arrays h_t,
    h_u, h_v, h_phi, h_w: new ones if the history had to grow)."""
    k1 = np.empty(y.size)
    k2 = np.empty(y.size)
    k3 = np.empty(y.size)
    k4 = np.empty(y.size)
    ytmp = np.empty(y.size)
    y_end = np.empty(y.size)
    k_end = np.empty(y.size)
    g0 = np.empty(2)
    g1 = np.empty(2)
    cache = np.full(4, np.nan)
    n_rec = 0
    layer = status[S_LAYER]
    stuck = status[S_STUCK] != 0
    on_bottom = status[S_ON] != 0
    layer = layer_index(p[P_DEPTH0] + y[0], tops, layer)
    eps = eps_l[layer]
    sig = sig_l[layer]
    w0, o0, vb = _surface(t, wob_in, omega_in, vb_in, grid, feed_steady, p, eps, sig, cache)
    d_blade, wob, tob, t_star, margin, ptr = rhs(y, k1, w0, o0, vb, p, eps, sig, stuck, on_bottom,
                                                 h_t, h_u, h_v, h_phi, h_w, status[S_HLEN], status[S_PTR])
    for step in range(n_steps):
        t_goal = t + h
        n_switch = 0
        while True:
            remaining = t_goal - t
            _switch_values(y, d_blade, margin, stuck, on_bottom, g0)
            d_b1, wob1, tob1, ts1, m1, w1, o1, ptr = _rk4(
                y, t, remaining, y_end, k_end, wob_in, omega_in, vb_in, grid, feed_steady, p, eps, sig, cache,
                stuck, on_bottom, h_t, h_u, h_v, h_phi, h_w, status[S_HLEN], ptr, k1, k2, k3, k4, ytmp)
            _switch_values(y_end, d_b1, m1, stuck, on_bottom, g1)
            which = -1
            if n_switch < 8:
                for j in range(2):
                    if g1[j] < 0.0 and (which < 0 or g1[j] / (g0[j] - g1[j] + 1e-300) < g1[which] / (g0[which] - g1[which] + 1e-300)):
                        which = j
            h_sub = remaining
            if which >= 0:
                # locate the switch by regula falsi on the fraction s of the remaining step
                lo = 0.0
                hi = 1.0
                g_lo = g0[which]
                g_hi = g1[which]
                s = 0.0
                if g_lo > 0.0:
                    for _ in range(4):
                        s = lo + (hi - lo) * g_lo / (g_lo - g_hi)
                        d_b1, wob1, tob1, ts1, m1, w1, o1, ptr = _rk4(
                            y, t, s * remaining, y_end, k_end, wob_in, omega_in, vb_in, grid, feed_steady, p,
                            eps, sig, cache, stuck, on_bottom, h_t, h_u, h_v, h_phi, h_w, status[S_HLEN], ptr,
                            k1, k2, k3, k4, ytmp)
                        _switch_values(y_end, d_b1, m1, stuck, on_bottom, g1)
                        if g1[which] > 0.0:
                            lo = s
                            g_lo = g1[which]
                        else:
                            hi = s
                            g_hi = g1[which]
                        if (hi - lo) * remaining < 1e-12:
                            break
                    s = hi
                    d_b1, wob1, tob1, ts1, m1, w1, o1, ptr = _rk4(
                        y, t, s * remaining, y_end, k_end, wob_in, omega_in, vb_in, grid, feed_steady, p,
                        eps, sig, cache, stuck, on_bottom, h_t, h_u, h_v, h_phi, h_w, status[S_HLEN], ptr,
                        k1, k2, k3, k4, ytmp)
                else:
                    for i in range(y.size):
                        y_end[i] = y[i]
                h_sub = s * remaining
            # accept the (sub-)step
            if t >= t_settle:
                if acc[A_STARTED] == 0.0:
                    acc[A_STARTED] = 1.0
                    acc[A_PHI0] = y[2]
                    acc[A_U0] = y[0]
                    acc[A_WMAX] = y[3]
                    acc[A_WMIN] = y[3]
                acc[A_T] += h_sub
                if stuck:
                    acc[A_STUCK_T] += h_sub
                if not on_bottom:
                    acc[A_OFF_T] += h_sub
            t = t + h_sub if which >= 0 else t_goal
            for i in range(y.size):
                y[i] = y_end[i]
            if t >= t_settle and acc[A_STARTED] != 0.0:
                acc[A_WMAX] = max(acc[A_WMAX], y[3])
                acc[A_WMIN] = min(acc[A_WMIN], y[3])
            status[S_PTR] = ptr
            h_t, h_u, h_v, h_phi, h_w = _append(t, y, h_t, h_u, h_v, h_phi, h_w, status)
            ptr = status[S_PTR]
            if which < 0:
                d_blade, wob, tob, t_star, margin = d_b1, wob1, tob1, ts1, m1
                for i in range(y.size):
                    k1[i] = k_end[i]
                break
            # switch the mode and start the rest of the step from the switch point
            n_switch += 1
            status[S_EVENTS] += 1
            if which == 0:
                stuck = not stuck
                if stuck:
                    y[3] = 0.0
            else:
                on_bottom = not on_bottom
            w0, o0, vb = _surface(t, wob_in, omega_in, vb_in, grid, feed_steady, p, eps, sig, cache)
            d_blade, wob, tob, t_star, margin, ptr = rhs(y, k1, w0, o0, vb, p, eps, sig, stuck, on_bottom,
                                                         h_t, h_u, h_v, h_phi, h_w, status[S_HLEN], ptr)
            if t_goal - t <= 1e-15:
                break
        new_layer = layer_index(p[P_DEPTH0] + y[0], tops, layer)
        if new_layer != layer:  # the rock changes at the end of the step it is reached in
            layer = new_layer
            eps = eps_l[layer]
            sig = sig_l[layer]
            w0, o0, vb = _surface(t, wob_in, omega_in, vb_in, grid, feed_steady, p, eps, sig, cache)
            d_blade, wob, tob, t_star, margin, ptr = rhs(y, k1, w0, o0, vb, p, eps, sig, stuck, on_bottom,
                                                         h_t, h_u, h_v, h_phi, h_w, status[S_HLEN], ptr)
        if rec_every > 0 and (step + 1) % rec_every == 0 and rec_start + n_rec < rec.shape[0]:
            r = rec_start + n_rec
            rec[r, R_T] = t
            rec[r, R_U] = y[0]
            rec[r, R_V] = y[1]
            rec[r, R_PHI] = y[2]
            rec[r, R_W] = y[3]
            rec[r, R_D] = p[P_N] * capped_doc(d_blade, p[P_CAP], p[P_WIDTH]) if on_bottom else 0.0
            rec[r, R_WOB] = wob
            rec[r, R_DELAY] = t - t_star
            rec[r, R_OMEGA0] = input_at(omega_in, grid, t)
            rec[r, R_WOB0] = input_at(wob_in, grid, t)
            if p.size > N_PARAMS:
                rec[r, R_TOB] = bit_spring_torque(y, p, N_PARAMS) if stuck else tob
                rec[r, R_TOP_TORQUE] = top_torque(y, p, N_PARAMS)
                if p[N_PARAMS + C_DRIVE] != 0.0:
                    rec[r, R_TOP_W] = y[Y_TOP_W]
                    rec[r, R_MOTOR] = motor_torque(y, p, N_PARAMS, rec[r, R_OMEGA0], rec[r, R_TOP_TORQUE])[0]
                else:
                    rec[r, R_TOP_W] = rec[r, R_OMEGA0]
            else:
                rec[r, R_TOB] = -p[P_KT] * (y[2] - y[5]) if stuck else tob
                rec[r, R_TOP_TORQUE] = p[P_KT] * (y[5] - y[2])
                rec[r, R_TOP_W] = rec[r, R_OMEGA0]
            n_rec += 1
    status[S_PTR] = ptr
    status[S_STUCK] = 1 if stuck else 0
    status[S_ON] = 1 if on_bottom else 0
    status[S_LAYER] = layer
    return t, n_rec, h_t, h_u, h_v, h_phi, h_w
