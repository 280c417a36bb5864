"""Tests of hcobs.estimation.als (autocovariance least squares).

References: the innovation autocovariances of the error system computed independently
of the module — in exact rational arithmetic (sympy: the steady-state covariance from
the linear equations ``P = Ā P Āᵀ + G Q Gᵀ + L R Lᵀ`` solved as they stand, then
``C_j`` by matrix powers) and in floating point through the Kronecker form
``vec P = (I - Ā ⊗ Ā)⁻¹ vec(...)`` (the module uses Lyapunov solves instead);
simulations of the papers' example (Odelson, Rajamani & Rawlings, Automatica 42 (2006)
303–308): A = [[0.1, 0, 0.1], [0, 0.2, 0], [0, 0, 0.3]], G = [1, 2, 3]ᵀ,
C = [0.1, 0.2, 0], Qw = 0.5, Rv = 0.1, the filter from 0.4 Qw and 4 Rv, N = 15.
"""

from __future__ import annotations

import functools
import json
import warnings

import numpy as np
import pytest
import scipy.signal
import sympy

from hcobs.estimation.als import (
    als,
    als_design,
    als_from_autocovariance,
    innovation_autocovariance,
    predictor_innovations,
)
from hcobs.estimation.kalman import steady_state, steady_state_filter
from tests._errors import one_line_error

# ------------------------------------------------------------------ references

#: A small rational system with two outputs and two noise inputs (full Q and R unique).
SMALL_A = [["1/2", "1/5", "0"], ["0", "1/3", "1/4"], ["1/10", "0", "1/5"]]
SMALL_C = [["1", "0", "0"], ["0", "1", "1"]]
SMALL_G = [["1", "0"], ["0", "1"], ["1", "1"]]
SMALL_L = [["1/4", "0"], ["0", "1/5"], ["1/10", "1/10"]]
SMALL_Q = [["2", "1/2"], ["1/2", "1"]]
SMALL_R = [["3/10", "1/10"], ["1/10", "1/5"]]


def _rational(rows) -> sympy.Matrix:
    return sympy.Matrix([[sympy.Rational(x) for x in row] for row in rows])


def exact_autocovariances(A, C, G, L, Q, R, lags: int) -> np.ndarray:
    """``C_j`` of the error system in exact arithmetic (sympy), as floats at the end."""
    A, C, G, L, Q, R = (sympy.Matrix(m) for m in (A, C, G, L, Q, R))
    closed = A - L * C
    n = A.shape[0]
    unknown = sympy.Matrix(n, n, lambda i, j: sympy.Symbol(f"p{min(i, j)}_{max(i, j)}"))
    equations = unknown - closed * unknown * closed.T - G * Q * G.T - L * R * L.T
    solution = sympy.solve(list(equations), list(unknown.free_symbols), dict=True)[0]
    P = unknown.subs(solution)
    blocks = [C * P * C.T + R]
    for j in range(1, lags):
        blocks.append(C * closed**j * P * C.T - C * closed ** (j - 1) * L * R)
    return np.array([np.array(b.evalf(30).tolist(), dtype=float) for b in blocks])


def kronecker_autocovariances(A, C, G, L, Q, R, lags: int) -> np.ndarray:
    """``C_j`` by the Kronecker form of the Lyapunov equation and explicit powers."""
    closed = A - L @ C
    n = A.shape[0]
    forcing = G @ Q @ G.T + L @ R @ L.T
    P = np.linalg.solve(np.eye(n * n) - np.kron(closed, closed), forcing.reshape(-1))
    P = P.reshape(n, n)
    blocks = [C @ P @ C.T + R]
    for j in range(1, lags):
        power = np.linalg.matrix_power(closed, j)
        blocks.append(C @ power @ P @ C.T - C @ np.linalg.matrix_power(closed, j - 1) @ L @ R)
    return np.array(blocks)


