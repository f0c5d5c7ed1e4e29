"""WITS0 parse rate [lines/s] on one core, against witskit's decoder measured in the same run.

The stream is the real ZZ-A2 capture (../shared/data/wits0, 66 frames, 1,878 lines) repeated to
about 1e6 lines, each repetition shifted by 70 s so that time keeps going forward per record (the
capture's own repeated frames stay, as a real feed sends them). Timed, interleaved (A, B, C, A, B,
C, ...), every run over the whole stream:

- drilltwin `parse_lines` on the stream's lines (str) -> Frames in SI, with range checks, duplicate
  and order checks and the parse report;
- drilltwin `Wits0Decoder.feed` on the stream's bytes in 64 KiB chunks (what the TCP client does);
- the peer, witskit 0.1.0 `WITSDecoder(use_metric_units=True).decode_frame`, on the same frames as
  frame strings (its API decodes one whole frame string); loguru sinks removed, so it does not
  print. It types each value (float/int/str) into a pydantic object, without unit conversion.

Target: drilltwin >= 200,000 lines/s. Writes out/bench/wits0.json (wits0_quick.json with
--quick) and prints a table.

    .venv/bin/python benchmarks/bench_wits0.py [--quick] [--runs 5] [--lines 1000000]
"""

from __future__ import annotations

import argparse
import datetime as dt
import gc
import logging
import os
import statistics
import sys
from pathlib import Path

from _common import machine_info, print_table, spread, timed, write_results
from _results import results_path

from drilltwin.io.wits0 import ParseReport, Wits0Decoder, parse_lines, read_capture_lines

CAPTURE = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "wits0" / "capture_ZZ-A2.wits"
SHIFT_S = 70                     # > the capture's 65 s span
TARGET_LINES_S = 200_000


def capture_frames() -> list[list[str]]:
    frames, current = [], []
    for line in read_capture_lines(CAPTURE):
        current.append(line)
        if line == "!!":
            frames.append(current)
            current = []
    return frames


def shifted(frame: list[str], seconds: int) -> list[str]:
    """The frame with its date/time items (04 datetime, 05 date, 06 time) moved by `seconds`."""
    stamp = next(line[4:] for line in frame if line[2:4] == "04")
    t = dt.datetime.strptime(stamp, "%Y-%m-%d %H:%M:%S") + dt.timedelta(seconds=seconds)
    new = {"04": t.strftime("%Y-%m-%d %H:%M:%S"), "05": t.strftime("%Y%m%d"), "06": t.strftime("%H%M%S")}
    return [line[:4] + new[line[2:4]] if line[2:4] in new and line != "&&" else line for line in frame]


def build_stream(n_lines: int) -> list[list[str]]:
    frames = capture_frames()
    per_copy = sum(len(f) for f in frames)
    copies = max(1, round(n_lines / per_copy))
    return [shifted(f, k * SHIFT_S) for k in range(copies) for f in frames]


def run_parse_lines(lines: list[str]) -> tuple[int, ParseReport]:
    report = ParseReport()
    values = sum(len(f.values) for f in parse_lines(lines, report=report))
    return values, report


def run_feed(data: bytes) -> int:
    decoder, values = Wits0Decoder(), 0
    for i in range(0, len(data), 65536):
        values += sum(len(f.values) for f in decoder.feed(data[i:i + 65536]))
    return values + sum(len(f.values) for f in decoder.end_stream())


