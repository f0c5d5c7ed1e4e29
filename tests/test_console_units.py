"""The console a drilling engineer reads: refusals in kN and rpm (never a repr, never two equal
numbers for a limit), `--units field` in tables, CSV and --json, and no rich markup from user
text ("[/x]" in a file name or a value)."""

import csv
import json
import logging

import pytest
from rich.console import Console
from typer.testing import CliRunner

from drilltwin.cli import app
from drilltwin.cli.common import table
from drilltwin.control.envelope import Command, EnvelopeLimits, SafetyEnvelope
from drilltwin.display import distinct, figure, record
from drilltwin.io.channels import Frame

runner = CliRunner()
KLBF = 4448.2216152605        # N
FOOT = 0.3048                 # m


def rendered(renderable) -> str:
    console = Console(width=200, record=True)
    console.print(renderable)
    return console.export_text()


# --- refusals and alarms in drilling units ------------------------------------------------------

def _envelope(max_wob_n=235816.8):
    limits = EnvelopeLimits(max_wob_n, 20.0, 40e3, 3e6, 1e9, 100.0, 2.0, 2.0, None, 6.8e6, 0.125)
    return SafetyEnvelope(limits, Command(150e3, 15.0), 0.0)


def _frame(t):
    return Frame(t, {"wob": 150e3, "hook_load": 1e6, "surface_torque": 20e3, "rop": 0.005, "rotary_speed": 15.0})


def test_a_refusal_just_above_the_limit_tells_value_and_limit_apart(caplog):
    env = _envelope()
    with caplog.at_level(logging.WARNING, logger="drilltwin.control.envelope"):
        d = env.check(Command(235816.83, 15.0), 1.0, _frame(1.0))
    assert not d.accepted
    assert d.reasons == ("rig WOB limit: WOB 235.81683 kN above 235.8168 kN",)
    assert "Command(" not in caplog.text and "wob_n=" not in caplog.text, caplog.text
    assert "holding WOB 150 kN, 143.2 rpm" in caplog.text, caplog.text


def test_rotary_speed_refusals_are_in_rpm():
    d = _envelope().check(Command(150e3, 25.0), 1.0, _frame(1.0))
    assert "rig rotary-speed limit: rotary speed 238.7 rpm above 191 rpm" in d.reasons
    assert all(" rad/s" not in r and " N " not in r for r in d.reasons), d.reasons


def test_distinct_adds_digits_only_when_needed():
    assert distinct(400e3, 300e3, "force") == ("400 kN", "300 kN")
    assert distinct(300.001e3, 300e3, "force") == ("300.001 kN", "300 kN")
    assert distinct(30e3, 40e3, "torque") == ("30 kN·m", "40 kN·m")


def test_table_shows_no_none_true_or_markup():
    text = rendered(table("t [/x]", {"reached": True, "forecast": None, "file": "out/[/x]/a.png", "n": 3.0}))
    assert "t [/x]" in text and "out/[/x]/a.png" in text
    assert "None" not in text and "True" not in text and "n/a" in text and "yes" in text


# --- --units field --------------------------------------------------------------------------------

