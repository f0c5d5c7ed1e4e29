"""Top-drive models for the RGD plant: a rotor of inertia J driven by a motor whose torque, limited
to [0, T_max], a drive controller computes from the speed set point and the drive's measurements.

The rotor carries the top of the string: J·ω̇ = T_m − T, T the torque of the top string element.
Three drives, each a speed PI controller T_m = K_p·e + K_i·∫e dt on the error e = ω_ref − ω:
- STIFF: ω_ref = Ω0, high gains K_p = J·ω_b, K_i = J·ω_b²/4 (a critically damped speed loop of
  bandwidth ω_b): the imposed speed of the thesis, up to the loop's finite stiffness.
- SOFT (Kyllingstad & Nessjøen, SPE/IADC-119660, 2009, "SoftSpeed"; the NOV SoftTorque idea):
  ω_ref = Ω0, K_p = Z and K_i = J'·ω_s² with inertia compensation J_c (the drive adds J_c·ω̇,
  so the string sees a rotor of J' = J − J_c): the drive's impedance to the string,
  Z_d(iω) = K_p + i(J'ω − K_i/ω), is real and equal to the pipe's Z at the stick-slip
  frequency ω_s (the string's first torsional mode), so the wave is absorbed there. J' = Z/ω_s
  keeps the reactive part within ±1.5 Z over ω_s/2 … 2ω_s; with the full rotor (J ω_s ≫ Z) the
  match is a narrow notch and the drive only splits the mode in two, damping neither (the
  4nDOF simulator compensates inertia the same way).
- ZTORQUE (Dwars, SPE/IADC-173037, 2015): ω_ref = Ω0 − (T − T̄)/Z over the stiff speed loop,
  T̄ the torque through a first-order low pass of time constant τ (T − T̄ is the high-passed
  torque): above 1/τ the drive moves as a pipe of impedance Z continued upward would, so an
  upward torsional wave is not reflected. Below 1/τ the drive is a spring of stiffness Z/τ
  (the slow loop, through the PI's integral, that holds the mean speed). That spring must
  not be soft beside the string's K_t: the RGD bit is velocity-weakening (a faster bit cuts
  thinner at the fed ROP) and a top softer than the string lets the whole string drift, and
  a stuck bit that is wound up only at Ω0/(1 + τK_t/Z) digs in axially and never breaks free.
  Hence τ = Z/(a·K_t) with a stiffness ratio a ~ 1, and a matching that is only partial at
  the first mode when ω₁Z ≈ K_t (the usual case: ω₁ ≈ c/L and K_t/Z = c/L).
What they buy on the RGD plant: the soft drives damp the string's torsional modes (first-mode
ζ 0.05 → 0.25-0.3, `rgd_chain.torsional_modes`) and a kicked oscillation at a stable set point,
but not the RGD stick-slip: that instability is the regenerative axial-torsional coupling of the
bit, nearly blind to torsional damping (the thesis string's critical speed at 150 kN moves from
12.63 to 12.77 rad/s with 1000 N·m·s more damper at the bit), and a soft top lets a stuck bit
dig in (at the 40 kN·m motor limit the drive can stall below the founder torque).
Z = J_p·√(G·ρ) is the characteristic impedance of the top pipe (`torsional_chain.characteristic_impedance_nms`).
An upward wave meeting a top of impedance Z_d is reflected with r = (Z − Z_d)/(Z + Z_d) (velocity
amplitude ratio, the transmission-line result for a torsional wave, e.g. Graff, "Wave Motion in
Elastic Solids", §1.4): −1 at a fixed top, 0 at a matched one.
Units: kg·m², N·m, N·m·s/rad, N·m/rad, rad/s, s.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np

from ..physics._checks import require_nonnegative, require_positive


class DriveKind(str, Enum):
    STIFF = "stiff"
    SOFT = "soft"
    ZTORQUE = "ztorque"


DEFAULT_INERTIA_KG_M2 = 2900.0
"""Rotor inertia referred to the drill stem, gearbox included [kg·m²]: the 4nDOF simulator's
default top drive (Open-Source-Drilling-Community/Simulator4nDOF, TopDriveDrawwork)."""
DEFAULT_BANDWIDTH_RAD_S = 20.0
"""Speed-loop bandwidth of the stiff drive [rad/s]: over ten times the first torsional mode of a
1-6 km string (0.7-2.8 rad/s), within what a VFD speed loop reaches."""


@dataclass(frozen=True)
class TopDrive:
    """One drive: kind, rotor inertia J [kg·m²] (the string's top half segment is added to it
    by the plant), motor torque limit T_max [N·m], PI gains K_p [N·m·s/rad] and K_i [N·m/rad],
    impedance_nms: Z of the Z-Torque law [N·m·s/rad] (ZTORQUE only), torque_filter_s: τ of its
    torque low pass [s] (ZTORQUE only), inertia_compensation_kg_m2: J_c < J [kg·m²]."""

    kind: DriveKind
    inertia_kg_m2: float
    max_torque_nm: float
    kp_nms: float
    ki_nm_rad: float
    impedance_nms: float = 0.0
    torque_filter_s: float = 0.0
    inertia_compensation_kg_m2: float = 0.0

    def __post_init__(self) -> None:
        if not isinstance(self.kind, DriveKind):
            raise ValueError(f"TopDrive.kind = {self.kind!r}: valid are {', '.join(k.value for k in DriveKind)}")
        require_positive("TopDrive.inertia_kg_m2", self.inertia_kg_m2)
        require_positive("TopDrive.max_torque_nm", self.max_torque_nm)
        require_positive("TopDrive.kp_nms", self.kp_nms)
        require_positive("TopDrive.ki_nm_rad", self.ki_nm_rad)
        require_nonnegative("TopDrive.impedance_nms", self.impedance_nms)
        require_nonnegative("TopDrive.torque_filter_s", self.torque_filter_s)
        require_nonnegative("TopDrive.inertia_compensation_kg_m2", self.inertia_compensation_kg_m2)
        if not self.inertia_compensation_kg_m2 <= 0.95 * self.inertia_kg_m2 * (1 + 1e-12):
            raise ValueError(f"TopDrive.inertia_compensation_kg_m2 = {self.inertia_compensation_kg_m2!r}: valid range "
                             f"is 0 <= J_c <= 0.95 J = {0.95 * self.inertia_kg_m2:.6g} kg·m²")
        if self.kind is DriveKind.ZTORQUE and not (self.impedance_nms > 0 and self.torque_filter_s > 0):
            raise ValueError(f"TopDrive: a Z-Torque drive needs impedance_nms > 0 (got {self.impedance_nms!r}) "
                             f"and torque_filter_s > 0 s (got {self.torque_filter_s!r})")

    @classmethod
    def stiff(cls, max_torque_nm: float, inertia_kg_m2: float = DEFAULT_INERTIA_KG_M2,
              bandwidth_rad_s: float = DEFAULT_BANDWIDTH_RAD_S) -> "TopDrive":
        """Stiff speed PI of bandwidth ω_b [rad/s]: K_p = J ω_b, K_i = J ω_b²/4."""
        require_positive("bandwidth_rad_s", bandwidth_rad_s)
        require_positive("inertia_kg_m2", inertia_kg_m2)
        kp = inertia_kg_m2 * bandwidth_rad_s
        return cls(DriveKind.STIFF, inertia_kg_m2, max_torque_nm, kp, kp * bandwidth_rad_s / 4)

    @classmethod
    def soft(cls, max_torque_nm: float, impedance_nms: float, mode_rad_s: float,
             inertia_kg_m2: float = DEFAULT_INERTIA_KG_M2) -> "TopDrive":
        """SoftSpeed PI tuned to the mode ω_s [rad/s]: K_p = Z, apparent inertia J' = Z/ω_s within
        [J/20, J] (inertia compensation J − J'; the floor keeps the compensated torque's gain
        1/(1 − J_c/J) at most 20), K_i = J' ω_s² (the string's top half segment the plant adds
        to the rotor is left out)."""
        require_positive("impedance_nms", impedance_nms)
        require_positive("mode_rad_s", mode_rad_s)
        require_positive("inertia_kg_m2", inertia_kg_m2)
        apparent = min(max(impedance_nms / mode_rad_s, inertia_kg_m2 / 20), inertia_kg_m2)
        return cls(DriveKind.SOFT, inertia_kg_m2, max_torque_nm, impedance_nms, apparent * mode_rad_s ** 2,
                   inertia_compensation_kg_m2=inertia_kg_m2 - apparent)

    @classmethod
    def z_torque(cls, max_torque_nm: float, impedance_nms: float, string_stiffness_nm_rad: float,
                 inertia_kg_m2: float = DEFAULT_INERTIA_KG_M2, bandwidth_rad_s: float = DEFAULT_BANDWIDTH_RAD_S,
                 stiffness_ratio: float = 1.0) -> "TopDrive":
        """Z-Torque over the stiff speed loop; the torque low pass has τ = Z/(a·K_t), a the
        stiffness_ratio of the drive's low-frequency spring Z/τ to the string's K_t [N·m/rad]."""
        require_positive("string_stiffness_nm_rad", string_stiffness_nm_rad)
        require_positive("stiffness_ratio", stiffness_ratio)
        base = cls.stiff(max_torque_nm, inertia_kg_m2, bandwidth_rad_s)
        z = require_positive("impedance_nms", impedance_nms)
        return cls(DriveKind.ZTORQUE, inertia_kg_m2, max_torque_nm, base.kp_nms, base.ki_nm_rad, z,
                   z / (stiffness_ratio * string_stiffness_nm_rad))

    def impedance(self, omega_rad_s, rotor_inertia_kg_m2: float | None = None) -> np.ndarray:
        """Small-signal impedance Z_d(iω) = −T̃/ω̃ the drive presents to the string (torque
        limit not reached) [N·m·s/rad]: (J's + C)/(1 + C·H/Z) with J' = J − J_c, C = K_p + K_i/s
        the PI and H = τs/(1 + τs) the Z-Torque high pass (H = 0 for the others).
        rotor_inertia_kg_m2: the inertia on the top node (default: the rotor's)."""
        s = 1j * np.asarray(require_positive("omega_rad_s", omega_rad_s), float)
        inertia = (self.inertia_kg_m2 if rotor_inertia_kg_m2 is None else rotor_inertia_kg_m2) \
            - self.inertia_compensation_kg_m2
        c = self.kp_nms + self.ki_nm_rad / s
        if self.kind is DriveKind.ZTORQUE:
            h = self.torque_filter_s * s / (1 + self.torque_filter_s * s)
            return (inertia * s + c) / (1 + c * h / self.impedance_nms)
        return inertia * s + c


def reflection_coefficient(drive_impedance, pipe_impedance_nms: float) -> np.ndarray:
    """Velocity reflection coefficient r = (Z − Z_d)/(Z + Z_d) of an upward torsional wave at the
    top [-]: −1 fixed, 0 matched, +1 free."""
    z = require_positive("pipe_impedance_nms", pipe_impedance_nms)
    zd = np.asarray(drive_impedance, complex)
    return (z - zd) / (z + zd)


def drive_on_string(kind: str, sections, damping_ratio: float, max_torque_nm: float):
    """(the torsional chain of the string `sections` (physics.drillstring.Section, bit first)
    with damping ratio ζ [-] on its first mode, the drive of `kind` ("stiff", "soft",
    "ztorque") with motor limit max_torque_nm [N·m], tuned to that chain: SoftSpeed to its first
    mode, Z-Torque to the top pipe's characteristic impedance and the chain's stiffness)."""
    from ..physics.torsional_chain import characteristic_impedance_nms, torsional_string

    kinds = [k.value for k in DriveKind]
    if kind not in kinds:
        raise ValueError(f"top drive = {kind!r}: valid are {', '.join(kinds)}")
    chain = torsional_string(sections, damping_ratio)
    z = characteristic_impedance_nms(sections[-1])
    if kind == DriveKind.STIFF.value:
        return chain, TopDrive.stiff(max_torque_nm)
    if kind == DriveKind.SOFT.value:
        return chain, TopDrive.soft(max_torque_nm, z, float(chain.frequencies_rad_s(1)[0]))
    return chain, TopDrive.z_torque(max_torque_nm, z, chain.series_stiffness_nm_rad)
