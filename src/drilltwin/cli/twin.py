"""`drilltwin demo`, `drilltwin serve`, `drilltwin replay`: the real-time twin from the command line.

demo   the virtual rig (WITS0 feed on 127.0.0.1, OPC UA control server with Basic256Sha256 and
       a password user), the twin ingesting, storing, deriving, estimating and (unless
       --no-autodriller) writing WOB and RPM set points to the rig, and the dashboard, in one
       event loop; --duration is in wall seconds; ends with a summary table (or --json).
serve  the twin alone against a real WITS0 feed, optionally writing to a rig's OPC UA server.
replay a recorded well (WITS0 capture, WITSML, CSV, LAS) through the same pipeline.

Credentials are never in the source: the demo makes its certificates and passwords at start
and prints them; serve reads the OPC UA password from an environment variable.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import math
import os
import secrets
import signal
import time
from enum import Enum
from pathlib import Path
from typing import Optional

import typer

from ..plan.report import json_safe
from .common import Units, cli, console, escape, json_record, load, progress, quantity, said, table
from ..io.folders import output_folder

EXAMPLES = Path(__file__).resolve().parents[3] / "examples"
DEMO_WELL = EXAMPLES / "demo_well.yaml"
RPM = 60 / (2 * math.pi)
FIRST_FRAME_TIMEOUT_S = 30.0
WEB_PASSWORD_ENV = "DRILLTWIN_WEB_PASSWORD"
"""demo, serve: the dashboard user's password comes from this variable, else it is made and printed."""
ANONYMOUS_VIEW = typer.Option(False, "--allow-anonymous-view", help="Let the dashboard show the rig without a "
                                                                     "log-in (acting always needs one).")
HOST_NAMES = typer.Option(None, "--host-name", metavar="NAME", help="A host name the dashboard answers to "
                                                                   "besides 127.0.0.1 and localhost (e.g. behind a "
                                                                   "tunnel); repeatable.")


class Format(str, Enum):
    auto = "auto"
    wits0 = "wits0"
    witsml = "witsml"
    csv = "csv"
    las = "las"


def _fail(message: str, code: int = 2) -> typer.Exit:
    console.print(f"[red]error:[/red] {escape(message)}")
    return typer.Exit(code)


def _store_url(store: Optional[str], out: Path) -> str:
    return store or f"sqlite:///{(out / 'twin.db').absolute()}"


def _stop_on_signals() -> asyncio.Event:
    stop = asyncio.Event()
    loop = asyncio.get_running_loop()
    for sig in (signal.SIGINT, signal.SIGTERM):
        loop.add_signal_handler(sig, stop.set)
    return stop


async def _pause(stop: asyncio.Event, seconds: float) -> None:
    with contextlib.suppress(TimeoutError):
        await asyncio.wait_for(stop.wait(), seconds)


async def _wait_for_frames(twin, stop: asyncio.Event, timeout_s: float = FIRST_FRAME_TIMEOUT_S) -> None:
    deadline = time.monotonic() + timeout_s
    while twin.frames < 2 and not stop.is_set():
        if time.monotonic() > deadline:
            raise _fail(f"no frames from the WITS0 feed within {timeout_s:g} s", 4)
        await asyncio.sleep(0.05)


def _say_gaps(feed, said: int, emit) -> int:
    """Say each feed gap after the first `said` (console; a feed_lost event for --json); the
    number said."""
    for gap in feed.gaps[said:]:
        console.print(f"[yellow]WITS0 feed {feed.host}:{feed.port} lost:[/yellow] {escape(gap.reason)}; retrying")
        emit({"event": "feed_lost", "feed": f"{feed.host}:{feed.port}", "reason": gap.reason, "lost_at": gap.lost_at})
    return len(feed.gaps)


