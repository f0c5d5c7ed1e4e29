"""Security pieces of the OPC UA rig server: certificates made at run time, password users and
the access rules (who may read, who may write, over which channel).

Certificates: self-signed RSA-2048/SHA-256 application certificates (OPC 10000-6 §6.2.2) made
with `cryptography` through asyncua.crypto.cert_gen, one for the server and one for the client,
written as PEM key + DER certificate; the client's certificate is placed in the server's trust
directory, and the client pins the server's.

Passwords are kept only as salted PBKDF2-HMAC-SHA256 hashes and compared in constant time.

Rules: a password login is taken only over an encrypted channel (SignAndEncrypt; the server offers
no Sign-only channel): over a None channel a user-name token is refused before its password is looked at, right or wrong
alike; a write needs such a login; anonymous users may only read, browse and subscribe; an
unsigned (None) channel may only read, and only if the server allows it (else it may do nothing).
"""

from __future__ import annotations

import hashlib
import hmac
import ipaddress
import logging
import os
import socket
from collections import deque
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

from asyncua import Server, ua
from asyncua.common.utils import ServiceError
from asyncua.crypto import cert_gen
from asyncua.crypto.security_policies import SecurityPolicyFactory, SecurityPolicyNone
from asyncua.crypto.permission_rules import USER_TYPES, PermissionRuleset, User, UserRole
from cryptography import x509
from cryptography.hazmat.primitives.serialization import Encoding
from cryptography.x509.oid import ExtendedKeyUsageOID

log = logging.getLogger("drilltwin.io.opcua_rig")

SERVER_URI = "urn:drilltwin:virtual-rig:server"
CLIENT_URI = "urn:drilltwin:virtual-rig:client"
_ITERATIONS = 100_000
_WRITE = ua.NodeId(ua.ObjectIds.WriteRequest_Encoding_DefaultBinary)
_CALL = ua.NodeId(ua.ObjectIds.CallRequest_Encoding_DefaultBinary)
_READ_TYPES = frozenset(ua.NodeId(i) for i in USER_TYPES) - {_WRITE, _CALL}


@dataclass(frozen=True)
class RigCertificates:
    """Paths of the server's and the client's key (PEM) and certificate (DER), and of the
    server's directory of trusted client certificates."""

    server_cert: Path
    server_key: Path
    client_cert: Path
    client_key: Path
    trusted_clients: Path


def _write_private(path: Path, data: bytes) -> None:
    """Write `data` to a new file at `path` created with mode 0600 (an old file is removed
    first, so that neither its mode nor a symbolic link there is reused)."""
    path.unlink(missing_ok=True)
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0), 0o600)
    with os.fdopen(fd, "wb") as f:
        f.write(data)


def _write_pair(directory: Path, name: str, uri: str, usage: x509.ObjectIdentifier, days: int) -> tuple[Path, Path]:
    key = cert_gen.generate_private_key()
    hosts = dict.fromkeys(("localhost", socket.gethostname()))
    names = [x509.UniformResourceIdentifier(uri), *map(x509.DNSName, hosts),
             x509.IPAddress(ipaddress.ip_address("127.0.0.1"))]
    cert = cert_gen.generate_self_signed_app_certificate(key, uri, {"organizationName": "drilltwin"}, names,
                                                         extended=[usage], days=days)
    key_path, cert_path = directory / f"{name}_key.pem", directory / f"{name}_cert.der"
    _write_private(key_path, cert_gen.dump_private_key_as_pem(key))
    cert_path.write_bytes(cert.public_bytes(Encoding.DER))
    return cert_path, key_path


def make_certificates(directory: Path, days: int = 30) -> RigCertificates:
    """Make a server and a client certificate valid for `days` in `directory` (created 0700 if
    missing; existing files are replaced; keys are created 0600) and trust the client's on the
    server."""
    if not 1 <= days <= 3650:
        raise ValueError(f"days = {days!r}: valid range 1 <= days <= 3650")
    directory = Path(directory)
    trusted = directory / "trusted_clients"
    directory.mkdir(mode=0o700, parents=True, exist_ok=True)
    trusted.mkdir(mode=0o700, exist_ok=True)
    server_cert, server_key = _write_pair(directory, "server", SERVER_URI, ExtendedKeyUsageOID.SERVER_AUTH, days)
    client_cert, client_key = _write_pair(directory, "client", CLIENT_URI, ExtendedKeyUsageOID.CLIENT_AUTH, days)
    (trusted / client_cert.name).write_bytes(client_cert.read_bytes())
    return RigCertificates(server_cert, server_key, client_cert, client_key, trusted)


