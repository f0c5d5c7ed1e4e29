"""Well-operations commands: `pore-pressure`, `trip-envelope`, `kick-study`, `mpd-demo`."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path
from typing import Optional

import numpy as np
import typer
from rich.console import Console

from .common import DEFAULT_SCENARIO, cli, console, error, escape, grid, json_record, load, quantity, said, table
from ..io.folders import output_folder

G0 = 9.80665
KICK_TARGET_M3 = 1.5
"""The kick study's target: every influx detected before this pit gain [m³]."""


def _fail(message: str) -> None:
    error(message)


def _interval(text: Optional[str], field: str) -> Optional[tuple[float, float]]:
    """'top:base' depths, e.g. '600 m:2000 m'."""
    if text is None:
        return None
    parts = text.split(":")
    if len(parts) != 2:
        _fail(f"{field} = {text!r}: expected 'top:base', e.g. '600 m:2000 m'")
    top, base = (quantity(p.strip(), "length", field, 0.0) for p in parts)
    if not 0 <= top < base:
        _fail(f"{field} = {text!r}: need 0 <= top < base")
    return top, base


def _zone(text: Optional[str], field: str) -> Optional[tuple[float, float, float]]:
    """'top:base:density', e.g. '1400 m:1450 m:1.15 sg'."""
    if text is None:
        return None
    parts = text.split(":")
    if len(parts) != 3:
        _fail(f"{field} = {text!r}: expected 'top:base:density', e.g. '1400 m:1450 m:1.15 sg'")
    top, base = _interval(":".join(parts[:2]), field)
    return top, base, quantity(parts[2].strip(), "density", field, 0.0)


def _sg(pressure_pa, depth_m):
    return np.asarray(pressure_pa) / (1000.0 * G0 * np.asarray(depth_m))


def _list(a) -> list[float | None]:
    """Floats for JSON, None where not finite (not limited, not defined)."""
    return [None if not math.isfinite(x) else float(x) for x in np.asarray(a, float)]


def _num(x: float) -> float | None:
    return _list([x])[0]


