"""The twin's in-process data hub: the state between the twin runtime and its viewers.

The runtime publishes, per well, in SI (names and units in TRACKS, the track registry of
drilltwin.io.channels):

    hub.publish_frame("A-1", frame, {"mse": 180e6, "msi": 6.5e10, "epsilon": 150e6,
                                     "epsilon_low": 140e6, "epsilon_high": 161e6})
    hub.publish_setpoints("A-1", t, wob_n=150e3, omega_rad_s=12.0, source="nmpc")
    hub.publish_controller_state("A-1", ControllerState(t, engaged=True, mode="nmpc", ...))
    hub.publish_advisory("A-1", Advisory(t, "warning", "STICK_SLIP", "...", 0.8, ("...",)))
    hub.publish_stability_map("A-1", smap, (150e3, 12.0), boundary=(wobs_n, omega_c_rad_s))

and registers what the dashboard may ask of it: `register_actions("A-1", Actions(...))`.
Viewers read `snapshot()`, `history()` and `depth_history()`, and `subscribe()` to a bounded
queue of JSON-able messages (dicts with a "type": frame, depth, setpoints, controller,
advisory, stability_map, audit, missed). A slow viewer loses its oldest messages and is told
how many ("missed"); a publisher never waits. Messages are shared between viewers: read only.

The hub stores and forwards only: engage, disengage and set-point proposals go to the
runtime's callbacks unchanged, and the runtime's Decision (from its safety envelope) comes
back; every action and every refusal is kept and published as an audit event.

Threads: publishing may happen on any thread (one lock guards the state); each subscriber's
queue is fed on the event loop that subscribed; actions run on the event loop that was
running when they were registered, if any.
"""

from __future__ import annotations

import asyncio
import inspect
import math
import threading
import time
from collections import deque
from collections.abc import Awaitable, Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..control.envelope import Decision
from ..io.advisory import Advisory
from ..io.channels import CHANNELS, Channel, Frame, produced_by
from ..io.channels import SETPOINTS as SETPOINT_PRODUCER
from ..io.channels import TRACKS as REGISTRY
from ..physics._checks import require_between, require_finite, require_nonnegative
from ..sim.stability_map import StabilityMap
from ._hub_buffers import DepthBinner, Ring

_INF = math.inf

DERIVED: dict[str, Channel] = {n: c for n, c in REGISTRY.items() if c.producer not in (None, SETPOINT_PRODUCER)}
"""Tracks the runtime derives from the frames (the `derived` argument of publish_frame)."""

SETPOINTS: dict[str, Channel] = produced_by(SETPOINT_PRODUCER)
"""The set point in force, recorded with every frame (set points against actuals)."""

TRACKS: dict[str, Channel] = REGISTRY
"""Every column of the hub's histories: every track of the registry (canonical channels,
derived tracks, set points)."""

_COLUMNS = tuple(TRACKS)
_COLUMN = {name: i for i, name in enumerate(_COLUMNS)}


def _check(ok: bool, name: str, value: object, valid: str) -> None:
    if not ok:
        raise ValueError(f"{name} = {value!r}: {valid}")


def _text(name: str, value: object) -> str:
    _check(isinstance(value, str) and value.strip() != "", name, value, "must be a non-empty string")
    return value


def _track_value(where: str, track: Channel, value: float) -> float:
    return float(require_between(f"{where} {track.name} [{track.unit}]", value, track.low, track.high))


def _present(row: np.ndarray) -> dict[str, float]:
    return {name: v for name, v in zip(_COLUMNS, row.tolist()) if not math.isnan(v)}


def _json_list(values: np.ndarray) -> list[float | None]:
    """A JSON-able list: NaN (absent) becomes None."""
    return [None if math.isnan(v) else v for v in np.asarray(values, float).tolist()]


def track_column(name: str) -> str:
    """`name` if it is a hub track; KeyError naming the valid ones otherwise."""
    if name not in TRACKS:
        raise KeyError(f"unknown track {name!r}; valid: {', '.join(_COLUMNS)}")
    return name


