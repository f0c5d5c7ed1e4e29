"""The twin runtime without sockets: derived tracks against closed forms, the stick-slip
indicator against a harmonic signal and against the simulator's linear stability, and the
pipeline (store, audit log, envelope, watchdog, resume) with a fake rig link and a fake clock.
The loopback end-to-end and fault tests are in test_demo_e2e.py and test_faults.py."""

import asyncio
import concurrent.futures
import math
from pathlib import Path

import numpy as np
import pytest

from drilltwin.app import build_case
from drilltwin.config import load_scenario
from drilltwin.control.envelope import Command, EnvelopeLimits, Status
from drilltwin.estimate.ekf import Estimate
from drilltwin.io.channels import Frame
from drilltwin.io.store import open_store
from drilltwin.physics.bit_rock import steady_state
from drilltwin.sim.stability import growth_rate
from drilltwin.twin import RigSettings, VirtualRig
from drilltwin.control.sensors import Reading
from drilltwin.control.static_optimum import Optimum, StaticController

from step_policy import StepPolicy
from drilltwin.twin.derived import DerivedSettings, DerivedTracks, StickSlipMonitor
from drilltwin.twin.hub import TwinHub
from drilltwin.twin.runtime import Twin, TwinSettings

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
# Exact unit definitions (NIST SP 811).
LBF = 0.45359237 * 9.80665        # N
FT = 0.3048                       # m
IN = 0.0254
PSI = LBF / IN ** 2
GAL = 231 * IN ** 3               # US gallon, m^3
PPG = 0.45359237 / GAL            # kg/m^3 per lb/gal


@pytest.fixture(scope="module")
def scenario():
    return load_scenario(EXAMPLES / "thesis_8.5in.yaml")


# --- derived tracks -----------------------------------------------------------------------------

DRILLING = {"wob": 100e3, "surface_torque": 10e3, "rotary_speed": 10.0, "rop": 0.01}


def test_mse_msi_and_depth_of_cut_match_the_field_form_of_teale():
    """Thesis Eq. 1 in field units (W lbf, T ft·lbf, N rpm, ROP ft/h, A in² → psi; Teale 1965),
    evaluated here independently, against the SI track; d = 2π·ROP/Ω by hand. Tolerance 1e-12."""
    derive = DerivedTracks(DerivedSettings(bit_diameter_m=0.2))
    out = derive(Frame(0.0, dict(DRILLING)))
    w_lbf, t_ftlbf = 100e3 / LBF, 10e3 / (LBF * FT)
    rpm, rop_fth, area_in2 = 10.0 * 60 / (2 * math.pi), 0.01 * 3600 / FT, math.pi * (0.2 / IN) ** 2 / 4
    mse_psi = w_lbf / area_in2 + 120 * math.pi * rpm * t_ftlbf / (area_in2 * rop_fth)
    assert out["mse"] / PSI == pytest.approx(mse_psi, rel=1e-12)
    assert out["msi"] == pytest.approx(out["mse"] / 0.01, rel=1e-12)
    assert out["depth_of_cut"] == pytest.approx(2 * math.pi * 0.01 / 10.0, rel=1e-12)
    assert "hmse" not in out
    assert list(derive.skipped) == ["hmse: no nozzle area, flow_in, mud density, standpipe_pressure"]


def test_hmse_adds_the_bit_hydraulic_power_of_bourgoyne_nozzle_drop():
    """ΔP_b = 8.311e-5 ρ q² / (Cd² A²) psi (ρ ppg, q gpm, A in², Cd 0.95; Bourgoyne et al. 1986,
    Eq. 4.31, a rounded constant: tolerance 1e-3); HMSE = MSE + ΔP_b·Q/(A·ROP) (thesis Eq. 2)."""
    derive = DerivedTracks(DerivedSettings(bit_diameter_m=0.2, nozzle_area_m2=5e-4))
    frame = Frame(0.0, DRILLING | {"flow_in": 0.03, "mud_density_in": 1200.0, "standpipe_pressure": 20e6})
    out = derive(frame)
    q_gpm, rho_ppg, a_in2 = 0.03 / GAL * 60, 1200.0 / PPG, 5e-4 / IN ** 2
    drop_pa = 8.311e-5 * rho_ppg * q_gpm ** 2 / (0.95 ** 2 * a_in2 ** 2) * PSI
    area = math.pi * 0.2 ** 2 / 4
    assert out["hmse"] == pytest.approx(out["mse"] + drop_pa * 0.03 / (area * 0.01), rel=1e-3)


