"""Torsional chain and top drive inside the RGD kernel (`rgd_kernel`): the bit hangs from a chain
of lumped inertias (`physics.torsional_chain.TorsionalString`) whose top is either an imposed
speed (the thesis's ideally stiff drive) or a top-drive rotor under its drive controller
(`top_drive.TopDrive`). The axial part, the bit-rock law and the delay stay the kernel's.

State layout with a chain (the first six entries keep their meaning in `rgd_kernel`):
    y[0:5] U, V, Φ, ω, Z;  y[5] angle of the top [rad];  y[6] top-drive speed [rad/s];
    y[7] the speed PI's integral ∫e dt [rad];  y[8] the Z-Torque torque low pass T̄ [N·m];
    y[9 + 2(j−1)], y[10 + 2(j−1)] angle [rad] and speed [rad/s] of chain node j = 1 … n−1.
Node 0 is the bit (its inertia and damper go to the kernel's P_INV_I and P_CT); element j joins
node j and node j+1, node n being the top. The chain's parameters follow the kernel's at
index `base` (C_* offsets). The compiled part (the chain's rates, the drive law) lives in
`rgd_kernel` with these offsets, so that numba's cache, kept per source file, recompiles the
kernel whenever any of it changes. Units SI.
"""

from __future__ import annotations

import numpy as np

from ..physics.torsional_chain import TorsionalString
from . import rgd_kernel as K
from .rgd_kernel import (C_ARRAYS, C_COMP, C_DRIVE, C_INV_J, C_KI, C_KP, C_NODES, C_TAU_INV, C_TMAX, C_ZINV, Y_INT,
                         Y_NODES, Y_TLP, Y_TOP_W)
from .top_drive import DriveKind, TopDrive


def state_size(nodes: int) -> int:
    """Length of the kernel state for a chain of `nodes` nodes (bit included)."""
    return Y_NODES + 2 * (nodes - 1)


def pack(string: TorsionalString, drive: TopDrive | None) -> np.ndarray:
    """The chain's parameter block (appended to the kernel's): node count, drive flag and
    gains, then 1/J, k and c per node (the top node's half segment added to the rotor)."""
    n = string.nodes
    head = np.zeros(C_ARRAYS)
    head[C_NODES] = n
    if drive is not None:
        head[C_DRIVE] = 1.0
        rotor = drive.inertia_kg_m2 + string.top_inertia_kg_m2
        head[C_INV_J] = 1.0 / rotor
        head[C_COMP] = drive.inertia_compensation_kg_m2 / rotor
        head[C_TMAX] = drive.max_torque_nm
        head[C_KP] = drive.kp_nms
        head[C_KI] = drive.ki_nm_rad
        if drive.kind is DriveKind.ZTORQUE:
            head[C_ZINV] = 1.0 / drive.impedance_nms
            head[C_TAU_INV] = 1.0 / drive.torque_filter_s
    inertia = np.asarray(string.inertia_kg_m2, float)
    return np.concatenate([head, 1.0 / inertia, np.asarray(string.stiffness_nm_rad, float),
                           np.asarray(string.damping_nms, float)])


def steady_state(block: np.ndarray, bit_damping_nms: float, tob_nm: float, omega_rad_s: float) -> np.ndarray:
    """Steady rotation at Ω0 [rad/s] with torque on bit T0 [N·m] and the top at angle 0: the
    state entries y[5:] followed by one more element, the bit's angle (its twist Φs) [rad].
    Element j carries T0 and the dampers of the nodes below it; the drive's integral holds
    the surface torque. Refuses a surface torque above the drive's limit."""
    n = int(block[C_NODES])
    k = block[C_ARRAYS + n:C_ARRAYS + 2 * n]
    c = block[C_ARRAYS + 2 * n:C_ARRAYS + 3 * n].copy()
    c[0] = bit_damping_nms
    torque = tob_nm + omega_rad_s * np.cumsum(c)
    angle = np.zeros(n + 1)                                 # node angles, top (node n) at 0
    for j in range(n - 1, -1, -1):
        angle[j] = angle[j + 1] - torque[j] / k[j]
    tail = np.zeros(state_size(n) - 5)
    tail[Y_TOP_W - 5] = omega_rad_s
    top_torque = float(torque[-1])
    if block[C_DRIVE]:
        if top_torque > block[C_TMAX]:
            raise ValueError(f"the steady surface torque {top_torque:.6g} N·m exceeds the top drive's "
                             f"max_torque_nm = {block[C_TMAX]:.6g} N·m")
        tail[Y_INT - 5] = top_torque / block[C_KI]     # u = T0, so T_m = T0 with or without compensation
        tail[Y_TLP - 5] = top_torque
    for j in range(1, n):
        tail[Y_NODES - 5 + 2 * (j - 1)] = angle[j]
        tail[Y_NODES - 4 + 2 * (j - 1)] = omega_rad_s
    return np.concatenate([tail, [angle[0]]])


def torsional_modes(string: TorsionalString, drive: TopDrive | None, omega_rad_s: float) -> np.ndarray:
    """Oscillatory modes of the chain and its top with the bit off bottom (no torque on it),
    linearised about steady rotation at Ω0 [rad/s] by central differences of the kernel's own
    rates (torque limit not reached): rows (frequency |λ| [rad/s], damping ratio −Re λ/|λ| [-]),
    sorted by frequency, complex pairs once."""
    block = pack(string, drive)
    p = np.concatenate([np.zeros(K.N_PARAMS), block])
    bit_damping, bit_inv = float(string.damping_nms[0]), 1.0 / float(string.inertia_kg_m2[0])
    tail = steady_state(block, bit_damping, 0.0, omega_rad_s)
    y0 = np.concatenate([[0.0, 0.0, tail[-1], omega_rad_s, 0.0], tail[:-1]])
    idx = [2, 3] + list(range(5, y0.size))

    def rates(y: np.ndarray) -> np.ndarray:
        dy = np.zeros(y.size)
        torque = K.chain_torsion(y, dy, p, K.N_PARAMS, omega_rad_s)
        dy[2], dy[3] = y[3], (torque - bit_damping * y[3]) * bit_inv
        return dy[idx]

    jac = np.empty((len(idx), len(idx)))
    for col, i in enumerate(idx):
        step = 1e-6 * max(1.0, abs(y0[i]))
        up, down = y0.copy(), y0.copy()
        up[i] += step
        down[i] -= step
        jac[:, col] = (rates(up) - rates(down)) / (2 * step)
    eig = np.linalg.eigvals(jac)
    osc = eig[eig.imag > 1e-9 * np.max(np.abs(eig))]
    rows = np.column_stack([np.abs(osc), -osc.real / np.abs(osc)])
    return rows[np.argsort(rows[:, 0])]