@dataclass(frozen=True)
class HubSettings:
    """history_s, history_rate_hz: the time history keeps history_s × history_rate_hz rows, the
    last history_s [s] while frames come at up to history_rate_hz [Hz] (faster frames shorten
    the span); depth_step_m: step of the depth-based log [m]; depth_rows: rows it keeps;
    max_advisories, max_audit: list lengths kept; queue_size: a subscriber's queue length;
    action_timeout_s: how long an action may take the runtime before it fails [s]."""

    history_s: float = 7200.0
    history_rate_hz: float = 5.0
    depth_step_m: float = 0.1
    depth_rows: int = 50_000
    max_advisories: int = 200
    max_audit: int = 200
    queue_size: int = 2000
    action_timeout_s: float = 5.0

    def __post_init__(self) -> None:
        for name in ("history_s", "history_rate_hz", "depth_step_m", "action_timeout_s"):
            value = getattr(self, name)
            _check(isinstance(value, (int, float)) and math.isfinite(value) and value > 0, name, value,
                   "must be a finite number > 0")
        for name in ("depth_rows", "max_advisories", "max_audit", "queue_size"):
            value = getattr(self, name)
            _check(isinstance(value, int) and value >= 1, name, value, "must be an integer >= 1")

    @property
    def time_rows(self) -> int:
        return math.ceil(self.history_s * self.history_rate_hz)


@dataclass(frozen=True)
class ControllerState:
    """The auto-driller: time_s [s]; engaged; mode, the policy's name ("advisory": none);
    solve_time_s, duration of the last solve [s] (None before the first); fallbacks, how many
    steps fell back (shifted plan or hold) so far; status, a short word on the last step;
    plan: the planned (t [s], WOB [N], Ω [rad/s]) over the horizon, or None."""

    time_s: float
    engaged: bool
    mode: str
    solve_time_s: float | None = None
    fallbacks: int = 0
    status: str = ""
    plan: tuple | None = None

    def __post_init__(self) -> None:
        require_finite("controller time_s", self.time_s)
        _check(isinstance(self.engaged, bool), "controller engaged", self.engaged, "must be True or False")
        _text("controller mode", self.mode)
        if self.solve_time_s is not None:
            require_nonnegative("controller solve_time_s", self.solve_time_s)
        _check(isinstance(self.fallbacks, int) and self.fallbacks >= 0, "controller fallbacks", self.fallbacks,
               "must be an integer >= 0")
        _check(isinstance(self.status, str), "controller status", self.status, "must be a string")

    def to_dict(self) -> dict:
        return {"time_s": float(self.time_s), "engaged": self.engaged, "mode": self.mode,
                "solve_time_s": None if self.solve_time_s is None else float(self.solve_time_s),
                "fallbacks": self.fallbacks, "status": self.status,
                "plan": None if self.plan is None else {k: [float(x) for x in v] for k, v in
                                                         zip(("t_s", "wob_n", "omega_rad_s"), self.plan)}}


Answer = Decision | Awaitable[Decision]


@dataclass(frozen=True)
class Actions:
    """The runtime's answers to the dashboard: engage(user), disengage(user),
    propose_setpoints(wob_n [N], omega_rad_s [rad/s], user) and manual(user) (the driller drives
    by hand), each returning the runtime's drilltwin.control.envelope.Decision, directly or as an
    awaitable."""

    engage: Callable[[str], Answer]
    disengage: Callable[[str], Answer]
    propose_setpoints: Callable[[float, float, str], Answer]
    manual: Callable[[str], Answer] | None = None


def _manual(actions: Actions, well: str) -> Callable[[str], Answer]:
    if actions.manual is None:
        raise LookupError(f"well {well!r}: its runtime offers no manual driving")
    return actions.manual


def decision_dict(decision: Decision) -> dict:
    """A Decision as JSON: accepted, status, reasons and the command (N, rad/s) the rig gets or holds."""
    return {"accepted": decision.accepted, "status": decision.status.value, "reasons": list(decision.reasons),
            "command": {"wob_n": decision.command.wob_n, "omega_rad_s": decision.command.rotary_speed_rad_s}}


