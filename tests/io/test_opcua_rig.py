"""The OPC UA rig-control server over real loopback sockets: address space and units, secure
writes (credentials, certificates, signed channels), writes through the rig's limits, the
envelope between a controller and the rig, the envelope and rig watchdogs, driller override.

One server per module (a secure session costs ~0.1-1 s); its asyncio loop runs in a thread and
every call into it is bounded by a timeout. Ports are ephemeral (port 0 on 127.0.0.1).
"""

import dataclasses
import math
import time

import pytest
from asyncua import Client, ua
from asyncua.crypto.security_policies import SecurityPolicyBasic256Sha256

from drilltwin.control.envelope import Command, EnvelopeLimits, SafetyEnvelope, Status
from drilltwin.io.opcua_rig import MEASUREMENTS, RigClient, RigServer, make_certificates
from drilltwin.twin import RigSettings, VirtualRig

USER, PASSWORD = "driller", "correct horse battery"
PERIOD = 0.05            # server update period [s]
HEARTBEAT = 1.0          # rig heartbeat timeout [s]


@pytest.fixture(scope="module")
def rig(scenario):
    return VirtualRig(scenario, RigSettings(seed=1))


@pytest.fixture(scope="module")
def server(loop, rig, certs):
    srv = RigServer(rig, certs, {USER: PASSWORD}, allow_anonymous_read=True, update_period_s=PERIOD,
                    heartbeat_timeout_s=HEARTBEAT)
    loop.run(srv.start())
    yield srv
    loop.run(srv.stop())


@pytest.fixture(scope="module")
def writer(loop, server, certs):
    client = RigClient(server.endpoint, username=USER, password=PASSWORD, certificates=certs)
    loop.run(client.connect())
    yield client
    loop.run(client.disconnect())


@pytest.fixture(autouse=True)
def fresh_rig_state(loop, server, rig):
    """Each test starts with the feed running and the auto-driller disengaged."""
    server.resume()
    loop.call(rig.disengage_auto_driller, "test start")
    yield
    server.resume()


def engage(loop, client):
    loop.run(client.heartbeat())
    loop.run(client.engage())


def control_step(loop, client, envelope, proposal):
    """One cycle of an auto-driller loop: read, ask the envelope, pass on only what it accepts."""
    frame = loop.run(client.read_frame())
    decision = envelope.check(proposal, time.time(), frame)
    if decision.accepted:
        loop.run(client.write_set_point(decision.command.wob_n, decision.command.rotary_speed_rad_s))
    elif decision.status in (Status.TRIPPED, Status.DISENGAGED):
        loop.run(client.disengage())
    return frame, decision


def test_address_space_names_units_and_limits(loop, writer, scenario):
    """D-WIS/OpenLab-style names; EngineeringUnits with the UNECE UnitId (OPC 10000-8 §5.6.3:
    the code's characters packed in bytes, "MTR" = 0x4D5452 = 5067858, "NEW" = 0x4E4557 =
    5129559); the rig limits are the scenario's."""
    async def inspect():
        setpoints = await writer.node("SetPoints.DesiredWOB").get_parent()
        names = {(await n.read_browse_name()).Name for n in await setpoints.get_children()}
        eu_depth = await (await writer.node("Measurements.BitDepth").get_child("0:EngineeringUnits")).read_value()
        eu_wob = await (await writer.node("SetPoints.DesiredWOB").get_child("0:EngineeringUnits")).read_value()
        description = await writer.node("Measurements.SurfaceWOB").read_description()
        limits = [await writer.node(f"Limits.{n}").read_value() for n in ("RigWOBMax", "RigTorqueMax")]
        return names, eu_depth, eu_wob, description, limits
    names, eu_depth, eu_wob, description, limits = loop.run(inspect())
    assert {"DesiredWOB", "SurfaceRPM", "WOBLimitHigh", "SurfaceRPMLimitHigh", "TorqueLimitHigh",
            "AutoDrillerEnabled", "Heartbeat"} <= names
    assert (eu_depth.UnitId, eu_depth.DisplayName.Text) == (5067858, "m")
    assert (eu_wob.UnitId, eu_wob.DisplayName.Text) == (5129559, "N")
    assert "[N]" in description.Text
    assert limits == pytest.approx([scenario.rig.max_wob, scenario.rig.max_torque])


