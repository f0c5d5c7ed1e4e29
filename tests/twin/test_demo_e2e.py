"""`drilltwin demo`, shortened, end to end in a subprocess over real loopback sockets: the
virtual rig streams WITS0, the twin stores and derives, the auto-driller (static optimiser)
writes set points over OPC UA (Basic256Sha256, password user), the dashboard answers, and
the command exits 0 with its JSON summary. Bounded: every wait has a timeout."""

import json
import os
import re
import subprocess
import sys
import threading
import time

import httpx
import pytest

from drilltwin.cli.twin import DEMO_WELL, WEB_PASSWORD_ENV
from drilltwin.config import load_scenario
from drilltwin.io.store import open_store

CLI = ("from drilltwin.cli.common import cli; import drilltwin.cli.twin; cli()",)
DURATION_S = 4
TIMEOUT_S = 90
WEB_PASSWORD = "e2e dashboard password"


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    """Run the demo with the dashboard password from $DRILLTWIN_WEB_PASSWORD; while it runs, log
    in and GET / and /api/snapshot (once the auto-driller is engaged and the regime map is
    published) from its dashboard, and /api/snapshot without the token."""
    out = tmp_path_factory.mktemp("demo")
    cmd = [sys.executable, "-c", *CLI, "demo", "--duration", str(DURATION_S), "--policy", "static", "--speedup", "30", "--port", "0",
           "--out", str(out), "--json"]
    env = os.environ | {WEB_PASSWORD_ENV: WEB_PASSWORD}
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    stderr_lines, url = [], threading.Event()
    found = {}

    def read_stderr():
        for line in proc.stderr:
            stderr_lines.append(line)
            m = re.search(r"http://127\.0\.0\.1:\d+", line)
            if m and not url.is_set():
                found["url"] = m.group(0)
                url.set()

    reader = threading.Thread(target=read_stderr, daemon=True)
    reader.start()
    pages = {}
    try:
        assert url.wait(TIMEOUT_S), "the demo printed no dashboard URL:\n" + "".join(stderr_lines)
        deadline = time.monotonic() + DURATION_S + 30
        with httpx.Client(base_url=found["url"], timeout=5.0) as client:
            pages["anonymous"] = client.get("/api/snapshot")
            token = client.post("/api/login", json={"username": "driller", "password": WEB_PASSWORD}).json()["token"]
            client.headers["Authorization"] = f"Bearer {token}"
            while time.monotonic() < deadline:   # the dashboard starts before the rig has drilled anything
                snap = client.get("/api/snapshot")
                if snap.status_code == 200 and snap.json()["wells"]:
                    well = next(iter(snap.json()["wells"].values()))
                    if well["controller"] and well["controller"]["engaged"] and well["stability_map"]:
                        pages["snapshot"] = snap.json()
                        break
                time.sleep(0.2)
            pages["index"] = client.get("/")
        stdout, _ = proc.communicate(timeout=TIMEOUT_S)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(10)
    reader.join(5)
    return proc.returncode, stdout, "".join(stderr_lines), pages, out


def test_demo_exits_0_with_its_summary(demo):
    code, stdout, stderr, _, _ = demo
    assert code == 0, stderr
    summary = json.loads(stdout)
    assert summary["ended"] == "duration reached"
    assert summary["frames"] > 30 and summary["metres_drilled"] > 0
    assert summary["accepted"] >= 3 and summary["alarms"] == []
    assert summary["rig_time_s"] >= 0.8 * DURATION_S * 30


def test_set_points_were_written_over_opc_ua_and_the_rig_moved(demo):
    _, stdout, _, _, out = demo
    summary = json.loads(stdout)
    rig = summary["rig"]
    start = (rig["initial_active_wob_n"], rig["initial_active_rotary_speed_rad_s"])
    end = (rig["final_active_wob_n"], rig["final_active_rotary_speed_rad_s"])
    assert end != start
    with open_store(f"sqlite:///{out / 'twin.db'}") as store:
        log = store.setpoint_log(summary["well"], accepted=True)
        assert log and {r.actor for r in log} == {"auto-driller"}
        last_wob = [r.value for r in log if r.name == "wob"][-1]
        codes = [a.code for a in store.advisories(summary["well"])]
        assert store.count(summary["well"]) == summary["acknowledged_samples"]
    assert last_wob == pytest.approx(end[0], rel=1e-9)     # the rig reached the last written set point
    assert "AUTODRILLER_ENGAGED" in codes


def test_the_dashboard_answered_while_the_demo_ran(demo):
    _, _, stderr, pages, _ = demo
    assert pages["index"].status_code == 200 and "<html" in pages["index"].text.lower()
    assert pages["anonymous"].status_code == 401                  # reading needs the log-in
    said = re.sub(r"[\s│]+", " ", stderr)                           # the table's cells, unwrapped
    assert f"log in as driller / ${WEB_PASSWORD_ENV} to view and act" in said and WEB_PASSWORD not in stderr
    snap = pages.get("snapshot")
    assert snap is not None, stderr
    well = next(iter(snap["wells"].values()))
    start = load_scenario(DEMO_WELL).simulation.start_depth
    assert well["latest"]["hole_depth"]["value"] > start and "mse" in well["latest"]
    assert well["controller"]["mode"] == "static" and well["setpoint"]["source"] == "auto-driller"
    smap = well["stability_map"]["map"]
    assert len(smap["regime"]) == len(smap["wob_n"]) > 1 and "stick-slip" in smap["regimes"]