PAPER_A = np.array([[0.1, 0.0, 0.1], [0.0, 0.2, 0.0], [0.0, 0.0, 0.3]])
PAPER_G = np.array([[1.0], [2.0], [3.0]])
PAPER_C = np.array([[0.1, 0.2, 0.0]])
PAPER_QW, PAPER_RV = 0.5, 0.1


@functools.cache
def _paper_gain() -> np.ndarray:
    Q = 0.4 * PAPER_QW * PAPER_G @ PAPER_G.T
    return steady_state(PAPER_A, PAPER_C, Q, [[4 * PAPER_RV]]).predictor_gain


def paper_gain() -> np.ndarray:
    """The steady-state Kalman predictor gain of the mistuned model (0.4 Qw, 4 Rv)."""
    return _paper_gain().copy()


# ------------------------------------------------------------------ exactness


def test_small_system_full_structure_recovers_q_and_r_exactly():
    A, C, G, L = (np.array(_rational(m), dtype=float) for m in (SMALL_A, SMALL_C, SMALL_G, SMALL_L))
    blocks = exact_autocovariances(
        _rational(SMALL_A), _rational(SMALL_C), _rational(SMALL_G), _rational(SMALL_L),
        _rational(SMALL_Q), _rational(SMALL_R), 6,
    )  # fmt: skip
    result = als_from_autocovariance(A, C, L, blocks, G=G)
    Q_true, R_true = np.array(_rational(SMALL_Q), float), np.array(_rational(SMALL_R), float)
    assert result.solver == "clarabel" and result.status == "optimal"
    assert result.unique and result.identifiable.all()
    assert np.allclose(result.Q, Q_true, rtol=0, atol=1e-8 * np.abs(Q_true).max())
    assert np.allclose(result.R, R_true, rtol=0, atol=1e-8 * np.abs(R_true).max())
    assert result.names == ("Q[0,0]", "Q[0,1]", "Q[1,1]", "R[0,0]", "R[0,1]", "R[1,1]")
    assert result.relative_residual < 1e-8


def test_small_system_structured_recovers_the_weights_exactly():
    A, C, G, L = (np.array(_rational(m), dtype=float) for m in (SMALL_A, SMALL_C, SMALL_G, SMALL_L))
    # SMALL_Q = 1.75 diag(1, 0) + 1 [[1/4, 1/2], [1/2, 1]]: weights of two fixed matrices
    Q_basis = [np.diag([1.0, 0.0]), np.array([[0.25, 0.5], [0.5, 1.0]])]
    R_basis = [np.diag([1.0, 0.0]), np.diag([0.0, 1.0])]
    theta, phi = (1.75, 1.0), (0.3, 0.2)
    Q_true = theta[0] * Q_basis[0] + theta[1] * Q_basis[1]
    R_true = np.diag(phi)
    blocks = exact_autocovariances(
        _rational(SMALL_A), _rational(SMALL_C), _rational(SMALL_G), _rational(SMALL_L),
        _rational(SMALL_Q), sympy.diag(sympy.Rational(3, 10), sympy.Rational(1, 5)), 6,
    )  # fmt: skip
    result = als_from_autocovariance(A, C, L, blocks, G=G, Q_basis=Q_basis, R_basis=R_basis)
    assert result.solver == "nnls" and result.unique
    assert np.allclose(result.parameters, [*theta, *phi], rtol=1e-8, atol=0)
    assert np.allclose(result.Q, Q_true, rtol=0, atol=1e-8 * np.abs(Q_true).max())
    assert np.allclose(result.R, R_true, rtol=0, atol=1e-8 * np.abs(R_true).max())


@pytest.mark.parametrize("structured", [False, True])
def test_paper_example_exact_autocovariances(structured):
    L = paper_gain()
    blocks = kronecker_autocovariances(
        PAPER_A, PAPER_C, PAPER_G, L, np.array([[PAPER_QW]]), np.array([[PAPER_RV]]), 15
    )
    bases = dict(Q_basis=[np.eye(1)], R_basis=[np.eye(1)]) if structured else {}
    result = als_from_autocovariance(PAPER_A, PAPER_C, L, blocks, G=PAPER_G, **bases)
    assert result.solver == ("nnls" if structured else "clarabel")
    assert abs(result.Q[0, 0] - PAPER_QW) < 1e-8 * PAPER_QW
    assert abs(result.R[0, 0] - PAPER_RV) < 1e-8 * PAPER_RV


