"""One policy contract (drilltwin.control.policy, issue 13): a toy policy registered in one file
runs unchanged in the closed-loop runner, in `drilltwin autodrill` and in the live twin."""

import asyncio
import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from drilltwin.app import build_case
from drilltwin.config import load_scenario
from drilltwin.control.policies import Setup, drill, make_policy
from drilltwin.control.policy import BasePolicy, load_plugin, policy_names, register

ROOT = Path(__file__).resolve().parents[2]
TOY = Path(__file__).parent / "plugins" / "toy_policy.py"
THESIS = ROOT / "examples" / "thesis_8.5in.yaml"
DEMO = ROOT / "examples" / "demo_well.yaml"


@pytest.fixture(scope="module")
def toy():
    load_plugin(TOY)
    assert "toy-ninety" in policy_names()
    return "toy-ninety"


def test_the_toy_drives_the_loop_runner(toy):
    sc = load_scenario(THESIS)
    setup = Setup.create(sc, build_case(sc), stand_m=0.3)
    result = drill(setup, make_policy(toy, setup))
    applied = result.log["wob_applied_n"]
    assert result.metrics["reached"] == 1.0 and result.policy["steps"] >= applied.size > 10
    # the envelope ramps the rig to the toy's 90 % and holds it there
    assert applied[-1] == pytest.approx(0.9 * setup.start.wob_n, rel=1e-9)


def test_the_toy_drives_autodrill(toy, tmp_path):
    from drilltwin.cli import cli

    out = CliRunner().invoke(cli, ["autodrill", str(THESIS), "--plugin", str(TOY), "--policy", toy, "--stand", "0.3 m",
                                   "--out", str(tmp_path), "--json"])
    assert out.exit_code == 0, out.output
    report = json.loads(out.stdout[out.stdout.index("{"):])
    assert report["policy"] == toy and report["metrics"]["reached"] == 1.0


def test_an_unknown_policy_is_refused_naming_the_valid_ones(toy, tmp_path):
    from drilltwin.cli import cli

    out = CliRunner().invoke(cli, ["autodrill", str(THESIS), "--policy", "nope", "--out", str(tmp_path)])
    assert out.exit_code == 2 and "'nope'" in out.output and toy in out.output


def test_a_second_policy_under_a_taken_name_is_refused():
    class Other(BasePolicy):
        pass

    with pytest.raises(ValueError, match="already registered"):
        register("nmpc")(Other)


def test_the_toy_drives_the_live_twin(toy, tmp_path):
    """The virtual rig's own target follows the toy's set point, written over OPC UA through the
    envelope by the live twin (demo_twin, the assembly `drilltwin demo` uses)."""
    from drilltwin.live import DemoOptions, demo_twin

    sc = load_scenario(DEMO)

    async def run():
        async with demo_twin(sc, DemoOptions(policy=toy, speedup=30.0, port=0, out=tmp_path)) as demo:
            await demo.first_frames()
            decision = await demo.engage("test")
            assert decision.accepted, decision.reasons
            want = (0.9 * sc.simulation.wob, sc.simulation.rotary_speed)
            for _ in range(400):    # the live envelope refuses a step past the rig's ramp: the toy gets there in time
                if demo.twin.accepted >= 3 and demo.side.rig.target == pytest.approx(want, rel=1e-9):
                    break
                await asyncio.sleep(0.05)
            return demo.side.rig.target, demo.twin.controller, demo.summary()

    target, policy, summary = asyncio.run(run())
    assert summary["policy"] == toy and summary["accepted"] >= 3
    assert policy.steps >= 3
    assert target == pytest.approx((0.9 * sc.simulation.wob, sc.simulation.rotary_speed), rel=1e-9)
