"""`drilltwin train`: the training section's validation, and a scored run on the live demo (virtual
rig, OPC UA over loopback, twin, envelope) in which a controller beats a deliberately bad fixed set
point. Bounded: each run stops at its rig-time limit, with a wall-time bound."""

import asyncio
import json
import math
import queue
from pathlib import Path

import pytest
import yaml

from drilltwin.live import run_training
from drilltwin.config import ConfigError
from drilltwin.live import DemoOptions
from drilltwin.physics.hydraulics import NOZZLE_DISCHARGE_COEFFICIENT
from drilltwin.twin.training import SCORE_DEFINITIONS, Recorder, Training, load_training, score_run
from drilltwin.twin.virtual_rig import VirtualRig

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "training"
KICK = EXAMPLES / "kick_and_washout.yaml"
RPM = 2 * math.pi / 60
BAD_WOB_N, BAD_RPM = 118e3, 90.0
"""Deep in the dysfunction of the demo well's plant: at 118 kN and 60 rpm the bit is stuck about
a fifth and off bottom (bit bounce) about a third of the time (at its 113.5 kN, 193.5 rpm:
neither) - measured on the VirtualRig, 60 s after 60 s of settling."""


def _write(tmp_path: Path, data: dict) -> Path:
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


def _example() -> dict:
    return yaml.safe_load(KICK.read_text(encoding="utf-8"))


def test_both_examples_load():
    for path in sorted(EXAMPLES.glob("*.yaml")):
        scenario, training = load_training(path)
        assert training.events and training.time_limit > 0, path
        assert scenario.simulation.start_depth < training.target_m(scenario) <= scenario.well.depth


@pytest.mark.parametrize("change, expected", [
    (lambda d: d.pop("training"), "training: a mapping is required"),
    (lambda d: d["training"]["events"][0].update(depth="1003 m"), "give exactly one of at"),
    (lambda d: d["training"]["events"][0].update(rate="5 kN"), "training.events[0].kick.rate = '5 kN'"),
    (lambda d: d["training"]["events"][0].update(type="earthquake"), "training.events[0]"),
    (lambda d: d["training"]["events"][1].update(diameter="5 in"),
     "training.events[1] (washout).diameter = 0.127 m: valid range 0 < diameter < 0.0714"),
    (lambda d: d["training"]["events"].append({"type": "formation", "at": "1 min", "layer": 3, "epsilon": "1 MPa",
                                               "sigma": "1 MPa"}), "training.events[2] (formation).layer = 3"),
    (lambda d: d["training"]["events"].append({"type": "bit_wear", "at": "1 min", "wear_flat": "0.5 mm"}),
     "training.events[2] (bit_wear).wear_flat = 0.0005 m: valid range 0.001 m"),
    (lambda d: d["training"]["events"].append({"type": "stick_slip", "at": "1 min"}), "give mu and/or damping_factor"),
    (lambda d: d["training"]["events"][0].update(at="20 min"), "at = 1200 s: valid range 0 <= at <= time_limit 720"),
    (lambda d: d["training"].update(target_depth="1300 m"), "training.target_depth = 1300 m: valid range 1000 m"),
    (lambda d: d["training"].update(time_limit=".nan"), "training.time_limit"),
    (lambda d: d["training"]["scoring"].update(weights={k: 0 for k in ("time_to_depth", "mse", "dysfunction",
                                                                       "kick_response", "refusals")}),
     "at least one weight must be > 0"),
    (lambda d: d["training"].update(colour="red"), "training.colour: unknown field"),
])
def test_bad_sections_are_refused_naming_field_and_range(tmp_path, change, expected):
    data = _example()
    change(data)
    with pytest.raises(ConfigError) as err:
        load_training(_write(tmp_path, data))
    assert expected in str(err.value)


def test_a_bad_scenario_and_a_bad_section_are_both_reported(tmp_path):
    data = _example()
    data["bit"]["mu"] = 5
    data["training"]["par_time"] = "-3 min"
    with pytest.raises(ConfigError) as err:
        load_training(_write(tmp_path, data))
    assert err.value.problems[0].startswith("bit.mu") and err.value.problems[1].startswith("training.par_time")


def test_a_washout_lowers_the_standpipe_pressure_by_the_nozzle_law():
    """Δp_bit = ρq²/(2 Cd² A²) (Bourgoyne et al. 1986, §4.6): a hole in the string in parallel with
    the nozzles (same Cd) adds its area; bore and annulus losses stay. Exact to round-off (1e-12)."""
    scenario, _ = load_training(KICK)
    rig = VirtualRig(scenario)
    nozzles, hole = rig.settings.nozzle_area_m2, math.pi / 4 * 0.0127 ** 2
    q, rho = rig.settings.flow_rate_m3_s, scenario.well.mud.density
    before = rig.hydraulics
    rig.set_washout(hole)
    after = rig.hydraulics
    assert after.bit_pa == pytest.approx(rho * q ** 2 / (2 * NOZZLE_DISCHARGE_COEFFICIENT ** 2 * (nozzles + hole) ** 2),
                                         rel=1e-12)
    assert before.total_pa - rig.true_values()["standpipe_pressure"] == pytest.approx(before.bit_pa - after.bit_pa,
                                                                                     rel=1e-12)
    assert rig.bit_hydraulic_power_w == pytest.approx(after.bit_pa * q * nozzles / (nozzles + hole), rel=1e-12)