def test_frames_arrive_in_si_with_fresh_timestamps(loop, writer, rig):
    """Standpipe pressure within 5σ of the rig's (noise 0.1 MPa); time stamps within 1 s of now."""
    frame = loop.run(writer.read_frame())
    assert abs(frame.time_s - time.time()) < 1.0
    assert frame.values["standpipe_pressure"] == pytest.approx(rig.hydraulics.total_pa, abs=5e5)
    assert 1989.0 < frame.values["bit_depth"] < 2010.0


def test_dropped_values_are_absent_from_the_frame_never_zero(loop, writer, rig):
    """With 90 % dropouts the server marks missing values BadSensorFailure and the client's
    frame leaves them out; no value becomes 0."""
    settings = rig.settings
    loop.call(setattr, rig, "settings", dataclasses.replace(settings, dropout_probability=0.9))
    try:
        time.sleep(3 * PERIOD)
        frame = loop.run(writer.read_frame())
        missing = sorted(set(MEASUREMENTS.values()) - set(frame.values))
        node = next(name for name, channel in MEASUREMENTS.items() if channel == missing[0])
        status = loop.run(writer.node(f"Measurements.{node}").read_data_value(raise_on_bad_status=False)).StatusCode
    finally:
        loop.call(setattr, rig, "settings", settings)
    assert missing
    assert status.value == ua.StatusCodes.BadSensorFailure
    assert all(value != 0.0 for value in frame.values.values())


def test_a_sign_only_channel_is_not_offered(loop, server, certs):
    """A Sign-only channel carries the password of a user-name token readable on the wire, so the
    server offers none: a client that forces one (real asyncua, right certificates) cannot even
    open the channel, and RigClient has no such mode."""
    async def forced_sign():
        client = Client(server.endpoint, timeout=3)
        await client.set_security(SecurityPolicyBasic256Sha256, certificate=str(certs.client_cert),
                                  private_key=str(certs.client_key), server_certificate=str(certs.server_cert),
                                  mode=ua.MessageSecurityMode.Sign)
        client.set_user(USER)
        client.set_password(PASSWORD)
        await client.connect()
        await client.disconnect()
    endpoints = loop.run(_endpoint_modes(server.endpoint))
    assert ua.MessageSecurityMode.Sign not in endpoints and ua.MessageSecurityMode.SignAndEncrypt in endpoints
    with pytest.raises((TimeoutError, ConnectionError, ua.UaError)):   # asyncua: no answer, a timeout
        loop.run(forced_sign())
    with pytest.raises(ValueError, match="mode = 'Sign'"):
        RigClient(server.endpoint, username=USER, password=PASSWORD, certificates=certs, mode="Sign")


async def _endpoint_modes(endpoint):
    """The security modes a server's endpoints offer (a discovery request over a None channel)."""
    client = Client(endpoint, timeout=3)
    return {e.SecurityMode for e in await client.connect_and_get_server_endpoints()}


def test_out_of_envelope_proposal_is_refused_logged_and_the_rig_unchanged(loop, writer, server, scenario, caplog):
    engage(loop, writer)
    before = loop.run(writer.status())
    envelope = SafetyEnvelope(EnvelopeLimits.from_scenario(scenario),
                              Command(before.target_wob_n, before.target_rotary_speed_rad_s), now=time.time() - 1.0)
    _, decision = control_step(loop, writer, envelope, Command(400e3, before.target_rotary_speed_rad_s))
    assert decision.status is Status.REFUSED
    assert any("rig WOB limit" in r and "WOB 400 kN above 300 kN" in r for r in decision.reasons)
    assert "refused" in caplog.text
    after = loop.run(writer.status())
    assert after.target_wob_n == before.target_wob_n
    assert after.target_rotary_speed_rad_s == before.target_rotary_speed_rad_s
    # the same value written past the envelope meets the rig's own limit
    with pytest.raises(ua.uaerrors.BadOutOfRange):
        loop.run(writer.write_set_point(wob_n=400e3))
    assert "DesiredWOB = 400000.0" in server.refusals[-1]
    assert loop.run(writer.status()).target_wob_n == before.target_wob_n
    # a proposal inside the envelope reaches the rig
    inside = Command(before.target_wob_n + 5e3, before.target_rotary_speed_rad_s)
    _, decision = control_step(loop, writer, envelope, inside)
    assert decision.accepted
    assert loop.run(writer.status()).target_wob_n == pytest.approx(before.target_wob_n + 5e3)