def _summary_rows(summary: dict) -> dict[str, object]:
    rop = summary["mean_rop_m_s"]
    lat = summary["latency_p99_s"]
    eps = summary["epsilon_pa"]
    return {
        "well": summary["well"], "frames ingested": summary["frames"],
        "samples acknowledged by the store": summary["acknowledged_samples"],
        "drilled (m)": summary["metres_drilled"], "rig time (s)": summary["elapsed_s"],
        "mean ROP (m/h)": None if rop is None else rop * 3600,
        "stick-slip time (s)": summary["stick_slip_s"],
        "set points accepted (written)": summary["accepted"], "set points refused": summary["refused"],
        "set-point changes": summary["changes"],
        "alarms": "; ".join(summary["alarms"]) or "none",
        "advisories raised": ", ".join(f"{code} ×{n}" for code, n in sorted(summary["advisories"].items())) or "none",
        "feed gaps": summary["feed_gaps"],
        "latency p99, frame to set point written (ms)": None if lat is None else lat * 1e3,
        "last ε estimate (MPa)": None if eps is None else eps / 1e6,
    }


def _report(summary: dict, title: str, as_json: bool, extra: dict[str, object] | None = None) -> None:
    if as_json:
        typer.echo(json.dumps(json_record(summary), default=str))
        return
    from rich.console import Console

    Console().print(table(title, _summary_rows(summary) | (extra or {})))


def _status_line(frame, twin) -> str:
    """One line for the progress bar: the rig's latest frame and the twin's state."""
    v = frame.values if frame is not None else {}
    eps = twin.estimate.epsilon_pa / 1e6 if twin.estimate is not None else math.nan
    return (f"depth {v.get('hole_depth', math.nan):7.1f} m  ROP {v.get('rop', math.nan) * 3600:5.0f} m/h  "
            f"WOB {v.get('wob', math.nan) / 1e3:4.0f} kN  {v.get('rotary_speed', math.nan) * RPM:4.0f} rpm  "
            f"ε {eps:4.0f} MPa  {'auto-driller ON' if twin.engaged else 'auto-driller off'}")


# --- demo -------------------------------------------------------------------------------------

async def _drill(twin, side, duration: float, stop: asyncio.Event) -> str:
    """Show a progress bar over `duration` wall seconds; why it ended."""
    t0 = time.monotonic()
    ended = "duration reached"
    with progress() as bar:
        task = bar.add_task("drilling", total=duration)
        while (elapsed := time.monotonic() - t0) < duration:
            if stop.is_set():
                ended = "interrupted"
                break
            if side.reached_td:
                ended = f"reached TD {side.total_depth_m:g} m"
                break
            bar.update(task, completed=elapsed, description=_status_line(side.last_frame, twin))
            await _pause(stop, 0.25)
        bar.update(task, completed=min(time.monotonic() - t0, duration))
    return ended


async def _demo(scenario, options, duration: float) -> dict:
    from ..io.store import masked
    from ..live import demo_twin

    stop = _stop_on_signals()
    with console.status("starting the virtual rig (OPC UA server), the dashboard and the auto-driller ..."):
        starting = demo_twin(scenario, options)
        try:
            demo = await starting.__aenter__()
        except ValueError as exc:
            raise _fail(str(exc))
    try:
        side = demo.side
        console.print(table(f"drilltwin demo: {scenario.name}, {demo.speedup:g}× real time", {
            "dashboard": f"{demo.url}  (log in as {demo.web_user} / "
                         f"{f'${WEB_PASSWORD_ENV}' if options.web_password else demo.web_password} to view and act)",
            "WITS0 feed": f"tcp://127.0.0.1:{side.wits_port}",
            "rig OPC UA": f"{side.endpoint}  (Basic256Sha256 SignAndEncrypt, user {demo.ua_user} / {demo.ua_password})",
            "auto-driller": demo.policy_note, "store": masked(demo.store_url), "well": demo.well,
            "certificates": str(demo.certificates),
            "duration": f"{duration:g} s wall ({duration * demo.speedup:g} s of rig time)"}))
        try:
            await demo.first_frames(FIRST_FRAME_TIMEOUT_S, stop)
        except TimeoutError as exc:
            raise _fail(str(exc), 4)
        if demo.twin.controller is not None:
            decision = await demo.engage("demo")
            if not decision.accepted:
                console.print(f"[yellow]auto-driller not engaged:[/yellow] {escape('; '.join(decision.reasons))}")
        ended = await _drill(demo.twin, side, duration, stop)
    finally:
        await starting.__aexit__(None, None, None)
    return demo.summary() | {"ended": ended, "store": masked(demo.store_url)}   # after the last flush


