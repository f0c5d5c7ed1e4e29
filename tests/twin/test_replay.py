"""Replay of recorded wells through the twin's pipeline: a synthetic LAS file (always), the
Volve USROP depth file of well 15/9-F-7 and the ZZ-A2 WITS0 capture (../shared/data; skipped
with the reason when absent). Expected values are computed here from the raw file cells with
exact unit definitions, not by the code under test."""

import csv
import itertools
import math
import time
from pathlib import Path

import numpy as np
import pytest

from las_text import las_text

from drilltwin.io.store import open_store
from drilltwin.io.wits0 import parse_lines, read_capture_lines
from drilltwin.twin.replay import read_recording, run_replay

DATA = Path(__file__).resolve().parents[2] / ".." / "shared" / "data"
USROP_F7 = DATA / "volve-usrop" / "USROP_A_1_N-S_F-7d.csv"
CAPTURE = DATA / "wits0" / "capture_ZZ-A2.wits"
KGF = 9.80665                  # N per kgf (exact); the USROP WOB is in kkgf = tonne-force


def teale(wob_n, torque_nm, omega_rad_s, rop_m_s, diameter_m):
    """Teale's MSE W/A + ΩT/(A·ROP) [Pa] (thesis Eq. 1 in SI), written out here."""
    area = math.pi * diameter_m ** 2 / 4
    return wob_n / area + omega_rad_s * torque_nm / (area * rop_m_s)


def write_las(path, row5_rop):
    """20 rows at 0.1 m: WOB 100-119 kN, torque 10 kN·m, 120 rpm, ROP 20-39 m/h except row 5
    (row5_rop, a text cell), bit 215.9 mm."""
    rows = [f"{1000 + 0.1 * i:.1f} {100 + i} 10 120 {row5_rop if i == 5 else 20 + i} 215.9" for i in range(20)]
    path.write_text(las_text("SYNTH-1", rows))
    return path


def test_las_replay_stores_mse_and_rop_for_every_drilling_row(tmp_path):
    """A depth log replayed in drilling time (each 0.1 m at its ROP, the first row at 0 s) at
    200 × real time: the MSE track has one value per row, equal to Teale's MSE from the cells
    (1e-12). A log with a row without ROP cannot be given a drilling time: it is refused with
    the reason."""
    with pytest.raises(ValueError, match="rop is absent"):
        run_replay(write_las(tmp_path / "null.las", "-999.25"), tmp_path / "bad")
    las = write_las(tmp_path / "synth.las", "25")
    t0 = time.perf_counter()
    result = run_replay(las, tmp_path / "out", pace=200.0, plot=False)
    wall = time.perf_counter() - t0
    rops = [25 if i == 5 else 20 + i for i in range(20)]
    drill_time = sum(0.1 / (rops[i] / 3600) for i in range(1, 20))
    assert wall >= drill_time / 200          # paced: not faster than 200 × the logged drilling time
    assert result.summary.frames == 20 and result.depth_range_m == (1000.0, 1001.9)
    assert result.summary.well == "SYNTH-1"                     # the LAS ~Well WELL, not the file name
    with open_store(f"sqlite:///{tmp_path / 'out' / 'twin.db'}") as store:
        mse = store.samples(result.summary.well, "mse")["mse"]
        depth = store.samples(result.summary.well, "hole_depth")["hole_depth"]
    assert mse.index.size == 20
    expected = [teale((100 + i) * 1e3, 10e3, 120 * 2 * math.pi / 60, rops[i] / 3600, 0.2159) for i in range(20)]
    np.testing.assert_allclose(mse.values, expected, rtol=1e-12)
    np.testing.assert_allclose(depth.values, [1000 + 0.1 * i for i in range(20)], rtol=0, atol=1e-9)


@pytest.fixture(scope="module")
def usrop_replay(tmp_path_factory):
    if not USROP_F7.is_file():
        pytest.skip(f"Volve USROP data not found at {USROP_F7} (../shared/data beside the repository)")
    out = tmp_path_factory.mktemp("usrop")
    return run_replay(USROP_F7, out), out