def test_writes_go_through_the_rig_ramp_and_operator_limits(loop, writer, rig):
    """After a 150 → 180 kN step the active set point rises at most the rig's WOB ramp (the
    scenario's rig.wob_ramp) per simulated second."""
    loop.call(rig.set_point, 150e3, 15.0)
    engage(loop, writer)
    start = loop.run(writer.status())
    loop.run(writer.write_set_point(wob_n=180e3))
    time.sleep(0.3)
    now = loop.run(writer.status())
    assert now.target_wob_n == 180e3
    assert start.active_wob_n < now.active_wob_n < 180e3
    ramp = rig.ramp_rates[0]
    assert now.active_wob_n - start.active_wob_n <= ramp * (now.simulation_time_s - start.simulation_time_s) + 1e-6
    loop.run(writer.set_limit_high("WOBLimitHigh", 200e3))
    with pytest.raises(ua.uaerrors.BadOutOfRange):
        loop.run(writer.write_set_point(wob_n=210e3))
    loop.run(writer.set_limit_high("WOBLimitHigh", 300e3))


def test_bad_credentials_are_refused_and_logged(loop, server, certs, caplog):
    for user, password in ((USER, "wrong password"), ("intruder", PASSWORD)):
        client = RigClient(server.endpoint, username=user, password=password, certificates=certs)
        with pytest.raises(ua.uaerrors.BadUserAccessDenied):
            loop.run(client.connect())
        assert f"login refused for user {user!r}" in server.refusals[-1]
    assert "login refused" in caplog.text


def test_anonymous_session_reads_but_cannot_write(loop, server, certs, rig):
    async def session():
        async with RigClient(server.endpoint, certificates=certs) as anonymous:
            frame = await anonymous.read_frame()
            with pytest.raises(ua.uaerrors.BadUserAccessDenied):
                await anonymous.write_set_point(wob_n=151e3)
            return frame
    target = rig.target
    assert "wob" in loop.run(session()).values
    assert rig.target == target
    assert "anonymous" in server.refusals[-1] and "WriteRequest" in server.refusals[-1]


def test_unsigned_session_reads_but_cannot_write(loop, server, rig, writer):
    """Anonymous over None; a password is not even taken there (tests/io/test_opcua_tokens.py)."""
    engage(loop, writer)

    async def session():
        async with RigClient(server.endpoint, mode="None") as unsigned:
            frame = await unsigned.read_frame()
            with pytest.raises(ua.uaerrors.BadUserAccessDenied):
                await unsigned.write_set_point(wob_n=152e3)
            return frame
    target = rig.target
    assert "wob" in loop.run(session()).values
    assert rig.target == target
    assert "unsigned (None)" in server.refusals[-1] and "anonymous" in server.refusals[-1]


def test_untrusted_client_certificate_is_refused(loop, server, certs, tmp_path):
    stranger = make_certificates(tmp_path)
    forged = dataclasses.replace(certs, client_cert=stranger.client_cert, client_key=stranger.client_key)
    client = RigClient(server.endpoint, username=USER, password=PASSWORD, certificates=forged)
    with pytest.raises(ua.uaerrors.BadCertificateUntrusted):
        loop.run(client.connect())


def test_unsigned_channel_not_offered_is_refused_everything(loop, rig, certs, monkeypatch):
    """Without allow_anonymous_read no None endpoint is offered; a client that ignores that and
    opens a None channel anyway (sending its password in plain text) is refused the login and
    may do nothing at all."""
    srv = RigServer(rig, certs, {USER: PASSWORD}, update_period_s=PERIOD)
    monkeypatch.setattr(Client, "find_endpoint", staticmethod(lambda endpoints, mode, uri: next(
        e for e in endpoints if e.SecurityMode == ua.MessageSecurityMode.SignAndEncrypt)))

    async def attack():
        async with srv:
            client = Client(srv.endpoint, timeout=3)
            await client.connect_socket()
            try:
                await client.send_hello()
                await client.open_secure_channel()
                await client.create_session()
                with pytest.raises(ua.uaerrors.BadIdentityTokenRejected):
                    await client.activate_session(username=USER, password=PASSWORD)
                idx = 2
                with pytest.raises(ua.uaerrors.BadUserAccessDenied):
                    await client.get_node(ua.NodeId("SetPoints.DesiredWOB", idx)).read_value()
                with pytest.raises(ua.uaerrors.BadUserAccessDenied):
                    await client.get_node(ua.NodeId("SetPoints.DesiredWOB", idx)).write_value(1.0)
            finally:
                client.disconnect_socket()
            return list(srv.refusals)
    refusals = loop.run(attack(), timeout_s=20.0)
    assert any("ReadRequest refused" in r and "unsigned (None)" in r for r in refusals)
    assert any("WriteRequest refused" in r for r in refusals)


