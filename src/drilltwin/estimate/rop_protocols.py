"""The ROP benchmark protocols of the USROP reference dataset, for any number of depth logs.

Tunkiel, Sui & Wiktorski (2021), "Reference dataset for rate of penetration benchmarking",
J. Pet. Sci. Eng. 196, 108069; their code: github.com/AndrzejTunkiel/USROP, `Code/`:
- continuous (Code/continuous.py): per well, train on the first k·577 rows and predict the
  next 577, k = 1, 2, ... while k·577 < the last row index; MAE pooled over every predicted row
  (Code/tdw_plot.py: mean |error| of the stacked folds);
- one-for-all (Code/basics.py): train on one well, test on all the others pooled (with test
  wells given: on each test well);
- all-for-one (Code/basics.py): train on all other wells, test on the one left out (with test
  wells given: the training wells predict each test well); needs three or more wells.
Rows are the log's raw rows, forward-filled repeats included, as the paper ran them.

Models, each fitted per split on the same rows and scored on the same rows: "mean" (the
training mean ROP, the paper's Code/average_rop.py), "gbr" (scikit-learn's
GradientBoostingRegressor with default settings, the paper's best, on the paper's columns: every
column but ROP, the row number and depth included; random_state=0), the physics models of
`estimate.rop_models`, and "forecaster" (`estimate.rop_forecast.ROPForecaster`). MAE in m/h; for every model the share of
flagged predictions (`rop_models.flag_rows`), for the forecaster the coverage of its 90 %
prediction interval.
"""

from __future__ import annotations

import re
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from sklearn.compose import ColumnTransformer
from sklearn.dummy import DummyRegressor
from sklearn.ensemble import GradientBoostingRegressor
from sklearn.pipeline import Pipeline

from ..io.read import read_log
from .rop_forecast import ROPForecaster
from .rop_models import M_H, PHYSICS_MODELS, ExtrapolationWarning, FittedRange, flag_rows

INCREMENT = 577
PROTOCOLS = ("continuous", "one-for-all", "all-for-one")
MODELS = ("mean", "gbr", *PHYSICS_MODELS, "forecaster")
PAPER_FEATURES = ("row", "hole_depth", "wob", "standpipe_pressure", "surface_torque", "rotary_speed", "flow_in",
                  "mud_density_in", "bit_diameter", "hook_load", "tvd", "gamma_ray")
"""The USROP file's columns but ROP, in its order: the unnamed row number, then MD to gamma."""
RANGE_CHANNELS = ("bit_diameter",)
"""What flags the predictions of models without their own `extrapolation` (mean, GBR), besides
an unbelievable ROP: a bit size they were not fitted on."""
INTERVAL_LEVEL = 0.9
PUBLICATION = ("Tunkiel, Sui & Wiktorski (2021), Reference dataset for rate of penetration benchmarking, "
               "J. Pet. Sci. Eng. 196, 108069; protocols of github.com/AndrzejTunkiel/USROP Code/. Its "
               "Code/Cont_heatmap.pdf gives GradientBoostingRegressor in the continuous protocol at 7.63 (F-9A), "
               "9.00 (F-7) and 10.17 m/h (F-9).")


@dataclass(frozen=True)
class Well:
    """One depth log: `x` canonical channels (SI) and `row` (the source's data-row number), `y` ROP [m/s]."""

    name: str
    x: pd.DataFrame
    y: np.ndarray

    def __len__(self) -> int:
        return len(self.y)


def well_name(path: Path) -> str:
    """'F-9A' for USROP_A_0_N-NA_F-9_Ad.csv (the USROP naming), else the file's stem."""
    m = re.search(r"(F-\d+)_?([A-Z]?)d$", path.stem)
    return m.group(1) + m.group(2) if m else path.stem