def test_design_columns_are_the_autocovariances_of_unit_parameters():
    # Reference: the Kronecker form, one unit parameter at a time
    L = paper_gain()
    D, names = als_design(PAPER_A, PAPER_C, L, 15, G=PAPER_G)
    assert names == ("Q[0,0]", "R[0,0]")
    for column, (Q, R) in enumerate([([[1.0]], [[0.0]]), ([[0.0]], [[1.0]])]):
        Q, R = np.array(Q), np.array(R)
        blocks = kronecker_autocovariances(PAPER_A, PAPER_C, PAPER_G, L, Q, R, 15)
        assert np.allclose(D[:, column], blocks.ravel(), rtol=1e-12, atol=1e-15)


def test_widely_scaled_structured_parameters_are_recovered():
    # The road model's parameters span 4e-4 ... 2.5e-7: the NNLS scales its columns
    A, C, G, L = (np.array(_rational(m), dtype=float) for m in (SMALL_A, SMALL_C, SMALL_G, SMALL_L))
    Q_basis = [np.diag([1.0, 0.0]), np.diag([0.0, 1.0])]
    R_basis = [np.diag([1.0, 0.0]), np.diag([0.0, 1.0])]
    truth = np.array([4e-4, 3e-5, 2.5e-7, 1e-6])
    Q, R = np.diag(truth[:2]), np.diag(truth[2:])
    blocks = kronecker_autocovariances(A, C, G, L, Q, R, 10)
    result = als_from_autocovariance(A, C, L, blocks, G=G, Q_basis=Q_basis, R_basis=R_basis)
    assert np.allclose(result.parameters, truth, rtol=1e-8, atol=0)


# ------------------------------------------------------------------ data path


def test_predictor_innovations_match_the_loop():
    rng = np.random.default_rng(3)
    L = paper_gain()
    y = rng.normal(size=(200, 1))
    x, expected = np.zeros(3), []
    for yk in y:
        e = yk - PAPER_C @ x
        expected.append(e)
        x = PAPER_A @ x + L @ e
    got = predictor_innovations(PAPER_A, PAPER_C, L, y)
    assert np.allclose(got, np.array(expected), rtol=0, atol=1e-12)


@pytest.mark.parametrize("samples", [1000, 5, 129])
def test_large_predictors_run_in_blocks_and_match_the_loop(samples):
    # reference: the recursion written out, one product per step; a model above
    # DENSE_MIN_STATES (modes ill conditioned or not) in blocks of LinearRecursion (also
    # a record shorter than one block, and one sample past a block), from a non-zero x0
    from hcobs.lti.iir import DENSE_MIN_STATES

    rng = np.random.default_rng(5)
    n, p = DENSE_MIN_STATES + 8, 3
    A = rng.normal(size=(n, n))
    A *= 0.97 / np.max(np.abs(np.linalg.eigvals(A)))
    C = rng.normal(size=(p, n))
    L = 0.01 * rng.normal(size=(n, p))
    assert np.max(np.abs(np.linalg.eigvals(A - L @ C))) < 1.0
    y, x0 = rng.normal(size=(samples, p)), rng.normal(size=n)
    x, expected = x0.copy(), []
    for yk in y:
        e = yk - C @ x
        expected.append(e)
        x = A @ x + L @ e
    got = predictor_innovations(A, C, L, y, x0=x0)
    assert np.allclose(got, np.array(expected), rtol=0, atol=1e-10)


