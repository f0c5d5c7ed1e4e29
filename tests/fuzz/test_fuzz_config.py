"""Fuzz of config loading (issue 14): valid example YAML mutated (a value replaced by a hostile
number, string, list or mapping; a key dropped; a line dropped or repeated; bytes replaced;
random bytes) and loaded. The only outcome besides a scenario or plan is a ConfigError, each
load ends within CASE_S (a hard timer, so a hang fails the case instead of stalling the run),
and a loaded config holds no NaN or infinity. 3,100 cases."""

from __future__ import annotations

import copy
import math
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from case_timer import bounded
from hypothesis import strategies as st
from pydantic import BaseModel

from drilltwin.config import ConfigError, load_scenario
from drilltwin.plan import load_plan

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
THESIS_TEXT = (EXAMPLES / "thesis_8.5in.yaml").read_bytes()
"""Longest a single load may take [s]."""
FUZZ = settings(deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True)
"""deadline=None: the hard per-case timer (CASE_S) bounds each load instead."""


def _si(model: BaseModel) -> dict:
    return model.model_dump(mode="json", exclude_none=True)


SCENARIO_SI = _si(load_scenario(EXAMPLES / "thesis_8.5in.yaml"))
PLAN_SI = _si(load_plan(EXAMPLES / "plan_thesis.yaml"))
for _string in PLAN_SI["strings"]:
    _string["pipe"].pop("length", None)   # set from the bit depth; a plan may not give it

UNITS = ["m", "in", "ft", "kN", "N", "klbf", "t", "rpm", "rad/s", "MPa", "psi", "sg", "ppg", "cP", "s", "ms",
         "h", "lbf/100ft2", "kg/m3", "N*m", "kN*m", "lb/ft", "GPa", "", "furlong"]
NUMBERS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([1e308, -1e308, 1e-300, -0.0, 0.0, 5e-324, math.inf, -math.inf, math.nan]),
    st.integers(min_value=-10 ** 400, max_value=10 ** 400),
    st.integers(min_value=-10, max_value=10 ** 6),
)
VALUES = st.one_of(
    NUMBERS,
    st.builds(lambda x, unit: f"{x} {unit}", NUMBERS, st.sampled_from(UNITS)),
    st.text(max_size=30),
    st.booleans(),
    st.none(),
    st.lists(NUMBERS, max_size=3),
    st.dictionaries(st.text(max_size=5), NUMBERS, max_size=2),
)


def _paths(node, path=()) -> list[tuple]:
    """Every key path into a nested mapping/list."""
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
    return [p for key, value in items for p in [(*path, key), *_paths(value, (*path, key))]]


def _finite(node) -> bool:
    if isinstance(node, float):
        return math.isfinite(node)
    items = node.values() if isinstance(node, dict) else node if isinstance(node, list) else ()
    return all(_finite(v) for v in items)


def _mutated(base: dict, path: tuple, value, drop: bool) -> dict:
    data = copy.deepcopy(base)
    parent = data
    for key in path[:-1]:
        parent = parent[key]
    if drop and isinstance(parent, dict):
        del parent[path[-1]]
    else:
        parent[path[-1]] = value
    return data


def _yaml(data: dict) -> bytes:
    return yaml.dump(data, Dumper=yaml.CSafeDumper).encode()


def _load(loader, path: Path, content: bytes) -> None:
    """Load content: a config without NaN or infinity, or a ConfigError naming the file."""
    path.write_bytes(content)
    with bounded("a config load"):
        try:
            config = loader(path)
        except ConfigError as exc:
            assert str(exc).startswith(f"{path}: ")
            return
    assert _finite(config.model_dump()), config


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("fuzz_config")


@settings(FUZZ, max_examples=1500)
@given(path=st.sampled_from(_paths(SCENARIO_SI)), value=VALUES, drop=st.booleans())
def test_a_scenario_with_a_value_replaced_or_a_key_dropped(folder, path, value, drop):
    data = _mutated(SCENARIO_SI, path, value, drop)
    _load(load_scenario, folder / "scenario.yaml", _yaml(data))


@settings(FUZZ, max_examples=300)
@given(path=st.sampled_from(_paths(PLAN_SI)), value=VALUES, drop=st.booleans())
def test_a_plan_with_a_value_replaced_or_a_key_dropped(folder, path, value, drop):
    data = _mutated(PLAN_SI, path, value, drop)
    _load(load_plan, folder / "plan.yaml", _yaml(data))


LINES = _yaml(SCENARIO_SI).splitlines(keepends=True)
"""The thesis example in SI, one key or list item a line."""


@settings(FUZZ, max_examples=600)
@given(line=st.integers(0, len(LINES) - 1), to=st.integers(0, len(LINES)), repeat=st.booleans())
def test_the_example_with_a_line_dropped_or_repeated(folder, line, to, repeat):
    """A repeated line is a key given twice (or a list item more); a dropped one, a missing key."""
    lines = [x for i, x in enumerate(LINES) if i != line]
    if repeat:
        lines.insert(to if to <= len(lines) else len(lines), LINES[line])
    _load(load_scenario, folder / "lines.yaml", b"".join(lines))


@settings(FUZZ, max_examples=700)
@given(edits=st.lists(st.tuples(st.integers(0, len(THESIS_TEXT)), st.binary(min_size=0, max_size=8)),
                      min_size=1, max_size=4),
       noise=st.binary(max_size=200), whole=st.booleans())
def test_bytes_replaced_or_random_bytes(folder, edits, noise, whole):
    content = bytearray(THESIS_TEXT)
    for at, chunk in edits:
        content[at:at + len(chunk)] = chunk
    _load(load_scenario, folder / "bytes.yaml", noise if whole else bytes(content))