def read_well(path: str | Path, name: str | None = None) -> Well:
    """A depth log with ROP as a Well; ValueError naming the file if it has no ROP or no valid row."""
    path = Path(path)
    log = read_log(path, collapse_repeats=False)    # the paper's protocols run on the raw rows
    if log.index_kind != "depth":
        raise ValueError(f"{path}: the ROP protocols need a depth log; this one is indexed by time")
    if "rop" not in log.channels:
        raise ValueError(f"{path}: no ROP channel; the protocols score predictions of ROP "
                         f"(channels found: {', '.join(log.channels)})")
    x = log.to_frame().reset_index(drop=True).astype(float)
    if "hole_depth" not in x:
        x["hole_depth"] = log.index
    x["row"] = log.source_rows.astype(float)
    keep = log.valid["rop"]
    if not keep.any():
        raise ValueError(f"{path}: no row has a valid ROP")
    x = x.loc[keep].reset_index(drop=True)
    return Well(name or well_name(path), x.drop(columns="rop"), x["rop"].to_numpy(float))


def make_model(name: str):
    """A fresh, unfitted estimator for model `name` (one of MODELS)."""
    if name == "mean":
        return DummyRegressor(strategy="mean")
    if name == "gbr":
        paper = ColumnTransformer([("paper", "passthrough", list(PAPER_FEATURES))], remainder="drop")
        return Pipeline([("paper_columns", paper), ("gbr", GradientBoostingRegressor(random_state=0))])
    if name in PHYSICS_MODELS:
        return PHYSICS_MODELS[name]()
    if name == "forecaster":
        return ROPForecaster()
    raise ValueError(f"model = {name!r}: expected one of {', '.join(MODELS)}")


def check_models(models: Sequence[str]) -> None:
    """ValueError naming a model that is not one of MODELS."""
    for name in models:
        if name not in MODELS:
            raise ValueError(f"model = {name!r}: expected one of {', '.join(MODELS)}")


def _inputs(name: str, x: pd.DataFrame) -> pd.DataFrame:
    """The columns model `name` sees: the forecaster gets canonical channels only (no row number)."""
    return x.drop(columns="row") if name == "forecaster" else x


@dataclass
class _Fold:
    pred: np.ndarray | None = None
    flagged: np.ndarray | None = None
    low: np.ndarray | None = None
    high: np.ndarray | None = None
    fit_s: float = 0.0
    error: str = ""


def _run_fold(name: str, x_tr: pd.DataFrame, y_tr: np.ndarray, x_te: pd.DataFrame) -> _Fold:
    """Fit model `name` on (x_tr, y_tr), predict x_te, flag its rows; a refusal becomes `error`."""
    try:
        model = make_model(name)
        t0 = time.perf_counter()
        model.fit(_inputs(name, x_tr), y_tr)
        fit_s = time.perf_counter() - t0
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ExtrapolationWarning)   # counted below instead
            pred = np.asarray(model.predict(_inputs(name, x_te)), dtype=float)
            low = high = None
            if name == "forecaster":
                low, high = (np.asarray(v, float) for v in model.predict_interval(_inputs(name, x_te),
                                                                                level=INTERVAL_LEVEL))
            if hasattr(model, "extrapolation"):
                flagged = model.extrapolation(_inputs(name, x_te)).mask
            else:
                flagged = flag_rows(FittedRange.of(x_tr, y_tr, RANGE_CHANNELS), x_te, pred).mask
    except (ValueError, np.linalg.LinAlgError) as exc:
        return _Fold(error=str(exc))
    if not np.all(np.isfinite(pred)):
        return _Fold(error=f"{int(np.sum(~np.isfinite(pred)))} non-finite predictions")
    return _Fold(pred, flagged, low, high, fit_s)


@dataclass(frozen=True)
class Score:
    """One model on one split: MAE [m/h] over `rows` predicted rows (None if it predicted none),
    flagged share [-] and the MAE over the unflagged rows [m/h], 90 % interval coverage [-]
    (forecaster), total fit time [s], and a note (folds refused, with the first reason)."""

    mae_m_h: float | None
    rows: int
    flagged_share: float | None
    mae_unflagged_m_h: float | None
    coverage: float | None
    fit_s: float
    note: str = ""

    def to_dict(self) -> dict:
        return dict(self.__dict__)


