"""Fixtures of the web tests: a hub, a user, a fake runtime that answers the dashboard's actions,
a fake publisher thread (its own event loop, frames at ~20 Hz, like the twin runtime), and a
live uvicorn server on 127.0.0.1 at an ephemeral port in a background thread.

The fake runtime is no safety envelope: it accepts engage/disengage and refuses a WOB above
FakeRuntime.MAX_WOB_N with a reason, so that tests can tell the runtime's decision arrives
unchanged through the hub and the API.
"""

import asyncio
import contextlib
import math
import threading
import time

import numpy as np
import pytest
import uvicorn

from drilltwin.control.envelope import Command, Decision, Status
from drilltwin.io.channels import Frame
from drilltwin.sim.stability_map import StabilityMap
from drilltwin.twin.hub import Actions, Advisory, ControllerState, TwinHub
from drilltwin.web.auth import AuthConfig, Authenticator, hash_password

USER, PASSWORD = "driller", "correct horse battery staple"
WELL = "A-1"


class Clock:
    """A settable clock [s] for the authenticator (token expiry, the log-in rate limit)."""

    def __init__(self):
        self.now = 0.0

    def __call__(self):
        return self.now


@pytest.fixture
def clock():
    return Clock()


@pytest.fixture(scope="session")
def password_hash():
    """A scrypt hash at a test cost (n = 2¹⁰, 1/16 of the default), so that log-ins are quick."""
    return hash_password(PASSWORD, n=2 ** 10)


@pytest.fixture
def make_auth(password_hash):
    def make(clock=time.monotonic, **settings):
        return Authenticator(AuthConfig(users={USER: password_hash}, **settings), clock=clock)
    return make


def drilling_frame(t_s: float, i: int) -> tuple[Frame, dict[str, float]]:
    """Row i of a fake drilling record at time t_s [s]: 1 cm of hole per row, a bit-speed swing
    of a torsional period 3.8 s (stick-slip look), and derived tracks with an ε band (SI)."""
    depth = 2000.0 + 0.01 * i
    swing = math.sin(2 * math.pi * t_s / 3.8)
    values = {"hole_depth": depth, "bit_depth": depth, "wob": 150e3 + 5e3 * swing, "hook_load": 1.1e6,
              "rotary_speed": 12.0, "bit_speed": max(0.0, 12.0 + 10.0 * swing), "surface_torque": 9e3 + 1e3 * swing,
              "rop": 30.0 / 3600.0, "standpipe_pressure": 180e5, "flow_in": 0.0315}
    derived = {"mse": 200e6 + 20e6 * swing, "msi": 2.4e10, "epsilon": 150e6, "epsilon_low": 140e6,
               "epsilon_high": 161e6}
    return Frame(t_s, values, "fake"), derived


def small_map() -> StabilityMap:
    """A hand-made 3 × 4 regime grid (codes into drilltwin.sim.stability_map.REGIMES)."""
    regime = np.array([[3, 1, 0, 0], [3, 3, 1, 0], [3, 3, 2, 1]])
    zeros = np.zeros(regime.shape)
    return StabilityMap(np.array([100e3, 150e3, 200e3]), np.array([6.0, 10.0, 14.0, 18.0]), regime, zeros,
                        zeros, zeros, zeros + 0.008)


class FakeRuntime:
    """Answers the hub's actions for one well and records each call (thread-safe)."""

    MAX_WOB_N = 250e3

    def __init__(self, hub: TwinHub, well: str = WELL):
        self.hub, self.well = hub, well
        self.calls: list[tuple] = []
        self.threads: list[int] = []
        self._lock = threading.Lock()
        self.command = Command(150e3, 12.0)

    def _record(self, *call) -> None:
        with self._lock:
            self.calls.append(call)
            self.threads.append(threading.get_ident())

    def _state(self, engaged: bool) -> None:
        self.hub.publish_controller_state(self.well, ControllerState(time.time(), engaged, "nmpc", 0.004, 0, "ok"))

    def engage(self, user: str) -> Decision:
        self._record("engage", user)
        self._state(True)
        return Decision(True, self.command, (), Status.ACCEPTED)

    def disengage(self, user: str) -> Decision:
        self._record("disengage", user)
        self._state(False)
        return Decision(False, self.command, ("driller override: the auto-driller is disengaged",), Status.DISENGAGED)

    async def propose_setpoints(self, wob_n: float, omega_rad_s: float, user: str) -> Decision:
        self._record("setpoints", wob_n, omega_rad_s, user)
        if wob_n > self.MAX_WOB_N:
            return Decision(False, self.command, (f"rig WOB limit: WOB {wob_n:.6g} N above {self.MAX_WOB_N:.6g} N",),
                            Status.REFUSED)
        self.command = Command(wob_n, omega_rad_s)
        return Decision(True, self.command, (), Status.ACCEPTED)

    def actions(self) -> Actions:
        return Actions(self.engage, self.disengage, self.propose_setpoints)