@cli.command("demo")
def demo_cmd(
    well: Path = typer.Option(DEMO_WELL, help="Scenario YAML of the well (default: examples/demo_well.yaml, "
                              "the 8.5-in section of Volve 15/9-F-9 A)."),
    policy: str = typer.Option("nmpc", help="The auto-driller (a registered policy): nmpc on the rig's 10-Hz "
                                            "OPC UA samples, static (the optimum on the 1-Hz frames), fixed, ..."),
    speedup: Optional[float] = typer.Option(None, min=1.0, max=200.0, help="Rig time per wall time (default: 3 "
                                                                           "for the NMPC, 30 otherwise)."),
    duration: float = typer.Option(120.0, min=1.0, help="How long to run, in wall seconds (rig time: × speedup)."),
    no_autodriller: bool = typer.Option(False, "--no-autodriller", help="Only watch and advise: write no set points."),
    port: int = typer.Option(8000, min=0, max=65535, help="Dashboard port on 127.0.0.1 (0: a free one)."),
    out: Path = typer.Option(Path("out/demo"), help="Folder for the store (twin.db) and the certificates."),
    store: Optional[str] = typer.Option(None, help="Store URL instead of out/twin.db, e.g. postgresql://..."),
    as_json: bool = typer.Option(False, "--json", help="Print the summary as JSON on stdout."),
    allow_anonymous_view: bool = ANONYMOUS_VIEW,
    host_name: Optional[list[str]] = HOST_NAMES,
) -> None:
    """Run the whole loop on this machine: virtual rig → WITS0 → twin → OPC UA → rig, with the dashboard."""
    from ..live import DemoOptions

    scenario = load(well)
    options = DemoOptions(policy=None if no_autodriller else policy, speedup=speedup, port=port, out=out,
                          store_url=store, web_password=os.environ.get(WEB_PASSWORD_ENV) or None,
                          anonymous_view=allow_anonymous_view, host_names=tuple(host_name or ()))
    summary = asyncio.run(_demo(scenario, options, duration))
    rig, plant, solver = summary["rig"], summary["plant"], summary["solver"] or {}
    _report(summary, f"drilltwin demo: {summary['ended']}", as_json, {
        "auto-driller": f"{summary['policy'] or 'none'}: {summary['policy_note']}",
        "plant: hole drilled (m)": plant["drilled_m"], "plant: mean ROP (m/h)": plant["mean_rop_m_s"] * 3600,
        "plant: stick-slip, share of on-bottom time": f"{plant['stuck_fraction_on_bottom']:.2%} "
                                                      f"({plant['stuck_s']:.1f} s of {plant['on_bottom_s']:.0f} s)",
        "NMPC solve p50 / p99 (ms)": (f"{solver['median_ms']:.1f} / {solver['p99_ms']:.1f}" if solver else "n/a"),
        "rig active set point, engaged → end": " → ".join(
            f"{said(rig[f'{when}_active_wob_n'], 'N', 'kN', '.4g')}, "
            f"{said(rig[f'{when}_active_rotary_speed_rad_s'], 'rad/s', 'rpm', '.3g')}"
            for when in ("initial", "final")),
        "dashboard (stopped)": summary["dashboard"], "store": summary["store"]})


# --- serve ------------------------------------------------------------------------------------

def _host_port(text: str) -> tuple[str, int]:
    host, sep, port = text.rpartition(":")
    if not sep or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise _fail(f"--wits {text!r}: expected HOST:PORT with a port 1-65535")
    return host, int(port)


