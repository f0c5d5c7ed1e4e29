"""Dashboard log-in: users with salted scrypt password hashes, random expiring bearer tokens.

    config = AuthConfig(users={"driller": hash_password("...")})
    auth = Authenticator(config)
    session = auth.login("driller", "...", client="127.0.0.1")   # None when the name or password is wrong
    auth.user(session.token)                    # "driller", until token_ttl_s has passed

Log-ins are rate-limited by a token bucket per client address and per configured user name:
login_burst tries at once, then one more every login_refill_s; a try with an empty bucket,
the right password included, raises RateLimited (how long to wait) without checking it.

A stored hash reads "scrypt$<n>$<r>$<p>$<salt>$<key>" (salt and key in base64; hashlib.scrypt,
RFC 7914). Tokens are 32 random bytes from `secrets`, kept only as their SHA-256. Print a
hash for the configuration with `python -m drilltwin.web.auth`.
"""

from __future__ import annotations

import base64
import binascii
import getpass
import hashlib
import hmac
import math
import secrets
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

from pydantic import BaseModel, ConfigDict, Field, field_validator

SCRYPT_N, SCRYPT_R, SCRYPT_P = 2 ** 14, 8, 1
"""Default scrypt cost: 16 MiB of memory, about 0.1 s per hash."""

_KEY_BYTES, _SALT_BYTES = 32, 16
_MAX_MEMORY = 256 * 2 ** 20
"""Largest scrypt working memory a stored hash may ask for [bytes]."""


def _b64(data: bytes) -> str:
    return base64.b64encode(data).decode("ascii")


def _scrypt(password: str, salt: bytes, n: int, r: int, p: int, length: int) -> bytes:
    return hashlib.scrypt(password.encode("utf-8"), salt=salt, n=n, r=r, p=p, dklen=length, maxmem=_MAX_MEMORY)


def hash_password(password: str, *, salt: bytes | None = None, n: int = SCRYPT_N, r: int = SCRYPT_R,
                  p: int = SCRYPT_P) -> str:
    """The stored form of `password`: scrypt with a fresh 16-byte random salt (unless given)."""
    if not isinstance(password, str) or password == "":
        raise ValueError("password: must be a non-empty string")
    salt = secrets.token_bytes(_SALT_BYTES) if salt is None else salt
    return "$".join(("scrypt", str(n), str(r), str(p), _b64(salt), _b64(_scrypt(password, salt, n, r, p, _KEY_BYTES))))


def parse_hash(stored: str) -> tuple[int, int, int, bytes, bytes]:
    """(n, r, p, salt, key) of a stored hash; ValueError saying what is wrong with it."""
    parts = stored.split("$") if isinstance(stored, str) else []
    if len(parts) != 6 or parts[0] != "scrypt":
        raise ValueError("not a password hash of the form 'scrypt$n$r$p$salt$key' (make one with "
                         "`python -m drilltwin.web.auth`)")
    try:
        n, r, p = (int(x) for x in parts[1:4])
        salt, key = (base64.b64decode(x, validate=True) for x in parts[4:6])
    except (ValueError, binascii.Error) as exc:
        raise ValueError(f"unreadable scrypt parameters or base64 in the hash: {exc}") from None
    if n < 2 or n & (n - 1) or r < 1 or p < 1 or 128 * n * r * p > _MAX_MEMORY // 2:
        raise ValueError(f"scrypt n={n}, r={r}, p={p}: n must be a power of 2 >= 2, r and p >= 1, and "
                         f"128·n·r·p at most {_MAX_MEMORY // 2} bytes")
    if not salt or not key:
        raise ValueError("empty salt or key in the hash")
    return n, r, p, salt, key


def verify_password(password: str, stored: str) -> bool:
    """Whether `password` matches the stored hash (constant-time comparison)."""
    n, r, p, salt, key = parse_hash(stored)
    return hmac.compare_digest(_scrypt(password, salt, n, r, p, len(key)), key)


