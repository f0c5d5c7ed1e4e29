"""JONSWAP against DNV-RP-C205 (2010/2019) §3.5.5 and the random-phase sea against its spectrum.

Independent checks: the spectrum is integrated with scipy's adaptive quadrature (not the
module's trapezoid), the peak is located by a scalar optimiser, and the zero-crossing and mean
periods are compared with DNV-RP-C205's own fitted polynomials (§3.5.5.5).
"""

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import minimize_scalar

from drilltwin.physics.waves import Sea, dnv_gamma, irregular_sea, jonswap, pierson_moskowitz


def _moment(fn, order):
    value, _ = quad(lambda w: w ** order * fn(w), 1e-3, 60.0, limit=400, points=[0.5, 0.63, 0.8])
    return value


@pytest.mark.parametrize("gamma, tol", [(1.0, 1e-6), (2.0, 0.01), (3.3, 0.01), (5.0, 0.01), (7.0, 0.02)])
def test_zeroth_moment_is_hs_squared_over_16(gamma, tol):
    """DNV-RP-C205 §3.5.5: m0 = Hs²/16; exact for Pierson–Moskowitz (γ = 1), within about 1 %
    with the approximate normalisation A_γ = 1 − 0.287 ln γ (2 % allowed at γ = 7)."""
    m0 = _moment(lambda w: float(jonswap(w, 3.0, 10.0, gamma)), 0)
    assert m0 == pytest.approx(3.0 ** 2 / 16, rel=tol)


@pytest.mark.parametrize("gamma", [1.0, 3.3, 6.0])
def test_peak_at_the_peak_frequency(gamma):
    """S_J has its maximum at ωp = 2π/Tp (the PM factor and the peak enhancement both peak there)."""
    wp = 2 * math.pi / 10.0
    best = minimize_scalar(lambda w: -float(jonswap(w, 3.0, 10.0, gamma)), bounds=(0.5 * wp, 2 * wp),
                           method="bounded", options={"xatol": 1e-8})
    assert best.x == pytest.approx(wp, rel=1e-4)


@pytest.mark.parametrize("gamma", [1.0, 2.0, 3.3, 5.0, 7.0])
def test_periods_match_dnv_fits(gamma):
    """DNV-RP-C205 §3.5.5.5: Tz/Tp = 0.6673 + 0.05037γ − 0.006230γ² + 0.0003341γ³ and
    T1/Tp = 0.7303 + 0.04936γ − 0.006556γ² + 0.0003610γ³ (fits; 0.5 % allowed)."""
    fn = lambda w: float(jonswap(w, 3.0, 10.0, gamma))  # noqa: E731
    m0, m1, m2 = (_moment(fn, k) for k in range(3))
    tz = 2 * math.pi * math.sqrt(m0 / m2)
    t1 = 2 * math.pi * m0 / m1
    g = gamma
    assert tz / 10.0 == pytest.approx(0.6673 + 0.05037 * g - 0.006230 * g ** 2 + 0.0003341 * g ** 3, rel=5e-3)
    assert t1 / 10.0 == pytest.approx(0.7303 + 0.04936 * g - 0.006556 * g ** 2 + 0.0003610 * g ** 3, rel=5e-3)


def test_jonswap_with_gamma_one_is_pierson_moskowitz():
    w = np.linspace(0.2, 3.0, 50)
    assert np.allclose(jonswap(w, 2.0, 8.0, 1.0), pierson_moskowitz(w, 2.0, 8.0), rtol=1e-12)


def test_dnv_default_gamma():
    """DNV-RP-C205 §3.5.5.5: γ = 5 for Tp/√Hs ≤ 3.6, exp(5.75 − 1.15 Tp/√Hs) below 5, 1 from 5."""
    assert dnv_gamma(4.0, 7.2) == 5.0
    assert dnv_gamma(4.0, 8.6) == pytest.approx(math.exp(5.75 - 1.15 * 4.3))
    assert dnv_gamma(4.0, 20.0) == 1.0


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_time_series_variance_matches_m0(seed):
    """A three-hour random-phase record (DNV-RP-C205 §3.5.11) has sample variance m0 = Hs²/16
    within 2 %; its components carry m0 within 1 % (a Riemann sum at random points in each
    frequency bin, less the far tail the band drops)."""
    sea = irregular_sea(3.0, 10.0, 3.3, seed=seed)
    eta, _, _ = sea.sample(0.5, 21600)
    assert sea.variance_m2 == pytest.approx(9 / 16, rel=0.01)
    assert np.var(eta) == pytest.approx(9 / 16, rel=0.02)
    assert abs(np.mean(eta)) < 0.02


def test_uniform_sampling_matches_direct_sum():
    sea = irregular_sea(2.0, 8.0, seed=4, n_components=64)
    t = np.arange(5000) * 0.01
    z, v, a = sea.sample(0.01, 5000)
    assert np.allclose(z, sea.elevation(t), atol=1e-9)
    assert np.allclose(v, sea.velocity(t), atol=1e-9)
    assert np.allclose(a, sea.acceleration(t), atol=1e-9)


def test_response_scales_and_shifts_components():
    sea = Sea(np.array([0.5]), np.array([2.0]), np.array([0.0]))
    out = sea.response(lambda w: np.full(w.shape, 0.5j))
    assert out.amplitude_m[0] == pytest.approx(1.0) and out.phase_rad[0] == pytest.approx(math.pi / 2)


def test_bad_input_is_named():
    with pytest.raises(ValueError, match="gamma"):
        jonswap(1.0, 3.0, 10.0, gamma=8.0)
    with pytest.raises(ValueError, match="hs_m"):
        jonswap(1.0, 0.0, 10.0)
    with pytest.raises(ValueError, match="omega_rad_s"):
        pierson_moskowitz(np.array([0.5, np.nan]), 3.0, 10.0)


@pytest.mark.parametrize("gamma", [1.0, 2.0, 3.3, 5.0])
def test_matches_mhkit_pointwise(gamma):
    """mhkit 1.x (NREL's marine-energy toolkit, a test dependency) implements the same
    DNV-RP-C205 JONSWAP per Hz: S_f(f) = 2π·S_ω(2πf) must agree at every frequency to 1e-9 of
    the peak (both use A_γ = 1 − 0.287 ln γ)."""
    from mhkit.wave.resource import jonswap_spectrum

    f = np.linspace(0.03, 0.5, 400)
    theirs = np.asarray(jonswap_spectrum(f, 10.0, 3.0, gamma=gamma)).ravel()
    ours = 2 * math.pi * np.asarray(jonswap(2 * math.pi * f, 3.0, 10.0, gamma))
    np.testing.assert_allclose(ours, theirs, rtol=0, atol=1e-9 * theirs.max())
