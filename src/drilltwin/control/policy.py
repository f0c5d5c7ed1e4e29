"""The one contract of every driller that sets WOB and rotary speed: the fixed and best-fixed set
points, the static optimum, the NMPC, the driller by hand. The same object is driven by the
closed-loop runner (`sim.closed_loop.run_closed_loop`: `autodrill`, the benchmarks) and by the
live twin (`twin.runtime.Twin`), so that a policy that works offline works live.

A policy is asked every control interval:
    start(now, reading, command)       once, when it takes over, with the command the rig runs;
    propose(now, reading) -> Proposal  the set point it wants (W0 [N], Ω0 [rad/s]) and why;
    applied(command, accepted)         what the safety envelope (and the rig) let through;
    report() -> dict                   its own figures (e.g. the NMPC's solve statistics);
    close()                            release workers.
`reading` is the rig sensors' sample (`control.sensors.Reading`, SI; surface torque with the
string's friction taken off; `.estimate`: the loop's rock estimate, or None). Nothing a policy
proposes reaches the rig without the envelope's check.

What the live twin shows of a policy: `name`, `status` (a short word on the last step),
`solve_time_s` (of the last solve [s] or None), `fallbacks` (steps that fell back to a shifted
plan or a hold), `stability_map` (for the dashboard, or None)
and `plan` (the planned (t [s], W [N], Ω [rad/s]) over the horizon, or None);
`sample_rate_hz`: the sample rate the policy needs (None: any; the NMPC's observer needs 10 Hz).

A new policy is one file: subclass `BasePolicy`, implement `propose`, register a factory
`Setup -> Policy` under a name, and import the file once (e.g. from a plug-in or a test):

    from drilltwin.control.policy import BasePolicy, Proposal, register

    @register("half-speed")
    class HalfSpeed(BasePolicy):
        def __init__(self, setup):
            super().__init__()
            self.target = setup.start
        def propose(self, now, reading):
            c = self.target
            return Proposal(type(c)(c.wob_n, 0.5 * c.rotary_speed_rad_s), "half the start speed")

It is then `--plugin half_speed.py --policy half-speed` in `autodrill` and `demo`, and
`make_policy("half-speed", setup)` in code.
"""

from __future__ import annotations

import importlib.util
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Protocol

from .envelope import Command

if TYPE_CHECKING:
    from .policies import Setup
    from .sensors import Reading


@dataclass(frozen=True)
class Proposal:
    """A policy's wish: the command (WOB [N], surface rotary speed [rad/s]) and why."""

    command: Command
    reason: str = ""


class Policy(Protocol):
    """See the module docstring."""

    name: str
    status: str
    solve_time_s: float | None
    fallbacks: int
    stability_map: tuple | None
    plan: tuple | None
    sample_rate_hz: float | None

    def start(self, now: float, reading: Reading, command: Command) -> None: ...
    def propose(self, now: float, reading: Reading) -> Proposal: ...
    def applied(self, command: Command, accepted: bool) -> None: ...
    def report(self) -> dict: ...
    def close(self) -> None: ...


class BasePolicy:
    """Defaults of the contract: nothing to start, apply, report or close."""

    name = "policy"
    sample_rate_hz: float | None = None
    fallbacks = 0

    def __init__(self) -> None:
        self.status = "ok"
        self.solve_time_s: float | None = None
        self.stability_map: tuple | None = None
        self.plan: tuple | None = None

    def start(self, now: float, reading: Reading, command: Command) -> None:
        pass

    def propose(self, now: float, reading: Reading) -> Proposal:
        raise NotImplementedError

    def applied(self, command: Command, accepted: bool) -> None:
        pass

    def report(self) -> dict:
        return {}

    def close(self) -> None:
        pass


PolicyFactory = Callable[["Setup"], Policy]
_REGISTRY: dict[str, PolicyFactory] = {}


def register(name: str) -> Callable[[PolicyFactory], PolicyFactory]:
    """Decorator: register `factory(setup) -> Policy` (a class or a function) under `name`."""
    if not (isinstance(name, str) and name.strip() and name == name.strip()):
        raise ValueError(f"policy name {name!r}: a non-empty name without surrounding spaces is needed")

    def add(factory: PolicyFactory) -> PolicyFactory:
        if name in _REGISTRY and _REGISTRY[name] is not factory:
            raise ValueError(f"policy {name!r} is already registered ({_REGISTRY[name]!r})")
        _REGISTRY[name] = factory
        if isinstance(factory, type) and factory.__dict__.get("name") is None:
            factory.name = name
        return factory

    return add


def policy_names() -> tuple[str, ...]:
    """The registered policies' names, in registration order."""
    from . import policies  # noqa: F401  (registers the built-in policies)

    return tuple(_REGISTRY)


def policy_factory(name: str) -> PolicyFactory:
    """The factory registered under `name`; ValueError naming the valid ones."""
    names = policy_names()
    if name not in _REGISTRY:
        raise ValueError(f"policy = {name!r}: valid are {', '.join(names)}")
    return _REGISTRY[name]


def load_plugin(path: str | Path) -> None:
    """Import the Python file at `path` once, so that the policies it registers can be named;
    ValueError naming the file if it is not a readable .py file or fails on import."""
    path = Path(path).resolve()
    if path.suffix != ".py" or not path.is_file():
        raise ValueError(f"--plugin {path}: expected a Python file (.py) that registers a policy")
    module = f"drilltwin_plugin_{abs(hash(str(path)))}"
    if module in sys.modules:
        return
    spec = importlib.util.spec_from_file_location(module, path)
    loaded = importlib.util.module_from_spec(spec)
    sys.modules[module] = loaded
    try:
        spec.loader.exec_module(loaded)
    except Exception as exc:
        del sys.modules[module]
        raise ValueError(f"--plugin {path}: importing it failed: {type(exc).__name__}: {exc}") from exc