# --------------------------------------------------------------------------------------------
@cli.command("pore-pressure")
def pore_pressure_cmd(
    file: Optional[Path] = typer.Argument(None, help="Depth log: a Volve USROP CSV or a LAS file."),
    synthetic: bool = typer.Option(False, "--synthetic", help="Use the seeded synthetic well instead of a file."),
    plot: Path = typer.Option(Path("out/pore_pressure.png"), help="PNG to write."),
    normal: str = typer.Option("1.03 sg", help="Normal pore-pressure equivalent density."),
    poisson: float = typer.Option(0.4, min=0.05, max=0.49, help="Poisson's ratio for Eaton's fracture pressure."),
    interval: Optional[str] = typer.Option(None, help="Normal interval 'top:base' (default: detected)."),
    bin_size: str = typer.Option("10 m", "--bin", help="Depth bin of the dc medians."),
    hmse_exponent: Optional[float] = typer.Option(
        None, min=0.1, max=5.0, help="Also the HMSE-trend pore pressure, with this (calibrated) exponent."),
    water_depth: str = typer.Option("0 m", help="Water depth above the mudline (file mode overburden)."),
    air_gap: str = typer.Option("0 m", help="Rig floor to sea level or ground (file mode overburden)."),
    min_gamma: Optional[float] = typer.Option(None, min=0.0, help="File mode: keep rows with gamma ray >= this "
                                              "(gAPI; shale; the d-exponent method is meant for shales)."),
    seed: int = typer.Option(0, help="Seed of the synthetic well."),
    window_out: Optional[Path] = typer.Option(None, help="Write the pore/fracture window JSON for trip-envelope --window."),
    as_json: bool = typer.Option(False, "--json", help="Print the profile as JSON on stdout."),
) -> None:
    """Pore, overburden and fracture pressure versus depth from drilling data: d-exponent, normal
    compaction trend, Eaton; overburden from an Athy compaction model; fracture by Eaton (1969)."""
    from ..physics.pore_pressure import athy_overburden, pore_pressure_from_drilling
    from ..physics.specific_energy import bit_area, mse
    from ._wellops_plots import plot_pore_pressure

    if synthetic == (file is not None):
        _fail("give a FILE or --synthetic (one of them)")
    rho_n = quantity(normal, "density", "--normal", 1030.0)
    step = quantity(bin_size, "length", "--bin", 10.0)
    span = _interval(interval, "--interval")
    try:
        if synthetic:
            from ..sim._synthetic_well import synthetic_well

            w = synthetic_well(seed)
            z, rop, omega, wob, bit, mud = (w.depth_m, w.rop_m_s, w.rotary_speed_rad_s, w.wob_n, w.bit_diameter_m,
                                            w.mud_density_kg_m3)
            overburden, energy, source = w.overburden_pa, w.hmse_pa, f"synthetic well (seed {seed})"
            rows = None
        else:
            rows = _read_drilling_log(file, min_gamma)
            z, rop, omega, wob, bit, mud, torque, source = (rows[k] for k in (
                "depth", "rop", "rotary_speed", "wob", "bit_diameter", "mud_density_in", "surface_torque", "source"))
            wd, ag = quantity(water_depth, "length", "--water-depth", 0.0), quantity(air_gap, "length", "--air-gap", 0.0)
            below = np.maximum(z - wd - ag, 0.0)
            overburden = athy_overburden(below, 0.45, 4.0e-4, 2650.0, rho_n, 1025.0 * G0 * wd)
            energy = mse(wob, torque, omega, rop, bit_area(bit))
        profile = pore_pressure_from_drilling(z, rop, omega, wob, bit, mud, overburden, rho_n, poisson, step, span,
                                              energy if hmse_exponent else None, hmse_exponent)
    except (ValueError, KeyError, FileNotFoundError) as exc:
        message = str(exc)
        if not message.startswith("normal trend refused"):
            _fail(message)
        if as_json:
            typer.echo(json.dumps({"source": str(file) if file else "synthetic", "refused": message}))
            return
        console.print(f"pore pressure [yellow]refused[/yellow]: {escape(message)}; no estimate is given")
        return
    mud_kg_m3 = np.interp(profile.depth_m, z, np.asarray(mud, float))
    flags = _balance(profile, mud_kg_m3, rows)
    inconsistent = np.array([f is not None and f.startswith("inconsistent") for f in flags])
    shown = replace(profile, pore_pa=np.where(inconsistent, np.nan, profile.pore_pa))
    output_folder(plot.parent)
    plot_pore_pressure(shown, mud_kg_m3 / 1000.0, plot, f"{source}: pore pressure by Eaton from dc"
                       + (f" ({int(inconsistent.sum())} bins inconsistent, not shown)" if inconsistent.any() else ""))
    p = shown
    data = {
        "source": source, "normal_density_kg_m3": rho_n, "poisson": poisson,
        "balance": flags, "inconsistent_bins": int(inconsistent.sum()),
        "subnormal_bins_refused": int(np.sum(np.isnan(profile.pore_pa))),
        "underbalanced_unchecked_bins": sum(f is not None and "cannot be checked" in f for f in flags),
        "inconsistent_pore_pa": _list(np.where(inconsistent, profile.pore_pa, np.nan)),
        "normal_trend": {"intercept": p.trend.intercept, "slope_per_m": p.trend.slope_per_m,
                         "top_m": p.trend.top_m, "base_m": p.trend.base_m, "residual_std": p.trend.residual_std},
        "depth_m": _list(p.depth_m), "dc": _list(p.dc), "pore_pa": _list(p.pore_pa), "frac_pa": _list(p.frac_pa),
        "overburden_pa": _list(p.overburden_pa), "pore_sg": _list(_sg(p.pore_pa, p.depth_m)),
        "frac_sg": _list(_sg(p.frac_pa, p.depth_m)), "overburden_sg": _list(_sg(p.overburden_pa, p.depth_m)),
        "plot": str(plot),
    }
    if p.hmse_pore_pa is not None:
        data["hmse_pore_pa"] = _list(p.hmse_pore_pa)
        data["hmse_exponent"] = hmse_exponent
    if window_out is not None:
        window_out.write_text(json.dumps({k: data[k] for k in ("depth_m", "pore_pa", "frac_pa")}))
    if as_json:
        typer.echo(json.dumps(json_record(data)))
        return
    Console().print(table("Pore pressure", {
        "source": source, "normal interval (m)": (p.trend.top_m, p.trend.base_m),
        "max pore pressure (sg)": float(np.nanmax(_sg(p.pore_pa, p.depth_m))),
        "at depth (m)": float(p.depth_m[int(np.nanargmax(_sg(p.pore_pa, p.depth_m)))]),
        "bins inconsistent (not shown)": int(inconsistent.sum()),
        "bins underbalanced, cannot be checked": data["underbalanced_unchecked_bins"],
        "bins refused below normal (dc above its trend)": data["subnormal_bins_refused"],
        "min fracture pressure (sg)": float(np.nanmin(_sg(p.frac_pa, p.depth_m))), "plot": str(plot)}))