def test_stale_data_stops_the_envelope_within_its_deadline(loop, writer, server, scenario, rig):
    """A 20 Hz control loop; the rig's feed hangs (server paused). The envelope passes commands
    while the newest data is at most 0.5 s old and refuses from the first check after that:
    measured from the newest published time stamp, the check before the trip was within the
    deadline and the trip beyond it (and well within 1 s). The rig is then told to hold."""
    deadline, loop_period = 0.5, 0.05
    engage(loop, writer)
    status = loop.run(writer.status())
    limits = dataclasses.replace(EnvelopeLimits.from_scenario(scenario), data_deadline_s=deadline,
                                 control_deadline_s=1.0)
    envelope = SafetyEnvelope(limits, Command(status.target_wob_n, status.target_rotary_speed_rad_s), time.time())
    proposal = envelope.last_safe
    newest, checks, t_end = 0.0, [], time.time() + 5.0
    for i in range(200):
        if i == 5:
            server.pause()
        loop.run(writer.heartbeat())
        frame, decision = control_step(loop, writer, envelope, proposal)
        newest = max(newest, frame.time_s)
        checks.append(time.time())
        if decision.status is Status.TRIPPED or time.time() > t_end:
            break
        assert decision.accepted
        time.sleep(loop_period)
    assert decision.status is Status.TRIPPED, "the envelope never tripped"
    before, latency = checks[-2] - newest, checks[-1] - newest
    print(f"stale-data watchdog: last pass {before:.3f} s, trip {latency:.3f} s after the newest sample "
          f"(deadline {deadline} s)")
    assert before <= deadline < latency < deadline + 0.5
    assert "stale data" in decision.reasons[0] and decision.hold
    assert envelope.check(proposal, time.time(), frame).status is Status.TRIPPED  # latched
    assert not rig.auto_driller_enabled
    assert rig.target == (envelope.last_safe.wob_n, envelope.last_safe.rotary_speed_rad_s)


def test_heartbeat_loss_makes_the_rig_hold(loop, writer, rig):
    """The client stops beating: after heartbeat_timeout_s (checked every update period; 0.5 s
    margin for a loaded machine) the rig disengages the auto-driller and keeps its set point."""
    engage(loop, writer)
    beat = time.monotonic()
    target = rig.target
    while rig.auto_driller_enabled and time.monotonic() - beat < 5.0:
        time.sleep(0.02)
    silence = time.monotonic() - beat
    print(f"rig heartbeat watchdog: disengaged after {silence:.3f} s (timeout {HEARTBEAT} s)")
    assert HEARTBEAT < silence <= HEARTBEAT + 0.5
    assert "heartbeat lost" in rig.disengage_reason
    assert rig.target == target
    assert loop.run(writer.status()).auto_driller_enabled is False


def test_driller_override_disengages_at_once(loop, writer, rig, scenario):
    engage(loop, writer)
    loop.call(rig.driller_override)
    with pytest.raises(ua.uaerrors.BadInvalidState):       # the very next remote write
        loop.run(writer.write_set_point(wob_n=151e3))
    assert "driller override" in rig.disengage_reason
    # the envelope's own override: the next proposal is not passed on and the rig is told to hold
    engage(loop, writer)
    status = loop.run(writer.status())
    envelope = SafetyEnvelope(EnvelopeLimits.from_scenario(scenario),
                              Command(status.target_wob_n, status.target_rotary_speed_rad_s), time.time())
    envelope.driller_override()
    _, decision = control_step(loop, writer, envelope, envelope.last_safe)
    assert decision.status is Status.DISENGAGED and not decision.accepted
    assert not rig.auto_driller_enabled
    assert math.isclose(rig.target[0], status.target_wob_n)