def run_witskit(decoder, frame_texts: list[str]) -> tuple[int, int]:
    points = errors = 0
    for text in frame_texts:
        decoded = decoder.decode_frame(text)
        points += len(decoded.data_points)
        errors += len(decoded.errors)
    return points, errors


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="1e5 lines, 3 runs -> out/bench/wits0_quick.json")
    parser.add_argument("--runs", type=int, default=None, help="interleaved runs (default 5, quick 3)")
    parser.add_argument("--lines", type=int, default=None, help="stream length (default 1e6, quick 1e5)")
    args = parser.parse_args()
    runs = args.runs or (3 if args.quick else 5)
    n_lines = args.lines or (100_000 if args.quick else 1_000_000)
    if not CAPTURE.exists():
        sys.exit(f"the WITS0 capture is needed and was not found at {CAPTURE}")
    try:
        from loguru import logger
        from witskit.decoder import WITSDecoder
    except ImportError:
        sys.exit("the peer witskit is not installed: .venv/bin/pip install -e '.[bench]'")
    logger.remove()                                   # no sinks: witskit logs every line at debug
    logging.getLogger("drilltwin.io.wits0").setLevel(logging.ERROR)   # the capture's repeats warn once per run
    cpu = min(os.sched_getaffinity(0))
    os.sched_setaffinity(0, {cpu})                    # one core

    frames = build_stream(n_lines)
    lines = [line for f in frames for line in f]
    data = ("\r\n".join(lines) + "\r\n").encode("latin-1")
    frame_texts = ["\n".join(f) for f in frames]
    peer = WITSDecoder(use_metric_units=True)
    machine = machine_info(["witskit", "pydantic", "loguru"])
    machine["pinned_cpu"] = cpu

    walls = {"parse_lines": [], "feed_bytes": [], "witskit": []}
    cpus = {name: [] for name in walls}
    outputs = {}
    for _ in range(runs):
        for name, job in (("parse_lines", lambda: run_parse_lines(lines)), ("feed_bytes", lambda: run_feed(data)),
                          ("witskit", lambda: run_witskit(peer, frame_texts))):
            gc.collect()
            outputs[name], wall, cpu_s = timed(job)
            walls[name].append(wall)
            cpus[name].append(cpu_s)

    values, report = outputs["parse_lines"]
    assert report.unaccounted() == (0, 0) and outputs["feed_bytes"] == values
    rates = {name: spread([len(lines) / w for w in ws]) for name, ws in walls.items()}
    pair = [w_peer / w_ours for w_ours, w_peer in zip(walls["parse_lines"], walls["witskit"], strict=True)]
    result = {
        "stream": {"lines": len(lines), "frames": len(frames), "bytes": len(data), "capture_copies":
                   len(frames) // 66, "shift_per_copy_s": SHIFT_S},
        "runs": runs,
        "lines_per_s": rates,
        "wall_s": {name: spread(ws) for name, ws in walls.items()},
        "cpu_s": {name: spread(cs) for name, cs in cpus.items()},
        "ratio_parse_lines_over_witskit": {
            "of_medians": statistics.median(walls["witskit"]) / statistics.median(walls["parse_lines"]),
            "per_pair": spread(pair),
            "of_best_runs": min(walls["witskit"]) / min(walls["parse_lines"])},
        "output": {"drilltwin_values": values, "drilltwin_report": report.as_dict(),
                   "witskit_data_points": outputs["witskit"][0], "witskit_errors": outputs["witskit"][1]},
        "target_lines_per_s": TARGET_LINES_S,
        "meets_target": rates["parse_lines"]["median"] >= TARGET_LINES_S,
    }
    name = "wits0_quick" if args.quick else "wits0"
    path = results_path(f"{name}.json")
    write_results(path, machine, {"runs": runs, "lines": n_lines, "quick": args.quick}, {"parse": result})

    rows = [[label, f"{rates[key]['median']:,.0f}", f"{rates[key]['min']:,.0f}–{rates[key]['max']:,.0f}",
             f"{statistics.median(walls[key]):.2f}"]
            for key, label in (("parse_lines", "drilltwin parse_lines (str lines)"),
                               ("feed_bytes", "drilltwin Wits0Decoder.feed (bytes)"),
                               ("witskit", "witskit 0.1.0 decode_frame (peer)"))]
    print_table(f"WITS0 parse rate, {len(lines):,} lines, {runs} interleaved runs, CPU {cpu}",
                ["decoder", "median lines/s", "range", "median wall s"], rows)
    ratio = result["ratio_parse_lines_over_witskit"]
    print(f"drilltwin / witskit: {ratio['of_medians']:.1f}x (medians), {ratio['per_pair']['min']:.1f}–"
          f"{ratio['per_pair']['max']:.1f}x per pair, {ratio['of_best_runs']:.1f}x best runs; target "
          f"{TARGET_LINES_S:,} lines/s {'met' if result['meets_target'] else 'NOT met'}; wrote {path}")


if __name__ == "__main__":
    main()