def test_tracks_that_cannot_be_derived_are_absent_and_counted():
    derive = DerivedTracks(DerivedSettings(bit_diameter_m=0.2, nozzle_area_m2=5e-4))
    off_bottom = derive(Frame(0.0, DRILLING | {"rop": 0.0}))
    assert off_bottom == {}
    no_torque = derive(Frame(1.0, {k: v for k, v in DRILLING.items() if k != "surface_torque"}))
    assert set(no_torque) == {"depth_of_cut"}
    low_spp = derive(Frame(2.0, DRILLING | {"flow_in": 0.03, "mud_density_in": 1200.0, "standpipe_pressure": 1e5}))
    assert "hmse" not in low_spp and "mse" in low_spp
    assert derive.skipped == {"depth_of_cut: ROP or rotary speed <= 0": 1,
                              "mse: off bottom or not drilling (ROP <= 0, or negative WOB, torque or speed)": 1,
                              "mse: no surface_torque": 1, "hmse: bit pressure drop above the standpipe pressure": 1}
    with pytest.raises(ValueError, match="nozzle_area_m2"):
        DerivedSettings(nozzle_area_m2=-1.0)


# --- stick-slip indicator -----------------------------------------------------------------------

def test_stick_slip_swing_of_a_harmonic_torque_signal_sampled_at_1_hz():
    """T = T0 + (K_t A_ω/ω_n)·cos(ω_n t) is what a bit-speed swing A_ω gives at surface
    (dT/dt = K_t(Ω − ω)). Sampled at 1 Hz the torque range can only be underestimated; over
    three periods the 1-s samples come within 20 % of it here. Flagged from half of Ω."""
    k_t, inertia, omega = 525.6, 192.5, 10.0
    for swing, stuck in ((6.0, True), (4.0, False)):
        monitor = StickSlipMonitor(k_t, inertia)
        amp = k_t * swing / monitor.omega_n
        est = [monitor.add(t, 15e3 + amp * math.cos(monitor.omega_n * t), omega) for t in range(30)]
        assert est[0] is None
        assert 0.8 * swing <= est[-1] <= swing * (1 + 1e-12)
        assert monitor.stuck is stuck


@pytest.mark.parametrize(("wob_n", "omega_rad_s", "stuck"), [(150e3, 10.0, True), (150e3, 20.0, False)])
def test_stick_slip_indicator_on_the_virtual_rig_agrees_with_linear_stability(scenario, wob_n, omega_rad_s, stuck):
    """The thesis case (Figure 3-13): 150 kN at 10 rad/s is below the critical speed of the
    linearised RGD model (drilltwin.sim.stability: Ω_c ≈ 12.6 rad/s; the rightmost mode grows),
    where the oscillation grows into stick-slip; at 20 rad/s it decays. The indicator, fed the
    rig's 1-s surface frames, must say so after the start-up transient (the second minute)."""
    case = build_case(scenario)
    assert (growth_rate(case.bit, case.string, wob_n, omega_rad_s, case.options)[0] > 0) is stuck
    fast = scenario.rig.with_values(wob_ramp="1 MN/s", rotary_ramp="100 rad/s^2")  # at once, next to 120 s
    rig = VirtualRig(scenario.model_copy(update={"rig": fast}), RigSettings(seed=3))
    rig.engage_auto_driller()
    rig.set_point(wob_n, omega_rad_s, remote=True)
    monitor = StickSlipMonitor(case.string.k_torsion_nm_rad, case.string.inertia_kg_m2)
    flags = []
    for _ in range(120):
        f = rig.advance(1.0)
        monitor.add(f.time_s, f.values["surface_torque"], f.values["rotary_speed"])
        flags.append(monitor.stuck)
    assert np.mean(flags[60:]) > 0.9 if stuck else not any(flags[60:])


