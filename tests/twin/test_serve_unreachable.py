"""Issue 14: `drilltwin serve` against a WITS0 feed nobody listens on said nothing for 25 s and
reported 0 feed gaps. It must say so within seconds and count the outage as a gap.

serve runs as a subprocess (--json, --duration 6 s) against a loopback port that is closed."""

import json
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
CLI = "from drilltwin.cli.common import cli; import drilltwin.cli.twin; cli()"
SAY_SO_WITHIN_S = 5.0


def _closed_port():
    with socket.socket() as s:                  # a free port with nobody listening
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_serve_against_an_unreachable_feed_says_so_within_seconds_and_counts_a_gap(tmp_path):
    port = _closed_port()
    cmd = [sys.executable, "-c", CLI, "serve", "--wits", f"127.0.0.1:{port}", "--store",
           f"sqlite:///{tmp_path / 'twin.db'}", "--name", "U-1", "--no-web", "--json", "--duration", "6",
           "--well", str(EXAMPLES / "thesis_layers.yaml")]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    events, seen = [], {}
    watchdog = threading.Timer(60.0, proc.kill)
    watchdog.start()
    try:
        for line in proc.stdout:               # bounded: serve stops after --duration, the watchdog kills it
            events.append(json.loads(line))
            seen.setdefault(events[-1]["event"], time.monotonic())
        _, err = proc.communicate(timeout=60)
    finally:
        watchdog.cancel()
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0, err
    assert [e["event"] for e in events][:2] == ["started", "feed_lost"], events
    assert seen["feed_lost"] - seen["started"] < SAY_SO_WITHIN_S
    lost = events[1]
    assert lost["feed"] == f"127.0.0.1:{port}" and "refused" in lost["reason"].lower()
    summary = events[-1]
    assert summary["event"] == "summary" and summary["feed_gaps"] == 1 and summary["frames"] == 0
    assert summary["advisories"].get("FEED_LOST") == 1
    assert f"data feed 127.0.0.1:{port} lost" in err