@dataclass
class Split:
    """A protocol split: training and test wells, the test rows' depth [m] and measured ROP
    [m/s], each model's pooled prediction [m/s] (NaN on rows of refused folds) and Score."""

    protocol: str
    train: tuple[str, ...]
    test: tuple[str, ...]
    depth_m: np.ndarray
    truth_m_s: np.ndarray
    folds: int
    predictions: dict[str, np.ndarray] = field(default_factory=dict)
    intervals: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    scores: dict[str, Score] = field(default_factory=dict)

    @property
    def label(self) -> str:
        if self.protocol == "continuous":
            return f"continuous {self.test[0]}"
        return f"{self.protocol} {'+'.join(self.train)} → {'+'.join(self.test)}"

    def to_dict(self) -> dict:
        return {"protocol": self.protocol, "train": list(self.train), "test": list(self.test),
                "rows": int(self.truth_m_s.size), "folds": self.folds,
                "models": {k: v.to_dict() for k, v in self.scores.items()}}


def _score(split: Split, name: str, folds: list[tuple[np.ndarray, _Fold]]) -> None:
    """Pool the folds of model `name` into split.predictions and split.scores."""
    n = split.truth_m_s.size
    pred, flagged = np.full(n, np.nan), np.zeros(n, bool)
    low, high = np.full(n, np.nan), np.full(n, np.nan)
    refused = [f.error for _, f in folds if f.error]
    for rows, f in folds:
        if f.pred is not None:
            pred[rows], flagged[rows] = f.pred, f.flagged
            if f.low is not None:
                low[rows], high[rows] = f.low, f.high
    done = np.isfinite(pred)
    note = f"refused in {len(refused)} of {len(folds)} fold(s): {refused[0]}" if refused else ""
    error_m_h = np.abs(pred - split.truth_m_s) * M_H
    mae = float(np.mean(error_m_h[done])) if done.any() else None
    trusted = done & ~flagged
    mae_trusted = float(np.mean(error_m_h[trusted])) if trusted.any() else None
    inside = np.isfinite(low) & done
    coverage = (float(np.mean((low[inside] <= split.truth_m_s[inside]) & (split.truth_m_s[inside] <= high[inside])))
                if inside.any() else None)
    split.predictions[name] = pred
    if inside.any():
        split.intervals[name] = (low, high)
    split.scores[name] = Score(mae, int(done.sum()), float(flagged[done].mean()) if done.any() else None, mae_trusted,
                               coverage, sum(f.fit_s for _, f in folds), note)


def continuous_folds(n: int, increment: int = INCREMENT, max_folds: int | None = None) -> list[tuple[int, int]]:
    """(end of training, end of test) row indices of Code/continuous.py: train on rows [0, e),
    test on [e, min(e + increment, n)) for e = increment, 2·increment, ... while e < n − 1."""
    if not (isinstance(increment, int) and increment >= 10):
        raise ValueError(f"increment = {increment!r}: at least 10 rows")
    ends = range(increment, n - 1, increment)
    folds = [(e, min(e + increment, n)) for e in ends][:max_folds]
    if not folds:
        raise ValueError(f"{n} rows: the continuous protocol needs at least {increment + 2} rows")
    return folds


Progress = Callable[[str], None]


def continuous(well: Well, models: Sequence[str] = MODELS, increment: int = INCREMENT, max_folds: int | None = None,
               progress: Progress | None = None) -> Split:
    """The continuous protocol on one well (module docstring); `progress(step)` after each model-fold."""
    folds = continuous_folds(len(well), increment, max_folds)
    start, stop = folds[0][0], folds[-1][1]
    split = Split("continuous", (well.name,), (well.name,), well.x["hole_depth"].to_numpy()[start:stop],
                  well.y[start:stop], len(folds))
    for name in models:
        out = []
        for end, test_end in folds:
            f = _run_fold(name, well.x.iloc[:end], well.y[:end], well.x.iloc[end:test_end])
            out.append((np.arange(end - start, test_end - start), f))
            if progress:
                progress(f"continuous {well.name} {name}")
        _score(split, name, out)
    return split


def _pooled(wells: Sequence[Well]) -> tuple[pd.DataFrame, np.ndarray]:
    return pd.concat([w.x for w in wells], ignore_index=True), np.concatenate([w.y for w in wells])


