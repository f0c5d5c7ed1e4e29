"""The NMPC drives the live twin (issue 13): the virtual rig publishes its surface measurements
as OPC UA subscriptions at 10 Hz of rig time, the twin steps the NMPC on each sample (in its
worker thread) and writes the set points back through the envelope; a rig that offers only
1 Hz gets the static optimum, with the reason."""

import asyncio
from pathlib import Path

from drilltwin.config import load_scenario
from drilltwin.live import DemoOptions, demo_twin

DEMO = Path(__file__).resolve().parents[2] / "examples" / "demo_well.yaml"


async def _engaged_run(options, wall_s: float, map_within_s: float = 0.0):
    """The demo engaged for wall_s; then up to map_within_s more for the dashboard's stability map."""
    sc = load_scenario(DEMO)
    async with demo_twin(sc, options) as demo:
        await demo.first_frames()
        decision = await demo.engage("test")
        assert decision.accepted, decision.reasons
        await asyncio.sleep(wall_s)
        for _ in range(int(map_within_s / 0.1)):
            if demo.twin.hub.snapshot(demo.well)["wells"][demo.well]["stability_map"] is not None:
                break
            await asyncio.sleep(0.1)
        return demo.summary() | {"map": demo.twin.hub.snapshot(demo.well)["wells"][demo.well]["stability_map"]}


def test_the_nmpc_drills_the_virtual_rig_on_10_hz_samples(tmp_path):
    s = asyncio.run(_engaged_run(DemoOptions(policy="nmpc", port=0, out=tmp_path), 20.0, map_within_s=60.0))
    assert s["policy"] == "nmpc" and "10-Hz" in s["policy_note"]
    engaged_rig_s = s["rig_time_s"]
    # one proposal per 0.1 s of rig time while engaged (a loaded machine may merge a few samples)
    assert s["proposals"] >= 0.7 * 10 * engaged_rig_s, s
    assert s["solver"]["steps"] == s["proposals"] and s["refused"] == 0 and s["alarms"] == []
    # the plant's own account: drilling, not stuck (issue 13: under 1 % of on-bottom time)
    assert s["plant"]["drilled_m"] > 0 and s["plant"]["stuck_fraction_on_bottom"] < 0.01
    # the dashboard's stability map, with the operating point, from the NMPC's advice worker
    assert s["map"] is not None and s["map"]["operating_point"] is not None


def test_a_1_hz_rig_gets_the_static_optimum_and_says_why(tmp_path):
    s = asyncio.run(_engaged_run(DemoOptions(policy="nmpc", port=0, out=tmp_path, surface_rate_hz=1.0,
                                             speedup=30.0), 3.0))
    assert s["policy"] == "static"
    assert "needs 10-Hz surface samples" in s["policy_note"] and "1 Hz" in s["policy_note"]
    assert s["advisories"].get("POLICY") == 1


def test_a_sample_without_a_policy_input_skips_the_step_and_says_so(tmp_path):
    """A dropped sensor value (a sample without surface torque) is no input for the NMPC: the
    twin skips that control step and counts why, and drives on with the next full sample."""
    sc = load_scenario(DEMO)

    async def run():
        async with demo_twin(sc, DemoOptions(policy="nmpc", port=0, out=tmp_path)) as demo:
            await demo.first_frames()
            assert (await demo.engage("test")).accepted
            await asyncio.sleep(2.0)
            before = demo.twin.proposals
            for _ in range(5):   # stamped 0.5 s ahead, so the rig's next samples do not overwrite it at once
                t, values, _ = demo.twin._sample
                demo.twin.sample(t + 0.5, {k: v for k, v in values.items() if k != "surface_torque"})
                await asyncio.sleep(0.4)
            await asyncio.sleep(2.0)
            return before, demo.summary()

    before, s = asyncio.run(run())
    assert any("sample lacks" in reason for reason in s["skipped"]), s["skipped"]
    assert s["proposals"] > before and s["refused"] == 0 and s["alarms"] == []