@pytest.mark.parametrize("name, value, shown_name, shown", [
    ("mean ROP (m/h)", 20.0, "mean ROP (ft/h)", 20 / FOOT),
    ("surface WOB (kN)", 150.0, "surface WOB (klbf)", 150e3 / KLBF),
    ("surface WOB (t)", 15.0, "surface WOB (klbf)", 15 * 9806.65 / KLBF),
    ("max surface torque (kN·m)", 40.0, "max surface torque (kft·lbf)", 40e3 / (FOOT * KLBF)),
    ("MSE (MPa)", 1.0, "MSE (psi)", 1e6 / 6894.757293168),
    ("surface_wob_n", 150e3, "surface_wob_klbf", 150e3 / KLBF),
    ("rop_m_s", 1.0, "rop_ft_h", 3600 / FOOT),
    ("tob_nm", 1.0, "tob_ft_lbf", 1 / (FOOT * KLBF / 1000)),
    ("mud_kg_m3", 1198.264, "mud_ppg", 10.0),
    ("flow_m3_s", 3.785411784e-3 / 60, "flow_gpm", 1.0),
    ("msi_pa_s_m", 1.0, "msi_psi_h_ft", FOOT / (6894.757293168 * 3600)),
    ("MSI (MPa·s/m)", 1.0, "MSI (psi·h/ft)", 1e6 * FOOT / (6894.757293168 * 3600)),
    ("mud out (°C)", 100.0, "mud out (°F)", 212.0),
    ("mud_out_degc", -40.0, "mud_out_degf", -40.0),
    ("air_spring_n_m", 5.0, "air_spring_n_m", 5.0),
    ("stuck fraction", 0.25, "stuck fraction", 0.25),
])
def test_field_units_by_label_and_by_key(name, value, shown_name, shown):
    new_name, new_value = figure(name, value, "field")
    assert new_name == shown_name and new_value == pytest.approx(shown, rel=1e-6)
    assert figure(name, value, "si") == (name, value)


def test_a_json_record_in_field_units_renames_nested_keys():
    data = record({"wob_n": 150e3, "inner": {"depth_m": [FOOT, None]}, "name": "x"}, "field")
    assert data == {"wob_klbf": pytest.approx(150e3 / KLBF), "inner": {"depth_ft": [pytest.approx(1.0), None]},
                    "name": "x"}


def test_units_field_in_the_printed_table():
    si = runner.invoke(app, ["solids"])
    field = runner.invoke(app, ["--units", "field", "solids"])
    assert si.exit_code == 0 and field.exit_code == 0, field.output
    assert "drilled_solids_m3_h" in si.output and "drilled_solids_bbl_h" in field.output
    assert "drilled_solids_m3_h" not in field.output
    assert "t [h]" in field.output      # a unit in brackets is not taken for rich markup