def _read_drilling_log(path: Path, min_gamma: Optional[float] = None) -> dict:
    """The rotary-drilling rows (rig states, drilltwin.estimate.rig_state) of a drilling log with
    ROP, rotary speed, WOB, bit diameter, mud density and surface torque valid and > 0 (and gamma
    ray >= min_gamma), depth increasing: depth (TVD if given, else MD) [m] and those channels
    (SI), flow_in, flow_out, pit_volume where the log has them (else None), and the source name."""
    from ..estimate.rig_state import RigState, classify_rig_states
    from ..io.read import read_log

    log = read_log(path)
    need = ("rop", "rotary_speed", "wob", "bit_diameter", "mud_density_in", "surface_torque")
    missing = [c for c in need if c not in log.values]
    if missing:
        raise ValueError(f"{path}: the log lacks {', '.join(missing)} (has: {', '.join(log.channels)})")
    ch = {c: np.where(log.valid[c], log.values[c], np.nan) for c in log.channels}
    md = np.asarray(log.index, float) if log.index_kind == "depth" else ch.get("hole_depth")
    if md is None:
        raise ValueError(f"{path}: no hole_depth channel (has: {', '.join(log.channels)}); the dc trend is by depth")
    codes = classify_rig_states(time_s=log.index if log.index_kind == "time" else None, hole_depth_m=md,
                                bit_depth_m=ch.get("bit_depth"), hook_load_n=ch.get("hook_load"),
                                rotary_speed_rad_s=ch["rotary_speed"], flow_in_m3_s=ch.get("flow_in"),
                                wob_n=ch["wob"], rop_m_s=ch["rop"])
    with np.errstate(invalid="ignore"):
        ok = (codes == RigState.ROTARY_DRILLING) & np.logical_and.reduce([ch[c] > 0 for c in need])
        if min_gamma is not None:
            if "gamma_ray" not in ch:
                raise ValueError(f"{path}: --min-gamma needs a gamma-ray channel")
            ok &= ch["gamma_ray"] >= min_gamma
    depth = ch["tvd"] if "tvd" in ch else md
    ok &= np.isfinite(depth)
    idx = np.flatnonzero(ok)
    d = depth[idx]
    idx = idx[np.concatenate([[True], d[1:] > np.maximum.accumulate(d)[:-1]])] if idx.size else idx
    if idx.size < 20:
        raise ValueError(f"{path}: only {idx.size} rotary-drilling rows with ROP, rotary speed, WOB, bit size, "
                         "mud density and torque; the dc trend needs 20 or more")
    rows = {name: ch[name][idx] for name in need} | {"depth": depth[idx], "source": path.name}
    return rows | {name: (ch[name][idx] if name in ch else None) for name in ("flow_in", "flow_out", "pit_volume")}