class AuthConfig(BaseModel):
    """users: user name → stored hash; anonymous_read: viewing without logging in, an explicit
    opt-in (acting always needs a log-in); token_ttl_s: how long a token is valid after log-in
    [s]; login_burst: failed log-ins allowed at once per client address and per user name;
    login_refill_s: then one more try per this many seconds [s]."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    users: dict[str, str] = Field(default_factory=dict)
    anonymous_read: bool = False
    token_ttl_s: float = Field(8 * 3600.0, gt=0, le=7 * 24 * 3600.0, allow_inf_nan=False)
    login_burst: int = Field(5, ge=1, le=1000)
    login_refill_s: float = Field(12.0, gt=0, le=3600.0, allow_inf_nan=False)

    @field_validator("users")
    @classmethod
    def _valid_hashes(cls, users: dict[str, str]) -> dict[str, str]:
        for name, stored in users.items():
            if not name.strip():
                raise ValueError(f"users: user name {name!r} is blank")
            try:
                parse_hash(stored)
            except ValueError as exc:
                raise ValueError(f"users[{name!r}]: {exc}") from None
        return users


@dataclass(frozen=True)
class Session:
    """A successful log-in: the bearer token, the user, and its lifetime [s]."""

    token: str
    user: str
    ttl_s: float


class RateLimited(Exception):
    """Too many failed log-ins: retry_after_s [s] until the next try is let through."""

    def __init__(self, retry_after_s: float):
        super().__init__(f"too many failed log-ins: try again in {math.ceil(retry_after_s)} s")
        self.retry_after_s = retry_after_s


_MAX_BUCKETS = 1024
"""Buckets kept before the full ones (nobody failed lately) are dropped."""


def _digest(token: str) -> str:
    return hashlib.sha256(token.encode("utf-8")).hexdigest()


class Authenticator:
    """Checks passwords against an AuthConfig and keeps the live tokens (thread-safe).
    clock: a monotonic time [s] for expiry."""

    def __init__(self, config: AuthConfig, clock: Callable[[], float] = time.monotonic):
        self.config, self._clock = config, clock
        self._lock = threading.Lock()
        self._sessions: dict[str, tuple[str, float]] = {}
        self._buckets: dict[tuple[str, str], tuple[float, float]] = {}   # key → (tries left, when)
        # unknown users cost a hash too, at the cost of the configured ones
        n, r, p = parse_hash(next(iter(config.users.values())))[:3] if config.users else (SCRYPT_N, SCRYPT_R, SCRYPT_P)
        self._decoy = hash_password(secrets.token_hex(16), n=n, r=r, p=p)

    def login(self, username: str, password: str, client: str = "unknown") -> Session | None:
        """A new session, or None for an unknown user or a wrong password (same cost either way);
        RateLimited when `client` (its address) or `username` has failed too often lately."""
        stored = self.config.users.get(username)
        keys = [("client", client)] + ([("user", username)] if stored is not None else [])
        self._take(keys)
        matches = verify_password(password, self._decoy if stored is None else stored)
        if stored is None or not matches:
            return None
        self._refund(keys)
        token = secrets.token_urlsafe(32)
        with self._lock:
            self._sessions[_digest(token)] = (username, self._clock() + self.config.token_ttl_s)
        return Session(token, username, self.config.token_ttl_s)

    def _level(self, key: tuple[str, str], now: float) -> float:
        tries, then = self._buckets.get(key, (self.config.login_burst, now))
        return min(self.config.login_burst, tries + (now - then) / self.config.login_refill_s)

    def _take(self, keys: list[tuple[str, str]]) -> None:
        """Take a try from each bucket up front (parallel tries cannot overdraw), or RateLimited."""
        now = self._clock()
        with self._lock:
            levels = [self._level(key, now) for key in keys]
            if min(levels) < 1:
                raise RateLimited(max((1 - level) * self.config.login_refill_s for level in levels))
            for key, level in zip(keys, levels):
                self._buckets[key] = (level - 1, now)
            if len(self._buckets) > _MAX_BUCKETS:
                for key in [k for k in self._buckets if self._level(k, now) >= self.config.login_burst]:
                    del self._buckets[key]

    def _refund(self, keys: list[tuple[str, str]]) -> None:
        """Give back the tries of a successful log-in."""
        now = self._clock()
        with self._lock:
            for key in keys:
                self._buckets[key] = (min(self.config.login_burst, self._level(key, now) + 1), now)

    def user(self, token: str | None) -> str | None:
        """The user of a live token; None for no token, an unknown one or an expired one."""
        if not token:
            return None
        now = self._clock()
        with self._lock:
            for key in [k for k, (_, expires) in self._sessions.items() if expires <= now]:
                del self._sessions[key]
            entry = self._sessions.get(_digest(token))
        return entry[0] if entry else None

    def logout(self, token: str) -> bool:
        """Revoke a token; whether it was live."""
        with self._lock:
            return self._sessions.pop(_digest(token), None) is not None


if __name__ == "__main__":
    print(hash_password(getpass.getpass("password to hash: ")))
