"""The twin hub on its own, fed by fake publishers: state, bounded histories, the depth log,
validation, bounded subscriber queues that drop the oldest, threads, and actions passed to
the runtime unchanged. Expected values are worked out by hand from the inputs."""

import asyncio
import json
import math
import threading

import numpy as np
import pytest

from drilltwin.control.envelope import Command, Decision, Status
from drilltwin.io.channels import CHANNELS, Frame
from drilltwin.twin.hub import Actions, Advisory, ControllerState, HubSettings, TwinHub


def frame(t, **values):
    return Frame(float(t), values)


def drain(queue):
    out = []
    while not queue.empty():
        out.append(queue.get_nowait())
    return out


def test_latest_values_units_and_set_points_against_actuals(hub):
    hub.publish_setpoints("A-1", 5.0, 140e3, 11.0, "nmpc")
    hub.publish_frame("A-1", frame(10, wob=150e3, rotary_speed=12.0), {"mse": 2e8})
    hub.publish_frame("A-1", frame(11, rop=0.01))
    snap = hub.snapshot()
    well = snap["wells"]["A-1"]
    assert well["time_s"] == 11.0
    assert well["latest"]["wob"] == {"value": 150e3, "time_s": 10.0}      # kept from the older frame
    assert well["latest"]["rop"] == {"value": 0.01, "time_s": 11.0}
    assert well["latest"]["mse"] == {"value": 2e8, "time_s": 10.0}
    assert well["setpoint"] == {"time_s": 5.0, "wob_n": 140e3, "omega_rad_s": 11.0, "source": "nmpc"}
    assert snap["tracks"]["wob"]["unit"] == CHANNELS["wob"].unit == "N"
    assert snap["tracks"]["msi"]["unit"] == "Pa*s/m"
    history = hub.history("A-1", ["wob", "wob_setpoint", "rotary_speed_setpoint"], 60.0)
    assert history.values["wob_setpoint"].tolist() == [140e3, 140e3]      # the set point in force, every row
    assert history.values["rotary_speed_setpoint"].tolist() == [11.0, 11.0]
    json.dumps(snap, allow_nan=False)


def test_time_history_is_a_bounded_ring_and_absent_values_stay_absent():
    hub = TwinHub(HubSettings(history_s=10.0, history_rate_hz=1.0))      # 10 rows
    for t in range(25):
        values = {"wob": 1000.0 * t} | ({"rop": 0.001 * t} if t % 2 == 0 else {})
        hub.publish_frame("A-1", frame(t, **values))
    everything = hub.history("A-1", ["wob", "rop"], 1000.0)
    assert everything.index.tolist() == list(range(15, 25))
    assert everything.seq == 25                                          # frames published, kept or not
    recent = hub.history("A-1", ["wob", "rop"], 3.0)                      # t >= 24 - 3
    assert recent.index.tolist() == [21, 22, 23, 24]
    assert recent.values["wob"].tolist() == [21e3, 22e3, 23e3, 24e3]
    assert recent.to_dict()["values"]["rop"] == [None, 0.022, None, 0.024]


def test_depth_log_averages_the_frames_that_deepened_the_hole():
    hub = TwinHub(HubSettings(depth_step_m=0.1))
    # first frame sets the start; then 0.05 m per frame with WOB 100, 200, 300, 400 kN ...
    hub.publish_frame("A-1", frame(0, hole_depth=1000.0, wob=1.0))
    for i, wob in enumerate((100e3, 200e3, 300e3, 400e3), 1):
        hub.publish_frame("A-1", frame(i, hole_depth=1000.0 + 0.05 * i, wob=wob))
        if i == 2:  # a connection: the hole does not deepen, whatever the WOB reads
            hub.publish_frame("A-1", frame(2.5, hole_depth=1000.1, wob=900e3))
    log = hub.depth_history("A-1", ["wob", "hole_depth"], 10.0)
    assert log.index.tolist() == pytest.approx([1000.1, 1000.2], abs=1e-9)
    assert log.values["wob"].tolist() == pytest.approx([150e3, 350e3])   # (100+200)/2, (300+400)/2
    assert log.values["hole_depth"].tolist() == pytest.approx([1000.075, 1000.175])
    assert hub.depth_history("A-1", ["wob"], 0.05).index.tolist() == pytest.approx([1000.2])