def _balance(profile, mud_kg_m3: np.ndarray, rows: dict | None) -> list[str | None]:
    """physics.pore_pressure.balance_flag per depth bin: the bin's pore estimate against its mud
    density, with the flow and pit data of the log rows in the bin (rows None: no such data)."""
    from ..physics.pore_pressure import balance_flag, influx_seen

    pore = profile.pore_pa / (G0 * profile.depth_m)
    edges = np.concatenate([[-np.inf], 0.5 * (profile.depth_m[1:] + profile.depth_m[:-1]), [np.inf]])
    flags = []
    for i, (p, m) in enumerate(zip(pore, mud_kg_m3)):
        influx = None
        if rows is not None:
            inside = (rows["depth"] >= edges[i]) & (rows["depth"] < edges[i + 1])
            pick = {k: (None if rows[k] is None else rows[k][inside]) for k in ("flow_in", "flow_out", "pit_volume")}
            influx = influx_seen(pick["flow_in"], pick["flow_out"], pick["pit_volume"])
        flags.append(balance_flag(float(p), float(m), influx))
    return flags


# --------------------------------------------------------------------------------------------
def _power_law_mud(mud_cfg):
    from ..physics.power_law import PowerLawMud

    if mud_cfg.flow_index is not None:
        return PowerLawMud(mud_cfg.density, mud_cfg.flow_index, mud_cfg.consistency_index)
    return PowerLawMud.from_bingham(mud_cfg.density, mud_cfg.plastic_viscosity, mud_cfg.yield_point)


