"""Tests of hcobs.lti.iir: the one modal-IIR engine for ``x[k+1] = A x[k] + B u[k]``.

Reference values: ``scipy.signal.dlsim`` (an independent implementation of the same
discrete recursion) and, for the conditioning rule, ``numpy.linalg.cond`` of an
eigenvector matrix built with a known condition number.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import dlsim

from hcobs import InputError
from hcobs.lti.iir import MAX_MODAL_CONDITION, LinearRecursion, _block_steps, rows_times


def _dlsim_states(A, B, u, x0):
    """x[1..L] from scipy's dlsim (it returns x[0..L-1]; one more step gives x[L])."""
    n, m = B.shape
    _, _, x = dlsim((A, B, np.eye(n), np.zeros((n, m)), 1.0), u, x0=x0)
    return np.vstack([x[1:], A @ x[-1] + B @ u[-1]])


def _mixed_system(seed=4):
    """A stable real 5x5 A with two complex pairs and one real eigenvalue, and a 5x2 B."""
    rng = np.random.default_rng(seed)
    blocks = np.zeros((5, 5))
    for i, (r, a) in enumerate([(0.95, 0.2), (0.7, 1.1)]):
        blocks[2 * i : 2 * i + 2, 2 * i : 2 * i + 2] = r * np.array(
            [[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]]
        )
    blocks[4, 4] = -0.5
    T = rng.normal(size=(5, 5)) + 3 * np.eye(5)
    return T @ blocks @ np.linalg.inv(T), rng.normal(size=(5, 2)), rng.normal(size=(400, 2))


@pytest.mark.parametrize("method", ["auto", "modal", "schur", "loop"])
def test_every_method_equals_scipy_dlsim(method):
    A, B, u = _mixed_system()
    x0 = np.array([0.3, -0.1, 0.2, 0.0, 1.0])
    engine = LinearRecursion(A, B, method=method)
    assert engine.method == ("modal" if method == "auto" else method)
    ref = _dlsim_states(A, B, u, x0)
    np.testing.assert_allclose(engine.run(u, x0), ref, rtol=0, atol=1e-12 * np.abs(ref).max())


def test_default_input_matrix_is_the_identity_and_the_initial_state_zero():
    A, _, _ = _mixed_system()
    b = np.random.default_rng(1).normal(size=(50, 5))
    ref = _dlsim_states(A, np.eye(5), b, np.zeros(5))
    np.testing.assert_allclose(LinearRecursion(A).run(b), ref, rtol=0, atol=1e-12)


def test_defective_matrix_falls_back_to_schur():
    # A Jordan block has no eigenvector basis: cond(V) is astronomically large.
    A = np.array([[0.9, 1.0, 0.0], [0.0, 0.9, 1.0], [0.0, 0.0, 0.9]])
    u = np.random.default_rng(2).normal(size=(300, 3))
    engine = LinearRecursion(A)
    assert engine.method == "schur" and engine.condition > MAX_MODAL_CONDITION
    ref = _dlsim_states(A, np.eye(3), u, np.ones(3))
    np.testing.assert_allclose(engine.run(u, np.ones(3)), ref, rtol=0, atol=1e-11)
    with pytest.raises(InputError, match="cond"):
        LinearRecursion(A, method="modal")


@pytest.mark.parametrize("eps, expected", [(1e-4, "modal"), (1e-8, "schur")])
def test_the_conditioning_rule_is_the_stated_threshold(eps, expected):
    # V = [[1, 1], [0, eps]] has cond(V) ~ 2 / eps: 2e4 passes the 1e6 rule, 2e8 does not.
    V = np.array([[1.0, 1.0], [0.0, eps]])
    A = V @ np.diag([0.5, 0.8]) @ np.linalg.inv(V)
    engine = LinearRecursion(A)
    assert engine.method == expected
    assert (np.linalg.cond(V) <= MAX_MODAL_CONDITION) == (expected == "modal")


def test_bad_shapes_and_methods_are_named():
    with pytest.raises(InputError, match="transition must be a square"):
        LinearRecursion(np.ones((2, 3)))
    with pytest.raises(InputError, match="input_matrix must have 2 rows"):
        LinearRecursion(np.eye(2), np.ones((3, 1)))
    with pytest.raises(InputError, match="method must be one of"):
        LinearRecursion(np.eye(2), method="fast")
    with pytest.raises(InputError, match=r"inputs must have shape \(L, 1\)"):
        LinearRecursion(np.eye(2), np.ones((2, 1))).run(np.ones((5, 2)))


@pytest.mark.parametrize("method", ["modal", "schur", "loop"])
def test_reverse_run_is_the_forward_run_of_the_reversed_record(method):
    """Reference: scipy's dlsim on the time-reversed inputs, its states reversed back."""
    A, B, u = _mixed_system()
    x0 = np.array([0.3, -0.1, 0.2, 0.0, 1.0])
    ref = _dlsim_states(A, B, u[::-1], x0)[::-1]
    out = np.empty((u.shape[0], 5))
    got = LinearRecursion(A, B, method=method).run(u, x0, out=out, reverse=True)
    assert got is out
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-12 * np.abs(ref).max())