@pytest.mark.parametrize("change, message", [
    (lambda rig: rig.set_bit_rock(mu=3.0), "mu = 3.0: valid range 0 <= mu <= 2"),
    (lambda rig: rig.set_bit_rock(wear_flat_m=math.nan), "wear_flat_m = nan"),
    (lambda rig: rig.set_torsional_damping(-1.0), "c_nms = -1.0: valid range >= 0"),
    (lambda rig: rig.set_layer_rock(3, 1e8, 1e8), "index = 3: valid range 0 <= index < 3"),
    (lambda rig: rig.set_layer_rock(0, 0.0, 1e8), "epsilon_pa = 0.0: valid range > 0"),
    (lambda rig: rig.set_washout(-1e-4), "area_m2 = -0.0001: valid range >= 0"),
])
def test_the_rig_refuses_bad_plant_changes(change, message):
    rig = VirtualRig(load_training(KICK)[0])
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        change(rig)


def test_the_recorder_applies_the_events_and_times_the_kick_response():
    """Offline, on a VirtualRig stepped by hand: every event at its time or depth, the wear flat's
    growth, the kick's end, and the kick response from an alarm on the queue to the WOB set point
    at or below stop_wob."""
    scenario, _ = load_training(KICK)
    start = scenario.simulation.start_depth
    training = Training.model_validate({
        "time_limit": "60 s", "par_time": "1 min", "scoring": {"stop_wob": "100 kN"},
        "events": [{"type": "formation", "depth": start + 0.05, "layer": 0, "epsilon": "150 MPa", "sigma": "700 MPa"},
                   {"type": "stick_slip", "at": "5 s", "mu": 0.4, "damping_factor": 0.5},
                   {"type": "bit_wear", "at": "10 s", "wear_flat": "1.2 mm", "over": "10 s"},
                   {"type": "kick", "at": "20 s", "rate": "600 L/min", "duration": "10 s"},
                   {"type": "washout", "at": "30 s", "diameter": "0.5 in"}]})
    rig, messages = VirtualRig(scenario), queue.Queue()
    damping = rig.torsional_damping_nms
    recorder = Recorder(scenario, training, rig, messages, rig.time_s)
    rig.add_observer(recorder)
    wear_at = {}
    while not recorder.done:
        rig.advance(0.1)
        t = round(rig.time_s, 6)
        wear_at[t] = rig.bit_rock[1]
        if t == 25.0:
            messages.put({"type": "advisory", "severity": "alarm", "code": "ADVISOR_KICK", "message": "kick"})
            rig.set_point(wob_n=95e3)     # 113.5 -> 95 kN at the rig's WOB ramp, from the step after 25 s
    a = recorder.account
    assert recorder.ended == "time limit reached" and recorder.error is None
    assert [(m.kind, round(m.t_s, 1)) for m in a.events][1:] == [("stick_slip", 5.0), ("bit_wear", 10.0),
                                                                 ("kick", 20.0), ("washout", 30.0), ("kick", 30.0)]
    assert a.events[0].kind == "formation" and a.events[0].depth_m >= start + 0.05
    assert rig.bit_rock[0] == 0.4 and rig.torsional_damping_nms == pytest.approx(0.5 * damping, rel=1e-12)
    assert wear_at[15.0] == pytest.approx(1.1e-3, rel=1e-9) and wear_at[20.0] == pytest.approx(1.2e-3, rel=1e-9)
    assert rig.influx_m3_s == 0.0 and rig.washout_area_m2 > 0
    assert a.kick_start_s == pytest.approx(20.0) and a.kick_alarm_s == pytest.approx(25.1)
    ramp_s = (scenario.simulation.wob - 100e3) / rig.ramp_rates[0]     # to the stop WOB
    assert a.kick_stop_s == pytest.approx(25.0 + math.ceil(ramp_s / 0.1 - 1e-9) * 0.1, abs=1e-6)  # the step it ends in
    score = score_run(a, training, scenario, refusals=2)
    assert score["metrics"]["kick"]["response_s"] == pytest.approx(a.kick_stop_s - a.kick_alarm_s)
    assert score["score"]["parts"]["refusals"] == pytest.approx(0.8)
    assert len(a.timeline["t_s"]) == 61     # the first step, then one a second to 60 s