@cli.command("trip-envelope")
def trip_envelope_cmd(
    scenario: Path = typer.Argument(DEFAULT_SCENARIO, help="Scenario YAML (well, string, mud)."),
    plot: Path = typer.Option(Path("out/trip_envelope.png"), help="PNG to write."),
    window: Optional[Path] = typer.Option(None, help="Pore/fracture window JSON (pore-pressure --window-out)."),
    shoe: Optional[str] = typer.Option(None, help="Casing shoe depth (default: half the well depth)."),
    casing_id: Optional[str] = typer.Option(None, help="Casing inner diameter (default: the hole size)."),
    margin: str = typer.Option("0.02 sg", help="Margin kept to pore and fracture pressure, as equivalent density."),
    pore: str = typer.Option("1.03 sg", help="Background pore-pressure equivalent density."),
    frac: str = typer.Option("1.75 sg", help="Background fracture-pressure equivalent density."),
    pressured_zone: Optional[str] = typer.Option(
        None, help="'top:base:pore density' (default: 50 m mid open hole at mud − 0.05 sg)."),
    weak_zone: Optional[str] = typer.Option(
        None, help="'top:base:frac density' (default: 30 m below the shoe at mud + 0.25 sg)."),
    open_end: bool = typer.Option(False, "--open-end", help="Open-ended string (default: closed, float or bit)."),
    step: str = typer.Option("50 m", help="Bit-depth step of the envelope."),
    stand: str = typer.Option("28.5 m", help="Stand length, for the trip-time comparison."),
    slips: str = typer.Option("60 s", help="Time in slips per connection."),
    as_json: bool = typer.Option(False, "--json", help="Print the envelope as JSON on stdout."),
) -> None:
    """Largest safe pulling and running speed versus bit depth, with the margin kept at every
    open-hole depth (not only at total depth), the safe acceleration, and the time a
    continuous-motion trip saves over stand-by-stand."""
    from ..physics import surge_swab as ss
    from ..physics.pore_pressure import PressureWindow
    from ..sim.trip import compare_trips
    from ._wellops_plots import plot_trip_envelope

    sc = load(scenario)
    td, hole = sc.well.depth, sc.well.hole_size
    shoe_m = quantity(shoe, "length", "--shoe", 0.5 * td)
    cid = quantity(casing_id, "length", "--casing-id", hole)
    m = quantity(margin, "density", "--margin", 20.0)
    if not 0.0 <= shoe_m < td:
        _fail(f"--shoe = {shoe_m:g} m: must be at or below the surface and above the well depth {td:g} m")
    try:
        mud = _power_law_mud(sc.well.mud)
        sections = sc.drill_string.sections_si()
        hole_sections = [ss.HoleSection(shoe_m, cid), ss.HoleSection(td, hole)] if shoe_m > 0 else [ss.HoleSection(td, hole)]
        well = ss.TripWell(hole_sections, shoe_m, sections, mud, cell_m=5.0)
        if window is not None:
            w = json.loads(window.read_text())
            win = PressureWindow(np.asarray(w["depth_m"]), np.asarray(w["pore_pa"]), np.asarray(w["frac_pa"]))
            if win.depth_m[0] > shoe_m or win.depth_m[-1] < td:
                raise ValueError(f"--window covers {win.depth_m[0]:g}..{win.depth_m[-1]:g} m, not the open hole "
                                 f"{shoe_m:g}..{td:g} m")
        else:
            mid = shoe_m + 0.5 * (td - shoe_m)
            pz = _zone(pressured_zone, "--pressured-zone") or (mid - 25.0, mid + 25.0, mud.density_kg_m3 - 50.0)
            wz = _zone(weak_zone, "--weak-zone") or (shoe_m, shoe_m + 30.0, mud.density_kg_m3 + 250.0)
            z = np.unique(np.concatenate([np.linspace(0.0, td, 401), [pz[0], pz[1], wz[0], wz[1]]]))
            pore_rho = np.where((z >= pz[0]) & (z <= pz[1]), pz[2], quantity(pore, "density", "--pore", 1030.0))
            frac_rho = np.where((z >= wz[0]) & (z <= wz[1]), wz[2], quantity(frac, "density", "--frac", 1750.0))
            win = PressureWindow(z, pore_rho * G0 * z, frac_rho * G0 * z + 1.0)
        bits = np.unique(np.append(np.arange(td, shoe_m, -quantity(step, "length", "--step", 50.0)), shoe_m + 5.0))[::-1]
        pull = ss.trip_envelope(well, win, bits, True, m, open_end)
        run = ss.trip_envelope(well, win, bits, False, m, open_end)
        td_pull = ss.safe_trip_speed(well, win, td, True, m, open_end, depths="td-only")
        td_run = ss.safe_trip_speed(well, win, td, False, m, open_end, depths="td-only")
        v_pull = min(pull.max_speed_m_s[0], ss.FAST_M_S)
        v_run = min(run.max_speed_m_s[0], ss.FAST_M_S)
        swab = ss.surge_profile(well, td, -v_pull, 0.0, open_end)
        surge = ss.surge_profile(well, td, v_run, 0.0, open_end)
        design = 0.8 * float(np.min(np.minimum(pull.max_speed_m_s, ss.FAST_M_S)))
        accel = float(np.min(pull.max_accel_m_s2))
        watch = float(np.nanmin(pull.limiting_depth_m)) if np.isfinite(pull.limiting_depth_m).any() else td
        cmp = compare_trips(well, td, shoe_m, design, min(accel, 1.0), watch,
                            quantity(stand, "length", "--stand", 28.5), quantity(slips, "time", "--slips", 60.0),
                            open_end, dt_s=1.0)
    except (ValueError, KeyError) as exc:
        _fail(str(exc))
    opened = well.open_hole
    zp = well.depth_m[opened]
    data = {
        "scenario": sc.name, "margin_kg_m3": m, "open_end": open_end, "shoe_m": shoe_m, "td_m": td,
        "mud_sg": mud.density_kg_m3 / 1000.0, "bit_depth_m": _list(bits),
        "pull": {"max_speed_m_s": _list(pull.max_speed_m_s), "limiting_depth_m": _list(pull.limiting_depth_m),
                 "max_accel_m_s2": _list(pull.max_accel_m_s2), "td_only_speed_m_s": _num(td_pull.speed_m_s)},
        "run": {"max_speed_m_s": _list(run.max_speed_m_s), "limiting_depth_m": _list(run.limiting_depth_m),
                "max_accel_m_s2": _list(run.max_accel_m_s2), "td_only_speed_m_s": _num(td_run.speed_m_s)},
        "profile": {"depth_m": _list(zp), "pore_sg": _list(_sg(win.pore_at(zp), zp)),
                    "frac_sg": _list(_sg(win.frac_at(zp), zp)),
                    "swab_sg": _list(swab.equivalent_density(mud.density_kg_m3)[opened] / 1000.0),
                    "surge_sg": _list(surge.equivalent_density(mud.density_kg_m3)[opened] / 1000.0)},
        "trip_out": {"speed_m_s": design, "accel_m_s2": min(accel, 1.0), "watch_depth_m": watch,
                     "accel_note": "the safe acceleration at 0.8 × the safe speed, capped at 1 m/s²",
                     "stand_by_stand_s": cmp.stand.duration_s, "continuous_s": cmp.cont.duration_s,
                     "time_saved_s": cmp.time_saved_s, "start_stop_cycles_stand": cmp.stand_cycles,
                     "start_stop_cycles_continuous": cmp.cont_cycles,
                     "peak_swab_stand_pa": cmp.peak_pa(cmp.stand_pressure_pa),
                     "peak_swab_continuous_pa": cmp.peak_pa(cmp.cont_pressure_pa),
                     "peak_surge_pulse_stand_pa": float(max(cmp.stand_pressure_pa.max(), 0.0))},
        "plot": str(plot),
    }
    output_folder(plot.parent)
    plot_trip_envelope(data, plot, f"{sc.name}: trip envelope, margin {m:g} kg/m³")
    if as_json:
        typer.echo(json.dumps(json_record(data)))
        return
    t = data["trip_out"]
    Console().print(table("Trip envelope (bit at total depth)", {
        "pulling: safe speed, all open hole (m/min)": 60 * pull.max_speed_m_s[0],
        "pulling: bottom-hole-only speed (m/min)": 60 * td_pull.speed_m_s,
        "pulling: limiting depth (m)": float(pull.limiting_depth_m[0]),
        "running: safe speed, all open hole (m/min)": 60 * run.max_speed_m_s[0],
        "running: bottom-hole-only speed (m/min)": 60 * td_run.speed_m_s,
        "running: limiting depth (m)": float(run.limiting_depth_m[0]),
        "trip out to the shoe at (m/min)": 60 * design,
        "stand by stand (h)": t["stand_by_stand_s"] / 3600, "continuous (h)": t["continuous_s"] / 3600,
        "start-stop cycles avoided": t["start_stop_cycles_stand"] - t["start_stop_cycles_continuous"],
        "plot": str(plot)}))


