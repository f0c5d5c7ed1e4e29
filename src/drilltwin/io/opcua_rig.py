"""OPC UA rig-control server over a rig plant (the virtual rig, or any object with its
interface, `RigPlant`), and the client the twin uses to read it and write set points.

Address space, namespace "urn:drilltwin:rig", under Objects/DrillingRig (D-WIS-style browse
names; the node ids are opaque numbers the server assigns, so a client finds the nodes by
browsing: RigClient does); every variable has EngineeringUnits (EUInformation, UNECE codes)
and a description naming its SI unit:
- Measurements/ (read-only): HoleDepth, BitDepth, ROP, SurfaceWOB, HookLoad, BlockPosition,
  SurfaceRotarySpeed, SurfaceTorque, StandpipePressure, FlowIn, FlowOut, ActivePitVolume,
  PitGain, MudDensityIn, MudDensityOut (MEASUREMENTS). The surface ones (SURFACE_CHANNELS)
  are written after every update, the others every `frame_every` updates; each variable's
  MinimumSamplingInterval is its interval [ms of rig time], so a client learns the rates.
  The values of one update share one SourceTimestamp: the publication's wall time, or with
  stamp_rig_time the rig's own time of the frame (its UNIX epoch + simulated time). A dropped
  sensor value has status BadSensorFailure and no value.
- SetPoints/ (writable): DesiredWOB [N], SurfaceRPM (desired surface rotary speed) [rad/s],
  WOBLimitHigh [N], SurfaceRPMLimitHigh [rad/s], TorqueLimitHigh [N·m], AutoDrillerEnabled,
  Heartbeat (a counter the client increases). A write goes to the plant through its own
  limits; it is refused with BadOutOfRange outside them and with BadInvalidState for a set
  point while the auto-driller is disengaged. The nodes show the plant's current values.
- Status/ (read-only): ActiveWOB, ActiveSurfaceRPM (the ramping set point), SimulationTime [s],
  Alarms, DisengageReason.
- Limits/ (read-only): RigWOBMax, RigSurfaceRPMMax, RigTorqueMax, RigHookLoadMax, WOBRampRate,
  SurfaceRPMRampRate, HeartbeatTimeout.

Security (see _opcua_security): endpoints Basic256Sha256 and Aes256Sha256RsaPss, SignAndEncrypt
only (no Sign-only channel, which would carry a password readable); client certificates must be
in the server's trust directory; a write needs a username/password login over an encrypted
channel, and a None channel takes no password at all
(the session activation is refused, right password or wrong). With allow_anonymous_read the
server also offers a None endpoint and anonymous logins, both read-only. Refused logins and
writes are logged ("drilltwin.io.opcua_rig") and kept in RigServer.refusals.

Rig watchdog: while the auto-driller is engaged the client must change Heartbeat at least every
heartbeat_timeout_s; otherwise the server disengages the auto-driller (the plant holds its set
point). Network: loopback by default, port 0 picks a free port.

Client link: RigClient watches its connection (asyncua's keep-alive read every watchdog_s);
on a loss it sets link_up False, calls on_link(False, reason), refuses every request at once
with ConnectionError, and reconnects with jitter-free exponential backoff (backoff_delays:
0.2 s doubling to 5 s) until disconnect(); after a reconnect it browses the nodes again,
re-creates its surface subscriptions and calls on_link(True, reason).
"""

from __future__ import annotations

import asyncio
import contextlib
import functools
import logging
import math
import time
from collections import deque
from collections.abc import Iterator
from dataclasses import dataclass
from datetime import datetime, timezone
from typing import Callable, Protocol

from asyncua import Client, ua
from asyncua.client.ua_client import UaClientState
from asyncua.crypto.security_policies import SecurityPolicyBasic256Sha256
from asyncua.crypto.truststore import TrustStore
from asyncua.crypto.validator import CertificateValidator, CertificateValidatorOptions

from ..config import RigLimits
from ._opcua_security import (
    CLIENT_URI, SERVER_URI, AccessRules, PasswordUsers, RigCertificates, UAServer, make_certificates,
)
from .channels import CHANNELS, Frame

__all__ = ["MEASUREMENTS", "NAMESPACE", "SURFACE_CHANNELS", "RigCertificates", "RigClient", "RigPlant", "RigServer",
           "RigStatus", "SurfaceSample", "SurfaceSubscription", "backoff_delays", "make_certificates"]

log = logging.getLogger(__name__)

NAMESPACE = "urn:drilltwin:rig"

MEASUREMENTS = {
    "HoleDepth": "hole_depth", "BitDepth": "bit_depth", "ROP": "rop", "SurfaceWOB": "wob",
    "HookLoad": "hook_load", "BlockPosition": "block_position", "SurfaceRotarySpeed": "rotary_speed",
    "SurfaceTorque": "surface_torque", "StandpipePressure": "standpipe_pressure", "FlowIn": "flow_in",
    "FlowOut": "flow_out", "ActivePitVolume": "pit_volume", "PitGain": "pit_gain",
    "MudDensityIn": "mud_density_in", "MudDensityOut": "mud_density_out",
}
"""Browse name → canonical channel (io/channels.py)."""

SURFACE_CHANNELS = ("hook_load", "wob", "surface_torque", "rotary_speed", "block_position", "standpipe_pressure",
                    "hole_depth", "bit_depth")
"""The canonical channels of the high-rate surface measurements (written after every update)."""

