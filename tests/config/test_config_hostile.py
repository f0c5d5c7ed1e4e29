"""Hostile and silently-wrong config files (issue 14) are refused with one ConfigError naming the
file, the field path, the value and the valid range; never a traceback, a hang or a value taken
as given. Each case failed before the fix (traceback, or the file loaded)."""

import math
import time
import types
import typing
from enum import Enum
from pathlib import Path

import annotated_types
import pytest
from pydantic import BaseModel
from pydantic.fields import FieldInfo

from drilltwin.config import ConfigError, Scenario, load_scenario
from drilltwin.config.loading import MAX_NESTING, MAX_VALUES
from drilltwin.config.types import Bounds, bounds_of
from drilltwin.plan import Plan, load_plan
from drilltwin.twin.well_ops import WellOps
from drilltwin.io.channels import Frame

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
THESIS = (EXAMPLES / "thesis_8.5in.yaml").read_text(encoding="utf-8")
FAST_S = 2.0
"""Wall time within which every refusal comes [s]."""


def refused(tmp_path: Path, content: str | bytes, *fragments: str, loader=load_scenario) -> str:
    """Write content, load it, assert a ConfigError naming the file and containing fragments,
    within FAST_S; the message."""
    path = tmp_path / "hostile.yaml"
    path.write_bytes(content if isinstance(content, bytes) else content.encode("utf-8"))
    start = time.monotonic()
    with pytest.raises(ConfigError) as info:
        loader(path)
    assert time.monotonic() - start < FAST_S
    message = str(info.value)
    assert message.startswith(f"{path}: ")
    for fragment in fragments:
        assert fragment in message, message
    return message


def changed(old: str, new: str, text: str = THESIS) -> str:
    assert text.count(old) == 1
    return text.replace(old, new)


# --- tracebacks before: UnicodeDecodeError, RecursionError, OverflowError ---------------------

def test_a_binary_file(tmp_path):
    refused(tmp_path, bytes(range(256)) * 4, "not UTF-8 text (byte 0x80 at offset 128); save the file as UTF-8")


def test_a_latin1_file(tmp_path):
    latin1 = changed("name: thesis", "name: thésis").encode("latin-1")
    refused(tmp_path, latin1, "not UTF-8 text (byte 0xe9 at offset")


@pytest.mark.parametrize("opening", ["[", "{a: "])
def test_100000_nested_brackets(tmp_path, opening):
    refused(tmp_path, "name: " + opening * 100_000, f"not valid YAML: nested deeper than {MAX_NESTING} levels")


def test_nesting_at_the_limit_is_still_read(tmp_path):
    """MAX_NESTING itself is refused only for its content, not as nesting (the mapping is level 1)."""
    refused(tmp_path, "name: " + "[" * (MAX_NESTING - 1) + "]" * (MAX_NESTING - 1),
            "name: Input should be a valid string")


CUT = "9" * 40 + "... (400 characters)"


@pytest.mark.parametrize("old, new, fragments", [
    ("depth: 2000 m", "depth: " + "9" * 400,
     (f"well.depth = {CUT}: too large a number; valid range > 0 m and <= 15000 m",)),
    ("blades: 6", "blades: " + "9" * 400, (f"bit.blades = {CUT}: Input should be less than or equal to 20",)),
    ("xi: 0.4", "xi: " + "9" * 400, (f"bit.xi = {CUT}: Input should be a valid number",)),
    ("blades: 6", "blades: " + "9" * 5000, ("not valid YAML: Exceeds the limit (4300 digits)",)),
])
def test_a_400_digit_integer(tmp_path, old, new, fragments):
    message = refused(tmp_path, changed(old, new), *fragments)
    assert len(message) < 400


def test_hole_size_1e308_is_refused_before_it_overflows_in_well_ops(tmp_path):
    refused(tmp_path, changed("hole_size: 8.5 in", "hole_size: 1e308 m"),
            "well.hole_size = '1e308 m': 1e+308 m is out of range; valid range >= 0.0762 m (3 in) and "
            "<= 0.9144 m (36 in)")


