"""The running twin, assembled: the virtual rig (or a real rig's feeds), store, OPC UA rig link,
policy, safety envelope, hub and dashboard, from a scenario and options. `drilltwin demo`, the
benchmarks and the tests call `demo_twin`; the CLI only parses options and shows progress.

    async with demo_twin(scenario, DemoOptions(policy="nmpc")) as demo:
        await demo.engage()
        ...                                  # demo.twin, demo.side, demo.url
    demo.summary()

`run_training` runs a training scenario (drilltwin.twin.training: scripted events, a score) on
the same demo.

The policy's rate: a policy that needs samples at `sample_rate_hz` (the NMPC: 10 Hz) gets them
from the rig's OPC UA subscription; a rig that offers fewer gets the static optimum instead,
and the reason is shown (`DemoTwin.policy_note`, an advisory).
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import math
import secrets
import time
from dataclasses import dataclass
from pathlib import Path

from .app import build_case
from .config import Scenario
from .control.envelope import EnvelopeLimits
from .control.policies import Setup, make_policy
from .control.policy import Policy, policy_names
from .io.folders import output_folder

log = logging.getLogger(__name__)

NMPC_SPEEDUP = 3.0
"""Default rig time per wall time of a demo driven by a policy on 10-Hz samples: 30 NMPC solves
per wall second fit one core with the virtual rig and the servers on the other."""
STATIC_SPEEDUP = 30.0
"""Default speedup of a demo driven on the 1-Hz frames."""
MAX_STEPS_PER_WALL_S = 60.0
"""Most policy steps per wall second a demo asks of this machine: a policy on 10-Hz samples at
k× real time is stepped 10·k times a wall second, and one that falls behind plans on stale
samples."""


def live_setup(scenario: Scenario) -> Setup:
    """The policies' setup for a live rig: the scenario's case at its start depth, its rig
    limits and ramps (scenario.rig, as the envelope's and the virtual rig's), a stand (or the
    rest of the formation) ahead."""
    depth = scenario.simulation.start_depth
    stand = min(30.0, scenario.formation.base_m - depth)
    return Setup.create(scenario, build_case(scenario), stand_m=stand, start_depth_m=depth, live=True)


def rate_checked(policy: Policy, setup: Setup, rig_rate_hz: float | None) -> tuple[Policy, str]:
    """The policy, if the rig's surface samples come fast enough for it (rig_rate_hz [Hz]; None:
    frames only), else the static optimum (the policy closed); and why."""
    name, need = policy.name, policy.sample_rate_hz
    if need is None or (rig_rate_hz is not None and rig_rate_hz >= need * (1 - 1e-6)):
        return policy, f"{name} on {'the frames' if need is None else f'{rig_rate_hz:g}-Hz rig samples'}"
    policy.close()
    offered = "only its 1-Hz frames" if rig_rate_hz is None else f"{rig_rate_hz:g} Hz"
    return make_policy("static", setup), (f"the {name} policy needs {need:g}-Hz surface samples and the rig offers "
                                          f"{offered}: the static optimum drives instead")


@dataclass(frozen=True)
class DemoOptions:
    """policy: a registered policy name (None: watch and advise only); speedup: rig time per wall
    time (None: NMPC_SPEEDUP for a policy on samples, else STATIC_SPEEDUP); port: dashboard
    port (0: free); out: folder for the store and certificates; store_url: instead of
    out/twin.db; surface_rate_hz: the virtual rig's OPC UA sample rate [Hz of rig time];
    web_password: the dashboard user's (None: a random one, in DemoTwin.web_password);
    anonymous_view: the dashboard shows the rig without a log-in (acting still needs one);
    host_names: names besides 127.0.0.1 and localhost the dashboard answers to."""

    policy: str | None = "nmpc"
    speedup: float | None = None
    port: int = 8000
    out: Path = Path("out/demo")
    store_url: str | None = None
    surface_rate_hz: float = 10.0
    web_password: str | None = None
    anonymous_view: bool = False
    host_names: tuple[str, ...] = ()


class DemoTwin:
    """A running demo (see demo_twin): twin, side (the virtual rig's servers), client (the
    twin's OPC UA link), url and credentials of the dashboard, the policy and why it drives."""

    def __init__(self, **parts):
        self.__dict__.update(parts)

    async def first_frames(self, timeout_s: float = 60.0, stop: asyncio.Event | None = None) -> None:
        """Wait until the twin has its first frames (what engaging needs); TimeoutError after
        timeout_s [wall s]; returns early when `stop` is set."""
        deadline = time.monotonic() + timeout_s
        while self.twin.frames < 2 and not (stop is not None and stop.is_set()):
            if time.monotonic() > deadline:
                raise TimeoutError(f"no frames from the virtual rig's WITS0 feed within {timeout_s:g} s")
            await asyncio.sleep(0.05)

    async def engage(self, user: str = "demo"):
        """Engage the auto-driller; the envelope's decision. The summary's plant account starts here."""
        decision = await self.twin.engage(user)
        self.rig_t0, self.truth0, self.initial = self.side.rig.time_s, dict(self.side.rig.truth), self.side.rig.active
        return decision

    def summary(self) -> dict:
        """The twin's summary, the plant's own account of the run (stuck and on-bottom time, hole
        drilled, mean ROP over rig time) and the policy's figures (solve times)."""
        rig, truth = self.side.rig, self.side.rig.truth
        rig_time = rig.time_s - self.rig_t0
        on_bottom = truth["on_bottom_s"] - self.truth0["on_bottom_s"]
        stuck = truth["stuck_s"] - self.truth0["stuck_s"]
        drilled = truth["drilled_m"] - self.truth0["drilled_m"]
        policy = self.twin.controller
        report = {} if policy is None else policy.report()
        return self.twin.summary().to_dict() | {
            "policy": None if policy is None else policy.name, "policy_note": self.policy_note,
            "speedup": self.speedup, "rig_time_s": rig_time, "samples": self.twin.samples,
            "plant": {"on_bottom_s": on_bottom, "stuck_s": stuck,
                      "stuck_fraction_on_bottom": stuck / on_bottom if on_bottom > 0 else math.nan,
                      "drilled_m": drilled, "mean_rop_m_s": drilled / rig_time if rig_time > 0 else math.nan},
            "solver": report.get("solver"), "dashboard": self.url, "frames_sent": self.side.sent,
            "rig": {"hole_depth_m": rig.hole_depth_m, "initial_active_wob_n": self.initial[0],
                    "initial_active_rotary_speed_rad_s": self.initial[1], "final_active_wob_n": rig.active[0],
                    "final_active_rotary_speed_rad_s": rig.active[1], "refusals": list(self.side.server.refusals)}}


@contextlib.asynccontextmanager
async def demo_twin(scenario: Scenario, options: DemoOptions = DemoOptions()):
    """The whole loop on this machine: virtual rig → WITS0 (1 Hz, recorded) and OPC UA samples →
    twin → policy → envelope → OPC UA set points → rig, with the dashboard; stopped on exit."""
    from .io.opcua_rig import RigClient, make_certificates
    from .io.store import open_store
    from .io.wits0_net import Wits0Client
    from .twin.derived import DerivedSettings
    from .twin.hub import TwinHub
    from .twin.rig_side import RigSide, RigSideSettings
    from .twin.runtime import ScaledClock, Twin, TwinSettings, running, scaled_timing
    from .twin.virtual_rig import RigSettings
    from .web.app import create_app
    from .web.auth import AuthConfig, Authenticator, hash_password
    from .web.server import WebServer

    out = Path(options.out)
    output_folder(out)
    case = build_case(scenario)
    epoch = float(int(time.time()))
    rig_settings = RigSettings(epoch_s=epoch)
    if options.policy is not None and options.policy not in policy_names():
        raise ValueError(f"policy = {options.policy!r}: valid are {', '.join(policy_names())}")
    setup = live_setup(scenario)
    policy = None if options.policy is None else await asyncio.to_thread(make_policy, options.policy, setup)
    speedup = options.speedup or (NMPC_SPEEDUP if policy is not None and policy.sample_rate_hz else STATIC_SPEEDUP)
    stepped_on_samples = (policy is not None and policy.sample_rate_hz is not None
                          and options.surface_rate_hz >= policy.sample_rate_hz)   # else: the static optimum
    if stepped_on_samples and policy.sample_rate_hz * speedup > MAX_STEPS_PER_WALL_S:
        policy.close()
        top = MAX_STEPS_PER_WALL_S / policy.sample_rate_hz
        raise ValueError(f"speedup = {speedup:g}: the {policy.name} policy steps {policy.sample_rate_hz:g} times a "
                         f"second of rig time, {policy.sample_rate_hz * speedup:g} times a wall second at this "
                         f"speedup; valid range 1 <= speedup <= {top:g} (or a policy on the frames, e.g. static)")
    side_settings = RigSideSettings(speedup=speedup, surface_rate_hz=options.surface_rate_hz)
    timing = scaled_timing(speedup, side_settings.frame_interval_s)
    limits = EnvelopeLimits.from_scenario(scenario, data_deadline_s=timing["data_deadline_s"],
                                          control_deadline_s=timing["control_deadline_s"], options=case.options)
    certs = make_certificates(out / "pki")
    ua_user, ua_password = "twin", secrets.token_urlsafe(16)
    web_user, web_password = "driller", options.web_password or secrets.token_urlsafe(12)
    store_url = options.store_url or f"sqlite:///{(out / 'twin.db').absolute()}"
    clock = ScaledClock(speedup, epoch)   # the twin's and the hub's: audit and advisories on one clock, rig time
    hub = TwinHub(clock=clock)
    web_auth = AuthConfig(users={web_user: hash_password(web_password)}, anonymous_read=options.anonymous_view)
    web = WebServer(create_app(hub, Authenticator(web_auth), options.host_names), options.port)
    store = open_store(store_url)
    side = RigSide(scenario, certs, {ua_user: ua_password}, side_settings, rig_settings)
    client = None
    well = f"demo-{time.strftime('%Y%m%dT%H%M%S')}"
    try:
        await side.start()
        url = await web.start()
        client = RigClient(side.endpoint, username=ua_user, password=ua_password, certificates=certs)
        await client.connect()
        note = "no auto-driller: watching and advising only"
        if policy is not None:
            policy, note = rate_checked(policy, setup, await client.surface_rate_hz())
        twin = Twin(scenario, store, hub, TwinSettings(well, control_period_s=timing["control_period_s"]),
                    rig=client, controller=policy, limits=limits, clock=clock,
                    derived=DerivedSettings(case.bit.radius_m * 2, rig_settings.nozzle_area_m2))
        client.on_link = twin.rig_link_changed
        if policy is not None and policy.sample_rate_hz:
            await client.subscribe_surface(lambda sample: twin.sample(sample.t_s, sample.values),
                                           period_s=max(0.02, 1.0 / options.surface_rate_hz / speedup))
        feed = Wits0Client("127.0.0.1", side.wits_port, wall_clock=twin.clock, backoff_initial_s=0.2,
                           idle_timeout_s=5.0)
        async with running(twin, feed):
            twin.advise("info", "POLICY", note, 1.0)
            demo = DemoTwin(twin=twin, side=side, client=client, url=url, store_url=store_url, well=well,
                            web_user=web_user, web_password=web_password, ua_user=ua_user, ua_password=ua_password,
                            certificates=out / "pki", speedup=speedup, policy_note=note, rig_t0=side.rig.time_s,
                            truth0=dict(side.rig.truth), initial=side.rig.active)
            yield demo
    finally:
        if client is not None:
            with contextlib.suppress(Exception):
                await client.disconnect()
        await web.stop()
        await side.stop()
        store.close()



@dataclass(frozen=True)
class TrainingResult:
    """The score (score.json's content) and where it was written."""

    score: dict
    score_json: Path
    plot_png: Path


async def run_training(scenario, training, options, *, on_start=None,
                       wall_timeout_s: float | None = None) -> TrainingResult:
    """Run `scenario` with its `training` section on the live demo with `options` (a
    drilltwin.live.DemoOptions; policy None: by hand, through the dashboard) and write
    options.out/score.json and score.png. on_start(demo): once the rig runs (to show the
    dashboard). wall_timeout_s: a bound on the run (default 3 × time_limit / speedup + 60 s)."""
    from .twin.training import Recorder, training_report, write_score

    async with demo_twin(scenario, options) as demo:
        twin, rig = demo.twin, demo.side.rig
        if on_start is not None:
            on_start(demo)
        await demo.first_frames()
        if twin.controller is not None:
            decision = await demo.engage("train")
            if not decision.accepted:
                raise RuntimeError(f"the auto-driller was not engaged: {'; '.join(decision.reasons)}")
        queue = twin.hub.subscribe()
        recorder = Recorder(scenario, training, rig, queue, rig.time_s)
        rig.add_observer(recorder)
        limit = wall_timeout_s or 3 * training.time_limit / demo.speedup + 60
        deadline = time.monotonic() + limit
        try:
            while not recorder.done:
                if time.monotonic() > deadline:
                    raise TimeoutError(f"the run did not end within {limit:g} s of wall time (rig time "
                                       f"{recorder.account.t_s:.0f} s of {training.time_limit:g} s)")
                await asyncio.sleep(0.05)
        finally:
            rig.remove_observer(recorder)
            twin.hub.unsubscribe(queue)
        if recorder.error is not None:
            raise RuntimeError(f"the training run failed: {recorder.error!r}") from recorder.error
        summary = demo.summary()
    result = training_report(recorder, summary, scenario, training)
    return TrainingResult(result, *write_score(result, Path(options.out)))