_SURFACE_NAMES = tuple(name for name, channel in MEASUREMENTS.items() if channel in SURFACE_CHANNELS)
_FOLDERS = ("Measurements", "SetPoints", "Status", "Limits")

# UNECE Recommendation 20 common codes of the SI units used here (OPC 10000-8 §5.6.3).
_UNECE = {"m": "MTR", "m/s": "MTS", "N": "NEW", "N*m": "NU", "Pa": "PAL", "m^3/s": "MQS", "m^3": "MTQ",
          "rad/s": "2A", "rad/s^2": "2B", "kg/m^3": "KMQ", "s": "SEC"}


def _eu(unit: str) -> ua.EUInformation:
    """EUInformation of an SI unit; UnitId from its UNECE code, -1 when it has none."""
    code = _UNECE.get(unit)
    unit_id = -1 if code is None else sum(ord(c) << 8 * (len(code) - 1 - i) for i, c in enumerate(code))
    return ua.EUInformation(NamespaceUri="http://www.opcfoundation.org/UA/units/un/cefact", UnitId=unit_id,
                            DisplayName=ua.LocalizedText(unit), Description=ua.LocalizedText(unit))


class RigPlant(Protocol):
    """What the server needs of a rig (drilltwin.twin.VirtualRig has it). SI units."""

    hard_limits: RigLimits
    limit_high: dict[str, float]            # operator high limits: "wob", "rotary_speed", "torque"
    auto_driller_enabled: bool
    disengage_reason: str

    @property
    def time_s(self) -> float: ...
    @property
    def target(self) -> tuple[float, float]: ...
    @property
    def active(self) -> tuple[float, float]: ...
    @property
    def ramp_rates(self) -> tuple[float, float]: ...
    @property
    def alarms(self) -> tuple[str, ...]: ...
    def advance(self, dt_s: float) -> Frame: ...
    def set_point(self, wob_n: float | None = None, rotary_speed_rad_s: float | None = None, *,
                  remote: bool = False) -> None: ...
    def set_limit_high(self, key: str, value: float) -> None: ...
    def engage_auto_driller(self) -> None: ...
    def disengage_auto_driller(self, reason: str) -> None: ...


@dataclass(frozen=True)
class _Writable:
    name: str
    unit: str
    description: str
    variant: ua.VariantType
    read: Callable[[RigPlant], object]


_SETPOINTS = (
    _Writable("DesiredWOB", "N", "desired surface weight on bit [N]", ua.VariantType.Double, lambda r: r.target[0]),
    _Writable("SurfaceRPM", "rad/s", "desired surface rotary speed [rad/s]", ua.VariantType.Double,
              lambda r: r.target[1]),
    _Writable("WOBLimitHigh", "N", "operator high limit of WOB [N]", ua.VariantType.Double,
              lambda r: r.limit_high["wob"]),
    _Writable("SurfaceRPMLimitHigh", "rad/s", "operator high limit of surface rotary speed [rad/s]",
              ua.VariantType.Double, lambda r: r.limit_high["rotary_speed"]),
    _Writable("TorqueLimitHigh", "N*m", "operator high limit of surface torque [N·m]", ua.VariantType.Double,
              lambda r: r.limit_high["torque"]),
    _Writable("AutoDrillerEnabled", "", "remote set points accepted (true) or refused (false)",
              ua.VariantType.Boolean, lambda r: r.auto_driller_enabled),
)


@dataclass(frozen=True)
class RigStatus:
    """The rig side of the set points, as read by RigClient.status(): target and active
    (ramping) WOB [N] and surface rotary speed [rad/s], operator high limits, auto-driller."""

    target_wob_n: float
    target_rotary_speed_rad_s: float
    active_wob_n: float
    active_rotary_speed_rad_s: float
    wob_limit_high_n: float
    rotary_speed_limit_high_rad_s: float
    torque_limit_high_nm: float
    auto_driller_enabled: bool
    disengage_reason: str
    alarms: str
    simulation_time_s: float


def _now() -> datetime:
    return datetime.now(timezone.utc)


class _Measured(ua.DataValue):
    """A measurement's DataValue, never changed once written: asyncua deep-copies a written value
    for every monitored item (~40 µs each, most of the cost of a high-rate feed); this one may
    be shared instead."""

    __slots__ = ()

    def __deepcopy__(self, memo) -> _Measured:
        return self


