"""Every figure of the package, read as a drilling engineer reads it: plain tick labels (no
offset, no ×10ⁿ), a flat signal not blown up by its round-off, WOB in kN, every legend entry
drawn inside its axes, the drill-off fit that fits better drawn, and MSE in plausible MPa.

The figures are taken as the package saves them: matplotlib's own `figure.hooks` hands every
figure pyplot creates during a test to `keep` (no patching); each case drives a public plot
function or a CLI command on real inputs and leaves its figures, drawn and saved, in the list."""

import json
import math
import re
from pathlib import Path

import matplotlib
import numpy as np
import pytest
import yaml
from matplotlib.collections import Collection, PathCollection, QuadMesh
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from typer.testing import CliRunner

from las_text import las_text

from drilltwin.app import build_case, simulate
from drilltwin.cli import app
from drilltwin.config import load_scenario

ROOT = Path(__file__).resolve().parents[1]
THESIS = ROOT / "examples" / "thesis_8.5in.yaml"
PLAN = ROOT / "examples" / "plan_thesis.yaml"
RPM = 60 / (2 * math.pi)
KEPT: list = []


def keep(fig):
    """figure.hooks entry: every figure pyplot makes while `drawn` makes the cases."""
    KEPT.append(fig)


_RUNS: dict = {}


def thesis_run(wob_n, omega_rad_s, duration_s, perturbation):
    """An RGD run of the thesis case (cached per module)."""
    key = (wob_n, omega_rad_s, duration_s, perturbation)
    if key not in _RUNS:
        sc = load_scenario(THESIS)
        _RUNS[key] = simulate(sc, build_case(sc), wob_n, omega_rad_s, duration_s, 5e-3, perturbation)
    return _RUNS[key]


# ---------------------------------------------------------------- the figures, one case each

def _time_series_stable(tmp):
    from drilltwin.plots import plot_time_series
    plot_time_series(thesis_run(150e3, 15.0, 3.0, 0.0), tmp / "stable.png", "stable, from steady drilling")


def _time_series_stick_slip(tmp):
    from drilltwin.plots import plot_time_series
    plot_time_series(thesis_run(150e3, 10.0, 12.0, 0.05), tmp / "stick_slip.png", "stick-slip")


def _stability_map(tmp):
    from drilltwin.plots import plot_stability_map
    from drilltwin.sim.stability_map import StabilityMap
    wob = np.linspace(50e3, 300e3, 4)
    omega = np.linspace(4.0, 20.0, 5)
    regime = np.array([[3, 3, 1, 0, 0], [3, 3, 1, 0, 0], [3, 1, 1, 0, 0], [3, 3, 0, 0, 0]])  # no bit bounce (2)
    zeros = np.zeros(regime.shape)
    smap = StabilityMap(wob, omega, regime, zeros, zeros, zeros, zeros + 0.01)
    plot_stability_map(smap, tmp / "map.png", tmp / "map.html", "map", [(50e3, 12.0), (300e3, 11.0), (200e3, np.nan)])


def _closed_loop(tmp):
    from drilltwin.control.envelope import Command
    from drilltwin.control.policies import Setup, drill, make_policy
    from drilltwin.plots_closed_loop import plot_depth, plot_stability_path, plot_time
    sc = load_scenario(THESIS)
    setup = Setup.create(sc, build_case(sc), stand_m=1.0, start_depth_m=1970.0, start=Command(150e3, 15.0),
                         perturbation=0.0)
    run = drill(setup, make_policy("fixed", setup))
    plot_time([run], tmp / "time.png", "closed loop")
    plot_depth([run], tmp / "depth.png", "closed loop", [1970.5])
    plot_stability_path([run], setup.stability_bands(), tmp / "path.png", "closed loop")