def test_well_ops_is_finite_at_the_ends_of_the_hole_size_range(tmp_path):
    """The largest and smallest valid hole (36 in, 6 in: the string's 6.5-in collars need more
    than 3 in) give finite ECD tracks in well_ops."""
    for hole in ("36 in", "6.75 in"):
        path = tmp_path / "edge.yaml"
        text = changed("hole_size: 8.5 in", f"hole_size: {hole}")
        path.write_text(changed("radius: 0.1 m", "radius: 3 in", text))
        ops = WellOps(load_scenario(path))
        out = ops.update(Frame(0.0, {"bit_depth": 1990.0, "flow_in": 0.04, "mud_density_in": 1200.0}), {})
        assert all(math.isfinite(out.tracks[k]) for k in ("bottom_hole_pressure", "ecd")), (hole, out.tracks)


# --- silently accepted before -----------------------------------------------------------------

@pytest.mark.parametrize("old, new, fragment", [
    ("max_wob: 300 kN", "max_wob: 1.0e+308", "rig.max_wob = 1e+308: out of range; valid range > 0 N and <= 1e+06 N "
                                             "(1000 kN)"),
    ("max_wob: 300 kN", "max_wob: 1e308 N", "rig.max_wob = '1e308 N': 1e+308 N is out of range; valid range > 0 N "
                                            "and <= 1e+06 N (1000 kN)"),
    ("blades: 6", "blades: 1.0e+15",
     "bit.blades = 1000000000000000.0: Input should be a valid integer (Number of blades n [-], an integer 1..20)"),
    ("blades: 6", "blades: 1000", "bit.blades = 1000: Input should be less than or equal to 20"),
    ("blades: 6", "blades: 6.0", "bit.blades = 6.0: Input should be a valid integer"),
    ("blades: 6", "blades: true", "bit.blades = True: Input should be a valid integer"),
    ("xi: 0.4", "xi: yes", "bit.xi = True: Input should be a valid number"),
    ("time_step: 1.0e-3 s", "time_step: 1.0e-300", "simulation.time_step = 1e-300: out of range; valid range "
                                                   ">= 1e-05 s (0.01 ms) and <= 10 s (10000 ms)"),
    ("time_step: 1.0e-3 s", "time_step: 1e-300 s", "simulation.time_step = '1e-300 s': 1e-300 s is out of range"),
    ("depth: 2000 m", "depth: 20 km", "well.depth = '20 km': 20000 m is out of range; valid range > 0 m and "
                                      "<= 15000 m (49212.6 ft)"),
    ("density: 1.2 g/cm3", "density: 12 g/cm3", "well.mud.density = '12 g/cm3': 12000 kg/m**3 is out of range; "
                                                "valid range >= 800 kg/m**3 (0.8 sg) and <= 2600 kg/m**3 (2.6 sg)"),
    ("max_rotary_speed: 200 rpm", "max_rotary_speed: 2000 rpm", "rig.max_rotary_speed = '2000 rpm': 209.44 rad/s "
                                                                "is out of range"),
    ("epsilon: 170 MPa", "epsilon: 170 GPa", "formation.layers[0].epsilon = '170 GPa': 1.7e+11 Pa is out of range"),
    ("radius: 0.1 m", "radius: 1 mm", "bit: bit diameter 0.002 m (0.0787402 in) is below 3 in"),
])
def test_an_implausible_value_is_refused_with_field_value_and_range(tmp_path, old, new, fragment):
    refused(tmp_path, changed(old, new), fragment)


@pytest.mark.parametrize("old, new, fragment", [
    ("  max_wob: 300 kN\n", "  max_wob: 300 kN\n  max_wob: 30 kN\n",
     "rig.max_wob: given twice (lines 17 and 18); keep one (YAML would silently use the last)"),
    ("name: thesis", "name: other\nname: thesis", "name: given twice (lines 5 and 6)"),
    ("      length: 250 m\n", "      length: 250 m\n      length: 25 m\n",
     "drill_string.sections[0].length: given twice"),
    ("  max_wob: 300 kN\n", "  max_wob: 300 kN\n  'max_wob': 30 kN\n", "rig.max_wob: given twice"),
])
def test_a_duplicate_key_is_refused(tmp_path, old, new, fragment):
    refused(tmp_path, changed(old, new), fragment)


