"""Posterior draws (forward filtering, backward sampling) against the dense joint posterior.

The oracle is independent of the filter and smoother: for a short record the whole
trajectory ``X = (x_0 .. x_{N-1})`` is one Gaussian vector whose prior precision is
block tridiagonal (``x_0 ~ N(0, P0)``, ``x_{k+1} = A x_k + w_k``), and conditioning on
the observed measurements is one dense solve. The draws must have that posterior's
mean and covariance, including the covariance *across* time steps, which independent
per-step draws would not have. The record has a gap (the step-by-step part of the
sampler) and long complete stretches (its stationary, modal-IIR part).
"""

from __future__ import annotations

import numpy as np
import pytest

from hcobs import InputError
from hcobs.estimation.kalman import (
    estimate_states,
    kalman_filter,
    posterior_samples,
    rts_smoother,
    steady_state,
)

N_STEPS = 160
GAP = slice(70, 76)
DRAWS = 6000


def _model():
    A = np.array([[1.0, 0.1], [-0.2, 0.9]])
    C = np.array([[1.0, 0.0]])
    Q = np.array([[0.02, 0.005], [0.005, 0.05]])
    R = np.array([[0.3]])
    return A, C, Q, R


def _record(seed=3):
    A, C, Q, R = _model()
    rng = np.random.default_rng(seed)
    x = np.zeros(2)
    y = np.empty((N_STEPS, 1))
    for k in range(N_STEPS):
        y[k] = C @ x + rng.normal(0.0, np.sqrt(R[0, 0]))
        x = A @ x + rng.multivariate_normal(np.zeros(2), Q)
    y[GAP] = np.nan
    return y


def _dense_posterior(y, P0):
    """Mean and covariance of the stacked trajectory given the observed rows."""
    A, C, Q, R = _model()
    n, N = 2, y.shape[0]
    precision = np.zeros((n * N, n * N))
    Qi = np.linalg.inv(Q)
    precision[:n, :n] += np.linalg.inv(P0)
    for k in range(N - 1):
        a, b = slice(n * k, n * k + n), slice(n * k + n, n * k + 2 * n)
        precision[a, a] += A.T @ Qi @ A
        precision[a, b] -= A.T @ Qi
        precision[b, a] -= Qi @ A
        precision[b, b] += Qi
    information = np.zeros(n * N)
    for k in np.flatnonzero(np.isfinite(y[:, 0])):
        a = slice(n * k, n * k + n)
        precision[a, a] += C.T @ np.linalg.inv(R) @ C
        information[a] += C.T @ np.linalg.inv(R) @ y[k]
    covariance = np.linalg.inv(precision)
    return covariance @ information, covariance


@pytest.fixture(scope="module")
def case():
    A, C, Q, R = _model()
    y = _record()
    P0 = 10.0 * steady_state(A, C, Q, R).predicted_covariance
    # a loose convergence tolerance (1e-8 stationary std products) so that most of the
    # short record runs on the stationary path
    smoothed = rts_smoother(kalman_filter(A, C, Q, R, y, P0=P0, convergence_tolerance=1e-8))
    draws = posterior_samples(smoothed, DRAWS, rng=np.random.default_rng(7))
    mean, covariance = _dense_posterior(y, P0)
    return smoothed, draws, mean, covariance


def test_the_record_exercises_both_paths_of_the_sampler(case):
    smoothed, *_ = case
    stationary = smoothed.filtered.stationary
    assert stationary.sum() >= 30  # the modal-IIR runs
    assert not stationary[GAP].any() and not stationary[0]  # the step-by-step part


def test_the_smoother_is_the_dense_posterior_mean(case):
    smoothed, _, mean, _ = case
    assert np.allclose(smoothed.mean.ravel(), mean, rtol=0, atol=1e-6)


def test_draws_have_the_posterior_mean_and_covariance_across_time(case):
    _, draws, mean, covariance = case
    flat = draws.reshape(DRAWS, -1)  # (draws, N * n), the oracle's stacking
    variance = np.diag(covariance)
    # the sample mean within 5 Monte Carlo standard errors everywhere
    z_mean = (flat.mean(axis=0) - mean) / np.sqrt(variance / DRAWS)
    assert np.abs(z_mean).max() < 5.0
    # covariances within 5 standard errors of a sample covariance,
    # sqrt((C_ii C_jj + C_ij^2) / M), on pairs of steps 0, 1, 5 and 30 apart
    centred = flat - mean
    for lag in (0, 1, 5, 30):
        i = np.arange(0, flat.shape[1] - 2 * lag, 7)
        j = i + 2 * lag  # same state, `lag` steps later
        sample = np.mean(centred[:, i] * centred[:, j], axis=0)
        exact = covariance[i, j]
        error = np.sqrt((variance[i] * variance[j] + exact**2) / DRAWS)
        assert np.abs((sample - exact) / error).max() < 5.0, lag


def test_a_lag_correlation_is_there_at_all(case):
    """Independent per-step draws would have zero correlation across steps."""
    _, _, _, covariance = case
    k = 2 * 120
    correlation = covariance[k, k + 2] / np.sqrt(covariance[k, k] * covariance[k + 2, k + 2])
    assert correlation > 0.5


def test_estimate_states_draws_the_chosen_states():
    A, C, Q, R = _model()
    y = _record(seed=4)
    P0 = 10.0 * steady_state(A, C, Q, R).predicted_covariance
    full = posterior_samples(
        rts_smoother(kalman_filter(A, C, Q, R, y, P0=P0)), 5, rng=np.random.default_rng(2)
    )
    lean = estimate_states(
        A, C, Q, R, y, states=[1], P0=P0, samples=5, rng=np.random.default_rng(2)
    )
    assert lean.samples.shape == (5, N_STEPS, 1)
    # the same generator and the same steps: the same draws (means to rounding)
    assert np.allclose(lean.samples[:, :, 0], full[:, :, 1], rtol=0, atol=1e-10)


def test_bad_requests_are_refused():
    A, C, Q, R = _model()
    y = _record()
    P0 = np.eye(2)
    with pytest.raises(InputError, match="samples need the smoother"):
        estimate_states(A, C, Q, R, y, states=[0], P0=P0, smoother=False, samples=3)
    with pytest.raises(InputError, match="samples"):
        estimate_states(A, C, Q, R, y, states=[0], P0=P0, samples=-1)
    with pytest.raises(InputError, match="count"):
        posterior_samples(rts_smoother(kalman_filter(A, C, Q, R, y, P0=P0)), 0)