def _certificates_in(folder: Path):
    from ..io.opcua_rig import RigCertificates

    certs = RigCertificates(folder / "server_cert.der", folder / "server_key.pem", folder / "client_cert.der",
                            folder / "client_key.pem", folder / "trusted_clients")
    missing = [p.name for p in (certs.server_cert, certs.client_cert, certs.client_key) if not p.is_file()]
    if missing:
        raise _fail(f"--certs {folder}: missing {', '.join(missing)} (the layout of "
                    "drilltwin.io.opcua_rig.make_certificates: the rig's server_cert.der, our client_cert.der "
                    "and client_key.pem)")
    return certs


async def _serve(scenario, wits: tuple[str, int], opcua: Optional[str], user: Optional[str], password: Optional[str],
                 certs_dir: Optional[Path], name: str, store_url: str, port: Optional[int], engage: bool,
                 duration: Optional[float], as_json: bool, policy: str = "nmpc", anonymous_view: bool = False,
                 host_names: tuple[str, ...] = ()) -> dict:
    from ..app import build_case
    from ..control.envelope import EnvelopeLimits
    from ..io.store import open_store
    from ..io.wits0_net import Wits0Client
    from ..twin.hub import TwinHub
    from ..twin.runtime import Twin, TwinSettings, running, scaled_timing

    stop = _stop_on_signals()
    case = build_case(scenario)
    timing = scaled_timing(1.0, 1.0)
    limits = EnvelopeLimits.from_scenario(scenario, data_deadline_s=timing["data_deadline_s"],
                                          control_deadline_s=timing["control_deadline_s"], options=case.options)
    client = controller = web = None

    def emit(event: dict) -> None:
        if as_json:
            typer.echo(json.dumps(json_record(event), default=str), nl=True)

    store = open_store(store_url)
    try:
        if opcua is not None:
            from ..control.policies import make_policy
            from ..io.opcua_rig import RigClient
            from ..live import live_setup, rate_checked

            client = RigClient(opcua, username=user, password=password, certificates=_certificates_in(certs_dir))
            try:
                await client.connect()
            except Exception as exc:
                client = None
                raise _fail(f"OPC UA connection to {opcua} as {user!r} refused: {type(exc).__name__}: {exc}", 3)
            setup = live_setup(scenario)
            controller, note = rate_checked(make_policy(policy, setup), setup, await client.surface_rate_hz())
            console.print(f"auto-driller: {escape(note)}")
        hub = TwinHub()
        twin = Twin(scenario, store, hub, TwinSettings(name, control_period_s=timing["control_period_s"]),
                    rig=client, controller=controller, limits=limits,
                    on_flush=lambda acked, last: emit({"event": "flush", "acknowledged": acked, "last_index": last}))
        if client is not None:
            client.on_link = twin.rig_link_changed
        if controller is not None and controller.sample_rate_hz:
            await client.subscribe_surface(lambda sample: twin.sample(sample.t_s, sample.values),
                                           period_s=1.0 / controller.sample_rate_hz)
        emit({"event": "started", "well": name, "resume_after": twin.resume_after})
        if port is not None:
            from ..web.app import create_app
            from ..web.auth import AuthConfig, Authenticator, hash_password
            from ..web.server import WebServer

            given = os.environ.get(WEB_PASSWORD_ENV)
            web_password = given or secrets.token_urlsafe(12)
            try:
                web = WebServer(create_app(hub, Authenticator(AuthConfig(users={"driller": hash_password(
                    web_password)}, anonymous_read=anonymous_view)), host_names), port)
            except ValueError as exc:
                raise _fail(str(exc))
            url = await web.start()
            shown = f"from ${WEB_PASSWORD_ENV}" if given else web_password
            console.print(f"dashboard on {url} (log in as driller, password {shown}, to "
                          f"{'act' if anonymous_view else 'view and act'})")
        feed = Wits0Client(*wits, backoff_initial_s=0.5, idle_timeout_s=30.0)
        async with running(twin, feed):
            if engage:
                await _wait_for_frames(twin, stop)
                decision = await twin.engage("serve --engage")
                if not decision.accepted:
                    console.print(f"[yellow]auto-driller not engaged:[/yellow] {escape('; '.join(decision.reasons))}")
            t0, said = time.monotonic(), 0
            while not stop.is_set() and (duration is None or time.monotonic() - t0 < duration):
                await _pause(stop, 0.5)
                said = _say_gaps(feed, said, emit)
        return twin.summary().to_dict()
    finally:
        if web is not None:
            await web.stop()
        if client is not None:
            with contextlib.suppress(Exception):
                await client.disconnect()
        store.close()