def _hash(password: str, salt: bytes) -> bytes:
    return hashlib.pbkdf2_hmac("sha256", password.encode("utf-8"), salt, _ITERATIONS)


class PasswordUsers:
    """asyncua user manager: named users with passwords may write; anonymous users may read
    only if allowed. A user name over a channel without a client certificate (a None channel,
    see _NoneChannel) is refused with BadIdentityTokenRejected before any password check.
    Refused logins are logged and appended to `refusals`."""

    def __init__(self, users: Mapping[str, str], allow_anonymous: bool, refusals: deque[str]):
        if not users:
            raise ValueError("users: at least one username/password is needed to write set points")
        self._hashes = {}
        for name, password in users.items():
            if not name or len(password) < 8:
                raise ValueError(f"user {name!r}: a non-empty name and a password of at least 8 characters are needed")
            salt = os.urandom(16)
            self._hashes[name] = (salt, _hash(password, salt))
        self.allow_anonymous, self.refusals = allow_anonymous, refusals

    def get_user(self, iserver, username: str | None = None, password: str | None = None,
                 certificate=None) -> User | None:
        if username is None:
            if self.allow_anonymous:
                return User(role=UserRole.Anonymous)
            return self._refuse("anonymous login refused: this server needs a username and password")
        if not certificate:
            self._refuse(f"login refused for user {username!r}: a password is taken only over an encrypted "
                         "channel (SignAndEncrypt); this channel has security None")
            raise ServiceError(ua.StatusCodes.BadIdentityTokenRejected)
        record = self._hashes.get(username)
        if record is None or password is None or not hmac.compare_digest(_hash(password, record[0]), record[1]):
            return self._refuse(f"login refused for user {username!r}: unknown user or wrong password")
        return User(role=UserRole.User, name=username)

    def _refuse(self, message: str) -> None:
        log.warning("OPC UA %s", message)
        self.refusals.append(message)
        return None


class AccessRules(PermissionRuleset):
    """What the users of one kind of channel may do: read, browse and subscribe if
    `reads_allowed`; write if `writes_allowed` and logged in with a password. Refused requests
    are logged and kept in `refusals`."""

    def __init__(self, reads_allowed: bool, writes_allowed: bool, channel: str, refusals: deque[str]):
        self.reads_allowed, self.writes_allowed = reads_allowed, writes_allowed
        self.channel, self.refusals = channel, refusals

    def check_validity(self, user: User, action_type_id: ua.NodeId, body) -> bool:
        if action_type_id in _READ_TYPES:
            if self.reads_allowed and user.role in (UserRole.User, UserRole.Anonymous):
                return True
            why = "this server offers no access on such a channel"
        elif action_type_id == _WRITE:
            if self.writes_allowed and user.role == UserRole.User:
                return True
            why = ("writes need a password login" if self.writes_allowed
                   else "writes need an encrypted channel (SignAndEncrypt)")
        else:
            why = "not allowed to remote clients"
        who = f"user {user.name!r}" if user.name else "an anonymous user"
        request = ua.ObjectIdNames.get(action_type_id.Identifier, str(action_type_id))
        request = request.removesuffix("_Encoding_DefaultBinary")
        message = f"{request} refused for {who} on the {self.channel} channel: {why}"
        log.warning("OPC UA %s", message)
        self.refusals.append(message)
        return False


class _NoneChannel(SecurityPolicyNone):
    """Security policy None that keeps no peer certificate: a None channel authenticates no
    application, whatever certificate its opening message carries, so that PasswordUsers sees
    none there."""

    def __init__(self, peer_cert=None, *args, **kwargs):
        super().__init__(None, *args, **kwargs)


class UAServer(Server):
    """asyncua's Server with the access rules of each channel's security mode.

    asyncua gives one rule set to every endpoint, and a channel with security policy None that
    no endpoint offers still opens, with no rules at all; here every None channel gets
    `unsigned` (and no peer certificate: _NoneChannel) and every signed one `signed`."""

    def __init__(self, signed: AccessRules, unsigned: AccessRules):
        super().__init__()
        self._rules_signed, self._rules_unsigned = signed, unsigned

    async def _setup_server_nodes(self) -> None:
        await super()._setup_server_nodes()
        none = ua.MessageSecurityMode.None_
        if not any(factory.mode == none for factory in self._policies):
            self._policies.append(SecurityPolicyFactory(SecurityPolicyNone, none))
        for factory in self._policies:
            if factory.mode == none:
                factory.cls = _NoneChannel
            factory.permission_ruleset = self._rules_unsigned if factory.mode == none else self._rules_signed
