"""Dryden turbulence, low-altitude form (MIL-F-8785C; MIL-HDBK-1797 §3.7), as exact
discrete-time shaping filters.

Below 1000 ft the spectra are those of MIL-F-8785C with, for the altitude h in feet,

    σ_w = 0.1 · W20,     σ_u = σ_v = σ_w / (0.177 + 0.000823 h)^0.4,
    L_w = h,             L_u = L_v = h / (0.177 + 0.000823 h)^1.2   (ft),

W20 the mean wind speed at 20 ft. Under Taylor's frozen-field hypothesis at airspeed V the
temporal autocorrelations are

    R_u(τ) = σ_u² exp(−Vτ/L_u),
    R_v(τ) = σ_v² exp(−Vτ/L_v) (1 − Vτ / (2 L_v)),   and R_w alike with L_w,

which is what the filters below reproduce: u a first-order Gauss–Markov process, v and w
the second-order filter (1 + √3 T s) / (1 + T s)², T = L/V, each discretised exactly (Van
Loan) and scaled to its stationary variance σ². A UAV flies at 1–30 m; h is clamped to
[10, 1000] ft, where the low-altitude form is stated, and V is clamped to at least
``MIN_AIRSPEED_MPS`` (the frozen field needs the air to move past the vehicle).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from scipy.linalg import expm, solve_discrete_lyapunov

FT = 0.3048  # m
MIN_AIRSPEED_MPS = 1.0


def low_altitude_scales(wind20_mps: float, altitude_m: float) -> tuple[np.ndarray, np.ndarray]:
    """(σ float[3] in m/s, L float[3] in m) of the u, v, w components for the mean wind at
    20 ft (m/s) and the altitude (m)."""
    h = min(max(altitude_m / FT, 10.0), 1000.0)
    factor = 0.177 + 0.000823 * h
    sigma_w = 0.1 * wind20_mps
    sigma_uv = sigma_w / factor ** 0.4
    length_uv = h / factor ** 1.2 * FT
    return (np.array([sigma_uv, sigma_uv, sigma_w]),
            np.array([length_uv, length_uv, h * FT]))


def correlation(component: int, sigma: float, length_m: float, airspeed_mps: float,
                lag_s: np.ndarray) -> np.ndarray:
    """The closed-form autocorrelation R(τ) (m²/s²) of component 0 (u), 1 (v) or 2 (w)."""
    x = airspeed_mps * np.abs(np.asarray(lag_s, float)) / length_m
    shape = np.exp(-x) if component == 0 else np.exp(-x) * (1 - x / 2)
    return sigma ** 2 * shape


def _discretise(a: np.ndarray, b: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Φ = exp(A dt) and the covariance Q_d of ∫ exp(A s) B dW over one step (Van Loan)."""
    n = a.shape[0]
    m = np.zeros((2 * n, 2 * n))
    m[:n, :n], m[:n, n:], m[n:, n:] = -a, b @ b.T, a.T
    e = expm(m * dt)
    phi = e[n:, n:].T
    return phi, phi @ e[:n, n:]


class DrydenFilter:
    """Three independent Dryden components (u, v, w), stepped at ``dt_s``.

    Args:
        sigma_mps: float[3] standard deviations (m/s).
        length_m: float[3] scale lengths (m).
        airspeed_mps: V, the frozen field's speed past the vehicle (clamped to
            ``MIN_AIRSPEED_MPS``).
        dt_s: the step (s).
        rng: the generator of the driving white noise.
    """

    def __init__(self, sigma_mps, length_m, airspeed_mps: float, dt_s: float,
                 rng: np.random.Generator) -> None:
        self.rng, self.airspeed_mps = rng, max(float(airspeed_mps), MIN_AIRSPEED_MPS)
        self.sigma, self.length = np.asarray(sigma_mps, float), np.asarray(length_m, float)
        self._phi, self._chol, self._out, self._state = [], [], [], []
        for i in range(3):
            t = self.length[i] / self.airspeed_mps
            if i == 0:
                a, b, c = np.array([[-1 / t]]), np.array([[1.0]]), np.array([1.0])
            else:  # (1 + √3 T s) / (T² s² + 2 T s + 1), controllable canonical form
                a = np.array([[0.0, 1.0], [-1 / t ** 2, -2 / t]])
                b, c = np.array([[0.0], [1 / t ** 2]]), np.array([1.0, math.sqrt(3) * t])
            phi, q = _discretise(a, b, dt_s)
            stationary = solve_discrete_lyapunov(phi, q)
            scale = self.sigma[i] / math.sqrt(float(c @ stationary @ c)) if self.sigma[i] \
                else 0.0
            self._phi.append(phi)
            self._chol.append(np.linalg.cholesky(q))
            self._out.append(c * scale)
            # start in the stationary distribution, so that the first sample is typical
            self._state.append(np.linalg.cholesky(stationary) @ rng.standard_normal(len(c)))

    def sample(self, n: int) -> np.ndarray:
        """float[n, 3]: the next ``n`` samples (m/s): u, v, w."""
        # one row of the driving noise a step (u: 1, v: 2, w: 2 columns), so that the
        # samples do not depend on how the steps are split into calls
        noise = self.rng.standard_normal((n, 5))
        out = np.empty((n, 3))
        for i, columns in enumerate((slice(0, 1), slice(1, 3), slice(3, 5))):
            out[:, i] = _run(self._phi[i], self._chol[i], self._out[i], self._state[i],
                             np.ascontiguousarray(noise[:, columns]))
        return out


@njit(cache=True)
def _run(phi, chol, out, state, noise):
    """y_k = out · x_k, x_k = Φ x_{k−1} + chol · noise_k, for each row of ``noise``;
    ``state`` (x) is updated in place. float64[K]."""
    n, d = noise.shape
    y = np.empty(n)
    x = np.empty(d)
    for k in range(n):
        for r in range(d):
            acc = 0.0
            for c in range(d):
                acc += phi[r, c] * state[c] + chol[r, c] * noise[k, c]
            x[r] = acc
        total = 0.0
        for r in range(d):
            state[r] = x[r]
            total += out[r] * x[r]
        y[k] = total
    return y
