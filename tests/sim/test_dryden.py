"""pilot.sim.dryden: the filters reproduce the low-altitude Dryden spectra's closed forms —
each component's variance, its autocorrelation at several lags, and its correlation
length — and the scales follow MIL-HDBK-1797's low-altitude formulas."""

from __future__ import annotations

import numpy as np
import pytest

from pilot.sim.dryden import FT, DrydenFilter, correlation, low_altitude_scales

AIRSPEED_MPS, DT_S = 8.0, 0.02
#: samples per check: ~10 000 correlation times of the slowest (u, v) component, so the
#: tolerances below are 3–4 standard errors of each estimate (measured over seeds)
SAMPLES = 1_500_000


@pytest.fixture(scope="module")
def series():
    sigma, length = low_altitude_scales(6.0, 2.0)
    f = DrydenFilter(sigma, length, AIRSPEED_MPS, DT_S, np.random.default_rng(7))
    return sigma, length, f.sample(SAMPLES)


def autocorrelations(x: np.ndarray, lags: int) -> np.ndarray:
    """The biased estimate R̂(k) = Σ x_i x_{i+k} / (n − k) for k < ``lags``, by FFT."""
    n = len(x)
    f = np.fft.rfft(x, 2 * n)
    r = np.fft.irfft(f * np.conj(f))[:lags]
    return r / (n - np.arange(lags))


def test_the_scales_follow_the_low_altitude_formulas():
    sigma, length = low_altitude_scales(10.0, 100 * FT)  # h = 100 ft
    factor = 0.177 + 0.000823 * 100
    assert sigma[2] == pytest.approx(1.0)  # σ_w = 0.1 W20
    assert sigma[0] == sigma[1] == pytest.approx(1.0 / factor ** 0.4)
    assert length[2] == pytest.approx(100 * FT)
    assert length[0] == length[1] == pytest.approx(100 / factor ** 1.2 * FT)
    # below 10 ft the form is clamped to 10 ft
    assert np.allclose(low_altitude_scales(10.0, 0.5)[1], low_altitude_scales(10.0, 10 * FT)[1])


@pytest.mark.parametrize("component", [0, 1, 2])
def test_the_variance_is_sigma_squared(series, component):
    sigma, _, x = series
    assert np.var(x[:, component]) == pytest.approx(sigma[component] ** 2, rel=0.06)


@pytest.mark.parametrize("component", [0, 1, 2])
def test_the_autocorrelation_is_the_closed_form(series, component):
    sigma, length, x = series
    t = length[component] / AIRSPEED_MPS
    lags = np.array([max(1, round(f * t / DT_S)) for f in (0.25, 0.5, 1, 2)])
    measured = autocorrelations(x[:, component], lags.max() + 1)[lags]
    expected = correlation(component, sigma[component], length[component], AIRSPEED_MPS,
                           lags * DT_S)
    # within 0.05 σ² of the closed form at each lag
    assert np.all(np.abs(measured - expected) < 0.05 * sigma[component] ** 2)


def test_the_correlation_length_is_the_scale_length(series):
    """∫ R_u dτ · V / σ² = L_u; for v and w the closed form integrates to L / 2."""
    sigma, length, x = series
    for component, share in ((0, 1.0), (1, 0.5), (2, 0.5)):
        t = length[component] / AIRSPEED_MPS
        r = autocorrelations(x[:, component], round(6 * t / DT_S))  # past 6 T: ~e^-6
        measured = (r.sum() - r[0] / 2) * DT_S * AIRSPEED_MPS / sigma[component] ** 2
        assert measured == pytest.approx(share * length[component], rel=0.15)


def test_the_same_generator_replays_and_a_zero_sigma_is_still():
    sigma, length = low_altitude_scales(4.0, 2.0)
    a = DrydenFilter(sigma, length, 5.0, DT_S, np.random.default_rng(3)).sample(50)
    b = DrydenFilter(sigma, length, 5.0, DT_S, np.random.default_rng(3))
    assert np.array_equal(a, np.concatenate([b.sample(20), b.sample(30)]))
    still = DrydenFilter(np.zeros(3), length, 5.0, DT_S, np.random.default_rng(3))
    assert not np.any(still.sample(10))