class RigServer:
    """OPC UA server of a rig plant: advances it every update_period_s of wall time by
    speedup × that in simulated time and publishes the surface measurements of the frame; every
    frame_every updates also the other measurements and Status/; applies authorised writes.
    stamp_rig_time: SourceTimestamp = the frame's own time (else the wall time of publication)."""

    def __init__(self, rig: RigPlant, certificates: RigCertificates, users: dict[str, str], *,
                 host: str = "127.0.0.1", port: int = 0, allow_anonymous_read: bool = False,
                 update_period_s: float = 0.1, speedup: float = 1.0, heartbeat_timeout_s: float = 2.0,
                 frame_every: int = 1, stamp_rig_time: bool = False):
        for name, value in (("update_period_s", update_period_s), ("speedup", speedup),
                            ("heartbeat_timeout_s", heartbeat_timeout_s)):
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} = {value!r}: valid range > 0")
        if not 0 <= port <= 65535:
            raise ValueError(f"port = {port!r}: valid range 0..65535 (0: a free port)")
        if not (isinstance(frame_every, int) and frame_every >= 1):
            raise ValueError(f"frame_every = {frame_every!r}: valid range a whole number >= 1")
        self.rig, self.certificates = rig, certificates
        self.host, self.port, self.allow_anonymous_read = host, port, allow_anonymous_read
        self.update_period_s, self.speedup, self.heartbeat_timeout_s = update_period_s, speedup, heartbeat_timeout_s
        self.frame_every, self.stamp_rig_time = frame_every, stamp_rig_time
        self.updates = 0
        self.refusals: deque[str] = deque(maxlen=1000)
        self._users = PasswordUsers(users, allow_anonymous_read, self.refusals)
        self._ua: UAServer | None = None
        self._task: asyncio.Task | None = None
        self._nodes: dict[str, ua.NodeId] = {}
        self._shown: dict[str, object] = {}
        self._paused = False
        self._mirrored: set[int] = set()   # ids of the DataValues the server itself writes to SetPoints/
        self._last_beat = time.monotonic()
        self.endpoint = ""

    async def start(self) -> str:
        """Start listening; returns the endpoint URL (with the port actually bound)."""
        signed = AccessRules(True, True, "signed", self.refusals)
        unsigned = AccessRules(self.allow_anonymous_read, False, "unsigned (None)", self.refusals)
        server = UAServer(signed, unsigned)
        await server.init()
        server.set_endpoint(f"opc.tcp://{self.host}:{self.port}/drilltwin/rig")
        server.set_server_name("drilltwin virtual rig")
        await server.set_application_uri(SERVER_URI)
        await server.load_certificate(str(self.certificates.server_cert))
        await server.load_private_key(str(self.certificates.server_key))
        # SignAndEncrypt only: a Sign channel would carry a user-name token's password readable
        policies = [ua.SecurityPolicyType.Basic256Sha256_SignAndEncrypt,
                    ua.SecurityPolicyType.Aes256Sha256RsaPss_SignAndEncrypt]
        tokens = [ua.UserNameIdentityToken]
        if self.allow_anonymous_read:
            policies.append(ua.SecurityPolicyType.NoSecurity)
            tokens.append(ua.AnonymousIdentityToken)
        server.set_security_policy(policies)
        server.set_identity_tokens(tokens)
        server.iserver.set_user_manager(self._users)
        trust = TrustStore([self.certificates.trusted_clients], [])
        await trust.load()
        server.set_certificate_validator(CertificateValidator(
            CertificateValidatorOptions.TRUSTED_VALIDATION | CertificateValidatorOptions.PEER_CLIENT, trust))
        await self._build(server)
        await server.start()
        self._ua = server
        self.endpoint = f"opc.tcp://{self.host}:{server.bserver.port}/drilltwin/rig"
        self._last_beat = time.monotonic()
        self._task = asyncio.create_task(self._run())
        self._task.add_done_callback(self._ended)
        log.info("rig server listening on %s", self.endpoint)
        return self.endpoint

    def _ended(self, task: asyncio.Task) -> None:
        """The update loop ends only by stop(); if it failed, say so and make the rig hold."""
        if not task.cancelled() and task.exception() is not None:
            log.error("rig server update loop failed; no more updates", exc_info=task.exception())
            self.rig.disengage_auto_driller(f"rig server update loop failed: {task.exception()}")

    async def stop(self) -> None:
        if self._task is not None:
            self._task.cancel()
            try:
                await self._task
            except asyncio.CancelledError:
                pass
            self._task = None
        if self._ua is not None:
            server, self._ua = self._ua, None
            await server.stop()
            # asyncua keeps the sessions of lost connections for a resumption (OPC 10000-4 §6.7), even
            # after stop(); a stopped rig has none to resume
            for session in list(server.iserver._external_sessions.values()):
                await session.close_session()

    async def __aenter__(self) -> RigServer:
        await self.start()
        return self

    async def __aexit__(self, *exc) -> None:
        await self.stop()

    def pause(self) -> None:
        """Stop advancing the rig and publishing (a hung data feed); the values go stale."""
        self._paused = True

    def resume(self) -> None:
        self._paused = False

    @property
    def surface_interval_s(self) -> float:
        """Rig time between two updates of the surface measurements [s]."""
        return self.update_period_s * self.speedup

    # --- address space ----------------------------------------------------------------------
    async def _variable(self, folder, idx: int, path: str, value, variant: ua.VariantType, unit: str,
                        description: str):
        """A variable named by the last part of `path`, with a node id the server assigns."""
        node = await folder.add_variable(ua.NodeId(0, idx), ua.QualifiedName(path.split(".")[-1], idx),
                                         value, variant)
        await node.write_attribute(ua.AttributeIds.Description, ua.DataValue(ua.Variant(ua.LocalizedText(description))))
        if unit:
            await node.add_property(ua.NodeId(0, idx), ua.QualifiedName("EngineeringUnits", 0), _eu(unit))
        self._nodes[path] = node.nodeid
        return node

    async def _build(self, server: UAServer) -> None:
        idx = await server.register_namespace(NAMESPACE)
        rig_obj = await server.nodes.objects.add_object(ua.NodeId(0, idx), ua.QualifiedName("DrillingRig", idx))
        folders = {name: await rig_obj.add_folder(ua.NodeId(0, idx), ua.QualifiedName(name, idx))
                   for name in _FOLDERS}
        for name, channel_name in MEASUREMENTS.items():
            ch = CHANNELS[channel_name]
            node = await self._variable(folders["Measurements"], idx, f"Measurements.{name}", 0.0,
                                        ua.VariantType.Double, ch.unit, f"{ch.description} [{ch.unit}]")
            every = 1 if name in _SURFACE_NAMES else self.frame_every
            await node.write_attribute(ua.AttributeIds.MinimumSamplingInterval, ua.DataValue(
                ua.Variant(1000.0 * self.surface_interval_s * every, ua.VariantType.Double)))
        for w in _SETPOINTS:
            node = await self._variable(folders["SetPoints"], idx, f"SetPoints.{w.name}", w.read(self.rig), w.variant,
                                        w.unit, w.description)
            await node.set_writable()
            server.set_attribute_value_setter(node.nodeid, self._setter(w))
            self._shown[w.name] = w.read(self.rig)
        beat = await self._variable(folders["SetPoints"], idx, "SetPoints.Heartbeat", ua.UInt32(0),
                                    ua.VariantType.UInt32, "",
                                    "watchdog counter: change it at least every HeartbeatTimeout seconds")
        await beat.set_writable()
        server.set_attribute_value_setter(beat.nodeid, self._beat)
        for name, unit, text, variant in (
                ("ActiveWOB", "N", "WOB set point applied now (ramping) [N]", ua.VariantType.Double),
                ("ActiveSurfaceRPM", "rad/s", "surface rotary speed set point applied now (ramping) [rad/s]",
                 ua.VariantType.Double),
                ("SimulationTime", "s", "simulated time of the rig [s]", ua.VariantType.Double),
                ("Alarms", "", "limits the rig exceeds now", ua.VariantType.String),
                ("DisengageReason", "", "why the auto-driller is disengaged", ua.VariantType.String)):
            initial = "" if variant == ua.VariantType.String else 0.0
            await self._variable(folders["Status"], idx, f"Status.{name}", initial, variant, unit, text)
        hard, rates = self.rig.hard_limits, self.rig.ramp_rates
        for name, value, unit, text in (
                ("RigWOBMax", hard.max_wob, "N", "rig hard limit of WOB [N]"),
                ("RigSurfaceRPMMax", hard.max_rotary_speed, "rad/s", "rig hard limit of surface rotary speed [rad/s]"),
                ("RigTorqueMax", hard.max_torque, "N*m", "rig hard limit of surface torque [N·m]"),
                ("RigHookLoadMax", hard.max_hook_load, "N", "rig hard limit of hook load [N]"),
                ("WOBRampRate", rates[0], "N/s", "rate at which the rig moves its WOB set point [N/s]"),
                ("SurfaceRPMRampRate", rates[1], "rad/s^2", "rate at which the rig moves its speed set point [rad/s²]"),
                ("HeartbeatTimeout", self.heartbeat_timeout_s, "s", "the rig disengages the auto-driller when "
                                                                     "Heartbeat has not changed for this long [s]")):
            await self._variable(folders["Limits"], idx, f"Limits.{name}", float(value), ua.VariantType.Double,
                                 unit, text)

    # --- writes -----------------------------------------------------------------------------
    def _refuse(self, name: str, value, exc: Exception, status: type[ua.UaStatusCodeError]):
        message = f"write refused: {name} = {value!r}: {exc}"
        log.warning("OPC UA %s", message)
        self.refusals.append(message)
        raise status()

    def _setter(self, w: _Writable):
        """The value setter of a writable node: apply a client's value to the plant, then store
        it; the server's own mirror writes are only stored."""
        def setter(node_data, attr, data_value: ua.DataValue) -> None:
            if id(data_value) not in self._mirrored:
                value = data_value.Value.Value
                try:
                    self._apply(w.name, value)
                except PermissionError as exc:
                    self._refuse(w.name, value, exc, ua.uaerrors.BadInvalidState)
                except (ValueError, KeyError, TypeError) as exc:
                    self._refuse(w.name, value, exc, ua.uaerrors.BadOutOfRange)
                log.info("OPC UA write applied: %s = %r", w.name, value)
            node_data.attributes[attr].value = data_value
        return setter

    def _apply(self, name: str, value) -> None:
        rig = self.rig
        if name == "AutoDrillerEnabled":
            if value:
                rig.engage_auto_driller()
                self._last_beat = time.monotonic()
            else:
                rig.disengage_auto_driller("disengaged by the remote client")
        elif name in ("DesiredWOB", "SurfaceRPM"):
            rig.set_point(**{"wob_n" if name == "DesiredWOB" else "rotary_speed_rad_s": float(value)}, remote=True)
        else:
            key = {"WOBLimitHigh": "wob", "SurfaceRPMLimitHigh": "rotary_speed", "TorqueLimitHigh": "torque"}[name]
            rig.set_limit_high(key, float(value))

    def _beat(self, node_data, attr, data_value: ua.DataValue) -> None:
        """Heartbeat: a new counter value restarts the rig watchdog (the same value does not)."""
        value = data_value.Value.Value
        if value is None:
            self._refuse("Heartbeat", value, ValueError("a UInt32 counter is needed"), ua.uaerrors.BadTypeMismatch)
        if value != node_data.attributes[attr].value.Value.Value:
            self._last_beat = time.monotonic()
        node_data.attributes[attr].value = data_value

    # --- the update loop --------------------------------------------------------------------
    async def _run(self) -> None:
        loop = asyncio.get_running_loop()
        next_t = loop.time()
        while True:
            if not self._paused:
                try:
                    frame = self.rig.advance(self.surface_interval_s)
                    self.updates += 1
                    await self._publish(frame, self.updates % self.frame_every == 0)
                except Exception as exc:  # stop the feed, so that clients see stale data and hold
                    log.exception("rig update failed; publishing stopped")
                    self.rig.disengage_auto_driller(f"rig update failed: {exc}")
                    self._paused = True
            self._watch_heartbeat()
            await self._mirror()
            next_t += self.update_period_s
            await asyncio.sleep(max(0.0, next_t - loop.time()))

    async def _write(self, path: str, value, variant: ua.VariantType, stamp: datetime) -> None:
        dv = ua.DataValue(ua.Variant(value, variant), SourceTimestamp=stamp, ServerTimestamp=stamp)
        await self._ua.write_attribute_value(self._nodes[path], dv)

    async def _publish(self, frame: Frame, full: bool) -> None:
        """The surface measurements of `frame`; if `full`, all of them and Status/ too."""
        stamp = datetime.fromtimestamp(frame.time_s, timezone.utc) if self.stamp_rig_time else _now()
        for name in MEASUREMENTS if full else _SURFACE_NAMES:
            channel_name = MEASUREMENTS[name]
            if channel_name in frame.values:
                dv = _Measured(ua.Variant(float(frame.values[channel_name]), ua.VariantType.Double),
                               SourceTimestamp=stamp, ServerTimestamp=stamp)
            else:
                dv = _Measured(StatusCode=ua.StatusCode(ua.StatusCodes.BadSensorFailure),
                               SourceTimestamp=stamp, ServerTimestamp=stamp)
            await self._ua.write_attribute_value(self._nodes[f"Measurements.{name}"], dv)
        if not full:
            return
        rig = self.rig
        for path, value, variant in (("Status.ActiveWOB", rig.active[0], ua.VariantType.Double),
                                     ("Status.ActiveSurfaceRPM", rig.active[1], ua.VariantType.Double),
                                     ("Status.SimulationTime", rig.time_s, ua.VariantType.Double),
                                     ("Status.Alarms", "; ".join(rig.alarms), ua.VariantType.String),
                                     ("Status.DisengageReason", rig.disengage_reason, ua.VariantType.String)):
            await self._write(path, value, variant, stamp)

    def _watch_heartbeat(self) -> None:
        silence = time.monotonic() - self._last_beat
        if self.rig.auto_driller_enabled and silence > self.heartbeat_timeout_s:
            reason = f"heartbeat lost: no change for {silence:.3g} s > {self.heartbeat_timeout_s:.3g} s"
            self.rig.disengage_auto_driller(reason)
            log.warning("OPC UA rig watchdog: %s; the rig holds its set point", reason)
            self.refusals.append(reason)

    async def _mirror(self) -> None:
        """Show the plant's current set points, limits and auto-driller state in SetPoints/."""
        for w in _SETPOINTS:
            value = w.read(self.rig)
            if value != self._shown[w.name]:
                self._shown[w.name] = value
                stamp = _now()
                dv = ua.DataValue(ua.Variant(value, w.variant), SourceTimestamp=stamp, ServerTimestamp=stamp)
                self._mirrored.add(id(dv))
                try:
                    await self._ua.write_attribute_value(self._nodes[f"SetPoints.{w.name}"], dv)
                finally:
                    self._mirrored.discard(id(dv))