def _short(tmp_path: Path) -> Path:
    """The example well started at the bad set point, 150 s of rig time, a harder streak at 30 s."""
    data = _example()
    data["simulation"].update(wob=f"{BAD_WOB_N / 1e3:g} kN", rotary_speed=f"{BAD_RPM:g} rpm")
    data["training"] = {"target_depth": "1010 m", "time_limit": "150 s", "par_time": "2 min",
                        "events": [{"type": "formation", "at": "30 s", "layer": 0, "epsilon": "150 MPa",
                                    "sigma": "700 MPa"}]}
    return _write(tmp_path, data)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("train")
    scenario, training = load_training(_short(folder))
    out = {}
    for policy in ("fixed", "static"):
        options = DemoOptions(policy=policy, speedup=10.0, port=0, out=folder / policy)
        out[policy] = asyncio.run(run_training(scenario, training, options, wall_timeout_s=90.0))
    return out


def test_a_controller_scores_better_than_a_bad_fixed_set_point(runs):
    fixed, static = runs["fixed"].score, runs["static"].score
    assert fixed["driven_by"]["policy"] == "fixed" and static["driven_by"]["policy"] == "static"
    for result in (fixed, static):
        assert result["ended"] == "time limit reached" and result["metrics"]["rig_time_s"] >= 150
        assert [e["kind"] for e in result["events"]] == ["formation"]
        assert result["events"][0]["t_s"] == pytest.approx(30.0, abs=0.11)      # within one surface step
    assert fixed["metrics"]["dysfunction_percent"] > 20          # the bad point is bad
    assert static["metrics"]["dysfunction_percent"] < fixed["metrics"]["dysfunction_percent"]
    assert static["metrics"]["drilled_m"] > fixed["metrics"]["drilled_m"]
    # the envelope moves a WOB held beyond the torque limit back (control.envelope), which also
    # lifts the bad fixed point (about 25 points, 20 before that rule): better, not by a set margin
    assert static["score"]["total"] > fixed["score"]["total"]


def test_the_score_is_written_with_its_weights_and_plot(runs):
    run = runs["static"]
    written = json.loads(run.score_json.read_text(encoding="utf-8"))
    assert written["score"]["total"] == pytest.approx(run.score["score"]["total"])
    assert set(written["score"]["weights"]) == set(SCORE_DEFINITIONS) - {"total"}
    assert set(written["score"]["parts"]) == {"time_to_depth", "mse", "dysfunction", "refusals"}  # no kick here
    parts, weights = written["score"]["parts"], written["score"]["weights"]
    total = 100 * sum(weights[k] * v for k, v in parts.items()) / sum(weights[k] for k in parts)
    assert written["score"]["total"] == pytest.approx(total)
    assert len(written["timeline"]["t_s"]) >= 150
    assert run.plot_png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


STOP_WOB_N = 20e3


async def _driller(demo, bounded_s: float) -> None:
    """A trainee at the dashboard: takes manual control, and at the twin's kick alarm steps the WOB
    down to half the stop WOB at 5 kN per rig second (half the envelope's ramp), through the
    twin's manual actions. Ends by itself within bounded_s of wall time."""
    from drilltwin.twin.training import KICK_CODES

    twin, loop = demo.twin, asyncio.get_running_loop()
    end = loop.time() + bounded_s
    queue = twin.hub.subscribe()
    try:
        while not (await twin.take_manual("trainee")).accepted:
            if loop.time() > end:
                return
            await asyncio.sleep(0.1)
        while True:
            msg = await asyncio.wait_for(queue.get(), max(0.0, end - loop.time()))
            if msg.get("type") == "advisory" and msg["code"] in KICK_CODES:
                break
        wob, omega = twin.envelope.last_safe.wob_n, twin.envelope.last_safe.rotary_speed_rad_s
        while wob > STOP_WOB_N / 2 and loop.time() < end:
            wob = max(STOP_WOB_N / 2, wob - 5e3)
            await twin.propose_setpoints(wob, omega, "trainee")
            await asyncio.sleep(1.0 / demo.speedup)
    finally:
        twin.hub.unsubscribe(queue)


def test_by_hand_the_kick_response_is_timed_from_the_alarm_to_the_stop(tmp_path):
    data = _example()
    data["training"] = {"target_depth": "1010 m", "time_limit": "240 s", "par_time": "4 min",
                        "scoring": {"stop_wob": f"{STOP_WOB_N / 1e3:g} kN"},
                        "events": [{"type": "kick", "at": "10 s", "rate": "1500 L/min"}]}
    scenario, training = load_training(_write(tmp_path, data))
    tasks = []
    options = DemoOptions(policy=None, speedup=20.0, port=0, out=tmp_path / "hand")
    result = asyncio.run(run_training(scenario, training, options, wall_timeout_s=90.0,
                                      on_start=lambda demo: tasks.append(asyncio.ensure_future(_driller(demo, 80.0)))))
    score = result.score
    kick = score["metrics"]["kick"]
    assert score["driven_by"]["mode"] == "by hand" and score["driven_by"]["set_points_by"].get("trainee", 0) >= 15
    assert kick["alarm_s"] is not None, score["alarms"]
    # stepping 93.5 kN down at 5 kN/s: ~19 s, plus the rig's own ramp and the driller's latency
    assert 15 < kick["response_s"] < 60
    assert score["score"]["parts"]["kick_response"] == pytest.approx(1 - kick["response_s"] / 120)
