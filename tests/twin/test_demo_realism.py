"""The demo well drills like the Volve well it was derived from (issue 12, "A believable
demo"): `drilltwin demo` as `make demo` runs it (virtual rig, OPC UA 10-Hz samples and WITS0,
twin, NMPC auto-driller over OPC UA, 3× real time) runs for 40 wall seconds (120 s of rig time)
on examples/demo_well.yaml, and the ROP, WOB,
rotary speed, surface torque and MSE the twin stored are compared with the rotary-drilling
rows of the 8.5-in section of 15/9-F-9 A in the USROP dataset (Diameter mm 215.9; WOB, RPM,
ROP > 0; rows that repeat the row before in every column but the depths dropped as forward-
filled copies). Acceptance (issue 12): each median within ±30 % of the well's, and the 5-95 %
ranges overlap. The Volve side is read here with pandas and its MSE computed with Teale's
formula (Teale 1965, SI: W/A + Ω·T/(A·ROP)), independently of the code under test."""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from drilltwin.io.store import open_store
from drilltwin.live import NMPC_SPEEDUP

DATA = Path(__file__).resolve().parents[2] / ".." / "shared" / "data" / "volve-usrop" / "USROP_A_0_N-NA_F-9_Ad.csv"
CLI = ("from drilltwin.cli.common import cli; import drilltwin.cli.twin; cli()",)
DURATION_S, TIMEOUT_S = 40, 240
SPEEDUP = NMPC_SPEEDUP   # the speedup `make demo` runs at (the NMPC default)
KGF = 9.80665          # N per kgf (exact)
CHANNELS = ("rop", "wob", "rotary_speed", "surface_torque", "mse")


@pytest.fixture(scope="module")
def volve():
    """The well's rotary-drilling rows of the 8.5-in section, SI, one array per channel."""
    if not DATA.is_file():
        pytest.skip(f"Volve USROP data not found at {DATA} (the shared data folder beside the project)")
    d = pd.read_csv(DATA).drop(columns="Unnamed: 0")
    d = d[d["Diameter mm"] == 215.9]
    repeats = d.drop(columns=["Measured Depth m", "Hole Depth (TVD) m"]).diff().abs().sum(axis=1) == 0
    d = d[~repeats]
    d = d[(d["Weight on Bit kkgf"] > 0) & (d["Average Rotary Speed rpm"] > 0) & (d["Rate of Penetration m/h"] > 0)]
    wob, torque = d["Weight on Bit kkgf"].to_numpy() * 1e3 * KGF, d["Average Surface Torque kN.m"].to_numpy() * 1e3
    rop, omega = d["Rate of Penetration m/h"].to_numpy() / 3600, d["Average Rotary Speed rpm"].to_numpy() * math.pi / 30
    area = math.pi / 4 * (d["Diameter mm"].to_numpy() / 1e3) ** 2
    return {"rop": rop, "wob": wob, "rotary_speed": omega, "surface_torque": torque,
            "mse": wob / area + omega * torque / (area * rop)}


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    """What the twin stored during the demo, on-bottom samples (ROP > 0), per channel."""
    out = tmp_path_factory.mktemp("demo-realism")
    cmd = [sys.executable, "-c", *CLI, "demo", "--duration", str(DURATION_S),
           "--port", "0", "--out", str(out), "--json"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=TIMEOUT_S)
    assert proc.returncode == 0, proc.stderr[-3000:]
    summary = json.loads(proc.stdout.strip().splitlines()[-1])
    with open_store(f"sqlite:///{out / 'twin.db'}") as store:
        tracks = store.samples(summary["well"], CHANNELS)
    return summary, {name: tracks[name].values for name in CHANNELS}


@pytest.mark.parametrize("name", CHANNELS)
def test_median_within_30_percent_and_ranges_overlap(volve, demo, name):
    _, rig = demo
    ours, theirs = rig[name], volve[name]
    assert ours.size > 0.5 * DURATION_S * SPEEDUP, f"{name}: {ours.size} samples"
    ratio = np.median(ours) / np.median(theirs)
    assert 0.7 <= ratio <= 1.3, f"{name}: demo median {np.median(ours):.4g}, Volve {np.median(theirs):.4g} (SI)"
    lo, hi = np.quantile(ours, [0.05, 0.95])
    vlo, vhi = np.quantile(theirs, [0.05, 0.95])
    assert lo <= vhi and vlo <= hi, f"{name}: demo 5-95 % [{lo:.4g}, {hi:.4g}], Volve [{vlo:.4g}, {vhi:.4g}]"


def test_the_auto_driller_drove_the_rig(demo):
    """The ranges above are the auto-driller's, not the start set point's: it wrote set points
    and the rig's active set point moved."""
    summary, _ = demo
    rig = summary["rig"]
    assert summary["ended"] == "duration reached" and summary["accepted"] >= 3
    assert (rig["final_active_wob_n"], rig["final_active_rotary_speed_rad_s"]) != \
        (rig["initial_active_wob_n"], rig["initial_active_rotary_speed_rad_s"])


def test_the_committed_demo_well_is_what_the_script_derives_from_the_data(volve):
    """examples/demo_well.yaml, numbers and comments, is scripts/derive_demo_well.py's output on
    the shared data: no number in it was tuned by hand."""
    import importlib.util

    root = Path(__file__).resolve().parents[2]
    spec = importlib.util.spec_from_file_location("derive_demo_well", root / "scripts" / "derive_demo_well.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    assert script.render(DATA.parents[1]) == (root / "examples" / "demo_well.yaml").read_text()


def test_layers_split_where_the_gamma_ray_steps_and_nowhere_else():
    """A gamma-ray step from 60 to 20 gAPI at 60 m over a flat drilling strength, both with
    seeded noise of 2 % of the step: one split, at the step (within a 0.5-m sample)."""
    from drilltwin.plan.well_from_log import split_layers

    rng = np.random.default_rng(1)
    depth = np.arange(0.0, 120.0, 0.5)
    gamma = np.where(depth < 60.0, 60.0, 20.0) + rng.normal(0.0, 0.8, depth.size)
    log_s = np.log(250e6) + rng.normal(0.0, 0.02, depth.size)
    layers = split_layers(depth, np.column_stack([gamma, log_s]), min_thickness_m=20.0)
    assert len(layers) == 2
    assert layers[0][1] == pytest.approx(60.0, abs=0.5) and layers[1][0] == layers[0][1]
    assert (layers[0][0], layers[1][1]) == (0.0, depth[-1])


def test_survey_drops_a_stale_tvd_and_runs_on_along_the_last_tangent():
    """A straight hole at 30° from surface, logged every metre from 100 m, with the TVD frozen
    (forward-filled) over 300-340 m: the stations kept lie on the 30° line, and the survey runs
    on at 30° to the total depth asked for."""
    from drilltwin.plan.well_from_log import survey_from_log

    md = np.arange(100.0, 500.0, 1.0)
    tvd = md * math.cos(math.radians(30.0))
    stale = (md >= 300.0) & (md < 340.0)
    tvd[stale] = tvd[np.argmax(stale) - 1]
    s_md, s_tvd = survey_from_log(md, tvd, 600.0)
    assert s_md[0] == 0.0 and s_tvd[0] == 0.0 and s_md[-1] == 600.0
    np.testing.assert_allclose(s_tvd, s_md * math.cos(math.radians(30.0)), atol=0.005)   # rounded to cm