class Publisher(threading.Thread):
    """A fake twin runtime on its own event loop: registers FakeRuntime's actions there, then
    publishes a set point, a stability map, an advisory and frames at rate_hz until stopped."""

    def __init__(self, hub: TwinHub, rate_hz: float = 20.0, well: str = WELL):
        super().__init__(daemon=True)
        self.hub, self.rate_hz, self.well = hub, rate_hz, well
        self.runtime = FakeRuntime(hub, well)
        self.ready, self._stop_event = threading.Event(), threading.Event()
        self.published = 0

    def run(self) -> None:
        asyncio.run(self._main())

    async def _main(self) -> None:
        hub, t0 = self.hub, time.time()
        hub.register_actions(self.well, self.runtime.actions())
        hub.publish_setpoints(self.well, t0, 150e3, 12.0, "fake runtime")
        hub.publish_stability_map(self.well, small_map(), (150e3, 12.0), ([100e3, 150e3, 200e3], [9.0, 12.5, math.nan]))
        hub.publish_advisory(self.well, Advisory(t0, "warning", "STICK_SLIP", "raise rotary speed", 0.8,
                                                 ("bit speed reaches 0 every torsional period",)))
        self.ready.set()
        while not self._stop_event.is_set():
            frame, derived = drilling_frame(time.time(), self.published)
            hub.publish_frame(self.well, frame, derived)
            self.published += 1
            await asyncio.sleep(1.0 / self.rate_hz)

    def stop(self) -> None:
        self._stop_event.set()
        self.join(timeout=5.0)


@contextlib.contextmanager
def publishing(hub: TwinHub, rate_hz: float = 20.0):
    publisher = Publisher(hub, rate_hz)
    publisher.start()
    if not publisher.ready.wait(10.0):
        raise RuntimeError("the fake publisher did not start within 10 s")
    try:
        yield publisher
    finally:
        publisher.stop()


@contextlib.contextmanager
def serving(app, port: int = 0):
    """uvicorn on 127.0.0.1 in a thread, at an ephemeral port unless given; yields the base URL."""
    config = uvicorn.Config(app, host="127.0.0.1", port=port, log_level="warning", lifespan="off",
                            timeout_graceful_shutdown=2)
    server = uvicorn.Server(config)
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    deadline = time.monotonic() + 10.0
    while not server.started:
        if not thread.is_alive() or time.monotonic() > deadline:
            raise RuntimeError("uvicorn did not start within 10 s")
        time.sleep(0.02)
    port = server.servers[0].sockets[0].getsockname()[1]
    try:
        yield f"http://127.0.0.1:{port}"
    finally:
        server.should_exit = True
        thread.join(timeout=10.0)


@pytest.fixture
def hub():
    return TwinHub()


@pytest.fixture
def credentials():
    """(user, password) of the one configured user."""
    return USER, PASSWORD


@pytest.fixture
def runtime(hub):
    """A FakeRuntime whose actions are registered (no event loop: they run on the caller's)."""
    fake = FakeRuntime(hub)
    hub.register_actions(fake.well, fake.actions())
    return fake


@pytest.fixture
def drilling():
    """drilling_frame(t_s, i) -> (Frame, derived)."""
    return drilling_frame


@pytest.fixture
def example_map():
    return small_map()


@pytest.fixture
def serve():
    """serving(app): a context manager yielding the live server's base URL."""
    return serving


@pytest.fixture
def publish():
    """publishing(hub, rate_hz): a context manager yielding a running Publisher."""
    return publishing
