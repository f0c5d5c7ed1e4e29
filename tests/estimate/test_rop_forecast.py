"""The ROP forecaster (drilltwin.estimate.rop_forecast): its scikit-learn contract, the trailing
means against a direct loop, members weighed by their forecast-mode errors, conformal intervals
that cover what they claim on data with a known noise, and the rows it flags."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from sklearn.base import clone
from sklearn.model_selection import KFold, cross_val_score
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import FunctionTransformer

from drilltwin.estimate.rop_forecast import INPUTS, MEMBERS, ROPForecaster, trailing_mean, well_runs

RPM = 2 * np.pi / 60


def drilled_hole(n: int = 3000, seed: int = 0, noise: float = 0.15) -> tuple[pd.DataFrame, np.ndarray]:
    """A synthetic hole drilled 4 cm a row: depth of cut d = k·W/1e5 m/rad with the rock's k
    stepping at 60 m, ROP = d·ω, times log-normal noise of σ = `noise` (so the central 90 %
    of measured/true ROP lies within exp(±1.645σ))."""
    rng = np.random.default_rng(seed)
    depth = 500 + 0.04 * np.arange(n)
    wob = rng.uniform(40e3, 140e3, n)
    omega = rng.uniform(80, 200, n) * RPM
    k = np.where((depth - 500) % 120 < 60, 1.0e-4, 1.6e-4)
    rop = k * wob / 1e5 * omega * np.exp(noise * rng.standard_normal(n))
    x = pd.DataFrame({"hole_depth": depth, "wob": wob, "surface_torque": 3000 + 0.05 * wob,
                      "rotary_speed": omega, "flow_in": np.full(n, 0.05), "standpipe_pressure": np.full(n, 15e6),
                      "hook_load": np.full(n, 9e5), "gamma_ray": np.where(k > 1.2e-4, 40.0, 110.0),
                      "bit_diameter": np.full(n, 0.2159)})
    return x, rop


def test_trailing_mean_matches_a_direct_loop_over_the_window():
    rng = np.random.default_rng(3)
    depth = np.sort(rng.uniform(0, 50, 400))
    values = rng.normal(size=400)
    direct = [values[(depth > z - 7.5) & (depth <= z)].mean() for z in depth]
    np.testing.assert_allclose(trailing_mean(depth, values, 7.5), direct, rtol=1e-12)


def test_it_is_a_scikit_learn_regressor_in_a_pipeline_and_cross_validation():
    x, y = drilled_hole(1500)
    model = clone(ROPForecaster(forgetting_m=50.0))
    assert model.get_params()["forgetting_m"] == 50.0
    pipe = Pipeline([("channels", FunctionTransformer(lambda f: f[list(INPUTS)])), ("rop", model)])
    scores = cross_val_score(pipe, x, y, cv=KFold(3), scoring="neg_mean_absolute_error")
    assert scores.shape == (3,) and np.all(np.isfinite(scores))


def test_it_forecasts_the_next_stretch_better_than_the_training_mean():
    """Held out: the 25 m below the fitted hole. The rock and loads explain ROP up to the 15 %
    noise, so the forecast's MAE must be well under the training mean's (a model that ignores
    the loads would not be)."""
    x, y = drilled_hole(3000)
    fit, ahead = slice(0, 2400), slice(2400, 3000)
    model = ROPForecaster().fit(x.iloc[fit], y[fit])
    forecast = model.predict(x.iloc[ahead])
    mae = np.mean(np.abs(forecast - y[ahead]))
    mae_mean = np.mean(np.abs(y[fit].mean() - y[ahead]))
    assert mae < 0.5 * mae_mean


def test_a_rotary_speed_raised_beyond_the_drilled_range_weighs_the_depth_of_cut_member_more():
    """ROP = d·ω with ω ramped from 60 to 240 rpm down the hole: each calibration stretch is
    drilled faster than any row above it. A tree ensemble fitted to ROP cannot go beyond the
    fastest fitted rate there; the depth-of-cut member carries ω into the forecast (Detournay &
    Defourny 1992), so its forecast-mode MAE is lower and its weight (∝ 1/MAE, summing to 1 with
    the rate member's) larger."""
    x, y = drilled_hole(2400)
    ramp = np.linspace(60, 240, len(x)) * RPM * np.exp(0.05 * np.random.default_rng(5).standard_normal(len(x)))
    weights = ROPForecaster().fit(x.assign(rotary_speed=ramp), y * ramp / x["rotary_speed"].to_numpy()).weights_
    assert [m.target for m in MEMBERS] == ["cut", "rate"]
    assert np.isclose(weights.sum(), 1.0)
    assert weights[0] > weights[1]


def test_the_90_percent_interval_covers_88_to_97_percent_of_the_hole_ahead():
    """Exchangeable noise: split conformal (Lei et al. 2018) guarantees at least 90 % on average.
    Pooled over 4 seeds × 600 rows the sampling spread is about ±1.5 %; the upper end allows for
    the conformal bound's conservatism with the model's own error added to the noise."""
    covered = []
    for seed in range(4):
        x, y = drilled_hole(3000, seed=seed)
        model = ROPForecaster().fit(x.iloc[:2400], y[:2400])
        low, high = model.predict_interval(x.iloc[2400:], level=0.9)
        covered.append((y[2400:] >= low) & (y[2400:] <= high))
    assert 0.88 <= np.mean(covered) <= 0.97


def slid_hole(n: int = 3000, slide_every: int = 10) -> tuple[pd.DataFrame, np.ndarray]:
    """drilled_hole with every `slide_every`-th row a slide: no string rotation, the mud motor
    drilling at a depth of cut set by the WOB at a motor speed of 150 rpm."""
    x, y = drilled_hole(n)
    slides = np.arange(n) % slide_every == 0
    y = np.where(slides, y / x["rotary_speed"].to_numpy() * 150 * RPM, y)
    return x.assign(rotary_speed=np.where(slides, 0.0, x["rotary_speed"])), y


def test_a_slide_is_forecast_from_the_slides_of_the_fitted_hole_not_as_zero():
    """A depth log's row without rotation is hole the motor drilled: its ROP is not 0. Fitted on
    a hole with slides, the forecast of the slides ahead is as good as the rotary rows' (within
    the 15 % noise) and not flagged."""
    x, y = slid_hole()
    model = ROPForecaster().fit(x.iloc[:2400], y[:2400])
    ahead = slice(2400, 3000)
    slides = x["rotary_speed"].to_numpy()[ahead] == 0
    error = np.abs(model.predict(x.iloc[ahead]) / y[ahead] - 1)
    assert np.median(error[slides]) < 0.2
    assert not model.extrapolation(x.iloc[ahead]).mask[slides].any()


def test_slides_rows_beyond_the_horizon_and_a_new_bit_size_are_flagged():
    """Slides after a hole drilled rotating only: forecast (> 0, by the rate member) but flagged."""
    x, y = drilled_hole(3000)
    model = ROPForecaster(horizon_m=10.0).fit(x.iloc[:2400], y[:2400])
    ahead = x.iloc[2400:].copy()
    ahead.iloc[:5, ahead.columns.get_loc("rotary_speed")] = 0.0
    flags = model.extrapolation(ahead)
    depth = ahead["hole_depth"].to_numpy()
    assert flags.mask[:5].all() and any("slide" in r for r in flags.reasons)
    assert np.array_equal(flags.mask[5:], depth[5:] > x["hole_depth"].iloc[2399] + 10.0)
    assert np.all(model.predict(ahead)[:5] > 0.0)
    other_bit = x.iloc[2400:2410].assign(bit_diameter=0.3112)
    assert model.extrapolation(other_bit).mask.all()
    assert any("bit size" in r for r in model.extrapolation(other_bit).reasons)


@pytest.mark.parametrize("params, message", [({"forgetting_m": 0.0}, "forgetting_m"),
                                             ({"horizon_m": float("nan")}, "horizon_m")])
def test_bad_settings_are_refused_with_the_field(params, message):
    x, y = drilled_hole(600)
    with pytest.raises(ValueError, match=message):
        ROPForecaster(**params).fit(x, y)


def test_wells_put_one_after_another_are_kept_apart():
    """Two wells pooled (as the USROP one-for-all protocol pools them): the trailing means do not
    reach across from one well into the next, so predicting the pool equals predicting each well
    alone, and fitting on a pool works."""
    a, ya = drilled_hole(1200, seed=1)
    b, yb = drilled_hole(1200, seed=2)
    pooled = pd.concat([a, b], ignore_index=True)
    assert well_runs(pooled["hole_depth"].to_numpy()).tolist() == [0] * 1200 + [1] * 1200
    model = ROPForecaster().fit(pd.concat([a, b], ignore_index=True), np.concatenate([ya, yb]))
    other, _ = drilled_hole(900, seed=3)
    joint = model.predict(pd.concat([other, other], ignore_index=True))
    alone = model.predict(other)
    np.testing.assert_allclose(joint, np.concatenate([alone, alone]), rtol=1e-12)


def test_incomplete_input_is_refused():
    x, y = drilled_hole(600)
    with pytest.raises(ValueError, match="gamma_ray"):
        ROPForecaster().fit(x.drop(columns="gamma_ray"), y)
    with pytest.raises(ValueError, match="at least 20"):
        ROPForecaster().fit(x.iloc[:15], y[:15])
