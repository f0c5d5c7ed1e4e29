"""Labelled scenarios for the advisor, and its precision and recall on them.

Each scenario is a window of tracks with seeded, correlated sensor noise and the set of
advisory types that are true of it. Where the project has the physics, the tracks come from
it and so do the labels:
- normal drilling, stick-slip and bit bounce: the RGD simulator (`sim.rgd`) at the thesis
  case (Table 3-1, Figure 3-13 points 1–3); labels from the simulated bit itself (it comes to
  rest: stick-slip; it leaves the bottom: bit bounce), surface torque and WOB from the lumped
  string's balance (T_surface = TOB + I·dω/dt, W_surface = WOB + M·dV/dt);
- bit wear and formation change: the RGD closed-form steady state (Eq. 3-22 to 3-24) with a
  growing wear flat or a harder layer;
- founder point and bit balling: the De Moura ROP model (thesis Eq. 3-3/3-4) and torque on
  bit (Eq. 3-2) along a WOB staircase;
- heave-compensator saturation: `physics.heave` (JONSWAP sea, RAO, active compensator);
- solids-control failure: `physics.solids` (mass balance, discharge-sensor efficiency);
the rest (kick, losses, washout, pack-off, hole cleaning, tripping, whirl, pore pressure)
are drawn from simple balances (pit volume = ∫ (flow out − flow in) dt, etc.).
Confounders (a connection's flow-back, a formation change, a normal trip, a drill-off test
below the founder point, a calm sea) are labelled normal.

The scenarios and the rules were written by the same hand: precision and recall here show
that the knowledge base is consistent with its own design cases and how it degrades on mild
variants, not field performance.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterable

import numpy as np

from ..physics.bit_rock import steady_state
from ..physics.drillstring import Lumping, lump_string
from ..physics.heave import ActiveCompensator, HeaveRAO, Hoist, compensated_load_n, simulate_heave
from ..physics.rop import de_moura_rop
from ..physics.solids import drilled_solids_rate_m3_s, efficiency_from_discharge, solids_balance
from ..physics.specific_energy import torque_on_bit
from ..physics.waves import irregular_sea
from ..sim.rgd import RGDSimulator
from .engine import KnowledgeBase, advise
from .facts import Context, Window, derive_facts

THESIS_YAML = Path(__file__).resolve().parents[3] / "examples" / "thesis_8.5in.yaml"
BIT_D = 0.2159                   # 8.5-in bit [m]
AREA = math.pi / 4 * BIT_D ** 2  # [m²]

# relative (or, for levels, absolute SI) standard deviation of each channel's noise
NOISE = {"wob": 0.02, "surface_torque": 0.03, "rotary_speed": 0.005, "rop": 0.05, "standpipe_pressure": 0.005,
         "flow_in": 0.005, "flow_out": 0.015, "mud_density_in": 0.001, "gamma_ray": 0.04, "bit_speed": 0.01,
         "downhole_wob": 0.02, "hook_load": 0.01}
LEVEL_NOISE = {"pit_volume": 0.05, "trip_tank": 0.01, "mud_temperature_out": 0.1, "mud_temperature_in": 0.1,
               "heave": 0.02, "compensator_stroke": 0.01, "suction_solids_fraction": 0.001}


@dataclass(frozen=True, eq=False)
class Scenario:
    """A labelled window: name, the advisory types true of it, what made the tracks."""

    name: str
    labels: frozenset[str]
    window: Window
    source: str


def _ar1(rng: np.random.Generator, n: int, rho: float = 0.8) -> np.ndarray:
    """Unit-variance AR(1) noise (sensor noise is correlated from sample to sample)."""
    e = rng.standard_normal(n) * math.sqrt(1 - rho ** 2)
    x = np.empty(n)
    x[0] = rng.standard_normal()
    for i in range(1, n):
        x[i] = rho * x[i - 1] + e[i]
    return x


def _noisy(tracks: dict[str, np.ndarray], rng: np.random.Generator) -> dict[str, np.ndarray]:
    out = {}
    for name, x in tracks.items():
        x = np.asarray(x, dtype=float)
        if name in NOISE:
            x = x * (1.0 + NOISE[name] * _ar1(rng, x.size))
        elif name in LEVEL_NOISE:
            x = x + LEVEL_NOISE[name] * _ar1(rng, x.size)
        out[name] = x
    return out


def _window(name: str, labels: Iterable[str], t: np.ndarray, tracks: dict, rng: np.random.Generator,
            source: str, context: Context | None = None) -> Scenario:
    window = Window(t, _noisy(tracks, rng), context or Context(bit_diameter_m=BIT_D))
    return Scenario(name, frozenset(labels), window, source)


def _smooth_step(t: np.ndarray, t0: float, width: float) -> np.ndarray:
    """0 before t0, 1 after t0 + width, a half-cosine between."""
    x = np.clip((t - t0) / width, 0.0, 1.0)
    return 0.5 * (1 - np.cos(math.pi * x))


def _drilling(t: np.ndarray, **over) -> dict[str, np.ndarray]:
    """Steady on-bottom drilling at typical values (8.5-in hole, 2000 m), overridable; the
    flow out and pit volume given are before the hole fill, which is taken from them."""
    n = t.size
    base = {"wob": 150e3, "rotary_speed": 15.0, "rop": 20 / 3600, "surface_torque": 12e3,
            "standpipe_pressure": 20e6, "flow_in": 0.032, "flow_out": 0.032, "pit_volume": 80.0,
            "mud_density_in": 1200.0, "gamma_ray": 80.0, "mud_temperature_out": 55.0}
    base.update(over)
    tracks = {k: np.broadcast_to(np.asarray(v, dtype=float), (n,)).copy() for k, v in base.items()}
    # the new hole takes its volume of mud from the returns and the pits (on top of any event)
    fill = (AREA - Context().pipe_displacement_m3_per_m) * np.maximum(tracks["rop"], 0.0)
    tracks["flow_out"] -= fill
    tracks["pit_volume"] -= np.concatenate([[0.0], np.cumsum(0.5 * (fill[1:] + fill[:-1]) * np.diff(t))])
    tracks["hole_depth"] = 2000.0 + np.concatenate([[0.0], np.cumsum(tracks["rop"][1:] * np.diff(t))])
    tracks["bit_depth"] = tracks["hole_depth"].copy()
    return tracks


# ---------------------------------------------------------------- physics-made scenarios


@functools.lru_cache(maxsize=1)
def _thesis():
    from ..app import build_case
    from ..config import load_scenario

    sc = load_scenario(THESIS_YAML)
    return sc, build_case(sc)


def _rgd(name: str, rng: np.random.Generator, wob_n: float, omega: float, lumping: Lumping,
         duration: float = 40.0, settle: float = 20.0) -> Scenario:
    sc, case = _thesis()
    string = lump_string(sc.drill_string.sections_si(), sc.drill_string.damping_ratio, lumping)
    sim = RGDSimulator(case.bit, string, wob_n, omega, dt_s=2e-3, perturbation=0.05, settle_s=settle,
                       record_every=50, start_depth_m=sc.simulation.start_depth)
    r = sim.run(settle + duration)
    keep = r.t_s >= settle
    t = r.t_s[keep]
    tob = r.tob_nm[keep] + string.inertia_kg_m2 * np.gradient(r.bit_speed_rad_s[keep], t)
    surface_wob = r.wob_n[keep] + string.mass_kg * np.gradient(r.rop_m_s[keep], t)
    hole = np.maximum.accumulate(r.depth_m[keep])
    lag = max(int(round(2.0 / (t[1] - t[0]))), 1)  # surface ROP: new hole over the last 2 s
    rop = np.concatenate([(hole[1:lag] - hole[0]) / (t[1:lag] - t[0]),
                          (hole[lag:] - hole[:-lag]) / (t[lag:] - t[:-lag])])
    rop = np.concatenate([[rop[0]], rop])
    truth = (("stick_slip", r.stuck_fraction > 0), ("bit_bounce", r.off_bottom_fraction > 0.01))
    labels = {name for name, true in truth if true}
    tracks = {"wob": np.maximum(surface_wob, 1.0), "downhole_wob": r.wob_n[keep],
              "rotary_speed": r.surface_speed_rad_s[keep],
              "bit_speed": r.bit_speed_rad_s[keep], "rop": rop,
              "surface_torque": np.maximum(tob + 3e3, 1.0),  # + 3 kN·m string friction (not from the thesis)
              "hole_depth": hole, "bit_depth": r.depth_m[keep]}
    ctx = Context(bit_diameter_m=2 * case.bit.radius_m)
    return _window(name, labels, t - t[0], tracks, rng, f"RGD simulator, {wob_n / 1e3:g} kN, {omega:g} rad/s, "
                   f"{lumping.value}", ctx)


def _steady_series(t: np.ndarray, wear_m: np.ndarray, eps_pa: np.ndarray, wob_n: float, omega: float):
    """ROP [m/s] and TOB [N·m] of the RGD steady state along a wear-flat and rock history."""
    _, case = _thesis()
    s = case.string
    rop, tob = np.empty(t.size), np.empty(t.size)
    for i, (flat, eps) in enumerate(zip(wear_m, eps_pa, strict=True)):
        bit = dataclasses.replace(case.bit, wear_flat_m=float(flat), epsilon_pa=float(eps), sigma_pa=float(eps))
        ss = steady_state(bit, wob_n, omega, s.c_axial_ns_m, s.c_torsion_nms, s.k_torsion_nm_rad)
        rop[i], tob[i] = ss.rop_m_s, ss.torque_on_bit_nm
    return rop, tob


def bit_wear(rng, severity: float) -> Scenario:
    """Two hours at 150 kN and 15 rad/s while the wear flat grows from 1 mm (Table 3-1) by
    severity × 4 mm (time compressed: real wear takes longer)."""
    t = np.arange(0.0, 7200.0, 10.0)
    wear = 1e-3 + severity * 4e-3 * t / t[-1]
    rop, tob = _steady_series(t, wear, np.full(t.size, 170e6), 150e3, 15.0)
    tracks = _drilling(t, rop=rop, surface_torque=tob + 3e3)
    return _window(f"bit wear ({severity:g})", {"bit_wear"}, t, tracks, rng,
                   "RGD steady state, wear flat growing", Context(bit_diameter_m=0.2))


def formation_change(rng, harder: float) -> Scenario:
    """Into a harder, shalier layer mid-window at constant 150 kN and 15 rad/s."""
    t = np.arange(0.0, 3600.0, 5.0)
    step = _smooth_step(t, 1500.0, 300.0)
    rop, tob = _steady_series(t, np.full(t.size, 1e-3), 170e6 * (1 + (harder - 1) * step), 150e3, 15.0)
    tracks = _drilling(t, rop=rop, surface_torque=tob + 3e3, gamma_ray=45.0 + 55.0 * step)
    return _window(f"formation change (x{harder:g} strength)", {"formation_change"}, t, tracks, rng,
                   "RGD steady state, layer change", Context(bit_diameter_m=0.2))


def _de_moura(wob: np.ndarray, omega: float) -> np.ndarray:
    """De Moura ROP [m/s] in a 60-MPa rock with its founder point at 180 kN (W* = −2b/3a for
    W0 = 0); b = 6.2 /m gives about 20 m/h at 150 kN and 15 rad/s (not from the thesis)."""
    b = 6.2
    return de_moura_rop(wob, omega, 60e6, BIT_D, -2.0 * b / (3.0 * 180e3), b)


def _staircase(t: np.ndarray, levels: list[float]) -> np.ndarray:
    idx = np.minimum((t / (t[-1] + 1e-9) * len(levels)).astype(int), len(levels) - 1)
    return np.asarray(levels)[idx]


def founder_point(rng, top_kn: float) -> Scenario:
    """A drill-off staircase of WOB up to top_kn across the founder point (180 kN)."""
    t = np.arange(0.0, 3000.0, 5.0)
    wob = _staircase(t, list(np.linspace(120e3, top_kn * 1e3, 5)))
    rop = _de_moura(wob, 15.0)
    tracks = _drilling(t, wob=wob, rop=rop, surface_torque=torque_on_bit(wob, BIT_D, 0.3) + 3e3)
    labels = {"founder_point"} if top_kn * 1e3 > 180e3 else set()
    name = "founder point" if labels else "drill-off test below the founder point"
    return _window(f"{name} ({top_kn:g} kN)", labels, t, tracks, rng, "De Moura ROP, WOB staircase")


def bit_balling(rng, severity: float) -> Scenario:
    """In shale the bit balls up; the driller adds WOB, the ROP and torque per WOB fall."""
    t = np.arange(0.0, 3000.0, 5.0)
    balled = severity * _smooth_step(t, 300.0, 2400.0)
    wob = _staircase(t, [110e3, 125e3, 140e3, 155e3, 170e3])
    rop = _de_moura(wob, 15.0) * (1 - balled)
    torque = torque_on_bit(wob, BIT_D, 0.3) * (1 - 0.6 * balled) + 3e3
    tracks = _drilling(t, wob=wob, rop=rop, surface_torque=torque, gamma_ray=110.0,
                       standpipe_pressure=20e6 * (1 + 0.04 * balled))
    return _window(f"bit balling ({severity:g})", {"bit_balling"}, t, tracks, rng, "De Moura ROP x balling factor")


def heave(rng, hs: float, tp: float, seed: int) -> Scenario:
    """Five minutes on a semi-submersible with an active compensator (physics.heave)."""
    sc, case = _thesis()
    sections = sc.drill_string.sections_si()
    hoist = Hoist(compensated_load_n=compensated_load_n(sections, 1200.0, 150e3, 50e3))
    rig = irregular_sea(hs, tp, seed=seed, n_components=200).response(HeaveRAO())
    res = simulate_heave(case.string, rig, 300.0, ActiveCompensator(), hoist=hoist, record_dt_s=0.5)
    labels = {"heave_compensator_saturation"} if res.saturation_fraction > 0.01 else set()
    tracks = _drilling(res.t_s - res.t_s[0], wob=np.maximum(res.wob_n, 1.0), heave=res.rig_heave_m,
                       compensator_stroke=res.stroke_m, downhole_wob=np.maximum(res.wob_n, 1.0))
    return _window(f"heave Hs {hs:g} m, Tp {tp:g} s", labels, res.t_s - res.t_s[0], tracks, rng,
                   "JONSWAP sea, RAO, active compensator (physics.heave)")


def solids(rng, efficiency_after: float) -> Scenario:
    """A day of drilling at 20 m/h; the shaker screen tears at 12 h (efficiency drops)."""
    t = np.arange(0.0, 86400.0, 60.0)
    rop = np.full(t.size, 20 / 3600)
    eff = np.where(t < 43200.0, 0.75, efficiency_after)
    q_ds = drilled_solids_rate_m3_s(rop, BIT_D)
    dil = 0.5 * q_ds * (1 - 0.75) * 19  # half the dilution the 5 % target needs at 75 %
    hist = solids_balance(t, rop, BIT_D, eff, dil, 250.0, 0.045)
    discharge = eff * q_ds * (1 + 0.1 * _ar1(rng, t.size))
    ends, est = efficiency_from_discharge(t, discharge, rop, BIT_D, 3600.0)
    sce = np.interp(t, ends, est)
    density = 1200.0 + (hist.fraction - 0.045) * (2600.0 - 1000.0)
    tracks = _drilling(t, rop=rop, suction_solids_fraction=hist.fraction, sce_efficiency=sce, mud_density_in=density)
    labels = {"solids_control_failure"} if efficiency_after < 0.6 else set()
    return _window(f"solids control, efficiency 0.75 -> {efficiency_after:g}", labels, t, tracks, rng,
                   "solids mass balance (physics.solids)")


# ---------------------------------------------------------------- balance-drawn scenarios


def kick(rng, influx_m3_s: float, drilling_break: bool) -> Scenario:
    t = np.arange(0.0, 1200.0, 2.0)
    q = influx_m3_s * _smooth_step(t, 400.0, 120.0)
    rop = 20 / 3600 * (1 + (1.0 if drilling_break else 0.0) * _smooth_step(t, 300.0, 60.0))
    tracks = _drilling(t, rop=rop, flow_out=0.032 + q, pit_volume=80.0 + np.cumsum(q) * 2.0,
                       standpipe_pressure=20e6 * (1 - 0.5 * q / 0.032 * 0.2))
    # a kick out of a zone entered with a drilling break: its pore pressure is above trend
    labels = {"kick", "pore_pressure_out_of_trend"} if drilling_break else {"kick"}
    return _window(f"kick ({influx_m3_s * 1000:g} L/s{', drilling break' if drilling_break else ''})", labels,
                   t, tracks, rng, "flow and pit balance")


def losses(rng, fraction: float) -> Scenario:
    t = np.arange(0.0, 1200.0, 2.0)
    q = fraction * 0.032 * _smooth_step(t, 400.0, 60.0)
    tracks = _drilling(t, flow_out=0.032 - q, pit_volume=80.0 - np.cumsum(q) * 2.0,
                       standpipe_pressure=20e6 * (1 - 0.1 * q / 0.032))
    return _window(f"losses ({fraction:.0%} of flow)", {"losses"}, t, tracks, rng, "flow and pit balance")


def connection(rng, flowback_m3: float) -> Scenario:
    """Pumps off for a connection: flow-back into the pits, then pumps on again (normal)."""
    t = np.arange(0.0, 1200.0, 2.0)
    off = (t > 500) & (t < 800)
    flow_in = np.where(off, 0.0, 0.032)
    back = np.where(off, flowback_m3 / 60.0 * np.exp(-(t - 500) / 60.0), 0.0)
    flow_out = flow_in + back
    pit = 80.0 + np.cumsum(flow_out - flow_in) * 2.0 - flowback_m3 * _smooth_step(t, 800.0, 120.0)
    tracks = _drilling(t, flow_in=flow_in, flow_out=flow_out, pit_volume=pit, rop=np.where(off, 0.0, 20 / 3600),
                       standpipe_pressure=np.where(off, 0.2e6, 20e6))
    return _window(f"connection, {flowback_m3:g} m3 flow-back", set(), t, tracks, rng, "pumps off/on")


def washout(rng, drop: float) -> Scenario:
    t = np.arange(0.0, 1800.0, 2.0)
    tracks = _drilling(t, standpipe_pressure=20e6 * (1 - drop * _smooth_step(t, 300.0, 1200.0)))
    return _window(f"washout ({drop:.0%} SPP)", {"washout"}, t, tracks, rng, "pressure at constant flow")


def pack_off(rng, severity: float) -> Scenario:
    t = np.arange(0.0, 900.0, 1.0)
    s = severity * _smooth_step(t, 300.0, 240.0)
    tracks = _drilling(t, standpipe_pressure=20e6 * (1 + 0.2 * s), surface_torque=12e3 * (1 + 0.3 * s),
                       flow_out=0.032 * (1 - 0.25 * s), pit_volume=80.0 - np.cumsum(0.032 * 0.25 * s))
    # the returns that do not come back are lost into the formation behind the pack-off
    return _window(f"pack-off ({severity:g})", {"pack_off", "losses"}, t, tracks, rng, "pressure, torque and returns")


def hole_cleaning(rng, rop_m_h: float) -> Scenario:
    """High ROP on low flow: cuttings load the annulus, torque and SPP creep up."""
    t = np.arange(0.0, 3600.0, 5.0)
    load = _smooth_step(t, 600.0, 2400.0)
    tracks = _drilling(t, rop=rop_m_h / 3600, flow_in=0.015, flow_out=0.015, surface_torque=12e3 * (1 + 0.2 * load),
                       standpipe_pressure=12e6 * (1 + 0.15 * load))  # annular ECD rise of ~0.1 sg
    return _window(f"poor hole cleaning ({rop_m_h:g} m/h at 15 L/s)", {"poor_hole_cleaning"}, t, tracks, rng,
                   "cuttings load and annular friction")


def trip(rng, speed_m_s: float, fill_ratio: float, direction: float) -> Scenario:
    """Tripping out (direction −1, filling from the trip tank) or in (+1, returns to it)."""
    t = np.arange(0.0, 600.0, 1.0)
    moving = (np.floor(t / 60.0) % 2 == 0) | (speed_m_s < 0.4)  # stands with pauses, unless slow
    v = direction * speed_m_s * np.where(moving, 1.0, 0.0)
    bit = 1500.0 + np.concatenate([[0.0], np.cumsum(v[1:] * np.diff(t))])
    tank = 5.0 + fill_ratio * (29.02 / 7850.0) * (bit - bit[0])  # out: the tank fills the hole; in: takes returns
    tracks = {"bit_depth": bit, "hole_depth": np.full(t.size, 2000.0), "trip_tank": tank,
              "hook_load": np.full(t.size, 800e3), "rotary_speed": np.zeros(t.size),
              "flow_in": np.zeros(t.size), "flow_out": np.zeros(t.size), "pit_volume": np.full(t.size, 80.0)}
    bad = speed_m_s > 0.5 or fill_ratio < 0.85
    name = f"trip {'out' if direction < 0 else 'in'} at {speed_m_s:g} m/s, fill {fill_ratio:.0%}"
    return _window(name, {"swab_surge_risk"} if bad else set(), t, tracks, rng, "trip-tank balance")


def whirl(rng, rpm: float) -> Scenario:
    t = np.arange(0.0, 60.0, 0.05)
    omega = rpm * 2 * math.pi / 60
    hf = rng.standard_normal(t.size)
    tracks = _drilling(t, wob=40e3, rotary_speed=omega, rop=8 / 3600,
                       surface_torque=6e3 * (1 + 0.25 * np.sin(2 * math.pi * 3.1 * t) + 0.1 * hf),
                       bit_speed=omega * (1 + 0.3 * np.sin(2 * math.pi * 2.3 * t)))
    return _window(f"whirl ({rpm:g} rpm, 40 kN)", {"whirl"}, t, tracks, rng, "high-frequency torque and bit speed")


def pore_pressure(rng, severity: float) -> Scenario:
    """Drilling into a transition zone: ROP up at constant WOB/RPM, flow-line temperature up."""
    t = np.arange(0.0, 5400.0, 10.0)
    into = _smooth_step(t, 1800.0, 2400.0)
    tracks = _drilling(t, rop=20 / 3600 * (1 + severity * into), mud_temperature_out=55.0 + 4.0 * severity * into,
                       gamma_ray=95.0)
    return _window(f"pore pressure transition ({severity:g})", {"pore_pressure_out_of_trend"}, t, tracks, rng,
                   "d-exponent and temperature trends")


def normal_drilling(rng, minutes: float) -> Scenario:
    t = np.arange(0.0, 60 * minutes, 2.0)
    return _window(f"normal drilling ({minutes:g} min)", set(), t, _drilling(t), rng, "steady drilling")


# ---------------------------------------------------------------- the set and its evaluation

_BUILDERS: tuple[tuple[str, Callable[[np.random.Generator, int], Scenario]], ...] = (
    ("rgd stable", lambda r, s: _rgd("normal drilling (RGD)", r, 150e3, 15.0, Lumping.BHA_THIRD_PIPE)),
    ("rgd stick-slip", lambda r, s: _rgd("stick-slip (RGD)", r, 150e3, 10.0, Lumping.BHA_THIRD_PIPE)),
    ("rgd bit bounce", lambda r, s: _rgd("bit bounce (RGD)", r, 100e3, 15.0, Lumping.BHA)),
    ("rgd stable 100 kN", lambda r, s: _rgd("normal drilling, 100 kN (RGD)", r, 100e3, 15.0, Lumping.BHA_THIRD_PIPE)),
    ("normal 30", lambda r, s: normal_drilling(r, 30.0)),
    ("kick strong", lambda r, s: kick(r, 0.004, True)),
    ("kick mild", lambda r, s: kick(r, 0.0015, False)),
    ("connection", lambda r, s: connection(r, 1.0)),
    ("losses strong", lambda r, s: losses(r, 0.3)),
    ("losses mild", lambda r, s: losses(r, 0.08)),
    ("washout strong", lambda r, s: washout(r, 0.15)),
    ("washout mild", lambda r, s: washout(r, 0.06)),
    ("pack-off", lambda r, s: pack_off(r, 1.0)),
    ("pack-off mild", lambda r, s: pack_off(r, 0.5)),
    ("hole cleaning", lambda r, s: hole_cleaning(r, 80.0)),
    ("hole cleaning mild", lambda r, s: hole_cleaning(r, 45.0)),
    ("whirl", lambda r, s: whirl(r, 190.0)),
    ("whirl mild", lambda r, s: whirl(r, 150.0)),
    ("bit balling", lambda r, s: bit_balling(r, 0.6)),
    ("bit balling mild", lambda r, s: bit_balling(r, 0.3)),
    ("founder", lambda r, s: founder_point(r, 215.0)),
    ("drill-off below founder", lambda r, s: founder_point(r, 170.0)),
    ("bit wear", lambda r, s: bit_wear(r, 1.0)),
    ("bit wear mild", lambda r, s: bit_wear(r, 0.4)),
    ("formation change", lambda r, s: formation_change(r, 1.6)),
    ("swab fast", lambda r, s: trip(r, 0.8, 1.0, -1.0)),
    ("swab short fill", lambda r, s: trip(r, 0.35, 0.6, -1.0)),
    ("surge fast", lambda r, s: trip(r, 0.8, 1.0, 1.0)),
    ("normal trip", lambda r, s: trip(r, 0.35, 1.0, -1.0)),
    ("solids failure", lambda r, s: solids(r, 0.35)),
    ("solids normal", lambda r, s: solids(r, 0.75)),
    ("heave storm", lambda r, s: heave(r, 9.0, 14.0, s)),
    ("heave calm", lambda r, s: heave(r, 3.0, 10.0, s)),
    ("pore pressure", lambda r, s: pore_pressure(r, 1.0)),
    ("pore pressure mild", lambda r, s: pore_pressure(r, 0.4)),
)


@functools.lru_cache(maxsize=4)
def _cached(seed: int) -> tuple[Scenario, ...]:
    out = []
    for i, (_, build) in enumerate(_BUILDERS):
        out.append(build(np.random.default_rng([seed, i]), seed))
    return tuple(out)


def labelled_scenarios(seed: int = 0) -> list[Scenario]:
    """All labelled scenarios, noise seeded by seed (built once per seed)."""
    return list(_cached(seed))


@dataclass(frozen=True)
class Score:
    """Counts for one advisory type and the precision/recall they give (None: undefined)."""

    tp: int
    fp: int
    fn: int

    @property
    def precision(self) -> float | None:
        return self.tp / (self.tp + self.fp) if self.tp + self.fp else None

    @property
    def recall(self) -> float | None:
        return self.tp / (self.tp + self.fn) if self.tp + self.fn else None


@dataclass(frozen=True)
class Evaluation:
    """Per advisory type scores, and per scenario: (name, labels, reported {type: CF})."""

    scores: dict[str, Score]
    cases: tuple[tuple[str, frozenset[str], dict[str, float]], ...]

    def to_dict(self) -> dict:
        return {"types": {k: {"tp": s.tp, "fp": s.fp, "fn": s.fn, "precision": s.precision, "recall": s.recall}
                          for k, s in self.scores.items()},
                "scenarios": [{"name": name, "labels": sorted(labels),
                               "reported": {k: round(v, 3) for k, v in said.items()}}
                              for name, labels, said in self.cases]}


def evaluate(kb: KnowledgeBase, scenarios: Iterable[Scenario]) -> Evaluation:
    """Run the advisor on each scenario and score every advisory type of the knowledge base."""
    counts = {name: [0, 0, 0] for name in kb.advisories}
    cases = []
    for sc in scenarios:
        unknown = sc.labels - set(kb.advisories)
        if unknown:
            raise ValueError(f"scenario {sc.name!r}: labels {sorted(unknown)} are not advisory types")
        reported = {a.type: a.certainty for a in advise(kb, derive_facts(sc.window))}
        for name, c in counts.items():
            said, true = name in reported, name in sc.labels
            c[0] += said and true
            c[1] += said and not true
            c[2] += true and not said
        cases.append((sc.name, sc.labels, reported))
    return Evaluation({k: Score(*v) for k, v in counts.items()}, tuple(cases))