# --- the controller -----------------------------------------------------------------------------

class _Pending(concurrent.futures.Executor):
    """An executor whose jobs never finish (an optimisation still running)."""

    def submit(self, fn, *args, **kwargs):
        return concurrent.futures.Future()


def _reading(estimate):
    """A rig sample carrying the twin's rock estimate (the static optimum reads only that)."""
    return Reading(0.0, 100e3, 200e3, 10e3, 20.0, 0.01, 1000.0, True, estimate)


def test_provisional_target_keeps_the_depth_of_cut_of_the_last_optimum(scenario):
    """While a new optimum is computed after a formation change, the target W is the last
    optimum's depth of cut at the new rock; steady_state (thesis Eq. 3-23, physics.bit_rock) at
    that W and the new rock must give the same depth of cut (1e-9)."""
    case = build_case(scenario)
    from drilltwin.control.setpoint import SetpointLimits

    limits = EnvelopeLimits.from_scenario(scenario, options=case.options)
    ctl = StaticController(case.bit, case.string, SetpointLimits.from_rig(scenario.rig),
                           (limits.wob_ramp_n_s, limits.rotary_ramp_rad_s2), options=case.options, executor=_Pending())
    ctl.optimum = Optimum(230e3, 20.0, 0.07, 3e8, 0.021, (), 1.0, 250e6, 25e3)
    z = np.log([120e6, 130e6, 0.4, 0.001])
    soft = Estimate(100.0, z, np.eye(4) * 1e-4, 50.0, True)
    ctl.start(0.0, None, Command(230e3, 20.0))
    first = ctl.propose(0.0, _reading(soft))
    ctl.applied(first.command, True)
    later = ctl.propose(1000.0, _reading(soft))
    assert "provisional" in later.reason
    bit = case.bit.with_rock(120e6, 130e6)
    s = case.string
    ss = steady_state(bit, later.command.wob_n, later.command.rotary_speed_rad_s,
                      s.c_axial_ns_m + case.options.extra_c_axial_ns_m, s.c_torsion_nms, s.k_torsion_nm_rad)
    assert ss.depth_of_cut_m == pytest.approx(0.021, rel=1e-9)
    # one step of the ramp from the first proposal: 95 % of the envelope's rate over 1000 s caps nothing here
    assert first.command == Command(230e3, 20.0)


def test_without_an_optimum_a_wob_past_the_founder_point_is_brought_down(scenario):
    """Before any optimum, the current command is held, unless it would cut deeper than 80 % of
    the founder depth of cut (6 blades × 10 mm) at the estimated rock: then the target is the
    WOB whose steady depth of cut (Eq. 3-23, physics.bit_rock.steady_state) is exactly that."""
    case = build_case(scenario)
    from drilltwin.control.setpoint import SetpointLimits

    limits = EnvelopeLimits.from_scenario(scenario, options=case.options)
    ctl = StaticController(case.bit, case.string, SetpointLimits.from_rig(scenario.rig),
                           (limits.wob_ramp_n_s, limits.rotary_ramp_rad_s2), options=case.options, executor=_Pending())
    soft = Estimate(100.0, np.log([100e6, 100e6, 0.4, 0.001]), np.eye(4) * 1e-4, 1.0, False)
    ctl.start(0.0, None, Command(100e3, 20.0))
    held = ctl.propose(0.0, _reading(soft))
    assert held.command == Command(100e3, 20.0) and "holding" in held.reason
    ctl.applied(Command(226e3, 20.0), False)
    ctl.propose(10.0, _reading(soft))
    down = ctl.propose(1000.0, _reading(soft))
    assert "founder point" in down.reason and down.command.wob_n < 226e3
    s = case.string
    ss = steady_state(case.bit.with_rock(100e6, 100e6), down.command.wob_n, 20.0,
                      s.c_axial_ns_m + case.options.extra_c_axial_ns_m, s.c_torsion_nms, s.k_torsion_nm_rad)
    assert ss.depth_of_cut_m == pytest.approx(0.8 * 6 * 0.01, rel=1e-9)