def test_steady_state_filter_innovations_are_the_predictors_with_gain_a_k():
    # hcobs's filter form x(k|k) = x(k|k-1) + K e(k) predicts with L = A K
    Q = 0.4 * PAPER_QW * PAPER_G @ PAPER_G.T
    R = [[4 * PAPER_RV]]
    y = np.random.default_rng(12).normal(size=(300, 1))
    filtered = steady_state_filter(PAPER_A, PAPER_C, Q, R, y)
    L = steady_state(PAPER_A, PAPER_C, Q, R).predictor_gain
    assert np.allclose(filtered.innovation, predictor_innovations(PAPER_A, PAPER_C, L, y),
                       rtol=0, atol=1e-12)  # fmt: skip


def test_sample_autocovariance_matches_the_direct_sum():
    rng = np.random.default_rng(4)
    e = rng.normal(size=(500, 2)) @ [[1.0, 0.3], [0.0, 0.5]]
    got = innovation_autocovariance(e, 7)
    for j in range(7):
        direct = sum(np.outer(e[k + j], e[k]) for k in range(500 - j)) / (500 - j)
        assert np.allclose(got[j], direct, rtol=0, atol=1e-12)


def paper_record(n_samples: int, seed: int, burn_in: int = 200) -> np.ndarray:
    """Innovations of the mistuned predictor on a simulated record of the papers' example.

    The states are simulated by scalar filters (A is triangular): x2 and x3 are
    first-order filters of w, x1 of w + 0.1 x3; the first ``burn_in`` samples (the
    system's and the predictor's start-up) are dropped.
    """
    rng = np.random.default_rng(seed)
    total = n_samples + burn_in
    w = rng.normal(0.0, np.sqrt(PAPER_QW), total)
    v = rng.normal(0.0, np.sqrt(PAPER_RV), total)
    x2 = scipy.signal.lfilter([0.0, 2.0], [1.0, -0.2], w)
    x3 = scipy.signal.lfilter([0.0, 3.0], [1.0, -0.3], w)
    x1 = scipy.signal.lfilter([0.0, 1.0], [1.0, -0.1], w + 0.1 * x3)
    y = (0.1 * x1 + 0.2 * x2 + v)[:, None]
    return predictor_innovations(PAPER_A, PAPER_C, paper_gain(), y)[burn_in:]


def paper_estimates(n_samples: int, seeds) -> tuple[np.ndarray, np.ndarray]:
    """(Qw, Rv) estimates and their standard errors over records, structured ALS, N = 15."""
    L = paper_gain()
    values, errors = [], []
    for seed in seeds:
        result = als(PAPER_A, PAPER_C, L, paper_record(n_samples, seed), lags=15, G=PAPER_G,
                     Q_basis=[np.eye(1)], R_basis=[np.eye(1)])  # fmt: skip
        assert result.unique and result.solver == "nnls"
        values.append(result.parameters)
        errors.append(result.std_errors)
    return np.array(values), np.array(errors)


# ------------------------------------------------------------------ consistency


#: Seeds per record length of the consistency test (fewer where a record costs more).
CONSISTENCY_PLAN = {1_000: range(40), 10_000: range(100, 130), 100_000: range(200, 215)}


def consistency_checks(plan) -> list[str]:
    """The consistency claims on the papers' example; the list of those that fail."""
    truth = np.array([PAPER_QW, PAPER_RV])
    spread, reported, normalised, failures = {}, {}, [], []
    for n_samples, seeds in plan.items():
        values, errors = paper_estimates(n_samples, seeds)
        spread[n_samples] = values.std(axis=0, ddof=1)
        reported[n_samples] = errors.mean(axis=0)
        normalised.append((values - truth) / errors)
        # unbiased: the mean within 3 standard errors of the mean
        bias = np.abs(values.mean(axis=0) - truth) / (spread[n_samples] / np.sqrt(len(seeds)))
        if not np.all(bias < 3):
            failures.append(f"bias at {n_samples}: {bias} standard errors of the mean")
    # each record's standard error describes the spread over records
    z = np.concatenate(normalised)
    if not (0.8 < z.std() < 1.5 and np.mean(np.abs(z) < 3) > 0.95):
        failures.append(
            f"normalised errors: std {z.std():.3g}, |z| < 3 in {np.mean(np.abs(z) < 3)}"
        )
    for small, large in zip(list(plan)[:-1], list(plan)[1:]):
        expected = np.sqrt(large / small)
        ratio = spread[small] / spread[large]
        if not np.all((expected / 2 < ratio) & (ratio < 2 * expected)):
            failures.append(f"spread {small} -> {large} fell {ratio}")
        ratio = reported[small] / reported[large]
        if not np.all(np.abs(ratio / expected - 1) < 0.25):
            failures.append(f"standard error {small} -> {large} fell {ratio}")
    return failures


