"""Files that hold secrets or the well's data are not readable by other users: private keys are
created 0600 (never written first and chmod-ed after: an audit hook watches for that), the
PKI folder 0700, the SQLite store and its WAL 0600, output folders 0750. Run under umask 0,
the most permissive, so that only the code's own modes count.
"""

import asyncio
import os
import stat
import sys
from pathlib import Path

import pytest

from drilltwin.config import load_scenario
from drilltwin.io.channels import Frame
from drilltwin.io.opcua_rig import make_certificates
from drilltwin.io.store import open_store
from drilltwin.live import DemoOptions, demo_twin

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "thesis_8.5in.yaml"
_chmods: list[tuple[str, int]] = []      # (path, mode) of os.chmod calls on paths, while recording
_recording = [False]


def _audit(event, args):
    if _recording[0] and event == "os.chmod" and isinstance(args[0], (str, bytes, os.PathLike)):
        _chmods.append((os.fsdecode(args[0]), args[1]))


sys.addaudithook(_audit)


def mode(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


@pytest.fixture
def open_umask():
    old = os.umask(0)
    yield
    os.umask(old)


def test_private_keys_are_created_0600_without_a_chmod_window(tmp_path, open_umask):
    pki = tmp_path / "pki"
    make_certificates(pki).server_key.chmod(0o644)     # an old key made readable: replaced, mode and all
    assert mode(pki) == 0o700 and mode(pki / "trusted_clients") == 0o700
    _chmods.clear()
    _recording[0] = True
    try:
        certs = make_certificates(tmp_path / "pki")
    finally:
        _recording[0] = False
    for key in (certs.server_key, certs.client_key):
        assert mode(key) == 0o600, key
        assert b"PRIVATE KEY" in key.read_bytes()
    assert not [c for c in _chmods if c[0].endswith("_key.pem")], _chmods


def test_the_sqlite_store_and_its_wal_are_0600(tmp_path, open_umask):
    path = tmp_path / "twin.db"
    store = open_store(f"sqlite:///{path}")
    try:
        store.add_well("A-1")
        store.append("A-1", [Frame(1.7e9, {"wob": 150e3})])
        assert store.flush() == 1
        files = [p for p in tmp_path.iterdir() if p.name.startswith("twin.db")]
        assert path in files
        assert {p.name: mode(p) for p in files} == {p.name: 0o600 for p in files}
    finally:
        store.close()


def test_the_demo_out_folder_is_not_world_readable(tmp_path, open_umask):
    """The demo makes its folder (store, certificates) before it looks at the policy: an
    unknown policy stops it right after, cheaply."""
    out = tmp_path / "demo"

    async def start():
        async with demo_twin(load_scenario(EXAMPLE), DemoOptions(out=out, policy="no-such-policy")):
            pass
    with pytest.raises(ValueError, match="no-such-policy"):
        asyncio.run(asyncio.wait_for(start(), 60.0))
    assert mode(out) == 0o750


def test_an_output_folder_and_its_new_parents_are_0750(tmp_path, open_umask):
    """Every command's out folder (output_folder): the folder and each parent it creates are not
    world-readable; a folder that exists keeps its mode; a file in the way is a clear error."""
    from drilltwin.io.folders import output_folder

    (tmp_path / "kept").mkdir(mode=0o755)
    made = output_folder(tmp_path / "kept" / "out" / "replay-f7")
    assert mode(made) == 0o750 and mode(made.parent) == 0o750 and mode(tmp_path / "kept") == 0o755
    (tmp_path / "a_file").write_text("")
    with pytest.raises(NotADirectoryError, match="not a folder"):
        output_folder(tmp_path / "a_file")


def test_an_out_that_is_a_file_is_a_one_line_error(tmp_path):
    """`simulate --out FILE`: exit 2 and one line naming the path, not a NotADirectoryError traceback."""
    from typer.testing import CliRunner

    from drilltwin.cli import app

    taken = tmp_path / "taken"
    taken.write_text("a file, not a folder")
    result = CliRunner().invoke(app, ["simulate", "--duration", "0.5 s", "--out", str(taken)])
    assert result.exit_code == 2, result.output
    assert f"error: {taken}: the output folder exists and is not a folder" in " ".join(result.output.split())
    assert "Traceback" not in result.output