# --- the pipeline with a fake rig ---------------------------------------------------------------

class FakeClock:
    def __init__(self, t=1_700_000_000.0):
        self.t = t

    def __call__(self):
        return self.t


class FakeStatus:
    def __init__(self, wob, speed):
        self.target_wob_n, self.target_rotary_speed_rad_s = wob, speed


class FakeRig:
    """Records the twin's calls; refuses writes when `refuse` is set."""

    def __init__(self):
        self.writes, self.calls, self.refuse = [], [], None
        self.target = (150e3, 15.0)

    async def write_set_point(self, wob_n=None, rotary_speed_rad_s=None):
        if self.refuse:
            raise RuntimeError(self.refuse)
        self.writes.append((wob_n, rotary_speed_rad_s))
        self.target = (wob_n, rotary_speed_rad_s)

    async def heartbeat(self):
        self.calls.append("heartbeat")

    async def engage(self):
        self.calls.append("engage")

    async def disengage(self):
        self.calls.append("disengage")

    async def status(self):
        return FakeStatus(*self.target)


def _frames(scenario, n, epoch):
    rig = VirtualRig(scenario, RigSettings(epoch_s=epoch, seed=5))
    return [rig.advance(1.0) for _ in range(n)]


def _twin(scenario, store, clock, rig=None, controller=None, **settings):
    limits = EnvelopeLimits.from_scenario(scenario, data_deadline_s=5.0, control_deadline_s=10.0)
    return Twin(scenario, store, TwinHub(), TwinSettings("A-1", control_period_s=2.0, flush_every=4, **settings),
                rig=rig, controller=controller, limits=limits, clock=clock)


async def _feed(twin, frames, clock, settle=0.01):
    for f in frames:
        clock.t = f.time_s
        twin.ingest(f)
        await asyncio.sleep(settle)


def test_every_stored_sample_is_acknowledged_and_resume_skips_them(scenario):
    store = open_store("sqlite:///:memory:")
    clock = FakeClock()
    frames = _frames(scenario, 30, clock.t)
    twin = _twin(scenario, store, clock)
    for f in frames[:20]:
        twin.ingest(f)
    twin.flush()
    assert twin.acknowledged == store.count("A-1") > 20 * 14
    mse = store.samples("A-1", "mse")["mse"]
    assert mse.index.size == 20 and np.all(mse.values > 0)
    assert store.samples("A-1", "epsilon")["epsilon"].index.size == 4      # one per 4-s window, 20 s
    again = _twin(scenario, store, clock)
    assert again.resume_after == frames[19].time_s
    for f in frames:
        again.ingest(f)
    again.flush()
    assert again.summary().skipped["already in the store (resumed)"] == 20
    assert store.count("A-1") == twin.acknowledged + again.acknowledged


def test_engage_control_audit_and_refusal(scenario):
    async def run():
        store, clock, rig = open_store("sqlite:///:memory:"), FakeClock(), FakeRig()
        frames = _frames(scenario, 20, clock.t)
        twin = _twin(scenario, store, clock, rig, StepPolicy())
        refused_early = await twin.engage("alice")
        await twin.start()
        await _feed(twin, frames[:3], clock)
        engaged = await twin.engage("alice")
        await _feed(twin, frames[3:12], clock)
        too_much = await twin.propose_setpoints(2 * scenario.rig.max_wob, 15.0, "bob")
        await _feed(twin, frames[12:], clock)
        await twin.stop()
        return store, rig, twin, refused_early, engaged, too_much

    store, rig, twin, refused_early, engaged, too_much = asyncio.run(run())
    assert not refused_early.accepted and "no data" in refused_early.reasons[0]
    assert engaged.accepted and engaged.command == Command(150e3, 15.0)
    assert rig.calls[0] == "engage"
    # a proposal every control period (2 s) of the 17 frames after engage, each 1 kN up, written
    assert len(rig.writes) >= 5 and [w for w, _ in rig.writes] == [150e3 + 1e3 * (i + 1) for i in range(len(rig.writes))]
    log = store.setpoint_log("A-1")
    assert {r.name for r in log} == {"wob", "rotary_speed"} and len(log) == 2 * twin.proposals
    accepted = [r for r in log if r.accepted]
    assert len(accepted) == 2 * len(rig.writes) and all(r.actor == "auto-driller" for r in accepted)
    refused = [r for r in log if not r.accepted]
    assert not too_much.accepted and too_much.status == Status.REFUSED
    assert [r.actor for r in refused] == ["bob", "bob"] and "rig WOB limit" in refused[0].envelope_reason
    assert refused[0].value == 2 * scenario.rig.max_wob
    assert twin.summary().refused == 1 and rig.calls[-1] == "disengage"   # stop() tells the rig to hold