def _road_map(tmp):
    from drilltwin.plan import load_plan, plan_section
    from drilltwin.plan.report import report_data
    from drilltwin.plots import plot_road_map
    example = yaml.safe_load(PLAN.read_text())
    small = tmp / "plan.yaml"
    small.write_text(yaml.safe_dump({"extends": str(PLAN), "bits": example["bits"][:1],
                                     "strings": example["strings"][:1],
                                     "simulation": {"time_step": "5 ms", "duration": "20 s", "settle": "8 s",
                                                    "perturbation": 0.05}}))
    data = json.loads(json.dumps(report_data([plan_section(load_plan(small), workers=1)], {})))  # as plan.json
    plot_road_map(data["plans"][0], tmp / "road_map.png")


def _cli(*args):
    result = CliRunner().invoke(app, [*args, "--json"])
    assert result.exit_code == 0, result.output
    return json.loads(result.stdout)


def _well_ops(tmp):
    _cli("pore-pressure", "--synthetic", "--plot", str(tmp / "pp.png"))
    _cli("trip-envelope", "--plot", str(tmp / "trip.png"))
    _cli("mpd-demo", "--plot", str(tmp / "mpd.png"))


def _heave_and_signal(tmp):
    _cli("heave", "--hs", "3 m", "--tp", "10 s", "--plot", str(tmp / "heave.png"))
    _cli("lab", "signal", "--kind", "sine", "--amplitude", "1000", "--frequency", "2", "--plot", str(tmp / "s.png"))


def _lab_experiments(tmp):
    from drilltwin.lab import experiments
    from drilltwin.lab._experiment_plots import plot
    for name in ("drill_off_test", "bit_bounce", "heave_superposition", "kick_experiment", "hil_string_drive"):
        plot(getattr(experiments, name)(), tmp / f"{name}.png")


def _replay(tmp):
    from drilltwin.twin.replay import run_replay
    rows = [f"{1000 + 0.1 * i:.1f} {100 + (i % 7)} {10 + 0.1 * (i % 5)} 120 {20 + (i % 11)} 215.9" for i in range(120)]
    las = tmp / "plot.las"
    las.write_text(las_text("PLOT-1", rows))
    run_replay(las, tmp / "replay")


def _training_score(tmp):
    from drilltwin.twin.training import plot_score
    t = np.arange(0.0, 600.0, 1.0)
    timeline = {"t_s": t, "hole_depth_m": 1000 + t / 60, "wob_n": np.full(t.size, 120e3), "wob_setpoint_n":
                np.full(t.size, 120e3), "rotary_speed_rad_s": np.full(t.size, 15.0),
                "standpipe_pressure_pa": np.full(t.size, 200e5), "pit_gain_m3": np.where(t > 300, (t - 300) / 600, 0)}
    plot_score({"timeline": timeline, "events": [{"t_s": 300.0, "kind": "kick"}],
                "alarms": [{"t_s": 400.0, "kind": "pit gain"}], "driven_by": {"policy": "static"},
                "scenario": "plot test", "score": {"total": 80.0}, "ended": "time limit"}, tmp / "score.png")


def _es_diagram(tmp):
    """The E–S figures of `drilltwin estimate` on points along a friction line E = 20 MPa + 0.8·S."""
    from drilltwin.cli.estimate import _plot
    from drilltwin.estimate.es_diagram import fit_by_depth
    rng = np.random.default_rng(0)
    depth = np.linspace(1000.0, 1100.0, 3000)
    s = rng.uniform(50e6, 300e6, depth.size)
    e = 20e6 + 0.8 * s + rng.normal(0.0, 5e6, depth.size)
    _plot(fit_by_depth(depth, e, s, 20.0, None, block=5, n_boot=50), depth, e, s, tmp, "E-S", None)


CASES = {"time series, stable": _time_series_stable, "time series, stick-slip": _time_series_stick_slip,
         "stability map": _stability_map, "closed loop": _closed_loop, "road map": _road_map,
         "well operations": _well_ops, "heave and signal": _heave_and_signal, "lab experiments": _lab_experiments,
         "replay": _replay, "training score": _training_score, "E-S diagram": _es_diagram}


# ---------------------------------------------------------------- what is checked in each figure