# --------------------------------------------------------------------------------------------
@cli.command("kick-study")
def kick_study_cmd(
    hours: float = typer.Option(24.0, min=1.0, max=2400.0, help="Hours of normal drilling for the false-alarm rate."),
    seeds: int = typer.Option(5, min=1, max=100, help="Seeded runs per influx rate."),
    rates: str = typer.Option("25,50,100,200,400,800", help="Influx rates (L/min), comma-separated."),
    as_json: bool = typer.Option(False, "--json", help="Print the study as JSON on stdout."),
) -> None:
    """Kick-detection delay per influx rate and false alarms over simulated drilling with
    connections (drilltwin.sim.kick_scenarios; detector drilltwin.estimate.kick)."""
    from ..estimate.kick import kick_study

    try:
        lpm = [float(r) for r in rates.split(",")]
    except ValueError:
        _fail(f"--rates = {rates!r}: expected numbers in L/min separated by commas")
    if not all(0 < r < 10_000 for r in lpm):
        _fail(f"--rates = {rates!r}: each rate must be in (0, 10000) L/min")
    st = kick_study([r / 60e3 for r in lpm], range(seeds), normal_hours=hours)
    rows = []
    for r in st.rows:
        ok = np.isfinite(r.delays_s)
        rows.append({"rate_l_min": r.rate_m3_s * 60e3, "detected": int(ok.sum()), "runs": int(r.delays_s.size),
                     "median_delay_s": float(np.median(r.delays_s[ok])) if ok.any() else None,
                     "max_delay_s": float(np.max(r.delays_s[ok])) if ok.any() else None,
                     "median_volume_m3": float(np.median(r.volumes_m3[ok])) if ok.any() else None,
                     "max_volume_m3": float(np.max(r.volumes_m3[ok])) if ok.any() else None})
    worst = max((x["max_volume_m3"] for x in rows if x["max_volume_m3"] is not None), default=math.inf)
    data = {"rows": rows, "normal_hours": st.normal_hours, "observed_hours": st.observed_hours,
            "false_alarms": st.false_alarms, "false_alarms_per_24h": st.false_alarms_per_day,
            "naive_pit_alarms_per_24h": st.naive_false_alarms_per_day,
            "connections_per_24h": st.connections * 24.0 / st.normal_hours,
            "all_detected": all(x["detected"] == x["runs"] for x in rows),
            "target_volume_met": worst < KICK_TARGET_M3, "target_false_alarms_met": st.false_alarms_per_day < 1.0}
    if as_json:
        typer.echo(json.dumps(json_record(data)))
        return
    def fmt(spec):
        return lambda x: "-" if x is None else format(x, spec)

    Console().print(grid("Kick detection: delay and volume at detection", {
        "influx (L/min)": fmt(".6g"), "detected": None, "median delay (s)": fmt(".0f"), "max delay (s)": fmt(".0f"),
        "median volume (m³)": fmt(".3g"), "max volume (m³)": fmt(".3g")},
        [(x["rate_l_min"], f"{x['detected']}/{x['runs']}", x["median_delay_s"], x["max_delay_s"],
          x["median_volume_m3"], x["max_volume_m3"]) for x in rows]))
    Console().print(table("False alarms", {
        "hours observed": st.observed_hours, "detector false alarms": st.false_alarms,
        "detector false alarms per 24 h": st.false_alarms_per_day,
        "naive pit-gain alarms per 24 h": st.naive_false_alarms_per_day,
        "connections per 24 h": data["connections_per_24h"],
        f"every gain detected below {said(KICK_TARGET_M3, 'm**3', 'm³')}": data["target_volume_met"],
        "fewer than 1 false alarm per 24 h": data["target_false_alarms_met"]}))