def test_an_anchor_bomb_is_refused_fast(tmp_path):
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
    lines += [f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 10)}]" for i in range(1, 9)]
    refused(tmp_path, "\n".join(lines) + "\n", f"more than {MAX_VALUES} values")


@pytest.mark.parametrize("where, fragment", [("/dev/zero", "larger than 1000000 bytes"),
                                             (".", "cannot read the file: Is a directory"),
                                             ("missing.yaml", "cannot read the file: No such file or directory")])
def test_a_file_that_is_no_config(tmp_path, where, fragment):
    path = tmp_path / where if not where.startswith("/") else Path(where)
    with pytest.raises(ConfigError, match=fragment):
        load_scenario(path)


def test_the_plan_loader_refuses_the_same(tmp_path):
    plan = (EXAMPLES / "plan_thesis.yaml").read_text(encoding="utf-8")
    refused(tmp_path, changed("  base: 2100 m\n", "  base: 2100 m\n  base: 2200 m\n", plan),
            "hostile.yaml: section.base: given twice", loader=load_plan)
    refused(tmp_path, bytes(range(256)), "hostile.yaml: not UTF-8 text", loader=load_plan)
    refused(tmp_path, changed("hole_size: 8.5 in", "hole_size: 1e308 m", plan),
            "section.hole_size = '1e308 m': 1e+308 m is out of range", loader=load_plan)
    refused(tmp_path, changed("price: 40000", "price: 1.0e+300", plan),
            "bits[0].price = 1e+300: Input should be less than or equal to 1000000000", loader=load_plan)


# --- every field has a range -----------------------------------------------------------------

RANGE_CHECKED_BY_MODEL = {"RigLimits.wob_ramp", "RigLimits.rotary_ramp"}
"""Quantities whose upper end is checked by their model (RigLimits._ranges), not their type."""


def _models_in(annotation) -> list[type[BaseModel]]:
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    return [m for arg in typing.get_args(annotation) for m in _models_in(arg)]


def _fields(model: type[BaseModel], seen: set) -> typing.Iterator[tuple[str, FieldInfo]]:
    """('Model.field', its FieldInfo) of every field of model and of the models inside it."""
    if model not in seen:
        seen.add(model)
        for name, info in model.model_fields.items():
            for sub in _models_in(info.annotation):
                yield from _fields(sub, seen)
            yield f"{model.__name__}.{name}", info


def _bounded(annotation, metadata) -> bool:
    """Whether a value of annotation with these constraints is bounded: a quantity below a finite
    high, a number between two bounds, a string or list of bounded length, a choice or a model."""
    args = [a for a in typing.get_args(annotation) if a is not type(None)]
    if typing.get_origin(annotation) in (typing.Union, types.UnionType) and len(args) == 1:
        annotation = args[0]
    kinds = {type(m) for m in metadata}
    if (bounds := next((m for m in metadata if isinstance(m, Bounds)), None) or bounds_of(annotation)) is not None:
        return not math.isinf(bounds.high)
    if typing.get_origin(annotation) is list:
        return annotated_types.MaxLen in kinds and _bounded(typing.get_args(annotation)[0], [])
    if annotation in (float, int):
        return bool(kinds & {annotated_types.Gt, annotated_types.Ge} and kinds & {annotated_types.Lt,
                                                                                 annotated_types.Le})
    if annotation is str:
        return annotated_types.MaxLen in kinds
    return (annotation is bool or typing.get_origin(annotation) is typing.Literal or bool(_models_in(annotation))
            or (isinstance(annotation, type) and issubclass(annotation, Enum)))


@pytest.mark.parametrize("root", [Scenario, Plan])
def test_every_config_field_has_a_range(root):
    unbounded = [name for name, info in _fields(root, set())
                 if not _bounded(info.annotation, info.metadata) and name not in RANGE_CHECKED_BY_MODEL]
    assert unbounded == []
