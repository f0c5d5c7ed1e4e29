"""Bad inputs are refused with an error naming the field, the value and the valid range."""

import copy
import math
from pathlib import Path

import pytest
import yaml
from pydantic import ValidationError

from drilltwin.config import BitConfig, ConfigError, DrillStringConfig, Scenario, load_scenario

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "thesis_8.5in.yaml"
LAYER = {"top": "0 m", "base": "1000 m", "epsilon": "170 MPa", "sigma": "170 MPa", "ucs": "60 MPa"}


@pytest.fixture
def data():
    return yaml.safe_load(EXAMPLE.read_text())


def refused(data, tmp_path, loc, *fragments):
    """Assert both the ValidationError and load_scenario's ConfigError name loc and fragments."""
    with pytest.raises(ValidationError) as info:
        Scenario.model_validate(data)
    errors = [e for e in info.value.errors() if e["loc"] == loc]
    assert errors, info.value
    for fragment in fragments:
        assert fragment in str(info.value)
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError) as config_info:
        load_scenario(path)
    message = str(config_info.value)
    assert message.startswith(f"{path}: ")
    return message


def test_negative_length(data, tmp_path):
    data["drill_string"]["sections"][1]["length"] = "-5 in"
    message = refused(data, tmp_path, ("drill_string", "sections", 1, "length"), "'-5 in'", "> 0 m")
    assert "drill_string.sections[1].length = '-5 in': -0.127 m is out of range; valid range > 0 m" in message


def test_zero_length(data, tmp_path):
    data["well"]["depth"] = 0
    refused(data, tmp_path, ("well", "depth"), "depth = 0", "valid range > 0 m")


def test_id_not_below_od(data, tmp_path):
    data["drill_string"]["sections"][1] = {"kind": "pipe", "od": "5 in", "id": "5.2 in",
                                           "nominal_weight": "19.5 lbf/ft", "length": "1750 m"}
    message = refused(data, tmp_path, ("drill_string", "sections", 1, "id"), "5.2 in", "less than od")
    assert "drill_string.sections[1].id: id 0.13208 m (5.2 in) must be less than od 0.127 m (5 in)" in message


def test_unknown_unit(data, tmp_path):
    data["simulation"]["wob"] = "150 kNN"
    message = refused(data, tmp_path, ("simulation", "wob"), "'150 kNN'", "unknown unit 'kNN'", "> 0 N")
    assert "simulation.wob = '150 kNN': unknown unit 'kNN'; expected a force" in message


def test_wrong_dimension(data, tmp_path):
    data["simulation"]["wob"] = "150 m"
    message = refused(data, tmp_path, ("simulation", "wob"), "'150 m'", "this is a length, expected a force")
    assert "simulation.wob = '150 m'" in message


def test_missing_field(data, tmp_path):
    del data["bit"]["blades"]
    message = refused(data, tmp_path, ("bit", "blades"), "Field required")
    assert "bit.blades: required field is missing (Number of blades n [-], an integer 1..20)" in message


def test_layer_gap(data, tmp_path):
    data["formation"]["layers"] = [dict(LAYER, name="shale"),
                                   dict(LAYER, name="sand", top="1010 m", base="2000 m")]
    message = refused(data, tmp_path, ("formation", "layers"), "gap between")
    assert ("formation.layers: gap between layers[0] 'shale' (0-1000 m) and "
            "layers[1] 'sand' (1010-2000 m)") in message


def test_layer_overlap(data, tmp_path):
    data["formation"]["layers"] = [dict(LAYER, name="shale"),
                                   dict(LAYER, name="sand", top="990 m", base="2000 m")]
    message = refused(data, tmp_path, ("formation", "layers"), "overlap between")
    assert "overlap between layers[0] 'shale' (0-1000 m) and layers[1] 'sand' (990-2000 m)" in message


def test_formation_must_cover_the_well(data, tmp_path):
    data["formation"]["layers"] = [dict(LAYER, base="1995 m")]
    message = refused(data, tmp_path, ("formation",), "1995 m is above well.depth 2000 m")
    assert "formation: the last layer's base 1995 m is above well.depth 2000 m" in message


def test_unknown_catalogue_item(data, tmp_path):
    data["drill_string"]["sections"][0]["item"] = "DC 7 x 3"
    message = refused(data, tmp_path, ("drill_string", "sections", 0, "item"),
                      "'DC 7 x 3' is not in the tubular catalogue", "known items:")
    assert "drill_string.sections[0].item: 'DC 7 x 3' is not in the tubular catalogue" in message