def transfer(protocol: str, train: Sequence[Well], test: Sequence[Well], models: Sequence[str] = MODELS,
             progress: Progress | None = None) -> Split:
    """Fit each model on the pooled `train` wells, score it on the pooled `test` wells."""
    x_tr, y_tr = _pooled(train)
    x_te, y_te = _pooled(test)
    split = Split(protocol, tuple(w.name for w in train), tuple(w.name for w in test),
                  x_te["hole_depth"].to_numpy(), y_te, 1)
    for name in models:
        _score(split, name, [(np.arange(len(y_te)), _run_fold(name, x_tr, y_tr, x_te))])
        if progress:
            progress(f"{protocol} {split.label} {name}")
    return split


def plan_splits(wells: Sequence[Well], tests: Sequence[Well] = (),
                protocols: Sequence[str] = PROTOCOLS) -> list[tuple[str, list[Well], list[Well]]]:
    """(protocol, train wells, test wells) of every split to run (module docstring); the
    continuous protocol runs on every well, training and test."""
    for p in protocols:
        if p not in PROTOCOLS:
            raise ValueError(f"protocol = {p!r}: expected one of {', '.join(PROTOCOLS)}")
    names = [w.name for w in (*wells, *tests)]
    if len(set(names)) < len(names):
        raise ValueError(f"well names must be distinct, got {', '.join(names)}; rename a file")
    plan: list[tuple[str, list[Well], list[Well]]] = []
    if "continuous" in protocols:
        plan += [("continuous", [w], [w]) for w in (*wells, *tests)]
    if "one-for-all" in protocols:
        if tests:
            plan += [("one-for-all", [w], [t]) for w in wells for t in tests]
        elif len(wells) >= 2:
            plan += [("one-for-all", [w], [o for o in wells if o is not w]) for w in wells]
    if "all-for-one" in protocols and len(wells) + len(tests) >= 3:
        if tests and len(wells) >= 2:
            plan += [("all-for-one", list(wells), [t]) for t in tests]
        elif not tests:
            plan += [("all-for-one", [o for o in wells if o is not w], [w]) for w in wells]
    return plan


def steps(plan: Sequence[tuple[str, list[Well], list[Well]]], models: Sequence[str], increment: int = INCREMENT,
          max_folds: int | None = None) -> int:
    """Number of model fits the plan takes (for a progress bar)."""
    per = [len(continuous_folds(len(tr[0]), increment, max_folds)) if p == "continuous" else 1 for p, tr, _ in plan]
    return sum(per) * len(models)


def run(plan: Sequence[tuple[str, list[Well], list[Well]]], models: Sequence[str] = MODELS,
        increment: int = INCREMENT, max_folds: int | None = None, progress: Progress | None = None) -> list[Split]:
    """Every split of `plan` (see plan_splits) with every model."""
    check_models(models)
    return [continuous(tr[0], models, increment, max_folds, progress) if p == "continuous"
            else transfer(p, tr, te, models, progress) for p, tr, te in plan]


def plot_continuous(split: Split, path: Path) -> Path:
    """PNG of the measured and predicted ROP [m/h] against depth for a continuous split: the
    mean, GBR and forecaster (with its 90 % interval) and the physics model of least MAE."""
    from .._mpl import plt, save

    physics = [m for m in PHYSICS_MODELS if split.scores.get(m) and split.scores[m].mae_m_h is not None]
    shown = [m for m in ("mean", "gbr", "forecaster") if m in split.predictions]
    if physics:
        shown.append(min(physics, key=lambda m: split.scores[m].mae_m_h))
    fig, ax = plt.subplots(figsize=(6, 9))
    ax.plot(split.truth_m_s * M_H, split.depth_m, color="k", lw=0.7, label="measured")
    for name in shown:
        mae = split.scores[name].mae_m_h
        if name in split.intervals:
            low, high = split.intervals[name]
            ax.fill_betweenx(split.depth_m, low * M_H, high * M_H, alpha=0.25, lw=0,
                             label=f"{name} {INTERVAL_LEVEL:.0%} interval")
        if mae is not None:
            ax.plot(split.predictions[name] * M_H, split.depth_m, lw=0.8, label=f"{name} (MAE {mae:.2f} m/h)")
    ax.set(xlabel="ROP [m/h]", ylabel="measured depth [m]", title=f"{split.test[0]}: continuous protocol, "
           f"{split.folds} folds", xlim=(0, max(100.0, float(np.max(split.truth_m_s)) * M_H)))
    ax.invert_yaxis()
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="lower right")
    return save(fig, path, dpi=120)