def _display_points(artist) -> np.ndarray:
    """An artist's data as display coordinates (N × 2)."""
    if isinstance(artist, Line2D):
        return artist.get_transform().transform(np.asarray(artist.get_xydata(), float))
    if isinstance(artist, PathCollection):
        offsets = np.asarray(artist.get_offsets(), float).reshape(-1, 2)
        return artist.get_offset_transform().transform(offsets)
    if isinstance(artist, Collection):
        paths = [p.vertices for p in artist.get_paths()]
        return artist.get_transform().transform(np.concatenate(paths)) if paths else np.zeros((0, 2))
    if isinstance(artist, Patch):                      # (get_verts misplaces a span over a log axis)
        return artist.get_transform().transform(artist.get_path().vertices)
    children = [c for c in getattr(artist, "get_children", lambda: [])() if c is not None]
    return np.concatenate([_display_points(c) for c in children]) if children else np.zeros((0, 2))


def _inside(ax, points: np.ndarray) -> bool:
    box = ax.get_window_extent()
    p = points[np.all(np.isfinite(points), axis=1)]
    return bool(np.any((p[:, 0] >= box.x0 - 1) & (p[:, 0] <= box.x1 + 1) & (p[:, 1] >= box.y0 - 1)
                       & (p[:, 1] <= box.y1 + 1)))


def _colour_in_mesh(ax, handle) -> bool:
    """A colour-key patch (rig state, regime) whose colour fills cells of a mesh in ax."""
    if not isinstance(handle, Patch):
        return False
    colour = np.asarray(handle.get_facecolor())[:3]
    for mesh in (c for c in ax.collections if isinstance(c, QuadMesh)):
        cells = np.asarray(mesh.get_facecolor()).reshape(-1, 4)
        if np.any(np.all(np.isclose(cells[:, :3], colour, atol=1e-3), axis=1) & (cells[:, 3] > 0)):
            return True
    return False


def undrawn_legend_entries(fig) -> list[str]:
    """Legend entries of fig with no artist of that label showing data inside its axes."""
    bad = []
    for ax in fig.axes:
        legend = ax.get_legend()
        if legend is None:
            continue
        artists = [*ax.lines, *ax.collections, *ax.patches, *ax.containers]
        for handle, text in zip(legend.legend_handles, legend.texts):
            label = text.get_text()
            drawn = [a for a in artists if a.get_label() == label and _inside(ax, _display_points(a))]
            if not label or label.startswith("_") or not (drawn or _colour_in_mesh(ax, handle)):
                bad.append(f"{fig.texts[0].get_text() if fig.texts else ax.get_title()}: {label!r}")
    return bad


def wob_axes(fig) -> list[str]:
    """Labels of fig's WOB axes: WOB is named before the label's first bracket (not "MSE [MPa]
    (surface WOB and torque)")."""
    labels = [axis.get_label_text() for ax in fig.axes for axis in (ax.xaxis, ax.yaxis)]
    return [label for label in labels if "WOB" in re.split(r"[\[(]", label)[0]]


@pytest.fixture(scope="module")
def drawn(tmp_path_factory):
    """drawn(case) -> the figures the case saved (drawn, closed), each case made once per module."""
    made = {}

    def get(name):
        if name not in made:
            KEPT.clear()
            with matplotlib.rc_context({"figure.hooks": [f"{__name__}:keep"]}):
                CASES[name](tmp_path_factory.mktemp(name.replace(" ", "_").replace(",", "")))
            made[name] = list(KEPT)
            KEPT.clear()
        assert made[name], f"{name}: no figure made"
        return made[name]
    return get


@pytest.mark.parametrize("case", list(CASES))
def test_tick_labels_have_no_offset_or_power_factor(drawn, case):
    shown = [(a.get_label_text(), a.get_offset_text().get_text()) for fig in drawn(case) for ax in fig.axes
             for a in (ax.xaxis, ax.yaxis) if a.get_offset_text().get_text()]
    assert shown == []


@pytest.mark.parametrize("case", list(CASES))
def test_every_legend_entry_is_drawn_inside_its_axes(drawn, case):
    assert [e for fig in drawn(case) for e in undrawn_legend_entries(fig)] == []