@pytest.mark.slow
def test_paper_example_is_unbiased_and_its_spread_falls_as_root_n():
    assert consistency_checks(CONSISTENCY_PLAN) == []


def test_standard_errors_come_from_batches_when_the_record_allows():
    L = paper_gain()
    bases = dict(G=PAPER_G, Q_basis=[np.eye(1)], R_basis=[np.eye(1)])
    long = als(PAPER_A, PAPER_C, L, paper_record(1200, seed=4), **bases)
    short = als(PAPER_A, PAPER_C, L, paper_record(250, seed=4), **bases)  # 4 blocks of 60
    assert long.std_error_method == "batch" and short.std_error_method == "residual"
    assert np.all(np.isfinite(long.std_errors)) and np.all(np.isfinite(short.std_errors))
    blocks = kronecker_autocovariances(
        PAPER_A, PAPER_C, PAPER_G, L, np.array([[PAPER_QW]]), np.array([[PAPER_RV]]), 15
    )
    fed = als_from_autocovariance(PAPER_A, PAPER_C, L, blocks, **bases)
    assert fed.std_error_method == "residual" and np.all(fed.std_errors < 1e-12)


def test_sdp_and_nnls_agree_on_a_record():
    # one unknown per covariance: the full and the structured problems are the same
    L = paper_gain()
    e = paper_record(5000, seed=7)
    full = als(PAPER_A, PAPER_C, L, e, G=PAPER_G)
    structured = als(PAPER_A, PAPER_C, L, e, G=PAPER_G, Q_basis=[np.eye(1)], R_basis=[np.eye(1)])
    assert full.solver == "clarabel" and structured.solver == "nnls"
    assert np.allclose(full.parameters, structured.parameters, rtol=1e-7, atol=0)
    assert np.allclose(full.std_errors, structured.std_errors, rtol=1e-6, atol=0)


# ------------------------------------------------------------------ uniqueness


def test_full_q_with_identity_noise_input_is_flagged_not_unique():
    # G = I: a 3x3 Q from one output; its 6 entries cannot all be told apart
    L = paper_gain()
    e = paper_record(2000, seed=1)
    result = als(PAPER_A, PAPER_C, L, e)
    assert not result.unique
    assert not result.identifiable[:6].all()
    assert np.isnan(result.std_errors[~result.identifiable]).all()


def test_duplicated_basis_matrices_are_not_identifiable():
    L = paper_gain()
    e = paper_record(2000, seed=2)
    result = als(PAPER_A, PAPER_C, L, e, G=PAPER_G, Q_basis=[np.eye(1), 2 * np.eye(1)],
                 R_basis=[np.eye(1)])  # fmt: skip
    assert not result.unique
    assert result.identifiable.tolist() == [False, False, True]


