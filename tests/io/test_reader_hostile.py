"""Hostile input to the log readers and the commands that read logs: one line of error, exit
status 2, never a traceback or a hang. The commands run as child processes (python -m
drilltwin) under a timeout, so that a hang fails the test instead of stalling the suite.
"""

import os
import subprocess
import sys
import time
from pathlib import Path

import lasio
import numpy as np
import pytest

from drilltwin.estimate.es_diagram import fit_by_depth
from drilltwin.io.read import read_log

TIMEOUT_S = 60.0          # a command that reads a hostile log must fail well within this
LONG = 140_000            # characters: beyond the csv module's 131,072-character field limit
HEADER = "MD (m),WOB (kN),Torque (kN.m),ROP (m/h),RPM,Bit Size (in)"


def run_cli(*args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "COLUMNS": "2000"}          # rich wraps at the terminal width otherwise
    return subprocess.run([sys.executable, "-m", "drilltwin", *args], capture_output=True, text=True,
                          timeout=TIMEOUT_S, env=env)


def refused_in_one_line(res: subprocess.CompletedProcess, *parts: str) -> str:
    lines = [line for line in (res.stdout + res.stderr).splitlines() if line.strip()]
    assert res.returncode == 2, res.stderr[-3000:]
    assert "Traceback" not in res.stderr and len(lines) == 1, res.stderr[-3000:]
    assert lines[0].startswith("error:") and all(p in lines[0] for p in parts), lines[0]
    return lines[0]


def csv_log(path: Path, long_row: int | None = None) -> Path:
    rows = [HEADER] + [f"{1000 + 0.5 * i},{100 + i % 7},{10 + i % 5},{20 + i % 3},120,8.5" for i in range(40)]
    if long_row is not None:
        rows[long_row] = f"1001.25,{'1' * LONG},10,20,120,8.5"
    path.write_text("\n".join(rows) + "\n")
    return path


def las_log(path: Path, cell: str = "5", curves=("DEPT.M", "WOB.KN", "ROP.M/H")) -> Path:
    head = "~Version\nVERS. 2.0:\nWRAP. NO:\n~Well\nNULL. -999.25:\n~Curve\n"
    data = "\n".join(" ".join([f"{1000 + i}"] + [cell if i == 1 else "7"] * (len(curves) - 1)) for i in range(5))
    path.write_text(head + "".join(f"{c} :\n" for c in curves) + "~A\n" + data + "\n")
    return path


def calibrate_args(log: Path, out: Path) -> list[str]:
    return ["calibrate", str(log), "--protocol", "continuous", "--model", "mean", "--out", str(out)]


COMMANDS = {
    "replay": lambda log, out: ["replay", str(log), "--out", str(out)],
    "estimate": lambda log, out: ["estimate", str(log), "--out", str(out)],
    "calibrate": calibrate_args,
}


@pytest.mark.parametrize("command", COMMANDS)
def test_a_csv_line_longer_than_the_field_limit_is_one_line_of_error(tmp_path, command):
    log = csv_log(tmp_path / "long.csv", long_row=3)
    refused_in_one_line(run_cli(*COMMANDS[command](log, tmp_path / "out")), "long.csv", "line 4")


@pytest.mark.parametrize("command", COMMANDS)
def test_a_las_line_longer_than_the_limit_is_refused_without_hanging(tmp_path, command):
    log = las_log(tmp_path / "long.las", cell="1" * LONG)
    refused_in_one_line(run_cli(*COMMANDS[command](log, tmp_path / "out")), "long.las", "line 12",
                        "longer than")


def test_a_long_number_in_a_las_file_is_refused_at_once(tmp_path):
    """30,000 digits: lasio's run-on substitutions took about 15 s on them (quadratic)."""
    path = las_log(tmp_path / "digits.las", cell="1" * 30_000)
    start = time.monotonic()
    with pytest.raises(ValueError, match=r"digits.las: line 12 holds a number longer than 32 digits and points"):
        read_log(path)
    assert time.monotonic() - start < 2.0


@pytest.mark.parametrize("well", ["/etc", "/dev/zero"])
def test_a_well_that_is_a_directory_or_a_device_is_one_line_of_error(tmp_path, well):
    log = csv_log(tmp_path / "ok.csv")
    refused_in_one_line(run_cli("replay", str(log), "--out", str(tmp_path / "out"), "--well", well), well)


def test_estimate_on_a_file_without_usable_rows_is_one_line_of_error(tmp_path):
    log = tmp_path / "idle.csv"
    log.write_text(HEADER + "\n" + "".join(f"{1000 + i},0,0,0,0,8.5\n" for i in range(30)))
    refused_in_one_line(run_cli("estimate", str(log), "--out", str(tmp_path / "out")), "idle.csv", "no usable rows")


@pytest.mark.parametrize("make", [lambda tmp: tmp, lambda tmp: Path("/dev/zero")], ids=["directory", "device"])
def test_a_log_path_that_is_not_a_regular_file_says_so(tmp_path, make):
    path = make(tmp_path)
    with pytest.raises(ValueError, match=rf"^{path}: not a regular file \((a directory|a device or pipe)\); "
                                         r"give the path of a CSV, LAS or WITSML log$"):
        read_log(path)


def test_a_missing_log_is_still_not_found(tmp_path):
    with pytest.raises(FileNotFoundError, match="log file not found"):
        read_log(tmp_path / "nothing.csv")


def test_a_las_curve_given_twice_is_refused_naming_it(tmp_path):
    """lasio renames repeated mnemonics WOB:1, WOB:2, which then map to nothing: the WOB would
    be lost without a word."""
    path = las_log(tmp_path / "twice.las", curves=("DEPT.M", "WOB.KN", "WOB.KN", "ROP.M/H"))
    assert [c.mnemonic for c in lasio.read(str(path)).curves][1:3] == ["WOB:1", "WOB:2"]
    with pytest.raises(ValueError, match=r"^\S*twice.las: curve 'WOB' appears twice in the ~Curve section "
                                         r"\(curves 2 and 3\); rename one of them"):
        read_log(path)


def test_fit_by_depth_without_points_is_a_value_error():
    with pytest.raises(ValueError, match=r"depth_m: no points; the E–S windows need at least min_points = 30"):
        fit_by_depth(np.array([]), np.array([]), np.array([]), 20.0)


def test_fit_by_depth_with_arrays_of_different_lengths_is_a_value_error():
    with pytest.raises(ValueError, match=r"depth_m, e_pa, s_pa: 3, 3 and 2 points; one per point each"):
        fit_by_depth(np.arange(3.0), np.ones(3), np.ones(2), 20.0)


def test_a_csv_channel_given_twice_under_the_same_name_is_refused(tmp_path):
    """WOB in kN and WOB in klbf: the first was read and the second dropped without a word."""
    path = tmp_path / "twice.csv"
    path.write_text("MD (m),WOB (kN),WOB (klbf)\n1000,100,22\n1001,101,23\n")
    with pytest.raises(ValueError, match=r"twice.csv: column 'WOB \(klbf\)' gives wob under the same name as "
                                         r"'WOB \(kN\)'; keep one of them"):
        read_log(path)


def test_different_names_of_one_channel_still_pick_the_earliest(tmp_path):
    path = tmp_path / "names.csv"
    path.write_text("MD (m),WOB (kN),SWOB (kN)\n1000,100,90\n1001,101,91\n")
    log = read_log(path)
    assert log.source_names["wob"] == "SWOB (kN)" and "WOB (kN)" in log.report.unmapped