def test_units_field_in_simulate_csv_and_json(tmp_path):
    res = runner.invoke(app, ["--units", "field", "simulate", "--duration", "3 s", "--step", "5 ms",
                              "--out", str(tmp_path), "--json"])
    assert res.exit_code == 0, res.output
    report = json.loads(res.stdout)
    assert report["wob_klbf"] == pytest.approx(150e3 / KLBF) and "wob_n" not in report
    assert "mean_rop_ft_h" in report["simulated"]
    with (tmp_path / "time_series.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert "surface_wob_klbf" in rows[0] and "surface_wob_n" not in rows[0]
    assert float(rows[0]["surface_wob_klbf"]) == pytest.approx(150e3 / KLBF, rel=1e-6)
    assert json.loads((tmp_path / "summary.json").read_text())["wob_n"] == 150e3    # the file stays SI


def test_an_unknown_unit_system_is_refused():
    res = runner.invoke(app, ["--units", "imperial", "solids"])
    assert res.exit_code == 2 and "--units" in res.output and "si, field" in res.output


# --- rich markup in user text ------------------------------------------------------------------

def test_markup_in_a_file_name_is_a_one_line_error(tmp_path):
    res = runner.invoke(app, ["simulate", str(tmp_path / "[/x].yaml"), "--out", str(tmp_path)])
    assert res.exit_code == 2 and (res.exception is None or isinstance(res.exception, SystemExit)), res.exception
    assert "error:" in res.output and "[/x].yaml" in res.output and "Traceback" not in res.output


def test_markup_in_a_value_is_a_one_line_error(tmp_path):
    res = runner.invoke(app, ["simulate", "--wob", "[/x]", "--out", str(tmp_path)])
    assert res.exit_code == 2 and isinstance(res.exception, SystemExit), res.exception
    assert "--wob = '[/x]'" in res.output


def test_replay_tracks_csv_in_field_units(tmp_path):
    from drilltwin.io.store import open_store
    from drilltwin.twin.replay import write_tracks

    store = open_store("sqlite:///:memory:")
    store.add_well("W")
    store.append("W", [Frame(1.7e9 + i, {"wob": 150e3, "rop": 20 / 3600, "surface_torque": 10e3}) for i in range(3)])
    store.flush()
    for units, header, value in (("si", "wob [N]", 150e3), ("field", "wob [klbf]", 150e3 / KLBF)):
        with write_tracks(store, "W", tmp_path / f"{units}.csv", units).open() as f:
            rows = list(csv.DictReader(f))
        assert float(rows[0][header]) == pytest.approx(value, rel=1e-9)
    assert float(rows[0]["rop [ft/h]"]) == pytest.approx(20 / FOOT)
    assert float(rows[0]["surface_torque [ft·lbf]"]) == pytest.approx(10e3 / (FOOT * KLBF / 1000))


# --- --units field in every command's table and --json (second wave) -----------------------------

BBL = 0.158987294928          # m³


WIDE = {"COLUMNS": "250"}      # rich tables unwrapped


def field(*args):
    res = runner.invoke(app, ["--units", "field", *args], env=WIDE)
    assert res.exit_code == 0, res.output
    return res.output


def test_kick_study_in_field_units():
    text = field("kick-study", "--hours", "1", "--seeds", "1", "--rates", "100")
    assert "influx (gpm)" in text and "max volume (bbl)" in text and "L/min" not in text and "m³" not in text, text
    assert f"{100 / 3.785411784:.6g}" in text                      # 100 L/min = 26.4172 gpm
    assert f"every gain detected below {1.5 / BBL:.6g} bbl" in text
    data = json.loads(field("kick-study", "--hours", "1", "--seeds", "1", "--rates", "100", "--json"))
    assert data["rows"][0]["rate_gpm"] == pytest.approx(100 / 3.785411784)


def test_optimize_in_field_units():
    from drilltwin.cli.common import DEFAULT_SCENARIO
    from drilltwin.config import load_scenario

    rig = load_scenario(DEFAULT_SCENARIO).rig
    text = field("optimize")
    assert "surface WOB (klbf)" in text and "(t)" not in text and "(kN" not in text and "MPa" not in text, text
    assert "MSI (psi·h/ft)" in text and " N*m" not in text and "rad/s" not in text
    assert f"{rig.max_wob / KLBF:.6g} klbf" in text               # the rig max WOB limit, in klbf
    data = json.loads(field("optimize", "--json"))
    assert data["wob_klbf"] == pytest.approx(json.loads(runner.invoke(app, ["optimize", "--json"]).stdout)["wob_n"]
                                             / KLBF)


def test_optimize_surface_wob_is_in_kn_only():
    res = runner.invoke(app, ["optimize"], env=WIDE)
    assert res.exit_code == 0 and "surface WOB (kN)" in res.output and "(t)" not in res.output, res.output


def test_lab_drill_off_in_field_units(tmp_path):
    si = json.loads(runner.invoke(app, ["lab", "drill-off", "--out", str(tmp_path), "--json"]).stdout)
    text = field("lab", "drill-off", "--out", str(tmp_path))
    assert "Maurer threshold W0 (lbf)" in text and "[N]" not in text, text
    assert f"{si['maurer']['threshold_wob_n'] / (KLBF / 1000):.6g}" in text
    assert "Maurer K (1/ft)" in text and f"{si['maurer']['k_per_m'] * FOOT:.6g}" in text


def _es_log(path):
    """400 rows at 0.1 m of a vertical well (TVD = MD): WOB 80-160 kN, torque, 120 rpm, ROP, 8.5-in bit."""
    import numpy as np

    head = ("~VERSION INFORMATION\n VERS. 2.0 :\n WRAP. NO :\n~WELL INFORMATION\n STRT.M 1000.0 :\n STOP.M 1039.9 :\n"
            " STEP.M 0.1 :\n NULL. -999.25 :\n WELL. SYNTH-ES : WELL\n~CURVE INFORMATION\n DEPT.M :\n WOB.KN :\n"
            " TORQUE.KN.M :\n RPM.RPM :\n ROP.M/HR :\n BS.MM :\n TVD.M :\n~ASCII\n")
    w = 80 + 80 * np.random.default_rng(1).random(400)
    rows = [f"{1000 + 0.1 * i:.1f} {x:.2f} {2 + 0.08 * x:.3f} 120 {5 + 0.25 * (x - 60):.2f} 215.9 {1000 + 0.1 * i:.1f}"
            for i, x in enumerate(w)]
    path.write_text(head + "\n".join(rows) + "\n")
    return path


def test_estimate_in_field_units(tmp_path):
    log = _es_log(tmp_path / "es.las")
    res = runner.invoke(app, ["--units", "field", "estimate", str(log), "--out", str(tmp_path / "f"), "--n-boot", "50"],
                        env=WIDE)
    assert res.exit_code == 0, res.output
    report = json.loads((tmp_path / "f" / "estimate.json").read_text())     # the file stays SI
    first = report["windows"][0]
    assert "E0 (psi)" in res.output and "depth (ft)" in res.output and "(MPa" not in res.output, res.output
    assert f"{first['top_m'] / FOOT:.0f}-{first['base_m'] / FOOT:.0f}" in res.output
    assert f"{first['e0_pa'] / 6894.757293168:.1f}" in res.output


def _small_plan(tmp_path):
    import copy

    import yaml

    from drilltwin.cli.common import DEFAULT_SCENARIO

    data = copy.deepcopy(yaml.safe_load((DEFAULT_SCENARIO.parent / "plan_thesis.yaml").read_text()))
    data |= {"name": "small", "section": {"top": "1500 m", "base": "1530 m", "hole_size": "8.5 in"},
             "prognosis": {"layers": [{"name": "soft", "top": "1500 m", "base": "1530 m", "epsilon": "130 MPa",
                                       "sigma": "130 MPa", "ucs": "40 MPa"}]},
             "bits": data["bits"][:1], "strings": data["strings"][:1],
             "simulation": {"time_step": "5 ms", "duration": "10 s", "settle": "4 s", "perturbation": 0.05}}
    (tmp_path / "plan.yaml").write_text(yaml.safe_dump(data))
    return tmp_path / "plan.yaml"


def test_plan_in_field_units_with_its_road_map(tmp_path):
    plan = _small_plan(tmp_path)
    res = runner.invoke(app, ["--units", "field", "plan", str(plan), "--workers", "1", "--out", str(tmp_path / "r"),
                              "--json"])
    assert res.exit_code == 0, res.output
    shown = json.loads(res.stdout)
    layer = json.loads((tmp_path / "r" / "plan.json").read_text())["plans"][0]["candidates"][0]["layers"][0]
    assert shown["plans"][0]["candidates"][0]["layers"][0]["wob_klbf"] == pytest.approx(layer["wob_n"] / KLBF)
    assert (tmp_path / "r" / "road_map.png").stat().st_size > 0
    text = field("plan", str(plan), "--workers", "1", "--out", str(tmp_path / "r"))
    assert "cost/ft" in text and "cost/m" not in text, text


def test_train_rows_in_field_units():
    from drilltwin.cli import common
    from drilltwin.cli.train import _rows

    score = {"driven_by": {"policy": "nmpc"}, "ended": "at depth",
             "metrics": {"time_to_depth_min": 10.0, "projected_time_to_depth_min": None, "drilled_m": FOOT * 100,
                         "mean_rop_m_h": FOOT * 60, "mean_mse_mpa": 1.0, "mean_epsilon_mpa": None,
                         "dysfunction_s": 1.0, "dysfunction_percent": 2.0, "envelope_refusals": 0, "kick": None},
             "score": {"parts": {"depth": 1.0}, "weights": {"depth": 1.0}, "total": 90.0}}
    common.Units.system = "field"
    try:
        text = rendered(table("t", _rows(score)))
    finally:
        common.Units.system = "si"
    assert "drilled (ft)" in text and "mean ROP (ft/h)" in text and "mean MSE (psi)" in text, text
    assert "(m)" not in text and "MPa" not in text
    assert "│ 100 " in text and "│ 60 " in text and f"│ {1e6 / 6894.757293168:.6g} " in text


def test_replay_table_and_json_in_field_units(tmp_path):
    head = ("~VERSION INFORMATION\n VERS. 2.0 :\n WRAP. NO :\n~WELL INFORMATION\n STRT.M 1000.0 :\n STOP.M 1001.9 :\n"
            " STEP.M 0.1 :\n NULL. -999.25 :\n WELL. SYNTH-1 : WELL\n~CURVE INFORMATION\n DEPT.M :\n WOB.KN :\n"
            " TORQUE.KN.M :\n RPM.RPM :\n ROP.M/HR :\n BS.MM :\n~ASCII\n")
    las = tmp_path / "s.las"
    las.write_text(head + "\n".join(f"{1000 + 0.1 * i:.1f} {100 + i} 10 120 {20 + i} 215.9" for i in range(20)) + "\n")
    res = runner.invoke(app, ["--units", "field", "replay", str(las), "--out", str(tmp_path / "a"), "--json"])
    assert res.exit_code == 0, res.output
    d = json.loads(res.stdout.splitlines()[-1])
    si = runner.invoke(app, ["replay", str(las), "--out", str(tmp_path / "s"), "--json"])
    si = json.loads(si.stdout.splitlines()[-1])
    assert d["summary"]["mean_rop_ft_h"] == pytest.approx(si["summary"]["mean_rop_m_s"] * 3600 / FOOT, rel=1e-9)
    assert "mean_rop_m_s" not in d["summary"] and si["summary"]["mean_rop_m_s"] > 0
    assert d["depth_range_ft"] == pytest.approx([1000 / FOOT, 1001.9 / FOOT])
    text = field("replay", str(las), "--out", str(tmp_path / "b"))
    assert "mean ROP (ft/h)" in text and "depth interval (ft)" in text and f"{1000 / FOOT:.6g}" in text, text
    assert "metres drilled" not in text and "drilled (ft)" in text


def test_demo_summary_table_in_field_units(tmp_path):
    """The demo, 4 s of wall time in a subprocess (bounded): its summary table in field units."""
    import os
    import subprocess
    import sys

    cmd = [sys.executable, "-c", "from drilltwin.cli import app; app()", "--units", "field", "demo", "--duration", "4",
           "--policy", "static", "--speedup", "30", "--port", "0", "--out", str(tmp_path)]
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=120, env=os.environ | WIDE)
    assert run.returncode == 0, run.stderr
    assert "plant: hole drilled (ft)" in run.stdout and "plant: mean ROP (ft/h)" in run.stdout, run.stdout
    assert " klbf, " in run.stdout and " kN" not in run.stdout and "(m)" not in run.stdout