DEPTHS = ("Measured Depth m", "Hole Depth (TVD) m")


def _usrop_rows():
    """The F-7 rows that are not forward-filled: a row whose every cell but the row number and
    the two depths repeats the last row kept is a filled-in copy (the reader collapses those)."""
    with USROP_F7.open(newline="") as f:
        reader = csv.DictReader(f)
        rows = list(reader)
    kept, last = [], None
    for r in rows:
        key = tuple(v for k, v in r.items() if k and k not in DEPTHS)
        if key != last:
            kept.append(r)
            last = key
    return rows, kept


def test_usrop_replay_gives_mse_and_rop_tracks_over_the_whole_interval(usrop_replay):
    """Well 15/9-F-7, 301-634 m MD, 6,389 rows (USROP revision A), 1,220 once the forward-filled
    copies are collapsed. MSE from the raw cells: WOB kkgf × 9806.65 N, torque kN·m × 1000,
    rpm × 2π/60, ROP m/h / 3600, bit mm / 1000."""
    result, out = usrop_replay
    every, rows = _usrop_rows()
    md = [float(r["Measured Depth m"]) for r in rows]
    assert len(every) == 6389 and result.summary.frames == len(rows) == 1220
    assert result.depth_range_m == (min(md), max(md))
    drilling = [r for r in rows if all(float(r[k]) > 0 for k in (
        "Weight on Bit kkgf", "Average Surface Torque kN.m", "Average Rotary Speed rpm", "Rate of Penetration m/h"))]
    with open_store(f"sqlite:///{out / 'twin.db'}") as store:
        well = result.summary.well
        tracks = store.samples(well, ["mse", "rop", "hole_depth"])
    assert tracks["rop"].index.size == len(rows)
    assert tracks["mse"].index.size == len(drilling) > 0.9 * len(rows)
    r = drilling[len(drilling) // 2]
    expected = teale(float(r["Weight on Bit kkgf"]) * 1e3 * KGF, float(r["Average Surface Torque kN.m"]) * 1e3,
                     float(r["Average Rotary Speed rpm"]) * 2 * math.pi / 60, float(r["Rate of Penetration m/h"]) / 3600,
                     float(r["Diameter mm"]) / 1e3)
    at = np.flatnonzero(np.isclose(tracks["hole_depth"].values, float(r["Measured Depth m"]), rtol=0, atol=1e-9))
    t = tracks["hole_depth"].index[at[0]]
    assert tracks["mse"].values[np.searchsorted(tracks["mse"].index, t)] == pytest.approx(expected, rel=1e-12)


def test_usrop_replay_estimates_rock_strength_for_the_whole_interval_and_plots_it(usrop_replay):
    """E–S friction lines per 25-m window from the top of the log to its bottom; windows follow
    each other, each has at least 30 points; in a window that fits Detournay's line, the
    bounds E0 < ε <= E_low hold ordered. The figure is a PNG; tracks.csv has every row."""
    result, _ = usrop_replay
    rock = result.rock
    top, bottom = result.depth_range_m
    assert rock and rock[0].top_m == pytest.approx(top) and rock[-1].base_m >= bottom
    assert all(b.top_m == pytest.approx(a.base_m) for a, b in itertools.pairwise(rock))
    assert all(w.n_points >= 30 and math.isfinite(w.e0_pa) and math.isfinite(w.mu_gamma) for w in rock)
    consistent = [w for w in rock if w.consistent]
    assert consistent and all(w.epsilon_low_bound_pa < w.epsilon_high_bound_pa for w in consistent)
    assert sum(w.n_points for w in rock) <= result.es_points
    png = result.plot_png.read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 20_000
    with result.tracks_csv.open() as f:
        header, *lines = list(csv.reader(f))
    assert "mse [Pa]" in header and "rop [m/s]" in header and len(lines) == result.summary.frames


def test_wits0_capture_frames_of_one_second_are_merged(tmp_path):
    """The ZZ-A2 capture sends records 01, 11 and 12 each second; the decoded frames of one time
    stamp become one frame with all their channels, and every one is ingested."""
    if not CAPTURE.is_file():
        pytest.skip(f"WITS0 capture not found at {CAPTURE} (../shared/data beside the repository)")
    decoded = list(parse_lines(read_capture_lines(CAPTURE)))
    by_time = {}
    for f in decoded:
        by_time.setdefault(f.time_s, set()).update(f.values)
    recording = read_recording(CAPTURE)
    assert len(decoded) > len(by_time) > 1
    assert [f.time_s for f in recording.frames] == sorted(by_time)
    assert all(set(f.values) == by_time[f.time_s] for f in recording.frames)
    result = run_replay(CAPTURE, tmp_path, plot=False)
    assert result.summary.frames == len(by_time) and result.summary.skipped.get("not after the previous frame") is None


def test_cli_replay_takes_a_bit_size_and_reports_the_rig_states_in_json(tmp_path):
    """`drilltwin replay capture --bit-size "8.5 in" --json`: the bit size reaches the frames
    (215.9 mm), the JSON carries the rig-state breakdown and one state per frame; a bit size
    that is not a length is refused in one line naming the option."""
    import json

    from typer.testing import CliRunner

    from drilltwin.cli import app

    if not CAPTURE.is_file():
        pytest.skip(f"WITS0 capture not found at {CAPTURE} (../shared/data beside the repository)")
    runner = CliRunner()
    res = runner.invoke(app, ["replay", str(CAPTURE), "--out", str(tmp_path / "a"), "--bit-size", "8.5 in", "--json"])
    assert res.exit_code == 0, res.output
    d = json.loads(res.stdout.splitlines()[-1])
    assert "bit size 215.9 mm as given (the file logs none)" in d["notes"]
    assert d["rig_states"]["basis"] == "time" and d["rig_states"]["per_state"]
    assert len(d["rig_state_per_frame"]) == d["summary"]["frames"]
    bad = runner.invoke(app, ["replay", str(CAPTURE), "--out", str(tmp_path / "b"), "--bit-size", "8.5 kg"])
    assert bad.exit_code == 2 and "--bit-size" in bad.output


def test_a_csv_with_unknown_column_names_replays_through_a_channels_file(tmp_path):
    """A depth-log CSV whose columns nobody recognises replays once a mapping YAML names them
    (drilltwin.io.read.read_log's `channels`); the ROP and WOB arrive in SI from the units given."""
    log = tmp_path / "odd.csv"
    log.write_text("Tiefe,Vortrieb,Last\n" + "".join(f"{1000 + 0.5 * i},{20 + i},{10 + i}\n" for i in range(10)))
    mapping = tmp_path / "map.yaml"
    mapping.write_text('"Tiefe": {channel: hole_depth, unit: m}\n"Vortrieb": {channel: rop, unit: m/h}\n'
                       '"Last": {channel: wob, unit: kN}\n')
    result = run_replay(log, tmp_path / "out", channels=mapping, plot=False)
    assert result.summary.frames == 10 and result.depth_range_m == (1000.0, 1004.5)
    with open_store(f"sqlite:///{tmp_path / 'out' / 'twin.db'}") as store:
        tracks = store.samples(result.summary.well, ["rop", "wob"])
    np.testing.assert_allclose(tracks["rop"].values, [(20 + i) / 3600 for i in range(10)], rtol=1e-12)
    np.testing.assert_allclose(tracks["wob"].values, [(10 + i) * 1e3 for i in range(10)], rtol=1e-12)
    assert result.rig_states["per_state"] == {"drilling": {"rows": 10, "percent_rows": 100.0,
                                                           "metres": pytest.approx(4.5)}}