# --------------------------------------------------------------------------------------------
@cli.command("mpd-demo")
def mpd_demo_cmd(
    scenario: Path = typer.Argument(DEFAULT_SCENARIO, help="Scenario YAML (well, string, mud)."),
    plot: Path = typer.Option(Path("out/mpd_demo.png"), help="PNG to write."),
    flow: str = typer.Option("2000 L/min", help="Drilling flow rate."),
    back_pressure: str = typer.Option("15 bar", help="Surface back-pressure while drilling (sets the BHP target)."),
    underbalance: str = typer.Option("8 bar", help="Kick-zone pore pressure above the BHP target."),
    as_json: bool = typer.Option(False, "--json", help="Print the figures as JSON on stdout."),
) -> None:
    """Managed-pressure drilling: the choke controller through a connection (against a fixed
    choke) and after a kick (drilltwin.physics.mpd, drilltwin.control.mpd_choke)."""
    from ..control.mpd_choke import ChokeController, connection_schedule, run_closed_loop
    from ..physics.mpd import KickZone, MPDPlant, MPDWell
    from ._wellops_plots import plot_mpd

    sc = load(scenario)
    q = quantity(flow, "flow_rate", "--flow", 2000 / 60e3)
    bp = quantity(back_pressure, "pressure", "--back-pressure", 15e5)
    ub = quantity(underbalance, "pressure", "--underbalance", 8e5)
    bpp = 0.3 * q
    try:
        well = MPDWell.from_geometry(sc.well.depth, sc.well.hole_size, sc.drill_string.sections_si(),
                                     _power_law_mud(sc.well.mud), max_flow_m3_s=max(2 * q, 0.01))
        target = well.hydrostatic_pa + well.friction_at(q) + bp
        limit = target + 50e5

        def controller():
            return ChokeController(well, target, limit, backpressure_pump_m3_s=bpp)

        pump = connection_schedule(q, 120.0, 60.0, 300.0, 60.0)
        noise = {"choke_pa": 0.2e5, "return_m3_s": 2e-4}
        conn = run_closed_loop(MPDPlant(well, backpressure_pump_m3_s=bpp, choke_pa=bp), controller(), pump, 900.0,
                               noise=noise)
        fixed = run_closed_loop(MPDPlant(well, backpressure_pump_m3_s=bpp, choke_pa=bp), None, pump, 900.0,
                                fixed_opening=float(np.median(conn.opening[conn.time_s < 100])))
        kick_zone = KickZone(target + ub, 5e-9, 200.0, 60.0)
        kick = run_closed_loop(MPDPlant(well, kick=kick_zone, backpressure_pump_m3_s=bpp, choke_pa=bp), controller(),
                               lambda t: q, 900.0, noise=noise)
    except ValueError as exc:
        _fail(str(exc))
    dev = (conn.bottomhole_pa - target) / 1e5
    stopped = np.flatnonzero(kick.influx_m3_s > 0.05 * kick.influx_m3_s.max())
    data = {
        "scenario": sc.name, "flow_m3_s": q, "target_bhp_pa": target, "target_bhp_sg": target / (1000 * G0 * well.depth_m),
        "connection": {"min_deviation_bar": float(dev.min()), "max_deviation_bar": float(dev.max()),
                       "fixed_choke_min_deviation_bar": float(((fixed.bottomhole_pa - target) / 1e5).min())},
        "kick": {"pore_pa": kick_zone.pore_pa, "peak_influx_l_min": float(kick.influx_m3_s.max() * 60e3),
                 "influx_volume_m3": float(kick.influx_m3[-1]),
                 "controlled_after_s": float(kick.time_s[stopped[-1]] - kick_zone.start_s) if stopped.size else None,
                 "final_overbalance_bar": float((kick.bottomhole_pa[-1] - kick_zone.pore_pa) / 1e5)},
        "plot": str(plot),
    }
    output_folder(plot.parent)
    plot_mpd(conn, fixed, kick, target, kick_zone.pore_pa, plot, f"{sc.name}: MPD choke control")
    if as_json:
        typer.echo(json.dumps(json_record(data)))
        return
    Console().print(table("MPD demo", {
        "BHP target (bar)": target / 1e5, "connection: BHP deviation (bar)": (float(dev.min()), float(dev.max())),
        "fixed choke: worst deviation (bar)": data["connection"]["fixed_choke_min_deviation_bar"],
        "kick: influx volume (m³)": data["kick"]["influx_volume_m3"],
        "kick: influx below 5 % of peak after (s)": data["kick"]["controlled_after_s"],
        "kick: final overbalance (bar)": data["kick"]["final_overbalance_bar"], "plot": str(plot)}))