@pytest.mark.parametrize("case", list(CASES))
def test_every_wob_axis_is_in_kn(drawn, case):
    assert [label for fig in drawn(case) for label in wob_axes(fig) if "[kN]" not in label] == []


def test_the_wob_axes_found_include_every_kind_of_figure(drawn):
    """The kN check above is not vacuous: these cases do draw WOB axes."""
    for case in ("time series, stable", "stability map", "closed loop", "road map", "heave and signal",
                 "lab experiments", "replay", "training score"):
        assert any(wob_axes(fig) for fig in drawn(case)), case


def test_a_flat_signal_is_not_magnified(drawn):
    """From steady drilling with no kick, every track of the stable run is flat to round-off
    (1e-9 rpm and less); each is drawn as a flat line: its variation is under 1 % of its axis,
    and the rotary-speed axis spans at least 1 rpm around 143 rpm."""
    (fig,) = drawn("time series, stable")
    for ax in fig.axes:
        lo, hi = sorted(ax.get_ylim())
        for line in ax.lines:
            y = np.asarray(line.get_ydata(), float)
            y = y[np.isfinite(y)]
            assert np.ptp(y) < 0.01 * (hi - lo), (ax.get_ylabel(), np.ptp(y), lo, hi)
    speed = next(ax for ax in fig.axes if "[rpm]" in ax.get_ylabel())
    lo, hi = sorted(speed.get_ylim())
    assert hi - lo >= 1.0 and lo < 15.0 * RPM < hi


def test_mse_is_drawn_in_plausible_mpa(drawn):
    """In stick-slip, the MSE track is in MPa as a rock's: its axis tops out between 10 and
    2000 MPa and its median between 100 and 1000 MPa (ε = 170 MPa, Table 3-1)."""
    (fig,) = drawn("time series, stick-slip")
    ax = next(ax for ax in fig.axes if "MSE" in ax.get_ylabel())
    assert "[MPa]" in ax.get_ylabel()
    assert 10.0 < ax.get_ylim()[1] < 2000.0
    y = np.concatenate([np.asarray(line.get_ydata(), float) for line in ax.lines])
    assert 100.0 < np.nanmedian(y) < 1000.0


def test_the_drill_off_plot_draws_the_straight_line_and_names_the_better_fit(drawn):
    """The summary scores Maurer's quadratic and the straight line (R² of each; on concrete the
    straight line fits better); the figure draws both, with their R², and names the better."""
    fig = next(f for f in drawn("lab experiments") if "drill-off" in f.axes[0].get_title())
    labels = [line.get_label() for line in fig.axes[0].lines]
    straight = [label for label in labels if label.startswith("straight line, R² = ")]
    maurer = [label for label in labels if label.startswith("Maurer fit, R² = ")]
    assert len(straight) == len(maurer) == 1
    r2 = {label: float(label.split("= ")[1].split()[0]) for label in straight + maurer}
    better = max(r2, key=r2.get)
    assert better.endswith("(better fit)") and sum(label.endswith("(better fit)") for label in labels) == 1


def test_the_docs_images_script_draws_every_image_in_docs_and_the_readme_names_it():
    """scripts/docs_images.py regenerates docs/ (the stale stick-slip figure with its 1.9e9 MPa
    MSE axis was drawn by code long changed): it knows every PNG there, and the README says so."""
    import importlib.util
    spec = importlib.util.spec_from_file_location("docs_images", ROOT / "scripts" / "docs_images.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert set(module.IMAGES) == {p.name for p in (ROOT / "docs").glob("*.png")}
    assert "scripts/docs_images.py" in (ROOT / "README.md").read_text(encoding="utf-8")


def test_a_run_shorter_than_the_mse_window_is_plotted(tmp_path):
    """`simulate --duration "0.5 s"` (shorter than the 1-s MSE window): the plot is drawn over the
    run's own length, not refused with a length mismatch."""
    result = CliRunner().invoke(app, ["simulate", "--duration", "0.5 s", "--out", str(tmp_path)])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "time_series.png").stat().st_size > 0