@cli.command("serve")
def serve_cmd(
    wits: str = typer.Option(..., help="The rig's WITS0 feed, HOST:PORT."),
    opcua: Optional[str] = typer.Option(None, help="The rig's OPC UA endpoint (none: advisory only, nothing written)."),
    user: Optional[str] = typer.Option(None, help="OPC UA user name."),
    password_env: Optional[str] = typer.Option(None, help="Environment variable holding the OPC UA password."),
    certs: Optional[Path] = typer.Option(None, help="Folder with server_cert.der, client_cert.der, client_key.pem."),
    well: Path = typer.Option(DEMO_WELL, help="Scenario YAML of the well (bit, string, rig limits)."),
    name: Optional[str] = typer.Option(None, help="Well name in the store (default: the scenario's name)."),
    out: Path = typer.Option(Path("out/serve"), help="Folder of the default store (twin.db)."),
    store: Optional[str] = typer.Option(None, help="Store URL instead of out/twin.db."),
    port: int = typer.Option(8000, min=0, max=65535, help="Dashboard port on 127.0.0.1 (0: a free one)."),
    no_web: bool = typer.Option(False, "--no-web", help="No dashboard."),
    engage: bool = typer.Option(False, "--engage", help="Engage the auto-driller at start (needs --opcua)."),
    policy: str = typer.Option("nmpc", help="The auto-driller (with --opcua): nmpc if the rig offers 10-Hz surface "
                                            "samples (else the static optimum, with the reason), static, fixed, ..."),
    duration: Optional[float] = typer.Option(None, min=0.1, help="Stop after this many wall seconds (default: run "
                                                                 "until interrupted)."),
    as_json: bool = typer.Option(False, "--json", help="JSON lines on stdout: started, every flush (acknowledged "
                                                       "samples), the summary."),
    allow_anonymous_view: bool = ANONYMOUS_VIEW,
    host_name: Optional[list[str]] = HOST_NAMES,
) -> None:
    """Run the twin against a live WITS0 feed; with --opcua, write set points through the envelope."""
    scenario = load(well)
    password = None
    if opcua is not None:
        if not (user and password_env and certs):
            raise _fail("--opcua needs --user, --password-env and --certs")
        password = os.environ.get(password_env)
        if not password:
            raise _fail(f"--password-env {password_env}: the environment variable is not set or empty")
    if engage and opcua is None:
        raise _fail("--engage needs --opcua: there is no rig to write to")
    if store is None:
        output_folder(out)
    summary = asyncio.run(_serve(scenario, _host_port(wits), opcua, user, password, certs, name or scenario.name,
                                 _store_url(store, out), None if no_web else port, engage, duration, as_json,
                                 policy, allow_anonymous_view, tuple(host_name or ())))
    if as_json:
        typer.echo(json.dumps(json_record({"event": "summary"} | summary), default=str))
    else:
        _report(summary, f"drilltwin serve: {summary['well']}", False)


# --- replay -----------------------------------------------------------------------------------