def test_nan_quantity(data, tmp_path):
    data["bit"]["radius"] = math.nan
    message = refused(data, tmp_path, ("bit", "radius"), "radius = nan", "not a finite number", "> 0 m")
    assert "bit.radius = nan: not a finite number" in message


def test_nan_plain_number(data, tmp_path):
    data["bit"]["xi"] = math.nan
    message = refused(data, tmp_path, ("bit", "xi"), "finite number")
    assert ("bit.xi = nan: Input should be a finite number "
            "(Inclination of the cutting force ξ [-], 0 < ξ <= 2)") in message


def test_bit_larger_than_hole(data, tmp_path):
    data["bit"]["radius"] = "5 in"
    message = refused(data, tmp_path, ("bit",), "bit diameter 0.254 m (10 in)", "0.2159 m (8.5 in)",
                      "bit diameter <= hole size")
    assert message.endswith("bit: bit diameter 0.254 m (10 in) is larger than well.hole_size "
                            "0.2159 m (8.5 in); valid range: bit diameter <= hole size")


def test_blade_count_below_one(data, tmp_path):
    data["bit"]["blades"] = 0
    message = refused(data, tmp_path, ("bit", "blades"), "greater than or equal to 1", "input_value=0")
    assert "bit.blades = 0: Input should be greater than or equal to 1" in message


@pytest.mark.parametrize("ratio, fragment", [(1.0, "less than 1"), (-0.1, "greater than or equal to 0")])
def test_damping_ratio_outside_unit_interval(data, tmp_path, ratio, fragment):
    data["drill_string"]["damping_ratio"] = ratio
    message = refused(data, tmp_path, ("drill_string", "damping_ratio"), fragment, f"input_value={ratio}")
    assert f"drill_string.damping_ratio = {ratio}: Input should be {fragment}" in message


def test_set_point_beyond_rig_limit(data, tmp_path):
    data["simulation"]["wob"] = "400 kN"
    refused(data, tmp_path, ("simulation",), "wob 400000 N (400 kN) exceeds rig.max_wob 300000 N (300 kN)")


def test_unknown_key(data, tmp_path):
    data["drill_string"]["damping"] = 0.05
    message = refused(data, tmp_path, ("drill_string", "damping"), "Extra inputs are not permitted")
    assert "drill_string.damping: unknown field" in message


def test_section_needs_item_or_full_geometry():
    with pytest.raises(ValidationError, match="missing id, nominal_weight: give a catalogue item or all of"):
        DrillStringConfig(sections=[{"kind": "pipe", "od": "5 in", "length": "10 m"}], damping_ratio=0.05)
    with pytest.raises(ValidationError, match="comes with its own geometry; remove od"):
        DrillStringConfig(sections=[{"item": "DP 5 19.5 S-135", "od": "5 in", "length": "10 m"}],
                          damping_ratio=0.05)


def test_bit_needs_one_size():
    fields = {"blades": 6, "wear_flat": 0.001, "xi": 0.4, "gamma": 1.3, "mu": 0.4}
    assert BitConfig(diameter="8.5 in", **fields).radius_m == pytest.approx(4.25 * 0.0254)
    with pytest.raises(ValidationError, match="give exactly one of diameter or radius"):
        BitConfig(diameter="8.5 in", radius="0.1 m", **fields)


def test_all_problems_are_reported(data, tmp_path):
    data["bit"]["blades"] = 0
    data["simulation"]["duration"] = "30 furlongs"
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError) as info:
        load_scenario(path)
    assert len(info.value.problems) == 2
    assert str(info.value).startswith(f"{path}: 2 problems")


def test_invalid_yaml(tmp_path):
    path = tmp_path / "broken.yaml"
    path.write_text("name: [unclosed\n")
    with pytest.raises(ConfigError, match="broken.yaml: not valid YAML"):
        load_scenario(path)


def test_explicit_section_and_overrides():
    string = DrillStringConfig(
        sections=[{"item": "DC 6-1/2 x 2-13/16 NC50", "length": "250 m", "youngs_modulus": "200 GPa"},
                  {"kind": "pipe", "od": "5 in", "id": "4.276 in", "nominal_weight": "19.5 lbf/ft",
                   "length": "1750 m"}],
        damping_ratio=0.05, shear_modulus="80 GPa", lumping="bha")
    collar, pipe = string.sections_si()
    assert collar.youngs_pa == 200e9                          # section override wins
    assert pipe.youngs_pa == pytest.approx(30e6 * 6894.757293168361)   # catalogue steel
    assert collar.shear_pa == pipe.shear_pa == 80e9           # string override
    assert string.lumped().mass_kg == pytest.approx(250 * 91 * 0.45359237 / 0.3048)  # BHA only