@dataclass(frozen=True)
class History:
    """Rows oldest first: index (index_name "time_s" [s] or "depth_m" [m]) and one array per
    track (SI; NaN where the track was absent); seq: the number of frames the well had when
    the rows were read (frame messages carry their own "seq": a viewer that subscribed before
    reading skips those with seq <= this one)."""

    index_name: str
    index: np.ndarray
    values: dict[str, np.ndarray]
    seq: int

    def to_dict(self) -> dict:
        """JSON-able: absent values are None."""
        return {self.index_name: self.index.tolist(), "values": {k: _json_list(v) for k, v in self.values.items()},
                "seq": self.seq}


class UpdateQueue(asyncio.Queue):
    """A viewer's queue of hub messages. Bounded: when full, a new message pushes out the
    oldest, and the next get returns {"type": "missed", "count": n} before the rest."""

    def __init__(self, maxsize: int, loop: asyncio.AbstractEventLoop):
        _check(isinstance(maxsize, int) and maxsize >= 1, "queue maxsize", maxsize, "must be an integer >= 1")
        super().__init__(maxsize)
        self.loop = loop
        self.missed_total = 0
        self._missed = 0

    def put_nowait(self, item: dict) -> None:
        if self.full():
            self._get()  # drop the oldest (asyncio.Queue's storage hook)
            self._missed += 1
            self.missed_total += 1
        super().put_nowait(item)

    def get_nowait(self) -> dict:
        if self._missed and not self.empty():
            count, self._missed = self._missed, 0
            return {"type": "missed", "count": count}
        return super().get_nowait()


def _put_all(queue: UpdateQueue, messages: list[dict]) -> None:
    for message in messages:
        queue.put_nowait(message)


def _running_loop() -> asyncio.AbstractEventLoop | None:
    try:
        return asyncio.get_running_loop()
    except RuntimeError:
        return None


async def _answer(call: Callable[[], Answer]) -> object:
    result = call()
    return await result if inspect.isawaitable(result) else result


class _Well:
    """One well's state."""

    def __init__(self, settings: HubSettings):
        n = len(_COLUMNS)
        self.time = Ring(settings.time_rows, n)
        self.depth = Ring(settings.depth_rows, n)
        self.binner = DepthBinner(settings.depth_step_m, n)
        self.seq = 0
        self.latest: dict[str, dict] = {}
        self.setpoint: dict | None = None
        self.controller: dict | None = None
        self.advisories: deque[dict] = deque(maxlen=settings.max_advisories)
        self.stability_map: dict | None = None

    def snapshot(self, name: str, has_actions: bool) -> dict:
        return {"well": name, "time_s": self.time.last_index, "latest": dict(self.latest),
                "setpoint": self.setpoint, "controller": self.controller, "advisories": list(self.advisories),
                "stability_map": self.stability_map, "actions": has_actions}


