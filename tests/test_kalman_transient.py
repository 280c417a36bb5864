"""The batched transients of hcobs.estimation.kalman against step-by-step references.

References (each test names its own):

* the filter's own step-by-step loop (``_run_filter(..., batched=False)``: Eq. 33-39, one
  step at a time, the path every transient took before the batch);
* a textbook Riccati / RTS recursion written out in the test (independent of the module);
* plain sequential loops for the strided scans.

Tolerances are in stationary standard deviations (means) and products of them
(covariances), the module's scaled distance: relative accuracy of every state
whatever its units.
"""

from __future__ import annotations

import numpy as np
import pytest

import hcobs.estimation.kalman as kalman
from hcobs.estimation.kalman import kalman_filter, rts_smoother, steady_state
from tests.test_kalman import bounded_measurements, small_problem, standin_12_state


def three_state_case(n_steps=600):
    """The 3-state test model whose transient is long enough to batch (~130 steps)."""
    A, C, Q, R, _, _, Y = small_problem(seed=3, n_steps=n_steps)
    return A, C, Q, R, Y, steady_state(A, C, Q, R)


def run_filter(A, C, Q, R, Y, P0, ss, batched):
    x0 = np.zeros(A.shape[0])
    return kalman._run_filter(A, C, Q, R, Y, x0, P0, ss, 1e-10, "time-varying", batched=batched)


def scaled(P, ss):
    return np.abs(np.asarray(P)) * kalman._inverse_scale(ss.predicted_covariance)


def spy_batches(monkeypatch):
    """Record the steps where the batch ran (``transient_run`` returned a result)."""
    taken = []
    original = kalman._FilterPass.transient_run

    def recording(self, k, xp, Pp):
        result = original(self, k, xp, Pp)
        if result is not None:
            taken.append((k, result[0]))
        return result

    monkeypatch.setattr(kalman._FilterPass, "transient_run", recording)
    return taken


@pytest.mark.parametrize("prior_scale", [100.0, 1e-3])
def test_batched_transient_equals_the_loop(monkeypatch, prior_scale):
    """Reference: the loop (batched=False). Large prior (100 P̄⁻, as the pipeline) and small
    (1e-3 P̄⁻: Δ_0 negative definite); asserted 1e-9 (on the 12-state model of the 13 km
    drive the same comparison gives 1e-12 std (means), 7e-13 std² (covariances))."""
    A, C, Q, R, Y, ss = three_state_case()
    P0 = prior_scale * ss.predicted_covariance
    loop = run_filter(A, C, Q, R, Y, P0, ss, batched=False)
    taken = spy_batches(monkeypatch)
    batch = run_filter(A, C, Q, R, Y, P0, ss, batched=True)
    assert taken and taken[0][0] == 0  # the batch ran, from step 0
    assert batch.converged_step == loop.converged_step
    assert taken[-1][1] == loop.converged_step  # it ends where the loop switches
    std = np.sqrt(np.diag(ss.covariance))
    assert np.max(np.abs(batch.mean - loop.mean) / std) < 1e-9
    assert np.max(np.abs(batch.predicted_mean - loop.predicted_mean) / std) < 1e-9
    stop = loop.converged_step + 1
    for name in ("covariance", "predicted_covariance"):
        got, want = getattr(batch, name)[:stop], getattr(loop, name)[:stop]
        assert np.max(scaled(got - want, ss)) < 1e-9
        assert np.array_equal(got, np.transpose(got, (0, 2, 1)))  # symmetric
    S_b, S_l = np.asarray(batch.innovation_covariance), np.asarray(loop.innovation_covariance)
    assert np.max(np.abs(S_b - S_l) / np.abs(S_l).max(axis=(1, 2))[:, None, None]) < 1e-9
    assert batch.log_likelihood == pytest.approx(loop.log_likelihood, rel=1e-12)


def test_a_nan_row_in_the_transient_falls_back_to_the_loop(monkeypatch):
    """Reference: the loop. A partial row at step 10 (fewer than _MIN_BATCH_STEPS complete
    rows before it: loop), a whole NaN row at 80 (the batch stops before it and starts
    again after it); the results equal the loop's."""
    A, C, Q, R, Y, ss = three_state_case()
    Y[10, 1] = np.nan
    Y[80] = np.nan
    P0 = 100.0 * ss.predicted_covariance
    loop = run_filter(A, C, Q, R, Y, P0, ss, batched=False)
    taken = spy_batches(monkeypatch)
    batch = run_filter(A, C, Q, R, Y, P0, ss, batched=True)
    assert taken[0] == (11, 80)  # the loop did steps 0-10 (the partial row among them)
    assert taken[1][0] == 81
    assert batch.converged_step == loop.converged_step
    std = np.sqrt(np.diag(ss.covariance))
    assert np.max(np.abs(batch.mean - loop.mean) / std) < 1e-9
    assert np.max(scaled(batch.covariance[:400] - loop.covariance[:400], ss)) < 1e-9
    assert batch.log_likelihood == pytest.approx(loop.log_likelihood, rel=1e-12)