@pytest.mark.parametrize("bad, message", [
    (lambda h: h.publish_frame("A-1", frame(0, wob=math.nan)), "frame wob [N] = nan"),
    (lambda h: h.publish_frame("A-1", frame(0, rop=3.0)), "rop [m/s] = 3.0: must be a finite number in [-0.1, 0.5]"),
    (lambda h: h.publish_frame("A-1", frame(math.inf, wob=1.0)), "frame time_s = inf"),
    (lambda h: h.publish_frame("A-1", frame(0), {"mse": -1.0}), "derived mse [Pa] = -1.0"),
    (lambda h: h.publish_frame("A-1", frame(0), {"epsilon": 2e8, "epsilon_high": 1e8}), "epsilon_low <= epsilon"),
    (lambda h: h.publish_setpoints("A-1", 0.0, 3e6, 10.0), "wob_setpoint [N] = 3000000.0"),
    (lambda h: h.publish_frame("", frame(0, wob=1.0)), "well = ''"),
    (lambda h: Advisory(0.0, "panic", "X", "m", 0.5), "advisory.severity = 'panic'"),
    (lambda h: Advisory(0.0, "info", "X", "m", 1.5), "advisory.certainty = 1.5"),
    (lambda h: ControllerState(0.0, True, " "), "controller mode = ' '"),
    (lambda h: ControllerState(0.0, True, "nmpc", fallbacks=-1), "controller fallbacks = -1"),
    (lambda h: HubSettings(history_s=0.0), "history_s = 0.0"),
])
def test_bad_input_is_refused_naming_field_and_value(hub, bad, message):
    with pytest.raises(ValueError) as info:
        bad(hub)
    assert message in str(info.value)


def test_unknown_tracks_and_wells_name_the_valid_ones(hub):
    with pytest.raises(KeyError, match="frame: unknown track 'weight'.*wob"):
        hub.publish_frame("A-1", frame(0, weight=1.0))
    with pytest.raises(KeyError, match="derived: unknown track 'dexp'.*mse"):
        hub.publish_frame("A-1", frame(0), {"dexp": 1.0})
    hub.publish_frame("A-1", frame(0, wob=1.0))
    with pytest.raises(KeyError, match="unknown track 'wobb'"):
        hub.history("A-1", ["wobb"], 10.0)
    with pytest.raises(KeyError, match="'B-2'.*A-1"):
        hub.history("B-2", ["wob"], 10.0)


def test_frames_must_come_in_time_order(hub):
    hub.publish_frame("A-1", frame(10, wob=1.0))
    with pytest.raises(ValueError, match="time_s = 9.0: is before the previous frame's 10.0 s"):
        hub.publish_frame("A-1", frame(9, wob=1.0))
    hub.publish_frame("B-2", frame(9, wob=1.0))  # another well keeps its own clock


def test_a_slow_viewer_loses_the_oldest_messages_and_is_told_how_many(hub):
    async def scenario():
        slow, fast = hub.subscribe(maxsize=5), hub.subscribe(maxsize=100)
        for t in range(12):  # never blocks although `slow` is full after 5
            hub.publish_frame("A-1", frame(t, wob=1.0))
        got = [await slow.get() for _ in range(6)]
        return got, drain(slow), drain(fast), slow.missed_total
    got, rest, fast, missed = asyncio.run(scenario())
    assert got[0] == {"type": "missed", "count": 7}
    assert [m["time_s"] for m in got[1:]] == [7.0, 8.0, 9.0, 10.0, 11.0]
    assert rest == [] and missed == 7
    assert [m["time_s"] for m in fast] == list(map(float, range(12)))
    assert [m["seq"] for m in fast] == list(range(1, 13))
    json.dumps(got, allow_nan=False)


def test_messages_of_every_kind_are_json_and_in_order(hub, example_map):
    async def scenario():
        queue = hub.subscribe()
        hub.publish_setpoints("A-1", 1.0, 150e3, 12.0, "static")
        hub.publish_frame("A-1", frame(1, wob=150e3))
        hub.publish_controller_state("A-1", ControllerState(1.0, True, "nmpc", 0.0042, 2, "ok"))
        hub.publish_advisory("A-1", Advisory(1.0, "alarm", "KICK", "flow out above flow in", 0.7, ("pit gain 1 m³",)))
        hub.publish_stability_map("A-1", example_map, (150e3, 12.0), ([100e3, 200e3], [9.0, math.nan]))
        hub.audit("engage", "driller", False, "unauthorized", ["no token"])
        return drain(queue)
    messages = asyncio.run(scenario())
    assert [m["type"] for m in messages] == ["setpoints", "frame", "controller", "advisory", "stability_map", "audit"]
    text = json.dumps(messages, allow_nan=False)
    assert json.loads(text)[4]["boundary"] == {"wob_n": [100e3, 200e3], "omega_c_rad_s": [9.0, None]}
    assert messages[4]["map"] == example_map.to_dict()
    assert messages[2]["solve_time_s"] == 0.0042 and messages[2]["fallbacks"] == 2
    assert messages[3]["why"] == ["pit gain 1 m³"] and messages[3]["certainty"] == 0.7
    well = hub.snapshot("A-1")["wells"]["A-1"]
    assert well["controller"]["mode"] == "nmpc"
    assert well["advisories"][0]["code"] == "KICK"
    assert well["stability_map"]["operating_point"] == {"wob_n": 150e3, "omega_rad_s": 12.0}


def test_stability_map_shapes_are_checked(hub, example_map):
    with pytest.raises(ValueError, match="boundary shapes"):
        hub.publish_stability_map("A-1", example_map, (150e3, 12.0), ([1.0, 2.0], [1.0]))
    with pytest.raises(ValueError, match="operating point omega_rad_s = nan"):
        hub.publish_stability_map("A-1", example_map, (150e3, math.nan))


