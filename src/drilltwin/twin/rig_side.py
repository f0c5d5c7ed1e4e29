"""The rig side of the demo: the virtual rig drilling the scenario's well (formation layers of
different strength), its OPC UA control server, and a WITS0 TCP feed of its frames.

    side = RigSide(scenario, make_certificates(pki), {"twin": password}, RigSideSettings(speedup=30))
    await side.start()            # side.wits_port, side.endpoint
    ...
    await side.stop()

The RigServer (drilltwin.io.opcua_rig) advances the rig in surface steps of 1/surface_rate_hz
of simulated time, one every 1/(surface_rate_hz · speedup) of wall time, and after each step
writes the surface measurements (hook load, WOB, torque, rotary speed, block position,
standpipe pressure, hole and bit depth) to OPC UA with one SourceTimestamp, the rig's UNIX
time (epoch_s + simulated time); the other measurements and Status/ every frame_interval_s.
The frame of every frame_interval_s (the rig's report at the end of that surface step, so its
ROP and flow out are over that step) is also encoded as a WITS0 record 01 (drilltwin.io.wits0.encode_frame, time stamped to the whole
second) and sent to every client of a Wits0Server on loopback: the 1-Hz recording feed.

For fault drills: `cut_feed` closes the WITS0 server (clients see the connection closed and
cannot reconnect), `restore_feed` opens it again on the same port, `mute`/`unmute` stop and
resume sending while connections stay open (stale data). The rig keeps drilling throughout.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Mapping
from dataclasses import dataclass

from ..config import Scenario
from ..io.channels import Frame
from ..io.opcua_rig import RigCertificates, RigServer
from ..io.wits0 import encode_frame
from ..io.wits0_net import Wits0Server
from .virtual_rig import RigSettings, VirtualRig

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class RigSideSettings:
    """speedup: simulated seconds per wall second [-]; frame_interval_s: simulated time between
    frames, a whole number of seconds (WITS0 time items have 1-s resolution) [s];
    surface_rate_hz: surface steps per simulated second, a whole number per frame [Hz];
    heartbeat_timeout_s: the rig's watchdog on the client's heartbeat [wall s]; host, ports:
    where the OPC UA and WITS0 servers listen (port 0: a free one)."""

    speedup: float = 30.0
    frame_interval_s: float = 1.0
    surface_rate_hz: float = 10.0
    heartbeat_timeout_s: float = 2.0
    host: str = "127.0.0.1"
    wits_port: int = 0
    opcua_port: int = 0

    def __post_init__(self) -> None:
        for name in ("speedup", "heartbeat_timeout_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} = {value!r}: valid range > 0")
        fi = self.frame_interval_s
        if not (math.isfinite(fi) and fi >= 1 and fi == round(fi)):
            raise ValueError(f"frame_interval_s = {fi!r}: valid range a whole number of seconds >= 1")
        rate = self.surface_rate_hz
        if not (math.isfinite(rate) and rate > 0 and abs(rate * fi - round(rate * fi)) < 1e-9 and rate * fi >= 1):
            raise ValueError(f"surface_rate_hz = {rate!r}: valid range > 0 with a whole number >= 1 of steps "
                             f"per frame_interval_s = {fi!r} s")

    @property
    def steps_per_frame(self) -> int:
        """Surface steps in one frame interval [-]."""
        return round(self.surface_rate_hz * self.frame_interval_s)


class _StreamingRig:
    """The rig as the RigServer sees it: the frame of every frame interval also goes out as WITS0."""

    def __init__(self, rig: VirtualRig, side: RigSide):
        self._rig, self._side = rig, side
        self._steps = 0

    def __getattr__(self, name: str):
        return getattr(self._rig, name)

    def advance(self, dt_s: float) -> Frame:
        frame = self._rig.advance(dt_s)
        self._side.last_frame = frame
        self._steps += 1
        if self._steps % self._side.settings.steps_per_frame == 0:
            self._side._send(frame)
        return frame


class RigSide:
    """VirtualRig + RigServer + Wits0Server (see the module docstring). users: OPC UA user
    name → password of those who may write set points."""

    def __init__(self, scenario: Scenario, certificates: RigCertificates, users: Mapping[str, str],
                 settings: RigSideSettings = RigSideSettings(), rig_settings: RigSettings | None = None):
        self.scenario, self.settings = scenario, settings
        self.rig = VirtualRig(scenario, rig_settings or RigSettings(epoch_s=float(int(time.time()))))
        self.server = RigServer(_StreamingRig(self.rig, self), certificates, dict(users), host=settings.host,
                                port=settings.opcua_port,
                                update_period_s=1.0 / (settings.surface_rate_hz * settings.speedup),
                                speedup=settings.speedup, heartbeat_timeout_s=settings.heartbeat_timeout_s,
                                frame_every=settings.steps_per_frame, stamp_rig_time=True)
        self.wits: Wits0Server | None = None
        self.wits_port = settings.wits_port
        self.endpoint = ""
        self.muted = False
        self.sent = self.not_sent = 0
        self.last_frame: Frame | None = None

    @property
    def total_depth_m(self) -> float:
        return self.scenario.well.depth

    @property
    def reached_td(self) -> bool:
        """The hole has reached the well's total depth (the rig drills on; the demo stops)."""
        return self.rig.hole_depth_m >= self.total_depth_m

    async def start(self) -> None:
        await self._open_feed()
        self.endpoint = await self.server.start()

    async def stop(self) -> None:
        await self.server.stop()
        await self.cut_feed()

    async def __aenter__(self) -> RigSide:
        await self.start()
        return self

    async def __aexit__(self, *exc) -> None:
        await self.stop()

    async def _open_feed(self) -> None:
        self.wits = Wits0Server(self.settings.host, self.wits_port)
        self.wits_port = await self.wits.start()

    async def cut_feed(self) -> None:
        """Close the WITS0 server and every connection to it."""
        if self.wits is not None:
            wits, self.wits = self.wits, None
            await wits.stop()

    async def restore_feed(self) -> None:
        """Listen again on the same port."""
        if self.wits is None:
            await self._open_feed()

    def mute(self) -> None:
        """Stop sending frames; connections stay open (the feed goes stale)."""
        self.muted = True

    def unmute(self) -> None:
        self.muted = False

    def _send(self, frame: Frame) -> None:
        if self.muted or self.wits is None:
            return
        try:
            text = encode_frame(Frame(float(round(frame.time_s)), frame.values, frame.source))
        except ValueError as exc:  # a value outside its channel's range: the frame is not sent, and said so
            self.not_sent += 1
            log.warning("rig frame at %.6g s not sent over WITS0: %s", frame.time_s, exc)
            return
        self.wits.broadcast(text)
        self.sent += 1
