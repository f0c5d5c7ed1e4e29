"""ROP forecaster for the hole ahead of the bit: two gradient-boosting members, re-fitted as the
well is drilled and weighed by how well each forecast the last stretches of its training hole,
with split-conformal prediction intervals.

- Members (MEMBERS): (1) the depth of cut per radian d = ROP/ω [m/rad] with absolute loss and
  depth forgetting: per revolution the bit removes a depth set by the rock and the loads
  (Detournay & Defourny 1992), so ROP = d·ω carries a change of rotary speed into the forecast,
  which a tree ensemble fitted to ROP cannot; (2) ROP itself with squared loss, every row
  alike: the USROP paper's best model (Tunkiel et al. 2021) on the same inputs, which assumes the
  whole hole's relation of ROP to the channels holds ahead rather than the newest hole's.
- Weights: each fit forecasts the calibration stretches (below) with each member and weighs it
  by the inverse of its MAE there (a combination of forecasts weighted by their errors, Bates &
  Granger 1969): chosen inside the fit from the training hole only.
- Inputs (canonical channels, SI): WOB, surface torque, rotary speed, flow in, standpipe
  pressure, hook load, gamma ray and hole depth, and their trailing means over TRAILING_M
  metres of hole (the logged ROP is itself an average over the hole just drilled, and a
  formation shows over metres, not at one row).
- Forgetting (member 1): each training row weighs exp(−(z_last − z)/forgetting_m), z its hole depth: the
  newest hole counts most, as in an online re-fit while drilling (recursive least squares with
  forgetting, Ljung 1999 §11.2, in depth instead of time).
- Loss (member 1): absolute error (Friedman 2001), so the forecast is the conditional median:
  robust to the spikes of averaged ROP and matched to the MAE that the USROP benchmark scores.
- Intervals: split conformal (Vovk et al. 2005; Lei et al. 2018) in forecast mode: members
  fitted on the hole above each stretch of `calibration_m` in the last `forgetting_m` of hole
  (the hole member 1 weighs most) forecast that stretch; the quantiles of measured over
  weighted forecast ROP there scale the forecast into the interval (the same stretches set the
  weights, so the coverage can fall a little short of the nominal level).

- Slides: a row of a depth log without rotation was drilled by the mud motor alone (the hole
  deepened), so its ROP is not 0. The depth of cut per string radian means nothing there; the
  rate member, fitted on every drilled row (slides among them), forecasts it alone. Slides are
  flagged when the fitted hole had fewer than MIN_SLIDES of them.

Rows without ROP cannot be fitted.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.ensemble import GradientBoostingRegressor
from sklearn.utils.validation import check_is_fitted

from .rop_models import Extrapolation, FittedRange, flag_rows, require_frame

INPUTS = ("hole_depth", "wob", "surface_torque", "rotary_speed", "flow_in", "standpipe_pressure",
          "hook_load", "gamma_ray")
TRAILED = ("wob", "surface_torque", "rotary_speed", "flow_in", "standpipe_pressure", "gamma_ray")
TRAILING_M = (10.0, 30.0)
RANGE_CHANNELS = ("bit_diameter", "wob", "rotary_speed", "surface_torque")
MIN_SLIDES = 20
"""Slid rows (no rotation) the fitted hole needs for a forecast of slides not to be flagged."""


@dataclass(frozen=True)
class Member:
    """One booster of the ensemble: `target` "cut" fits the depth of cut ROP/ω [m/rad], "rate"
    the ROP [m/s]; `loss` a GradientBoostingRegressor loss; `forgets`: rows weighed by depth
    forgetting (ROPForecaster.forgetting_m), else all alike."""

    target: str
    loss: str
    forgets: bool


MEMBERS = (Member("cut", "absolute_error", True), Member("rate", "squared_error", False))


def trailing_mean(depth_m: np.ndarray, values: np.ndarray, window_m: float) -> np.ndarray:
    """Mean of `values` over the rows whose depth lies in (z − window_m, z] of each row's z;
    depth_m must be non-decreasing."""
    total = np.concatenate([[0.0], np.cumsum(values)])
    first = np.searchsorted(depth_m, depth_m - window_m, side="right")
    last = np.arange(1, depth_m.size + 1)
    return (total[last] - total[first]) / (last - first)


def well_runs(depth_m: np.ndarray) -> np.ndarray:
    """The number of the well each row belongs to: rows of several wells put one after another
    (as the USROP one-for-all and all-for-one protocols pool them) start a new well wherever the
    hole depth falls."""
    return np.concatenate([[0], np.cumsum(np.diff(depth_m) < 0)])


def _features(x: pd.DataFrame) -> np.ndarray:
    """The model's input matrix: INPUTS and their trailing means over TRAILING_M within each
    well (well_runs), rows as in x."""
    depth = x["hole_depth"].to_numpy(float)
    runs = well_runs(depth)
    columns = [x[c].to_numpy(float) for c in INPUTS]
    for c in TRAILED:
        values = x[c].to_numpy(float)
        for w in TRAILING_M:
            trailed = np.empty(depth.size)
            for run in np.unique(runs):
                rows = runs == run
                trailed[rows] = trailing_mean(depth[rows], values[rows], w)
            columns.append(trailed)
    return np.column_stack(columns)


class ROPForecaster(RegressorMixin, BaseEstimator):
    """Forecast ROP [m/s] from drilling parameters (see the module docstring).

    forgetting_m: depth over which a training row's weight falls by e in the depth-of-cut member
    [m]; calibration_m: the
    deepest stretch of training hole forecast to calibrate the intervals [m]; horizon_m: how
    far below the deepest fitted row a forecast is trusted [m] (deeper rows are flagged);
    random_state: seed of the boosting's tie-breaking."""

    def __init__(self, forgetting_m: float = 100.0, calibration_m: float = 25.0, horizon_m: float = 50.0,
                 random_state: int = 0):
        self.forgetting_m = forgetting_m
        self.calibration_m = calibration_m
        self.horizon_m = horizon_m
        self.random_state = random_state

    def _check_params(self) -> None:
        for name in ("forgetting_m", "calibration_m", "horizon_m"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and np.isfinite(value) and value > 0):
                raise ValueError(f"ROPForecaster: {name} = {value!r}: valid range > 0 m")

    def _booster(self, member: Member, x: np.ndarray, rop: np.ndarray, omega: np.ndarray, depth: np.ndarray,
                 runs: np.ndarray) -> GradientBoostingRegressor:
        """`member` fitted on rows x of ROP rop [m/s] and rotary speed omega > 0 [rad/s]; with
        forgetting each row weighs by the hole drilled since it in its own well (runs: well_runs)."""
        weight = None
        if member.forgets:
            wells = np.unique(runs)
            deepest = np.array([depth[runs == r].max() for r in wells])[np.searchsorted(wells, runs)]
            weight = np.exp(-(deepest - depth) / self.forgetting_m)
        target = rop / omega if member.target == "cut" else rop
        return GradientBoostingRegressor(loss=member.loss, random_state=self.random_state).fit(
            x, target, sample_weight=weight)

    @staticmethod
    def _member_rop(member: Member, model: GradientBoostingRegressor, x: np.ndarray, omega: np.ndarray
                    ) -> np.ndarray:
        """ROP [m/s] forecast by a fitted member on rows x (the depth-of-cut member: 0 where
        omega ≤ 0 [rad/s])."""
        rop = np.maximum(model.predict(x), 0.0)
        return rop * np.maximum(omega, 0.0) if member.target == "cut" else rop

    def fit(self, X: pd.DataFrame, y: ArrayLike) -> ROPForecaster:
        """Fit on rows of X (canonical channels, SI, each well's rows by increasing hole depth,
        wells one after another) and ROP y [m/s]."""
        self._check_params()
        x = require_frame(X, INPUTS, "ROPForecaster.fit")
        rop = np.asarray(y, dtype=float)
        if rop.shape != (len(x),) or not np.all(np.isfinite(rop)):
            raise ValueError(f"ROPForecaster.fit: y must hold one finite ROP per row of X ({len(x)}), got shape "
                             f"{rop.shape}")
        depth = x["hole_depth"].to_numpy(float)
        runs = well_runs(depth)
        features = _features(x)
        omega = x["rotary_speed"].to_numpy(float)
        drilled = rop > 0
        keep = drilled & (omega > 0)
        if keep.sum() < 20:
            raise ValueError(f"ROPForecaster.fit: {int(keep.sum())} rows with ROP > 0 and rotation; at least 20 needed")
        self.models_ = []
        for m in MEMBERS:
            use = keep if m.target == "cut" else drilled    # the depth of cut needs rotation; ROP does not
            self.models_.append(self._booster(m, *(a[use] for a in (features, rop, omega, depth, runs))))
        self.slides_ = int(np.sum(drilled & (omega <= 0)))
        v, w, z, f, r = rop[keep], omega[keep], depth[keep], features[keep], runs[keep]
        self.weights_, self.ratio_bounds_ = self._calibrate(f, v, w, z, r)
        self.fitted_range_ = FittedRange.of(x.loc[drilled], rop[drilled], tuple(c for c in RANGE_CHANNELS if c in x))
        self.deepest_m_ = float(z[r == r[-1]].max())
        tail = x.loc[(runs == runs[-1]) & (depth > self.deepest_m_ - max(TRAILING_M))]
        self.tail_ = tail[list(INPUTS)].reset_index(drop=True)
        return self

    def _calibrate(self, f: np.ndarray, rop: np.ndarray, omega: np.ndarray, z: np.ndarray, runs: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray]:
        """(weights of MEMBERS [-], sorted measured/forecast ROP [-]) over the stretches of
        calibration_m that fill the last forgetting_m of the last well's fitted hole (fewer, and
        shorter, where the hole is short: at most half of it), each forecast by members fitted on
        the hole above it and the wells before. A member's weight is the inverse of its MAE there
        (normalised to sum 1); the ratios are those of the weighted forecast."""
        last = runs == runs[-1]
        z_last = z[last]
        length = min(self.calibration_m, 0.5 * (z_last.max() - z_last.min()))
        forecasts, measured = [], []
        for k in range(math.ceil(self.forgetting_m / self.calibration_m)):
            top, base = z_last.max() - (k + 1) * length, z_last.max() - k * length
            above, stretch = ~last | (z <= top), last & (z > top) & (z <= base)
            if above.sum() < 10 or stretch.sum() < 10:
                break
            fitted = [(m, self._booster(m, f[above], rop[above], omega[above], z[above], runs[above])) for m in MEMBERS]
            forecasts.append(np.array([self._member_rop(m, b, f[stretch], omega[stretch]) for m, b in fitted]))
            measured.append(rop[stretch])
        if not forecasts:
            raise ValueError(f"ROPForecaster.fit: too little hole ({z_last.max() - z_last.min():.1f} m with ROP and "
                             "rotation) to calibrate the intervals")
        forecast, measured = np.concatenate(forecasts, axis=1), np.concatenate(measured)
        mae = np.mean(np.abs(forecast - measured), axis=1)
        best = mae.min()
        weights = np.where(mae == best, 1.0, best / np.where(mae > 0, mae, 1.0))    # ∝ 1/MAE; all on a perfect one
        weights /= weights.sum()
        combined = weights @ forecast
        ok = combined > 0
        return weights, np.sort(measured[ok] / combined[ok])

    def _prepared(self, X: pd.DataFrame) -> tuple[pd.DataFrame, np.ndarray]:
        """X checked, and its features; the fitted hole's tail is put before X when X continues
        it, so that the trailing means at its first rows see the hole above."""
        check_is_fitted(self, "models_")
        x = require_frame(X, INPUTS, "ROPForecaster.predict")
        depth = x["hole_depth"].to_numpy(float)
        continues = depth.size and depth[0] >= self.deepest_m_
        joined = pd.concat([self.tail_, x[list(INPUTS)]], ignore_index=True) if continues else x
        return x, _features(joined)[len(joined) - len(x):]

    def _forecast(self, x: pd.DataFrame, features: np.ndarray) -> np.ndarray:
        """The members' weighted forecast [m/s]; on slides (no rotation) the rate member's alone."""
        omega = x["rotary_speed"].to_numpy(float)
        members = [self._member_rop(m, b, features, omega) for m, b in zip(MEMBERS, self.models_)]
        rate = members[[m.target for m in MEMBERS].index("rate")]
        return np.where(omega > 0, sum(w * f for w, f in zip(self.weights_, members)), rate)

    def predict(self, X: pd.DataFrame) -> np.ndarray:
        """ROP [m/s] of each row of X (slides by the rate member alone: see extrapolation)."""
        return self._forecast(*self._prepared(X))

    def predict_interval(self, X: pd.DataFrame, level: float = 0.9) -> tuple[np.ndarray, np.ndarray]:
        """(low, high) ROP [m/s] of the central `level` prediction interval (0 < level < 1)."""
        if not (0 < level < 1):
            raise ValueError(f"level = {level!r}: valid range 0 < level < 1")
        rop = self.predict(X)
        ratios = self.ratio_bounds_
        n = ratios.size
        k_low = int(np.floor((n + 1) * (1 - level) / 2)) - 1
        k_high = int(np.ceil((n + 1) * (1 + level) / 2)) - 1
        low = ratios[k_low] if k_low >= 0 else 0.0
        high = ratios[k_high] if k_high < n else np.inf
        return rop * low, rop * high

    def extrapolation(self, X: pd.DataFrame) -> Extrapolation:
        """Rows a forecast cannot be trusted on: slides when the fitted hole had fewer than
        MIN_SLIDES, inputs or bit size outside the fitted range, deeper than horizon_m below the
        fitted hole, or an unbelievable ROP."""
        x, features = self._prepared(X)
        depth = x["hole_depth"].to_numpy(float)
        slides = x["rotary_speed"].to_numpy(float) <= 0
        domain = [(slides & (self.slides_ < MIN_SLIDES),
                   f"no rotation (a slide) and {self.slides_} slid rows in the fitted hole: forecast by the rate member "
                   f"from rotary drilling"),
                  (depth > self.deepest_m_ + self.horizon_m,
                   f"more than {self.horizon_m:g} m below the deepest fitted row ({self.deepest_m_:.1f} m)")]
        return flag_rows(self.fitted_range_, x, self._forecast(x, features), domain)