def test_run_in_place_overwrites_its_inputs_with_the_states():
    A, _, _ = _mixed_system()
    b = np.random.default_rng(3).normal(size=(5000, 5))
    ref = _dlsim_states(A, np.eye(5), b, np.ones(5))
    got = LinearRecursion(A).run(b, np.ones(5), out=b)
    assert got is b
    np.testing.assert_allclose(b, ref, rtol=0, atol=1e-12 * np.abs(ref).max())


def test_rows_times_equals_matmul_for_any_stride_and_in_place():
    """Reference: numpy's matmul of the whole array (blocks of 1820 rows for 12 x 12)."""
    rng = np.random.default_rng(5)
    x, M = rng.normal(size=(10_000, 12)), rng.normal(size=(12, 12))
    ref = x @ M
    np.testing.assert_allclose(rows_times(x, M), ref, rtol=1e-14, atol=1e-13)
    np.testing.assert_allclose(rows_times(x[::-1], M), ref[::-1], rtol=1e-14, atol=1e-13)
    assert rows_times(x, M, out=x) is x
    np.testing.assert_allclose(x, ref, rtol=1e-14, atol=1e-13)


@pytest.mark.parametrize("reverse", [False, True])
@pytest.mark.parametrize("steps", [15, 16, 17, 31, 33, 2003])
def test_blocked_run_equals_scipy_dlsim_around_the_block_length(steps, reverse):
    """The blocked modal run (no more inputs than states) cuts the record into blocks of
    16 steps here (the rule for 2 inputs and 5 states) and a partial one; every length
    around that equals dlsim (on the reversed record backwards)."""
    A, B, _ = _mixed_system()
    assert _block_steps(2, 5) == 16
    u = np.random.default_rng(6).normal(size=(steps, 2))
    x0 = np.array([0.3, -0.1, 0.2, 0.0, 1.0])
    ref = _dlsim_states(A, B, u[::-1], x0)[::-1] if reverse else _dlsim_states(A, B, u, x0)
    got = LinearRecursion(A, B).run(u, x0, reverse=reverse)
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-12 * np.abs(ref).max())


@pytest.mark.parametrize("reverse", [False, True])
def test_more_inputs_than_states_filters_each_mode_and_equals_dlsim(reverse):
    """The mode-by-mode run (more inputs than states, blocks of 16 384 rows: three here)."""
    A, _, _ = _mixed_system()
    rng = np.random.default_rng(7)
    B, u = rng.normal(size=(5, 7)), rng.normal(size=(40_000, 7))
    x0 = np.array([0.3, -0.1, 0.2, 0.0, 1.0])
    ref = _dlsim_states(A, B, u[::-1], x0)[::-1] if reverse else _dlsim_states(A, B, u, x0)
    got = LinearRecursion(A, B).run(u, x0, reverse=reverse)
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-12 * np.abs(ref).max())


def test_blocked_run_fills_a_strided_out_and_runs_backwards_in_place():
    A, _, _ = _mixed_system()
    b = np.random.default_rng(8).normal(size=(1001, 5))
    ref = _dlsim_states(A, np.eye(5), b[::-1], np.ones(5))[::-1]
    wide = np.zeros((1001, 10))
    got = LinearRecursion(A).run(b, np.ones(5), out=wide[:, ::2], reverse=True)
    np.testing.assert_allclose(wide[:, ::2], ref, rtol=0, atol=1e-12 * np.abs(ref).max())
    assert np.all(wide[:, 1::2] == 0.0) and np.shares_memory(got, wide)
    assert LinearRecursion(A).run(b, np.ones(5), out=b, reverse=True) is b
    np.testing.assert_allclose(b, ref, rtol=0, atol=1e-12 * np.abs(ref).max())


def _delay_line_system(seed=0, n_plant=20, n_delay=60, m=3):
    """A stable ill-conditioned (n_plant + n_delay)-state A, rotated dense, and a B: a
    random plant (spectral radius 0.95) driven by the end of a delay line (a nilpotent
    Jordan block, so no eigenvector basis: cond(V) ~1e16), like the ALS road models."""
    rng = np.random.default_rng(seed)
    n = n_plant + n_delay
    T = np.zeros((n, n))
    plant = rng.normal(size=(n_plant, n_plant))
    T[:n_plant, :n_plant] = 0.95 * plant / np.max(np.abs(np.linalg.eigvals(plant)))
    T[n_plant + 1 :, n_plant:-1] = np.eye(n_delay - 1)
    T[:n_plant, -1] = rng.normal(size=n_plant)
    Q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    return Q @ T @ Q.T, Q @ rng.normal(size=(n, m)), rng


