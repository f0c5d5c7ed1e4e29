"""ROP benchmark: the continuous protocol of the USROP reference dataset (Tunkiel, Sui & Wiktorski
2021, J. Pet. Sci. Eng. 196, 108069; Code/continuous.py: train on the first k·577 rows, predict
the next 577) on the three shared Volve wells, raw rows, every model of
drilltwin.estimate.rop_protocols side by side in the same run.

Reported per well and model: MAE [m/h] pooled over the predicted rows, share of flagged
predictions, the forecaster's 90 % interval coverage, total fit time and its ratio to GBR's;
GBR beside the paper's Code/Cont_heatmap.pdf figures; GBR fitted on the whole well but each test
block (the hole below known too: a bound on what GBR can draw from these channels); and the
acceptance check of issue 12: the ROPForecaster's MAE at least 15 % below GBR's on each well. Writes out/bench/rop.json
(rop_quick.json with --quick: the first 3 folds per well) and prints a table.

    .venv/bin/python benchmarks/bench_rop.py [--quick] [--data ../shared/data/volve-usrop]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import REPO_ROOT, machine_info, print_table, write_results  # noqa: E402
from _results import results_path  # noqa: E402

from drilltwin.estimate import rop_protocols as rp  # noqa: E402

WELLS = {"F-9A": "USROP_A_0_N-NA_F-9_Ad.csv", "F-7": "USROP_A_1_N-S_F-7d.csv", "F-9": "USROP_A_6_N-SH_F-9d.csv"}
PAPER_GBR_M_H = {"F-9A": 7.63, "F-7": 9.00, "F-9": 10.17}   # Code/Cont_heatmap.pdf
TARGET = 0.85                                                # forecaster MAE ≤ 85 % of GBR's
GUARD_ROWS = 50                                              # rows left out on either side of a block


def interpolation_mae(well: rp.Well, folds: int | None) -> float:
    """MAE [m/h] of the paper's GBR on each continuous test block when it is fitted on the
    whole well but that block (and GUARD_ROWS on either side): the hole below is known too.
    No forecast can use more of the log than this: a bound on what GBR draws from the channels."""
    errors = []
    for end, test_end in rp.continuous_folds(len(well), rp.INCREMENT, folds):
        keep = np.ones(len(well), bool)
        keep[max(0, end - GUARD_ROWS):test_end + GUARD_ROWS] = False
        model = rp.make_model("gbr").fit(well.x.loc[keep], well.y[keep])
        errors.append(np.abs(model.predict(well.x.iloc[end:test_end]) - well.y[end:test_end]))
    return float(np.mean(np.concatenate(errors)) * rp.M_H)


def bench(cfg: argparse.Namespace) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for name, file in WELLS.items():
        well = rp.read_well(cfg.data / file, name)
        t0 = time.perf_counter()
        split = rp.continuous(well, rp.MODELS, max_folds=cfg.folds)
        print(f"  {name}: {len(well)} rows, {split.folds} folds, {time.perf_counter() - t0:.0f} s", flush=True)
        gbr = split.scores["gbr"]
        models = {m: s.to_dict() | {"fit_time_vs_gbr": s.fit_s / gbr.fit_s if s.mae_m_h is not None else None}
                  for m, s in split.scores.items()}
        fc = split.scores["forecaster"]
        if fc.mae_m_h is None:
            check = {"passed": None, "reason": fc.note}
        else:
            check = {"passed": fc.mae_m_h <= TARGET * gbr.mae_m_h, "forecaster_mae_m_h": fc.mae_m_h,
                     "gbr_mae_m_h": gbr.mae_m_h, "improvement": 1 - fc.mae_m_h / gbr.mae_m_h,
                     "coverage_90": fc.coverage, "coverage_target": [0.88, 0.92]}
        out[name] = {"rows": len(well), "folds": split.folds, "predicted_rows": int(split.truth_m_s.size),
                     "paper_gbr_mae_m_h": PAPER_GBR_M_H[name], "models": models, "acceptance": check,
                     "gbr_interpolation_mae_m_h": interpolation_mae(well, cfg.folds)}
    done = [w["acceptance"]["passed"] for w in out.values()]
    out["acceptance"] = {"rule": "ROPForecaster MAE at least 15 % below GradientBoostingRegressor on each well",
                         "passed": all(done) if None not in done else None}
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="first 3 continuous folds per well")
    ap.add_argument("--data", type=Path, default=REPO_ROOT / ".." / "shared" / "data" / "volve-usrop")
    cfg = ap.parse_args()
    cfg.folds = 3 if cfg.quick else None
    if not all((cfg.data / f).is_file() for f in WELLS.values()):
        sys.exit(f"USROP files not found in {cfg.data}: {', '.join(WELLS.values())}")
    result = bench(cfg)
    path = results_path("rop_quick.json" if cfg.quick else "rop.json")
    write_results(path, machine_info(["scikit-learn", "numpy", "pandas", "scipy"]),
                  {"protocol": "continuous", "increment": rp.INCREMENT, "max_folds": cfg.folds,
                   "rows": "raw, forward-filled repeats included", "publication": rp.PUBLICATION},
                  {"continuous": result})
    rows = []
    for model in rp.MODELS:
        cells = []
        for well in WELLS:
            s = result[well]["models"][model]
            partial = s["rows"] < result[well]["predicted_rows"]
            cells.append("—" if s["mae_m_h"] is None else
                         f"{s['mae_m_h']:.2f}" + (f" on {s['rows']} rows" if partial else "")
                         + (f" ⚑{100 * s['flagged_share']:.0f}%" if s["flagged_share"] else "")
                         + (f" cov {100 * s['coverage']:.0f}%" if s["coverage"] is not None else ""))
        ratio = [result[w]["models"][model]["fit_time_vs_gbr"] for w in WELLS]
        cells.append(" / ".join("—" if r is None else f"{r:.2g}" for r in ratio))
        rows.append([model, *cells])
    rows.append(["paper GBR", *(f"{PAPER_GBR_M_H[w]:.2f}" for w in WELLS), ""])
    rows.append(["GBR knowing the hole below (bound)", *(f"{result[w]['gbr_interpolation_mae_m_h']:.2f}"
                                                         for w in WELLS), ""])
    print_table(f"Continuous protocol, MAE in m/h ({'quick: 3 folds per well' if cfg.quick else 'all folds'})",
                ["model", *WELLS, "fit time / GBR"], rows)
    print(f"acceptance (forecaster ≥ 15 % below GBR on each well): {result['acceptance']['passed']}")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
