"""The command line: figures as JSON, plots written, bad input refused with the field named."""

import json

from typer.testing import CliRunner

from drilltwin.cli import app

runner = CliRunner()


def test_simulate_json_and_files(tmp_path):
    res = runner.invoke(app, ["simulate", "examples/thesis_8.5in.yaml", "--duration", "3 s", "--step", "5 ms",
                              "--out", str(tmp_path), "--json"])
    assert res.exit_code == 0, res.output
    report = json.loads(res.stdout)
    # unperturbed at the scenario's stable set point the simulated ROP is the closed form's
    assert abs(report["simulated"]["mean_rop_m_h"] / report["steady_state"]["rop_m_h"] - 1) < 1e-3
    assert (tmp_path / "time_series.png").stat().st_size > 10_000
    assert json.loads((tmp_path / "summary.json").read_text())["wob_n"] == 150e3


def test_bad_quantity_names_the_option(tmp_path):
    res = runner.invoke(app, ["simulate", "--wob", "150 m", "--out", str(tmp_path)])
    assert res.exit_code == 2
    assert "--wob" in res.output


def test_bad_scenario_file_names_the_field(tmp_path):
    bad = tmp_path / "bad.yaml"
    text = open("examples/thesis_8.5in.yaml").read().replace("blades: 6", "blades: 0")
    bad.write_text(text)
    res = runner.invoke(app, ["simulate", str(bad), "--out", str(tmp_path)])
    assert res.exit_code == 2
    assert "blades" in res.output


def test_stability_map_json(tmp_path):
    res = runner.invoke(app, ["stability-map", "--n-wob", "2", "--n-speed", "2", "--duration", "5 s",
                              "--workers", "1", "--out", str(tmp_path), "--json"])
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    assert len(data["regime"]) == 2 and (tmp_path / "stability_map.html").exists()


def test_bare_number_on_the_command_line_is_refused(tmp_path):
    """A bare number's unit would be a guess (issue 14: 120 taken as rad/s is 1146 rpm)."""
    res = runner.invoke(app, ["simulate", "--wob", "150000", "--duration", "1 s", "--out", str(tmp_path), "--json"])
    assert res.exit_code == 2 and "--wob = '150000': a bare number" in res.output, res.output


def test_heave_reports_efficiencies_in_the_thesis_ranges(tmp_path):
    """Active compensation within the thesis's 90-95 %; passive well below active (thesis ch. 2.2)."""
    res = runner.invoke(app, ["heave", "--hs", "3 m", "--tp", "10 s", "--plot", str(tmp_path / "h.png"), "--json"])
    assert res.exit_code == 0, res.output
    comp = json.loads(res.stdout)["compensators"]
    assert 0.90 <= comp["active"]["efficiency_wob"] <= 0.95
    assert comp["passive"]["efficiency_wob"] < comp["active"]["efficiency_wob"]
    assert comp["none"]["wob_std_kn"] > comp["passive"]["wob_std_kn"] > comp["active"]["wob_std_kn"]
    assert (tmp_path / "h.png").stat().st_size > 0


def test_advise_evaluate_scores_every_advisory_type():
    res = runner.invoke(app, ["advise", "evaluate", "--json"])
    assert res.exit_code == 0, res.output
    types = json.loads(res.stdout)["types"]
    assert len(types) >= 14
    assert all(0.0 <= t["precision"] <= 1.0 and 0.0 <= t["recall"] <= 1.0 for t in types.values())
    assert types["stick_slip"]["recall"] == 1.0  # simulated stick-slip is always recognised