def test_advisory_list_is_bounded():
    hub = TwinHub(HubSettings(max_advisories=3))
    for t in range(5):
        hub.publish_advisory("A-1", Advisory(float(t), "info", f"C{t}", "note", 1.0))
    assert [a["code"] for a in hub.snapshot()["wells"]["A-1"]["advisories"]] == ["C2", "C3", "C4"]


def test_publishing_from_another_thread_reaches_a_subscriber_in_order(hub):
    async def scenario():
        queue = hub.subscribe()
        worker = threading.Thread(target=lambda: [hub.publish_frame("A-1", frame(t, wob=1.0)) for t in range(50)])
        worker.start()
        got = [await asyncio.wait_for(queue.get(), 5.0) for _ in range(50)]
        worker.join(5.0)
        return got
    assert [m["time_s"] for m in asyncio.run(scenario())] == list(map(float, range(50)))


def _decision(accepted, status, *reasons):
    return Decision(accepted, Command(150e3, 12.0), tuple(reasons), status)


def test_actions_go_to_the_runtime_unchanged_and_its_decision_comes_back(hub):
    calls = []

    async def propose(wob_n, omega_rad_s, user):
        calls.append((wob_n, omega_rad_s, user))
        return _decision(False, Status.REFUSED, "rig WOB limit: WOB 1e+09 N above 2.5e+05 N")

    hub.register_actions("A-1", Actions(lambda user: calls.append(("engage", user)) or _decision(True, Status.ACCEPTED),
                                        lambda user: _decision(False, Status.DISENGAGED, "driller override"), propose))

    async def scenario():
        queue = hub.subscribe()
        engaged = await hub.engage("A-1", "driller")
        refused = await hub.propose_setpoints("A-1", 1e9, -3.0, "driller")  # absurd: the hub does not judge
        return engaged, refused, drain(queue)
    engaged, refused, messages = asyncio.run(scenario())
    assert engaged.accepted and engaged.status is Status.ACCEPTED
    assert not refused.accepted and refused.reasons == ("rig WOB limit: WOB 1e+09 N above 2.5e+05 N",)
    assert calls == [("engage", "driller"), (1e9, -3.0, "driller")]
    audit = [m for m in messages if m["type"] == "audit"]
    assert [(a["action"], a["user"], a["accepted"], a["status"]) for a in audit] == [
        ("engage", "driller", True, "accepted"), ("setpoints", "driller", False, "refused")]
    assert audit[1]["request"]["wob_n"] == 1e9
    assert audit[1]["request"]["decision"]["reasons"] == ["rig WOB limit: WOB 1e+09 N above 2.5e+05 N"]
    assert hub.snapshot()["audit"] == [{k: v for k, v in a.items() if k != "type"} for a in audit]


def test_actions_run_on_the_runtime_event_loop(hub):
    """Registered from a runtime thread's loop, an action runs there even when asked from another loop."""
    seen, ready, stop = [], threading.Event(), threading.Event()

    def runtime_thread():
        async def main():
            hub.register_actions("A-1", Actions(lambda user: seen.append(threading.get_ident())
                                                or _decision(True, Status.ACCEPTED), None, None))
            ready.set()
            while not stop.is_set():
                await asyncio.sleep(0.01)
        asyncio.run(main())

    worker = threading.Thread(target=runtime_thread)
    worker.start()
    try:
        assert ready.wait(5.0)
        decision = asyncio.run(hub.engage("A-1", "driller"))
    finally:
        stop.set()
        worker.join(5.0)
    assert decision.accepted
    assert seen == [worker.ident] != [threading.get_ident()]


def test_missing_runtime_bad_answers_and_slow_runtimes_fail_clearly():
    hub = TwinHub(HubSettings(action_timeout_s=0.2))
    with pytest.raises(LookupError, match="no runtime has registered actions"):
        asyncio.run(hub.engage("A-1", "driller"))

    async def slow(user):
        await asyncio.sleep(5.0)

    hub.register_actions("A-1", Actions(lambda user: "yes", slow, None))
    with pytest.raises(TypeError, match="returned 'yes', not a drilltwin.control.envelope.Decision"):
        asyncio.run(hub.engage("A-1", "driller"))
    with pytest.raises(TimeoutError):
        asyncio.run(hub.disengage("A-1", "driller"))
    with pytest.raises(ValueError, match="user = ''"):
        asyncio.run(hub.engage("A-1", ""))
    assert [(a["action"], a["status"]) for a in hub.snapshot()["audit"]] == [("engage", "error"), ("disengage", "error")]


def test_subscribe_needs_a_running_loop(hub):
    with pytest.raises(RuntimeError, match="running asyncio event loop"):
        hub.subscribe()


def test_resolve_well():
    hub = TwinHub()
    with pytest.raises(KeyError, match="none published yet"):
        hub.resolve_well(None)
    hub.publish_frame("A-1", frame(0, wob=1.0))
    assert hub.resolve_well(None) == "A-1"
    hub.publish_frame("B-2", frame(0, wob=1.0))
    with pytest.raises(KeyError, match="name one of: A-1, B-2"):
        hub.resolve_well(None)
    assert np.isnan(hub.history("B-2", ["rop"], 1.0).values["rop"]).all()