def small_record(Q, R, n_samples: int, seed: int, burn_in: int = 100) -> np.ndarray:
    """Innovations of SMALL_L on a record of the small system, simulated step by step."""
    A, C, G, L = (np.array(_rational(m), dtype=float) for m in (SMALL_A, SMALL_C, SMALL_G, SMALL_L))
    rng = np.random.default_rng(seed)
    w = rng.multivariate_normal(np.zeros(2), Q, size=n_samples + burn_in)
    v = rng.multivariate_normal(np.zeros(2), R, size=n_samples + burn_in)
    x, y = np.zeros(3), np.empty((n_samples + burn_in, 2))
    for k in range(n_samples + burn_in):
        y[k] = C @ x + v[k]
        x = A @ x + G @ w[k]
    return predictor_innovations(A, C, L, y)[burn_in:]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_tiny_noise_is_identifiable_but_not_determined_by_the_record(seed):
    # the second channel's noise (1e-6 against 0.3) is invisible in 20 000 samples
    A, C, G, L = (np.array(_rational(m), dtype=float) for m in (SMALL_A, SMALL_C, SMALL_G, SMALL_L))
    truth = np.array([2.0, 1.0, 0.3, 1e-6])
    e = small_record(np.diag(truth[:2]), np.diag(truth[2:]), 20_000, seed)
    units = [np.diag([1.0, 0.0]), np.diag([0.0, 1.0])]
    result = als(A, C, L, e, G=G, Q_basis=units, R_basis=units)
    assert result.identifiable.all() and result.unique
    assert result.determined().tolist() == [True, True, True, False]
    assert np.all(np.abs(result.parameters - truth) < 3 * result.std_errors)
    assert result.to_dict()["parameters"]["R_basis[1]"]["determined"] is False


def test_channel_weighting_makes_the_estimate_independent_of_units():
    # output 2 in other units (x 1000): C, L, the innovations and R's basis change
    A, C, G, L = (np.array(_rational(m), dtype=float) for m in (SMALL_A, SMALL_C, SMALL_G, SMALL_L))
    e = small_record(np.diag([2.0, 1.0]), np.diag([0.3, 0.05]), 8000, seed=3)
    units = np.diag([1.0, 1000.0])
    Q_basis = [np.diag([1.0, 0.0]), np.diag([0.0, 1.0])]
    R_basis = [np.diag([1.0, 0.0]), np.diag([0.0, 1.0])]
    R_scaled = [units @ R @ units for R in R_basis]
    L_scaled = L @ np.linalg.inv(units)
    for weighting, same in (("channels", True), ("none", False)):
        kw = dict(G=G, Q_basis=Q_basis, weighting=weighting)
        plain = als(A, C, L, e, R_basis=R_basis, **kw)
        scaled = als(A, units @ C, L_scaled, e @ units, R_basis=R_scaled, **kw)
        agree = np.allclose(plain.parameters, scaled.parameters, rtol=1e-8, atol=0)
        assert agree == same, (weighting, plain.parameters, scaled.parameters)
        if same:
            assert np.allclose(plain.std_errors, scaled.std_errors, rtol=1e-6, atol=0)


def test_scaling_a_basis_matrix_scales_its_weight_and_standard_error_only():
    # parameters spanning decades (the road model's 4e-4 ... 2.5e-7): nothing may depend
    # on how the basis matrices are scaled, the batch standard errors included
    A, C, G, L = (np.array(_rational(m), dtype=float) for m in (SMALL_A, SMALL_C, SMALL_G, SMALL_L))
    e = small_record(np.diag([2.0, 1.0]), np.diag([0.3, 0.05]), 8000, seed=4)
    Q_basis = [np.diag([1.0, 0.0]), np.diag([0.0, 1.0])]
    R_basis = [np.diag([1.0, 0.0]), np.diag([0.0, 1.0])]
    factors = np.array([1e-6, 1e3, 1e7, 1e-4])
    plain = als(A, C, L, e, G=G, Q_basis=Q_basis, R_basis=R_basis)
    scaled = als(A, C, L, e, G=G, Q_basis=[f * M for f, M in zip(factors[:2], Q_basis)],
                 R_basis=[f * M for f, M in zip(factors[2:], R_basis)])  # fmt: skip
    assert plain.std_error_method == scaled.std_error_method == "batch"
    assert np.allclose(scaled.parameters * factors, plain.parameters, rtol=1e-8, atol=0)
    assert np.allclose(scaled.std_errors * factors, plain.std_errors, rtol=1e-6, atol=0)