def test_lab_hil_model_outputs_name_their_units():
    text = field("lab", "hil", "--duration", "0.2")
    assert "model_bit_position (ft)" in text and "model_bit_speed (rpm)" in text, text


def test_csv_columns_convert_celsius_with_its_offset():
    import numpy as np

    from drilltwin.cli import common

    common.Units.system = "field"
    try:
        shown = common.csv_columns({"mud_out_degc": np.array([0.0, 100.0]), "wob_n": np.array([KLBF])})
    finally:
        common.Units.system = "si"
    np.testing.assert_allclose(shown["mud_out_degf"], [32.0, 212.0])
    np.testing.assert_allclose(shown["wob_klbf"], [1.0])


def test_calibrate_in_field_units(tmp_path):
    from pathlib import Path

    well = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "volve-usrop" / "USROP_A_1_N-S_F-7d.csv"
    if not well.is_file():
        pytest.skip(f"Volve USROP data not found at {well}")
    args = ["calibrate", str(well), "--protocol", "continuous", "--model", "mean", "--folds", "1", "--out", str(tmp_path)]
    si = runner.invoke(app, [*args, "--json"])
    mae = json.loads(si.stdout[si.stdout.index("{"):])["splits"][0]["models"]["mean"]["mae_m_h"]
    shown = field(*args, "--json")
    assert json.loads(shown[shown.index("{"):])["splits"][0]["models"]["mean"]["mae_ft_h"] == pytest.approx(mae / FOOT)
    text = field(*args)
    assert "ROP MAE in ft/h" in text and f"{mae / FOOT:.2f}" in text, text