def test_stale_data_trips_the_watchdog_and_the_rig_is_told_to_hold(scenario):
    """No frame for longer than the data deadline (5 s of the process clock): the watchdog
    (polled every watch_period_s) disengages; nothing is written after."""
    async def run():
        store, clock, rig = open_store("sqlite:///:memory:"), FakeClock(), FakeRig()
        frames = _frames(scenario, 10, clock.t)
        twin = _twin(scenario, store, clock, rig, StepPolicy(), watch_period_s=0.01)
        await twin.start()
        await _feed(twin, frames[:4], clock)
        await twin.engage("alice")
        await _feed(twin, frames[4:8], clock)
        writes = len(rig.writes)
        clock.t += 4.9
        await asyncio.sleep(0.1)
        engaged_before = twin.engaged
        clock.t += 0.2
        await asyncio.sleep(0.1)
        await twin.stop()
        return store, rig, twin, writes, engaged_before

    store, rig, twin, writes, engaged_before = asyncio.run(run())
    assert engaged_before and not twin.engaged
    assert rig.calls[-1] == "disengage" and len(rig.writes) == writes
    stopped = [a for a in store.advisories("A-1") if a.code == "AUTODRILLER_STOPPED"]
    assert len(stopped) == 1 and "stale data" in stopped[0].message and stopped[0].severity == "alarm"


def test_a_write_the_rig_refuses_is_logged_refused_and_disengages(scenario):
    async def run():
        store, clock, rig = open_store("sqlite:///:memory:"), FakeClock(), FakeRig()
        frames = _frames(scenario, 10, clock.t)
        twin = _twin(scenario, store, clock, rig, StepPolicy())
        await twin.start()
        await _feed(twin, frames[:3], clock)
        await twin.engage("alice")
        rig.refuse = "BadInvalidState"
        await _feed(twin, frames[3:], clock)
        await twin.stop()
        return store, twin

    store, twin = asyncio.run(run())
    log = store.setpoint_log("A-1")
    assert log and not any(r.accepted for r in log)
    assert "the rig refused the write" in log[0].envelope_reason and "BadInvalidState" in log[0].envelope_reason
    assert not twin.engaged and any("rig refused" in a for a in twin.summary().alarms)


def test_repeated_refusals_raise_one_alarm(scenario):
    async def run():
        store, clock, rig = open_store("sqlite:///:memory:"), FakeClock(), FakeRig()
        frames = _frames(scenario, 20, clock.t)
        twin = _twin(scenario, store, clock, rig, StepPolicy(fixed=Command(2 * scenario.rig.max_wob, 15.0)))
        await twin.start()
        await _feed(twin, frames[:3], clock)
        await twin.engage("alice")
        await _feed(twin, frames[3:], clock)
        await twin.stop()
        return store, rig, twin

    store, rig, twin = asyncio.run(run())
    assert twin.refused >= 5 and rig.writes == []
    alarms = [a for a in store.advisories("A-1") if a.code == "ENVELOPE_REFUSING"]
    assert len(alarms) == 1 and alarms[0].severity == "alarm" and "rig WOB limit" in alarms[0].message