class TwinHub:
    """Publish/subscribe state between the twin runtime and its viewers (see the module doc).
    clock: the twin's clock [s] (wall time live; the scaled rig clock in the demo) for audit and
    stability-map stamps, so that they read on the advisories' clock (frames carry their own times)."""

    def __init__(self, settings: HubSettings = HubSettings(), clock: Callable[[], float] = time.time):
        self.settings, self._clock = settings, clock
        self._lock = threading.Lock()
        self._wells: dict[str, _Well] = {}
        self._actions: dict[str, tuple[Actions, asyncio.AbstractEventLoop | None]] = {}
        self._audit: deque[dict] = deque(maxlen=settings.max_audit)
        self._subscribers: set[UpdateQueue] = set()

    # --- publishing (the runtime) --------------------------------------------------------------
    def publish_frame(self, well: str, frame: Frame, derived: Mapping[str, float] | None = None) -> None:
        """One time stamp of canonical channels (SI) and, optionally, derived tracks (DERIVED)."""
        t = float(require_finite("frame time_s", frame.time_s))
        row = np.full(len(_COLUMNS), np.nan)
        for source, vocabulary, values in (("frame", CHANNELS, frame.values), ("derived", DERIVED, derived or {})):
            for name, value in values.items():
                if name not in vocabulary:
                    raise KeyError(f"{source}: unknown track {name!r}; valid: {', '.join(vocabulary)} "
                                   "(tracks are declared in the registry, drilltwin.io.channels.TRACKS)")
                row[_COLUMN[name]] = _track_value(source, vocabulary[name], value)
        low, mid, high = (row[_COLUMN[n]] for n in ("epsilon_low", "epsilon", "epsilon_high"))
        _check(not (low > mid or mid > high or low > high), "derived epsilon interval", (low, mid, high),
               "must hold epsilon_low <= epsilon <= epsilon_high [Pa]")
        with self._lock:
            state = self._well(well)
            last = state.time.last_index
            _check(last is None or t >= last, f"well {well!r} frame time_s", t,
                   f"is before the previous frame's {last!r} s: frames must come in time order")
            if state.setpoint is not None:
                row[_COLUMN["wob_setpoint"]] = state.setpoint["wob_n"]
                row[_COLUMN["rotary_speed_setpoint"]] = state.setpoint["omega_rad_s"]
            state.time.append(t, row)
            state.seq += 1
            values = _present(row)
            state.latest.update((name, {"value": v, "time_s": t}) for name, v in values.items())
            messages = [{"type": "frame", "well": well, "seq": state.seq, "time_s": t, "values": values}]
            if "hole_depth" in frame.values:
                binned = state.binner.add(row[_COLUMN["hole_depth"]], row)
                if binned is not None:
                    state.depth.append(*binned)
                    messages.append({"type": "depth", "well": well, "depth_m": binned[0],
                                     "values": _present(binned[1])})
            self._broadcast(messages)

    def publish_setpoints(self, well: str, time_s: float, wob_n: float, omega_rad_s: float,
                          source: str = "") -> None:
        """The set point now in force: WOB [N] and surface rotary speed [rad/s], from `source`."""
        entry = {"time_s": float(require_finite("set point time_s", time_s)),
                 "wob_n": _track_value("set point", SETPOINTS["wob_setpoint"], wob_n),
                 "omega_rad_s": _track_value("set point", SETPOINTS["rotary_speed_setpoint"], omega_rad_s),
                 "source": source}
        with self._lock:
            state = self._well(well)
            state.setpoint = entry
            for name, key in (("wob_setpoint", "wob_n"), ("rotary_speed_setpoint", "omega_rad_s")):
                state.latest[name] = {"value": entry[key], "time_s": entry["time_s"]}
            self._broadcast([{"type": "setpoints", "well": well, **entry}])

    def publish_advisory(self, well: str, advisory: Advisory) -> None:
        _check(isinstance(advisory, Advisory), "advisory", advisory, "must be a drilltwin.io.advisory.Advisory")
        entry = advisory.to_dict()
        with self._lock:
            self._well(well).advisories.append(entry)
            self._broadcast([{"type": "advisory", "well": well, **entry}])

    def publish_controller_state(self, well: str, state: ControllerState) -> None:
        _check(isinstance(state, ControllerState), "controller state", state,
               "must be a drilltwin.twin.hub.ControllerState")
        entry = state.to_dict()
        with self._lock:
            self._well(well).controller = entry
            self._broadcast([{"type": "controller", "well": well, **entry}])

    def publish_stability_map(self, well: str, smap: StabilityMap, operating_point: tuple[float, float],
                              boundary: tuple[Sequence[float], Sequence[float]] | None = None) -> None:
        """A regime map over WOB × rotary speed (drilltwin.sim.stability_map), the operating
        point (W [N], Ω [rad/s]) and optionally the linear stability boundary (W [N], Ω_c
        [rad/s]) as from drilltwin.sim.stability.stability_boundary; NaN in Ω_c means no
        crossing in the scanned range and is published as None."""
        for name in ("wob_n", "omega_rad_s", "severity", "stuck_fraction", "off_bottom_fraction", "mean_rop_m_s"):
            require_finite(f"stability map {name}", getattr(smap, name))
        shape = (np.size(smap.wob_n), np.size(smap.omega_rad_s))
        _check(np.shape(smap.regime) == shape, "stability map regime shape", np.shape(smap.regime),
               f"must be (len(wob_n), len(omega_rad_s)) = {shape}")
        wob, omega = (float(require_finite(f"operating point {n}", v))
                      for n, v in zip(("wob_n", "omega_rad_s"), operating_point))
        entry = {"time_s": self._clock(), "map": smap.to_dict(),
                 "operating_point": {"wob_n": wob, "omega_rad_s": omega}, "boundary": None}
        if boundary is not None:
            b_wob, b_omega = (np.asarray(b, float) for b in boundary)
            _check(b_wob.ndim == 1 and b_wob.shape == b_omega.shape, "boundary shapes", (b_wob.shape, b_omega.shape),
                   "must be two 1-D sequences of equal length")
            require_finite("boundary wob_n", b_wob)
            require_finite("boundary omega_c_rad_s", b_omega[~np.isnan(b_omega)])
            entry["boundary"] = {"wob_n": b_wob.tolist(), "omega_c_rad_s": _json_list(b_omega)}
        with self._lock:
            self._well(well).stability_map = entry
            self._broadcast([{"type": "stability_map", "well": well, **entry}])

    def audit(self, action: str, user: str | None, accepted: bool, status: str, reasons: Sequence[str],
              well: str | None = None, request: Mapping | None = None) -> dict:
        """Keep and publish one audit event (an action, its outcome, who asked); returns it."""
        entry = {"time_s": self._clock(), "well": well, "user": user, "action": action, "accepted": bool(accepted),
                 "status": status, "reasons": list(reasons), "request": dict(request or {})}
        with self._lock:
            self._audit.append(entry)
            self._broadcast([{"type": "audit", **entry}])
        return entry

    def _well(self, name: str) -> _Well:
        """The state of well `name`, created on first use (call under the lock)."""
        if name not in self._wells:
            self._wells[_text("well", name)] = _Well(self.settings)
        return self._wells[name]

    def _broadcast(self, messages: list[dict]) -> None:
        """Queue messages for every subscriber, on its own loop (call under the lock)."""
        here = _running_loop()
        for queue in list(self._subscribers):
            if queue.loop is here:
                _put_all(queue, messages)
                continue
            try:
                queue.loop.call_soon_threadsafe(_put_all, queue, messages)
            except RuntimeError:  # that viewer's event loop is closed: it is gone
                self._subscribers.discard(queue)

    # --- viewing ---------------------------------------------------------------------------
    def subscribe(self, maxsize: int | None = None) -> UpdateQueue:
        """A new viewer's queue (call from its running event loop); unsubscribe when done."""
        loop = _running_loop()
        if loop is None:
            raise RuntimeError("TwinHub.subscribe() must be called from a running asyncio event loop")
        queue = UpdateQueue(maxsize or self.settings.queue_size, loop)
        with self._lock:
            self._subscribers.add(queue)
        return queue

    def unsubscribe(self, queue: UpdateQueue) -> None:
        with self._lock:
            self._subscribers.discard(queue)

    @property
    def wells(self) -> list[str]:
        """Names of the wells with published state or registered actions."""
        with self._lock:
            return sorted(set(self._wells) | set(self._actions))

    def resolve_well(self, well: str | None) -> str:
        """`well` if the hub knows it; None means the hub's only well. KeyError otherwise."""
        wells = self.wells
        if well is None:
            if len(wells) == 1:
                return wells[0]
            raise KeyError(f"no well named; the hub has several, name one of: {', '.join(wells)}" if wells
                           else "no well named, and none published yet")
        if well not in wells:
            raise KeyError(f"well {well!r} unknown; wells: {', '.join(wells) or 'none'}")
        return well

    def snapshot(self, well: str | None = None) -> dict:
        """JSON-able state: track units, every well's (or one well's) latest values, set point,
        controller, advisories and stability map, and the audit list."""
        with self._lock:
            names = list(self._wells) if well is None else [self._known(well)]
            wells = {n: self._wells[n].snapshot(n, n in self._actions) for n in names}
            audit = list(self._audit)
        return {"server_time_s": self._clock(),
                "tracks": {n: c.to_dict() for n, c in TRACKS.items()},
                "wells": wells, "audit": audit}

    def history(self, well: str, tracks: Sequence[str], seconds: float) -> History:
        """Time-based rows of `tracks` over the last `seconds` [s] before the newest frame."""
        return self._rows(well, tracks, "seconds", seconds, "time")

    def depth_history(self, well: str, tracks: Sequence[str], metres: float) -> History:
        """Depth-based rows of `tracks` over the last `metres` [m] above the deepest row."""
        return self._rows(well, tracks, "metres", metres, "depth")

    def _rows(self, well: str, tracks: Sequence[str], span_name: str, span: float, ring: str) -> History:
        columns = [_COLUMN[track_column(t)] for t in tracks]
        _check(isinstance(span, (int, float)) and math.isfinite(span) and span > 0, span_name, span,
               "must be a finite number > 0")
        with self._lock:
            state = self._wells[self._known(well)]
            buffer = getattr(state, ring)
            last = buffer.last_index
            index, values = buffer.since(-_INF if last is None else last - span)
            seq = state.seq
        return History("time_s" if ring == "time" else "depth_m", index,
                       {t: values[:, c] for t, c in zip(tracks, columns)}, seq)

    def _known(self, well: str) -> str:
        if well not in self._wells:
            raise KeyError(f"well {well!r}: no state published; wells: {', '.join(self._wells) or 'none'}")
        return well

    # --- actions (the dashboard asks, the runtime decides) -----------------------------------
    def register_actions(self, well: str, actions: Actions) -> None:
        """The runtime's callbacks for `well`; they run on the event loop running now, if any."""
        _check(isinstance(actions, Actions), "actions", actions, "must be a drilltwin.twin.hub.Actions")
        with self._lock:
            self._actions[_text("well", well)] = (actions, _running_loop())

    async def engage(self, well: str, user: str) -> Decision:
        return await self._act(well, "engage", user, {}, lambda a: a.engage(user))

    async def disengage(self, well: str, user: str) -> Decision:
        return await self._act(well, "disengage", user, {}, lambda a: a.disengage(user))

    async def manual(self, well: str, user: str) -> Decision:
        """The driller takes over and drives by hand; the runtime's Decision (LookupError if the
        well's runtime offers no manual driving)."""
        return await self._act(well, "manual", user, {}, lambda a: _manual(a, well)(user))

    async def propose_setpoints(self, well: str, wob_n: float, omega_rad_s: float, user: str) -> Decision:
        """Pass a set-point proposal (W [N], Ω [rad/s]) to the runtime unchanged; its Decision."""
        request = {"wob_n": wob_n, "omega_rad_s": omega_rad_s}
        return await self._act(well, "setpoints", user, request, lambda a: a.propose_setpoints(wob_n, omega_rad_s, user))

    async def _act(self, well: str, action: str, user: str, request: dict,
                   call: Callable[[Actions], Answer]) -> Decision:
        _text("user", user)
        with self._lock:
            registered = self._actions.get(well)
            known = ", ".join(self._actions) or "none"
        if registered is None:
            raise LookupError(f"well {well!r}: no runtime has registered actions; wells with a runtime: {known}")
        actions, loop = registered
        try:
            if loop is None or loop is asyncio.get_running_loop():
                pending = _answer(lambda: call(actions))
            else:
                pending = asyncio.wrap_future(asyncio.run_coroutine_threadsafe(_answer(lambda: call(actions)), loop))
            decision = await asyncio.wait_for(pending, self.settings.action_timeout_s)
            if not isinstance(decision, Decision):
                raise TypeError(f"the runtime's {action} for well {well!r} returned {decision!r}, "
                                "not a drilltwin.control.envelope.Decision")
        except Exception as exc:
            self.audit(action, user, False, "error", [f"{type(exc).__name__}: {exc}"], well, request)
            raise
        self.audit(action, user, decision.accepted, decision.status.value, decision.reasons, well,
                   request | {"decision": decision_dict(decision)})
        return decision
