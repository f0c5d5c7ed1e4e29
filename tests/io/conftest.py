"""Fixtures of the io tests: a real, private PostgreSQL server for the whole test session, and
`store_url`, which runs a test once on SQLite and once on PostgreSQL.

The server (drilltwin.io._pg_server.PrivatePostgres): `initdb` into a temporary directory,
`pg_ctl start` on 127.0.0.1 at a free port with fsync=on, a random password, stopped and
deleted at the end of the session; each test gets a schema of its own (its URL sets the
search_path). PostgreSQL refuses to run as root, so when the tests run as root the server runs
as the unprivileged user "drilltwin-pg" (or $DRILLTWIN_PG_USER), created with
`useradd --system` if it is missing.

Without the PostgreSQL server binaries (initdb, pg_ctl, postgres: Debian package `postgresql`)
the PostgreSQL cases are skipped, unless DRILLTWIN_REQUIRE_POSTGRES=1, which makes them fail.
"""

import itertools
import os
from pathlib import Path

import pytest

from drilltwin.config import load_scenario
from drilltwin.io._pg_server import PrivatePostgres, find_bindir
from drilltwin.io.opcua_rig import make_certificates

RIG_EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "thesis_8.5in.yaml"

_schemas = itertools.count()


SETTINGS = {"shared_buffers": "32MB", "max_connections": "40"}     # light: the machine is shared


def _bindir():
    """The PostgreSQL binaries, or skip (fail with DRILLTWIN_REQUIRE_POSTGRES=1) if absent."""
    bindir = find_bindir()
    if bindir is None:
        reason = ("PostgreSQL server binaries (initdb, pg_ctl, postgres) not found via $DRILLTWIN_PG_BINDIR, "
                  "pg_config --bindir or /usr/lib/postgresql/*/bin; install Debian's 'postgresql' package")
        if os.environ.get("DRILLTWIN_REQUIRE_POSTGRES") == "1":
            pytest.fail(reason + " (DRILLTWIN_REQUIRE_POSTGRES=1)")
        pytest.skip(reason)
    return bindir


@pytest.fixture(scope="session")
def postgres_server():
    """The session's server, shared by every PostgreSQL test that does not crash it."""
    with PrivatePostgres(_bindir(), settings=SETTINGS) as server:
        yield server


@pytest.fixture
def own_postgres_server():
    """A server for one test alone, which may kill it (see PrivatePostgres.kill)."""
    with PrivatePostgres(_bindir(), settings=SETTINGS) as server:
        yield server


@pytest.fixture(scope="session")
def postgres_database(postgres_server):
    """The name of the one test database on the session's server."""
    postgres_server.create_database("drilltwin_test")
    return "drilltwin_test"


@pytest.fixture
def postgres_url(postgres_server, postgres_database):
    """An empty namespace on the session's server: a fresh schema, set as the URL's search_path."""
    return postgres_server.create_schema(postgres_database, f"test_{next(_schemas)}")


@pytest.fixture(params=["sqlite", "postgresql"])
def store_url(request, tmp_path):
    """The URL of an empty store: a SQLite file in tmp_path, or a fresh PostgreSQL database."""
    if request.param == "sqlite":
        return f"sqlite:///{tmp_path / 'store.db'}"
    return request.getfixturevalue("postgres_url")


@pytest.fixture(scope="module")
def scenario():
    """The thesis case, the rig of the OPC UA tests (a test module may define its own)."""
    return load_scenario(RIG_EXAMPLE)


@pytest.fixture(scope="module")
def certs(tmp_path_factory):
    """A fresh PKI for the OPC UA server and client of a test module."""
    return make_certificates(tmp_path_factory.mktemp("pki"))