def _plain_loop(A, B, u, x0):
    """x[1..L] of x[k+1] = A x[k] + B u[k], one product per step (the reference)."""
    states, x = [], np.array(x0, dtype=float)
    for uk in u:
        x = A @ x + B @ uk
        states.append(x)
    return np.array(states).reshape(len(u), A.shape[0])


@pytest.mark.parametrize("steps", [1, 3, 1001])
def test_dense_form_equals_the_plain_loop_on_an_ill_conditioned_large_system(steps):
    """Reference: the recursion written out (above). An ill-conditioned A above
    DENSE_MIN_STATES runs in dense blocks (the Schur form below), forwards and backwards,
    for the states and for outputs C x; within 1e-12 of the loop relative to its size."""
    from hcobs.lti.iir import DENSE_MIN_STATES

    A, B, rng = _delay_line_system()
    assert A.shape[0] > DENSE_MIN_STATES
    engine = LinearRecursion(A, B)
    assert engine.method == "dense" and engine.condition > MAX_MODAL_CONDITION
    u, x0 = rng.normal(size=(steps, 3)), rng.normal(size=A.shape[0])
    C = rng.normal(size=(4, A.shape[0]))
    with_outputs = LinearRecursion(A, B, output_matrix=C)
    for reverse in (False, True):
        ref = _plain_loop(A, B, u[::-1], x0)[::-1] if reverse else _plain_loop(A, B, u, x0)
        got = engine.run(u, x0, reverse=reverse)
        assert got.shape == ref.shape
        assert np.max(np.abs(got - ref)) < 1e-12 * np.max(np.abs(ref))
        outputs = ref @ C.T
        got = with_outputs.run(u, x0, reverse=reverse)
        assert np.max(np.abs(got - outputs)) < 1e-12 * np.max(np.abs(outputs))
    small, _, _ = _delay_line_system(n_plant=10, n_delay=DENSE_MIN_STATES - 10)
    engine = LinearRecursion(small)  # ill conditioned too, at the threshold
    assert engine.method == "schur" and engine.condition > MAX_MODAL_CONDITION


def test_dense_form_writes_out_and_runs_in_place():
    A, _, rng = _delay_line_system(seed=1)
    n = A.shape[0]
    b = rng.normal(size=(700, n))
    ref = _plain_loop(A, np.eye(n), b, np.ones(n))
    engine = LinearRecursion(A, method="dense")
    assert engine.run(b, np.ones(n), out=b) is b
    assert np.max(np.abs(b - ref)) < 1e-12 * np.max(np.abs(ref))


@pytest.mark.parametrize("method", ["modal", "schur", "loop", "dense"])
def test_output_matrix_gives_c_times_the_states_in_every_form(method):
    """Reference: scipy's dlsim states times C."""
    A, B, u = _mixed_system()
    C = np.random.default_rng(9).normal(size=(2, 5))
    x0 = np.array([0.3, -0.1, 0.2, 0.0, 1.0])
    ref = _dlsim_states(A, B, u, x0) @ C.T
    engine = LinearRecursion(A, B, method=method, output_matrix=C)
    assert engine.n_outputs == 2
    out = np.empty((u.shape[0], 2))
    assert engine.run(u, x0, out=out) is out
    np.testing.assert_allclose(out, ref, rtol=0, atol=1e-12 * np.abs(ref).max())
    with pytest.raises(InputError, match="output_matrix must have 5 columns"):
        LinearRecursion(A, B, output_matrix=np.ones((2, 4)))


def test_dense_block_length_follows_its_cost_rule():
    # the power of two nearest n / sqrt(m q), 2 to DENSE_MAX_BLOCK_STEPS (hand-computed)
    from hcobs.lti.iir import DENSE_MAX_BLOCK_STEPS, _dense_block_steps

    assert _dense_block_steps(4, 325, 4) == 64  # 81.25
    assert _dense_block_steps(3, 80, 80) == 4  # 5.2
    assert _dense_block_steps(1, 10_000, 1) == DENSE_MAX_BLOCK_STEPS
    assert _dense_block_steps(80, 80, 80) == 2


@pytest.mark.parametrize("eps", [1e-3, 1e-5, 1e-9, 1e-12])
def test_the_one_lu_bound_of_the_condition_never_overstates_it(eps):
    """Reference: numpy's 2-norm cond; V = [[1, 1], [0, eps]] (cond ~ 2 / eps): the bound
    says "above 1e6" only when it is, and for eps = 1e-12 it says so."""
    from hcobs.lti.iir import _condition_surely_above

    V = np.array([[1.0, 1.0], [0.0, eps]])
    above = _condition_surely_above(V, MAX_MODAL_CONDITION)
    assert not above or np.linalg.cond(V) > MAX_MODAL_CONDITION
    assert above == (eps <= 1e-9)