def test_an_ill_conditioned_transient_is_refused_and_is_the_loop_exactly(monkeypatch):
    """Reference: the loop, bit for bit. On the 12-state stand-in (vehicle Q of 1e-12, near
    singular) the closed form misses the loop's own step by ~6e-9 std² (> _BATCH_RESIDUAL):
    the batch is refused and the loop runs."""
    A, C, Q, R = standin_12_state()
    _, Y = bounded_measurements(A, C, R, 1500)
    ss = steady_state(A, C, Q, R)
    P0 = 100.0 * ss.predicted_covariance
    loop = run_filter(A, C, Q, R, Y, P0, ss, batched=False)
    taken = spy_batches(monkeypatch)
    refused = run_filter(A, C, Q, R, Y, P0, ss, batched=True)
    assert taken == []
    assert np.array_equal(refused.mean, loop.mean)
    assert np.array_equal(np.asarray(refused.covariance), np.asarray(loop.covariance))
    assert refused.log_likelihood == loop.log_likelihood


def test_closed_form_riccati_transient_equals_the_textbook_recursion():
    """Reference: P(k+1|k) = A P Aᵀ − A P Cᵀ (C P Cᵀ + R)⁻¹ C P Aᵀ + Q, stepped in the test,
    for every step and for a stride of 8 (every 8th step)."""
    A, C, Q, R, _, ss = three_state_case(2)
    inv_scale = kalman._inverse_scale(ss.predicted_covariance)
    P = 100.0 * ss.predicted_covariance
    want = []
    for _ in range(96):
        want.append(P)
        gain = A @ P @ C.T @ np.linalg.inv(C @ P @ C.T + R)
        P = A @ P @ A.T - gain @ C @ P @ A.T + Q
        P = 0.5 * (P + P.T)
    want = np.array(want)
    for stride in (1, 8):
        closed, W = kalman._transient_model(ss, A, C, inv_scale, stride)
        got = kalman._riccati_transient(
            want[0], ss.predicted_covariance, closed, W, inv_scale, 0.0, 96 // stride
        )
        assert got.shape[0] == 96 // stride
        assert np.max(np.abs(got - want[::stride]) * inv_scale) < 1e-9


def textbook_rts(f, A):
    """RTS (Eq. 47-51) stepped in the test on the filter's full arrays."""
    Pf, Pp = np.asarray(f.covariance), np.asarray(f.predicted_covariance)
    xs, Ps = f.mean.copy(), Pf.copy()
    for k in range(f.mean.shape[0] - 2, -1, -1):
        F = Pf[k] @ A.T @ np.linalg.inv(Pp[k + 1])
        xs[k] = f.mean[k] + F @ (xs[k + 1] - f.predicted_mean[k + 1])
        Ps[k] = Pf[k] - F @ (Pp[k + 1] - Ps[k + 1]) @ F.T
    return xs, Ps


def test_batched_smoother_equals_the_textbook_recursion():
    """Reference: the RTS recursion stepped in the test. The smoother's varying run (strided
    scans over the filter's transient) and its end transient (closed form with powers of
    F) are both in the 600 steps; asserted 1e-9 (std, std²)."""
    A, C, Q, R, Y, ss = three_state_case()
    f = run_filter(A, C, Q, R, Y, 100.0 * ss.predicted_covariance, ss, batched=True)
    s = rts_smoother(f)
    assert not s.stationary[:100].any() and s.stationary[300]
    xs, Ps = textbook_rts(f, A)
    inv_scale = kalman._inverse_scale(ss.smoothed_covariance)
    std = np.sqrt(np.diag(ss.smoothed_covariance))
    assert np.max(np.abs(s.mean - xs) / std) < 1e-9
    assert np.max(np.abs(np.asarray(s.covariance) - Ps) * inv_scale) < 1e-9


@pytest.mark.parametrize("length", [1, 31, 77])
def test_strided_scans_equal_sequential_loops(length):
    """Reference: x_i = M_i x_(i-1) + b_i and X_i = F_i X_(i-1) F_iᵀ + B_i in a loop."""
    rng = np.random.default_rng(length)
    M = 0.3 * rng.normal(size=(length, 4, 4))
    b, x0 = rng.normal(size=(length, 4)), rng.normal(size=4)
    B, X0 = rng.normal(size=(length, 4, 4)), rng.normal(size=(4, 4))
    x, X = x0, X0
    xs, Xs = [], []
    for i in range(length):
        x = M[i] @ x + b[i]
        X = M[i] @ X @ M[i].T + B[i]
        xs.append(x)
        Xs.append(X)
    assert np.allclose(kalman._affine_scan(M, b, x0), xs, rtol=0, atol=1e-12)
    assert np.allclose(kalman._congruence_scan(M, B, X0), Xs, rtol=0, atol=1e-12)


def test_public_filter_uses_the_batch_and_tolerance_zero_does_not(monkeypatch):
    """kalman_filter batches its transient; convergence_tolerance=0 stays a pure loop."""
    A, C, Q, R, Y, ss = three_state_case(600)
    taken = spy_batches(monkeypatch)
    kalman_filter(A, C, Q, R, Y, P0=100.0 * ss.predicted_covariance, solution=ss)
    assert taken
    taken.clear()
    kalman_filter(A, C, Q, R, Y, P0=100.0 * ss.predicted_covariance, convergence_tolerance=0.0)
    assert taken == []