@cli.command("replay")
def replay_cmd(
    file: Path = typer.Argument(..., help="Recorded well: WITS0 capture, WITSML log, CSV or LAS."),
    format: Format = typer.Option(Format.auto, "--format", help="File format (auto: from the suffix)."),
    pace: Optional[float] = typer.Option(None, min=1e-6, help="Multiple of real time (default: as fast as possible)."),
    out: Path = typer.Option(..., help="Folder for twin.db, tracks.csv and replay.png."),
    well: Optional[Path] = typer.Option(None, help="Scenario YAML of the recorded well: adds the EKF estimate and "
                                                   "ζ for ε (without it: E–S bounds only)."),
    window: float = typer.Option(25.0, min=1.0, help="Depth window of the E–S friction lines [m]."),
    csv_preset: Optional[str] = typer.Option(None, help="CSV preset (drilltwin.io.logs.CSV_PRESETS) instead of "
                                                        "recognising the columns by name."),
    channels: Optional[Path] = typer.Option(None, "--channels", help="Mapping YAML: source column -> channel "
                                                                     "(and unit), overriding recognition."),
    bit_size: Optional[str] = typer.Option(None, "--bit-size", help="Bit size when the file has none, with a unit "
                                                                    "(e.g. '8.5 in', '215.9 mm')."),
    store: Optional[str] = typer.Option(None, help="Store URL instead of a fresh out/twin.db."),
    as_json: bool = typer.Option(False, "--json", help="Print the result as JSON on stdout."),
) -> None:
    """Replay a recorded well through the twin: rig states, MSE and ROP tracks, rock strength, a plot."""
    from ..twin.replay import run_replay

    scenario = None if well is None else load(well)
    bit_size_m = quantity(bit_size, "length", "--bit-size", None)
    try:
        with console.status(f"replaying {escape(file.name)} ..."):
            result = run_replay(file, out, fmt=format.value, pace=pace, scenario=scenario, store_url=store,
                                window_m=window, csv_preset=csv_preset, channels=channels, bit_size_m=bit_size_m,
                                units=Units.system)
    except (ValueError, FileNotFoundError) as exc:
        raise _fail(str(exc))
    d = result.to_dict()
    if as_json:
        typer.echo(json.dumps(json_record(json_safe(d)), default=str))
        return
    rock = [w for w in result.rock if w.consistent]
    _report(d["summary"], f"drilltwin replay: {file.name}", False, {
        "depth interval (m)": None if result.depth_range_m is None else tuple(result.depth_range_m),
        "E–S windows (consistent / all)": f"{len(rock)} / {len(result.rock)}",
        "tracks": str(result.tracks_csv), "plot": str(result.plot_png), "wall time (s)": result.wall_s})
    from rich.console import Console

    Console().print(table(f"rig states: {file.name}", _rig_state_rows(result.rig_states)))
    for note in result.notes:
        console.print(f"note: {escape(note)}")


def _rig_state_rows(states: dict) -> dict[str, object]:
    """The replay's rig-state breakdown as table rows: per state, then the totals."""
    from ..estimate.rig_state import RigState

    if states.get("basis") == "time":
        rows = {RigState[name.upper()].label: f"{v['hours']:.2f} h ({v['percent']:.1f} %)"
                for name, v in states["per_state"].items()}
        conn = states["connections"]
        s2s, w2w = conn["slips_to_slips"], conn["weight_to_weight"]
        rows |= {"drilling time (h)": states["drilling_h"], "flat time: not drilling (h)": states["flat_h"],
                 "unknown (h)": states["unknown_h"], "gaps in the log (h)": states["gap_h"],
                 "connections while drilling": s2s["count"]}
        for label, st in (("slips to slips", s2s), ("weight to weight (off bottom to back on bottom)", w2w)):
            if st["count"]:
                rows[f"{label}: median (p10-p90) (min)"] = (f"{st['median_s'] / 60:.1f} "
                                                           f"({st['p10_s'] / 60:.1f}-{st['p90_s'] / 60:.1f})")
        return rows
    rows = {RigState[name.upper()].label: f"{v['rows']} rows, {said(v['metres'], 'm', 'm', '.1f')} "
                                          f"({v['percent_rows']:.1f} % of rows)"
            for name, v in states["per_state"].items()}
    return rows | {"basis": states["basis"], "drilled (m)": states["drilling_m"],
                   "gaps in the log (m)": states["gap_m"]}