BACKOFF_INITIAL_S, BACKOFF_MAX_S = 0.2, 5.0
"""Reconnect backoff of RigClient: the first wait, doubled after every failed attempt, up to the last [s]."""

_QUEUE = 1000
"""Values a monitored item keeps between two publications: 10 s of 100 updates per wall second."""

_MAX_PENDING = 64
"""Time stamps a SurfaceSubscription waits on before it gives up on the oldest one's missing channels."""


def backoff_delays(initial_s: float = BACKOFF_INITIAL_S, max_s: float = BACKOFF_MAX_S) -> Iterator[float]:
    """Waits between reconnect attempts [s]: initial_s, doubling, capped at max_s; no jitter."""
    if not (math.isfinite(initial_s) and 0 < initial_s <= max_s and math.isfinite(max_s)):
        raise ValueError(f"initial_s, max_s = {initial_s!r}, {max_s!r}: valid range 0 < initial_s <= max_s, finite")
    delay = initial_s
    while True:
        yield delay
        delay = min(2.0 * delay, max_s)


@dataclass(frozen=True)
class SurfaceSample:
    """The surface measurements of one rig time stamp. t_s: their SourceTimestamp [UNIX s];
    values: canonical channel → SI value of those that arrived good; missing: the subscribed
    channels that did not arrive, or arrived bad (a dropped sensor) or not finite."""

    t_s: float
    values: dict[str, float]
    missing: tuple[str, ...] = ()


