"""User-name tokens on the rig server over real loopback sockets: a password is taken only over
an encrypted channel. A real asyncua client that forces security None and sends a user name and
password (in plain text, or encrypted in the token) has its session activation refused, the
right password and a wrong one alike (same status, same logged refusal, no password check), so
a None channel is no password oracle; an encrypted channel still logs in and writes.
"""

import pytest
from asyncua import Client, ua
from asyncua.crypto.security_policies import SecurityPolicyNone

from drilltwin.io._opcua_security import _NoneChannel
from drilltwin.io.opcua_rig import RigClient, RigServer
from drilltwin.twin import RigSettings, VirtualRig

USER, PASSWORD = "driller", "correct horse battery"
WRONG = "wrong horse battery"


@pytest.fixture(scope="module")
def rig(scenario):
    return VirtualRig(scenario, RigSettings(seed=3))


@pytest.fixture(scope="module", params=[True, False], ids=["none-offered", "none-not-offered"])
def server(request, loop, rig, certs):
    """With allow_anonymous_read the server offers a None endpoint; without, a None channel
    still opens (asyncua) and must take no password either."""
    srv = RigServer(rig, certs, {USER: PASSWORD}, allow_anonymous_read=request.param, update_period_s=0.05)
    loop.run(srv.start())
    yield srv
    loop.run(srv.stop())


def _pick(plain):
    """find_endpoint replacement: a None channel, whose user-token policy comes from the
    SignAndEncrypt endpoint (the client then sends the password in plain text) if `plain`, else
    from the None endpoint (the client encrypts the password in the token)."""
    def find(endpoints, _mode, _uri):
        wanted = ua.MessageSecurityMode.SignAndEncrypt if plain else ua.MessageSecurityMode.None_
        return next(e for e in endpoints if e.SecurityMode == wanted)
    return find


async def _activate_over_none(endpoint, password):
    """Open a None channel by hand and activate a session with USER/password; the status of
    the refusal (None if activated) and whether a read then worked."""
    client = Client(endpoint, timeout=3)
    client.set_user(USER)
    client.set_password(password)
    await client.connect_socket()
    try:
        await client.send_hello()
        await client.open_secure_channel()
        await client.create_session()
        try:
            await client.activate_session(username=USER, password=password)
        except ua.UaStatusCodeError as exc:
            status = exc.code
        else:
            status = None
        try:
            await client.get_node(ua.NodeId(ua.ObjectIds.Server_ServerStatus_State)).read_value()
            read = True
        except ua.UaStatusCodeError:
            read = False
        return status, read
    finally:
        client.disconnect_socket()


@pytest.mark.parametrize("server, plain", [(True, True), (True, False), (False, True)], indirect=["server"],
                         ids=["none-offered-plaintext", "none-offered-token-encrypted", "none-not-offered-plaintext"])
def test_a_password_over_a_none_channel_is_refused_right_or_wrong(loop, server, monkeypatch, plain):
    monkeypatch.setattr(Client, "find_endpoint", staticmethod(_pick(plain)))
    outcomes, refusals = [], []
    for password in (PASSWORD, WRONG):
        before = len(server.refusals)
        outcomes.append(loop.run(_activate_over_none(server.endpoint, password), timeout_s=20.0))
        refusals.append([r for r in list(server.refusals)[before:] if "login refused" in r])
    (right_status, right_read), (wrong_status, wrong_read) = outcomes
    assert right_status == ua.StatusCodes.BadIdentityTokenRejected
    assert wrong_status == right_status                 # no oracle: the same answer
    assert not right_read and not wrong_read            # no session: nothing at all
    assert refusals[0] == refusals[1] and len(refusals[0]) == 1
    assert "security None" in refusals[0][0] and "wrong password" not in refusals[0][0]


def test_rig_client_refuses_a_password_without_a_signed_channel():
    with pytest.raises(ValueError, match=r"mode = 'None'.*password.*SignAndEncrypt"):
        RigClient("opc.tcp://127.0.0.1:4840/x", username=USER, password=PASSWORD, mode="None")


def test_an_encrypted_channel_still_logs_in_and_writes(loop, server, certs, rig):
    async def session():
        async with RigClient(server.endpoint, username=USER, password=PASSWORD, certificates=certs) as writer:
            await writer.set_limit_high("TorqueLimitHigh", 38e3)
            return rig.limit_high["torque"]
    assert loop.run(session()) == 38e3
    wrong = RigClient(server.endpoint, username=USER, password=WRONG, certificates=certs)
    with pytest.raises(ua.uaerrors.BadUserAccessDenied):
        loop.run(wrong.connect())


def test_a_none_channel_keeps_no_client_certificate(certs):
    """A client may put any certificate in the opening message of a None channel; asyncua would
    keep it as the channel's peer, and the user manager would take it for a signed channel."""
    der = certs.client_cert.read_bytes()
    assert SecurityPolicyNone(der).peer_certificate == der
    assert not _NoneChannel(der).peer_certificate