# ------------------------------------------------------------------ bad input


def test_bad_inputs_give_one_line_errors():
    L = paper_gain()
    e = paper_record(400, seed=0)
    one_line_error(lambda: als(PAPER_A, PAPER_C, np.zeros((3, 1)) - 5.0, e), "L", "Schur")
    one_line_error(lambda: als(PAPER_A, PAPER_C, L[:2], e), "L", "shape")
    one_line_error(lambda: als(PAPER_A[:2], PAPER_C, L, e), "A", "square")
    one_line_error(lambda: als(PAPER_A, PAPER_C[:, :2], L, e), "C", "shape")
    one_line_error(lambda: als(PAPER_A, PAPER_C, L, e, lags=101), "lags", "1..100")
    one_line_error(lambda: als(PAPER_A, PAPER_C, L, e, lags=0), "lags")
    bad = e.copy()
    bad[10, 0] = np.nan
    one_line_error(lambda: als(PAPER_A, PAPER_C, L, bad), "innovations", "non-finite")
    one_line_error(lambda: als(PAPER_A, PAPER_C, L, np.hstack([e, e])), "innovations", "columns")
    one_line_error(lambda: als(PAPER_A, PAPER_C, L, e, G=PAPER_G, Q_basis=[-np.eye(1)],
                               R_basis=[np.eye(1)]), "Q_basis[0]", "semidefinite")  # fmt: skip
    one_line_error(lambda: als(PAPER_A, PAPER_C, L, e, solver="nope"), "solver")
    one_line_error(lambda: als(PAPER_A, PAPER_C, L, e, weighting="optimal"), "weighting")
    one_line_error(lambda: als_design(PAPER_A, PAPER_C, L, 0), "lags")


def test_full_q_with_structured_r_is_an_sdp_and_exact():
    A, C, G, L = (np.array(_rational(m), dtype=float) for m in (SMALL_A, SMALL_C, SMALL_G, SMALL_L))
    Q_true = np.array(_rational(SMALL_Q), dtype=float)
    R_true = np.diag([0.3, 0.2])
    blocks = kronecker_autocovariances(A, C, G, L, Q_true, R_true, 6)
    R_basis = [np.diag([1.0, 0.0]), np.diag([0.0, 1.0])]
    result = als_from_autocovariance(A, C, L, blocks, G=G, R_basis=R_basis, n_samples=10)
    assert result.solver == "clarabel" and result.unique and result.n_samples == 10
    assert result.names[-2:] == ("R_basis[0]", "R_basis[1]")
    assert np.allclose(result.Q, Q_true, rtol=0, atol=1e-8 * np.abs(Q_true).max())
    assert np.allclose(result.parameters[-2:], [0.3, 0.2], rtol=1e-8, atol=0)


@pytest.mark.parametrize("solver", ["CLARABEL", "SCS"])
def test_the_sdp_emits_no_warning(solver):
    # cvxpy >= 1.6 warns on reshape/vec without order=, and on inaccurate solutions
    L = paper_gain()
    e = paper_record(3000, seed=5)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = als(PAPER_A, PAPER_C, L, e, G=PAPER_G, solver=solver)
    assert [str(w.message) for w in caught] == []
    assert result.status == "optimal" and result.solver == solver.lower()


def test_result_to_dict_is_json_ready():
    L = paper_gain()
    result = als(PAPER_A, PAPER_C, L, paper_record(2000, seed=3))
    text = json.dumps(result.to_dict(), allow_nan=False)
    back = json.loads(text)
    assert back["unique"] is False and back["solver"] == "clarabel"
    not_identified = [k for k, v in back["parameters"].items() if not v["identifiable"]]
    assert not_identified
    assert all(back["parameters"][k]["std_error"] is None for k in not_identified)
    assert not any(back["parameters"][k]["determined"] for k in not_identified)
    one_line_error(lambda: result.determined(0.0), "max_relative_error")