class SurfaceSubscription:
    """The handle RigClient.subscribe_surface returns: an asyncua data-change subscription of
    the surface measurements that groups the notifications by SourceTimestamp and calls back
    with one SurfaceSample per time stamp, in time order.

    A time stamp is complete when every channel has reported for it; it is given up on (sent
    with the rest marked missing) once every channel that has not reported for it has reported
    a later one (the server queues each channel's values in order, so none is still coming), or
    when more than _MAX_PENDING time stamps wait. Values not newer than the last sample sent
    (the current values a new subscription starts with) are dropped. After a reconnect the
    client re-creates the subscription (what was pending is sent first, marked missing)."""

    def __init__(self, rig_client: RigClient, callback: Callable[[SurfaceSample], None], period_s: float,
                 channels: tuple[str, ...]):
        self.channels, self.period_s = channels, period_s
        self.samples = self.incomplete = 0
        self._rig_client, self._callback = rig_client, callback
        self._pending: dict[float, dict[str, float | None]] = {}
        self._newest: dict[str, float] = {}
        self._last_t = -math.inf
        self._times: deque[float] = deque(maxlen=256)
        self._sub = None
        self._channel_of: dict[ua.NodeId, str] = {}

    async def _attach(self, client: Client, nodes: dict[str, ua.NodeId]) -> None:
        """Subscribe on a (new) connection; nodes: path → node id as browsed on it."""
        self._flush()
        names = {channel: name for name, channel in MEASUREMENTS.items()}
        targets = [client.get_node(nodes[f"Measurements.{names[c]}"]) for c in self.channels]
        sub = await client.create_subscription(1000.0 * self.period_s, self)
        await sub.subscribe_data_change(targets, queuesize=_QUEUE, sampling_interval=0.0)
        self._channel_of = {node.nodeid: c for node, c in zip(targets, self.channels, strict=True)}
        self._sub = sub

    def measured_rate_hz(self) -> float | None:
        """Samples per second of source time over the last (at most 256) samples [Hz]; None
        before two samples."""
        if len(self._times) < 2 or self._times[-1] <= self._times[0]:
            return None
        return (len(self._times) - 1) / (self._times[-1] - self._times[0])

    async def cancel(self) -> None:
        """Stop the subscription (on the server too, if the link is up)."""
        if self in self._rig_client._subscriptions:
            self._rig_client._subscriptions.remove(self)
        sub, self._sub = self._sub, None
        if sub is not None and self._rig_client.link_up:
            await sub.delete()

    # asyncua subscription handler
    def datachange_notification(self, node, val, data) -> None:
        dv = data.monitored_item.Value
        channel = self._channel_of.get(node.nodeid)
        if channel is None or dv is None or dv.SourceTimestamp is None:
            log.warning("surface subscription: a value without a known node or SourceTimestamp ignored (%s)", node)
            return
        good = dv.StatusCode.is_good() and isinstance(val, (int, float))
        self.add(channel, dv.SourceTimestamp.timestamp(), float(val) if good else None)

    def add(self, channel: str, t_s: float, value: float | None) -> None:
        """One channel's value [SI] at source time t_s [UNIX s] (None: bad), as a notification
        brings it; sends the samples this settles."""
        if t_s <= self._last_t:
            return
        if value is not None and not math.isfinite(value):
            log.warning("surface subscription: %s = %r at %.6f s is not finite; marked missing", channel, value, t_s)
            value = None
        self._pending.setdefault(t_s, {})[channel] = value
        self._newest[channel] = max(t_s, self._newest.get(channel, -math.inf))
        self._emit_ready()

    def status_change_notification(self, status) -> None:
        log.info("surface subscription status: %s", status.Status)

    def _emit_ready(self) -> None:
        while self._pending:
            t = min(self._pending)
            slot = self._pending[t]
            settled = all(c in slot or self._newest.get(c, -math.inf) > t for c in self.channels)
            if not settled and len(self._pending) <= _MAX_PENDING:
                return
            self._emit(t, self._pending.pop(t))

    def _flush(self) -> None:
        for t in sorted(self._pending):
            self._emit(t, self._pending[t])
        self._pending.clear()
        self._newest.clear()

    def _emit(self, t: float, slot: dict[str, float | None]) -> None:
        values = {c: v for c, v in slot.items() if v is not None}
        missing = tuple(c for c in self.channels if slot.get(c) is None)
        self.samples += 1
        self.incomplete += bool(missing)
        self._last_t = t
        self._times.append(t)
        try:
            self._callback(SurfaceSample(t, values, missing))
        except Exception:
            log.exception("surface subscription: the callback failed on the sample at %.6f s", t)


class RigClient:
    """Async OPC UA client of a RigServer: reads frames and status, writes set points,
    subscribes to the surface measurements; finds the nodes by browsing their names.

    mode: "SignAndEncrypt" (needs certificates), or "None" (anonymous and read-only: the server
    takes no password over a None channel, and offers no Sign-only channel).
    timeout_s bounds every request [s]; watchdog_s: between two keep-alive reads [s].
    Link (see the module docstring): `link_up`, `link_reason` (why it last changed) and
    `reconnects` (successful ones); on_link(up, reason) is called in the event loop on every
    loss and every reconnect (not on connect() or disconnect()); it must not block. While the
    link is down every request raises ConnectionError at once; with reconnect=False the client
    then stays down."""

    def __init__(self, endpoint: str, *, username: str | None = None, password: str | None = None,
                 certificates: RigCertificates | None = None, mode: str = "SignAndEncrypt", timeout_s: float = 4.0,
                 watchdog_s: float = 1.0, on_link: Callable[[bool, str], None] | None = None,
                 reconnect: bool = True):
        modes = {"SignAndEncrypt": ua.MessageSecurityMode.SignAndEncrypt, "None": ua.MessageSecurityMode.None_}
        if mode not in modes:
            raise ValueError(f"mode = {mode!r}: valid {', '.join(modes)}")
        if mode != "None" and certificates is None:
            raise ValueError(f"mode = {mode!r} needs the client certificates")
        if mode == "None" and username is not None:
            raise ValueError(f"mode = 'None' with username = {username!r}: a password is sent only over an "
                             "encrypted channel; use mode SignAndEncrypt with the client certificates")
        for name, value in (("timeout_s", timeout_s), ("watchdog_s", watchdog_s)):
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} = {value!r}: valid range > 0")
        self.endpoint, self.mode, self.certificates = endpoint, modes[mode], certificates
        self.username, self._password = username, password
        self.timeout_s, self.watchdog_s, self.on_link, self.reconnect = timeout_s, watchdog_s, on_link, reconnect
        self.link_up, self.link_reason, self.reconnects = False, "not connected", 0
        self._client = self._new_client()
        self._nodes: dict[str, ua.NodeId] = {}
        self._beat = 0
        self._subscriptions: list[SurfaceSubscription] = []
        self._stop = asyncio.Event()
        self._reconnecting: asyncio.Task | None = None

    def _new_client(self) -> Client:
        client = Client(self.endpoint, timeout=self.timeout_s, watchdog_intervall=self.watchdog_s)
        client.application_uri = CLIENT_URI
        client.session_timeout = 60_000  # ms: the server drops an abandoned session after a minute
        if self.username is not None:
            client.set_user(self.username)
            client.set_password(self._password or "")
        client.connection_lost_callback = functools.partial(self._lost, client)
        return client

    async def _open(self, client: Client) -> None:
        """Connect `client`, browse the rig's nodes, re-create the subscriptions; then use it."""
        if self.mode != ua.MessageSecurityMode.None_:
            c = self.certificates
            await client.set_security(SecurityPolicyBasic256Sha256, certificate=str(c.client_cert),
                                      private_key=str(c.client_key), server_certificate=str(c.server_cert),
                                      mode=self.mode)
        await client.connect()
        try:
            nodes = await _browse_rig(client)
            beat = await client.get_node(nodes["SetPoints.Heartbeat"]).read_value()
            for sub in self._subscriptions:
                await sub._attach(client, nodes)
            if client.state is not UaClientState.CONNECTED:   # lost while setting up: its loss went unheard
                raise ConnectionError(f"{self.endpoint}: the connection was lost while setting it up")
        except BaseException:
            await _close_quietly(client)
            raise
        self._client, self._nodes, self._beat = client, nodes, beat

    async def connect(self) -> None:
        self._stop.clear()
        await self._open(self._new_client())
        self.link_up, self.link_reason = True, "connected"

    async def disconnect(self) -> None:
        """Close the session and stop reconnecting."""
        self._stop.set()
        if self._reconnecting is not None:
            self._reconnecting.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._reconnecting
            self._reconnecting = None
        up, self.link_up, self.link_reason = self.link_up, False, "disconnected by the client"
        if up:
            await self._client.disconnect()
        else:
            await _close_quietly(self._client)

    async def __aenter__(self) -> RigClient:
        await self.connect()
        return self

    async def __aexit__(self, *exc) -> None:
        await self.disconnect()

    # --- the link ---------------------------------------------------------------------------
    def _set_link(self, up: bool, reason: str) -> None:
        self.link_up, self.link_reason = up, reason
        (log.info if up else log.warning)("rig link %s: %s", "up" if up else "down", reason)
        if self.on_link is not None:
            try:
                self.on_link(up, reason)
            except Exception:
                log.exception("rig link: the on_link callback failed")

    async def _lost(self, client: Client, exc: Exception) -> None:
        """asyncua's connection_lost_callback: the keep-alive failed or the transport closed."""
        if client is not self._client or self._stop.is_set() or not self.link_up:
            return
        self._set_link(False, f"connection to {self.endpoint} lost: {exc!r}")
        if self.reconnect:
            self._reconnecting = asyncio.create_task(self._reconnect())

    async def _reconnect(self) -> None:
        """Try again after each backoff delay until connected or disconnect()."""
        await _close_quietly(self._client)
        for attempt, delay in enumerate(backoff_delays(), start=1):
            with contextlib.suppress(asyncio.TimeoutError):
                await asyncio.wait_for(self._stop.wait(), delay)
            if self._stop.is_set():
                return
            try:
                await self._open(self._new_client())
            except Exception as exc:   # refused, timed out, rejected: all mean "not yet"
                log.info("rig link: reconnect attempt %d to %s failed: %r", attempt, self.endpoint, exc)
                continue
            self.reconnects += 1
            self._reconnecting = None
            self._set_link(True, f"reconnected to {self.endpoint} after {attempt} attempt(s)")
            return

    def _require_link(self, what: str) -> None:
        if not self.link_up:
            raise ConnectionError(f"{self.endpoint}: {what} refused: the rig link is down ({self.link_reason})")

    # --- nodes and requests -----------------------------------------------------------------
    def node(self, path: str):
        """The asyncua Node of a path "Folder.BrowseName" such as "SetPoints.DesiredWOB" (see the
        module docstring), as browsed on connecting."""
        try:
            return self._client.get_node(self._nodes[path])
        except KeyError:
            raise KeyError(f"{self.endpoint} offers no node {path!r}; it offers {', '.join(sorted(self._nodes))}") \
                from None

    async def subscribe_surface(self, callback: Callable[[SurfaceSample], None], period_s: float = 0.1,
                                channels: tuple[str, ...] = SURFACE_CHANNELS) -> SurfaceSubscription:
        """Call `callback` with every SurfaceSample of `channels` (canonical names, of MEASUREMENTS);
        period_s: the subscription's publishing interval [wall s]."""
        if not (math.isfinite(period_s) and 0 < period_s <= 60):
            raise ValueError(f"period_s = {period_s!r}: valid range 0 < period_s <= 60 s")
        unknown = sorted(set(channels) - set(MEASUREMENTS.values()))
        if unknown or not channels:
            raise ValueError(f"channels = {channels!r}: valid a non-empty subset of {sorted(MEASUREMENTS.values())}")
        self._require_link("subscribe")
        sub = SurfaceSubscription(self, callback, period_s, tuple(channels))
        await sub._attach(self._client, self._nodes)
        self._subscriptions.append(sub)
        return sub

    async def surface_rate_hz(self) -> float | None:
        """The rate the rig advertises for its surface measurements [Hz of rig time]: 1000 / the
        largest of their MinimumSamplingInterval [ms]; None if one advertises none (<= 0)."""
        self._require_link("read")
        paths = [f"Measurements.{n}" for n in _SURFACE_NAMES if f"Measurements.{n}" in self._nodes]
        values = await self._client.read_attributes([self.node(p) for p in paths],
                                                    ua.AttributeIds.MinimumSamplingInterval)
        intervals = [dv.Value.Value if dv.StatusCode.is_good() and dv.Value is not None else None for dv in values]
        if not intervals or any(ms is None or not ms > 0 for ms in intervals):
            return None
        return 1000.0 / max(intervals)

    async def read_frame(self) -> Frame:
        """The rig's measurements; a value with a bad status is absent. time_s: the UNIX time the
        server published them (SourceTimestamp) [s]."""
        self._require_link("read")
        names = [n for n in MEASUREMENTS if f"Measurements.{n}" in self._nodes]
        values = await self._client.read_attributes([self.node(f"Measurements.{n}") for n in names])
        stamps = [dv.SourceTimestamp for dv in values if dv.SourceTimestamp is not None]
        if not stamps:
            raise ValueError(f"{self.endpoint}: the measurements carry no SourceTimestamp")
        frame = Frame(max(stamps).timestamp(), source=f"opcua:{self.endpoint}")
        for name, dv in zip(names, values, strict=True):
            if dv.StatusCode.is_good() and dv.Value is not None and dv.Value.Value is not None:
                frame.values[MEASUREMENTS[name]] = float(dv.Value.Value)
        return frame

    async def status(self) -> RigStatus:
        paths = ["SetPoints.DesiredWOB", "SetPoints.SurfaceRPM", "Status.ActiveWOB", "Status.ActiveSurfaceRPM",
                 "SetPoints.WOBLimitHigh", "SetPoints.SurfaceRPMLimitHigh", "SetPoints.TorqueLimitHigh",
                 "SetPoints.AutoDrillerEnabled", "Status.DisengageReason", "Status.Alarms", "Status.SimulationTime"]
        self._require_link("read")
        values = await self._client.read_values([self.node(p) for p in paths])
        return RigStatus(*values)

    async def _write(self, path: str, value, variant: ua.VariantType) -> None:
        self._require_link(f"write of {path}")
        await self.node(path).write_value(ua.DataValue(ua.Variant(value, variant)))

    async def write_set_point(self, wob_n: float | None = None, rotary_speed_rad_s: float | None = None) -> None:
        """Write DesiredWOB [N] and/or SurfaceRPM [rad/s] (one request each; a refused one raises)."""
        if wob_n is not None:
            await self._write("SetPoints.DesiredWOB", float(wob_n), ua.VariantType.Double)
        if rotary_speed_rad_s is not None:
            await self._write("SetPoints.SurfaceRPM", float(rotary_speed_rad_s), ua.VariantType.Double)

    async def set_limit_high(self, name: str, value: float) -> None:
        """Write WOBLimitHigh, SurfaceRPMLimitHigh or TorqueLimitHigh [SI]."""
        if name not in ("WOBLimitHigh", "SurfaceRPMLimitHigh", "TorqueLimitHigh"):
            raise ValueError(f"name = {name!r}: valid WOBLimitHigh, SurfaceRPMLimitHigh, TorqueLimitHigh")
        await self._write(f"SetPoints.{name}", float(value), ua.VariantType.Double)

    async def engage(self) -> None:
        await self._write("SetPoints.AutoDrillerEnabled", True, ua.VariantType.Boolean)

    async def disengage(self) -> None:
        """Tell the rig to hold its current set point and refuse remote set points."""
        await self._write("SetPoints.AutoDrillerEnabled", False, ua.VariantType.Boolean)

    async def heartbeat(self) -> None:
        self._beat = (self._beat + 1) % 2 ** 32
        await self._write("SetPoints.Heartbeat", ua.UInt32(self._beat), ua.VariantType.UInt32)


async def _browse_rig(client: Client) -> dict[str, ua.NodeId]:
    """"Folder.BrowseName" → node id of every variable under Objects/DrillingRig/<folder>."""
    idx = await client.get_namespace_index(NAMESPACE)
    rig = await client.nodes.objects.get_child(ua.QualifiedName("DrillingRig", idx))
    nodes = {}
    for folder in _FOLDERS:
        node = await rig.get_child(ua.QualifiedName(folder, idx))
        for ref in await node.get_children_descriptions(nodeclassmask=ua.NodeClass.Variable):
            nodes[f"{folder}.{ref.BrowseName.Name}"] = ref.NodeId
    return nodes


async def _close_quietly(client: Client) -> None:
    """Tear down an asyncua client whose link may be dead (close what still answers)."""
    with contextlib.suppress(Exception):
        await asyncio.wait_for(client.close_session(), 1.0)
    client.disconnect_socket()
