"""Kalman filtering and Rauch–Tung–Striebel smoothing for a linear Gaussian model.

The model (discrete time, Eq. 22–29 of the paper)::

    X(k+1) = A X(k) + w(k),      E[w wᵀ] = Q      (Q = blkdiag(Q, S) for the augmented model)
    u(k)   = C X(k) + v(k),      E[v vᵀ] = R

Functions
---------
:func:`kalman_filter`
    The time-varying filter of Eq. 33–39 (Joseph-form covariance update). Once its
    predicted covariance has converged to the stationary (Riccati) value within
    ``convergence_tolerance``, the remaining samples run with constant gains as a
    linear recursion in compiled code (see *Fast path* below).
:func:`steady_state_filter`
    The same recursion with the constant, filter-form gain of the discrete
    algebraic Riccati equation (DARE) from the first sample on.
:func:`rts_smoother`
    The RTS smoother of Eq. 47–51 applied to either filter's result (constant
    smoother gain wherever the filter was stationary).
:func:`estimate_states`
    Filter + smoother keeping only a few states' means and standard deviations
    (what the pipeline needs: the profile states), without the full result's
    per-step predictions and innovations, in place.
:func:`posterior_samples` (and ``estimate_states(..., samples=M)``)
    Draws of the whole state trajectory from the smoother's joint posterior
    (forward filtering, backward sampling), for intervals of any function of the
    profile (e.g. its IRI).
:func:`steady_state`
    The stationary solution: DARE covariance, filter-form and predictor gains,
    the stationary smoother gain and smoothed covariance.
:func:`model_matrices`
    ``(A, C)`` of a discrete :class:`control.StateSpace` (``B`` is ignored: the
    process noise is given as a discrete covariance).

Time indexing
-------------
Arrays are time first: ``measurements`` has shape ``(n_steps, n_outputs)`` and row
``k`` is the measurement ``u(k)`` at time ``t_k``. ``x0`` and ``P0`` are the prior
mean and covariance of the state **at the time of the first measurement**, before
it is used: ``x(0|-1) = x0``, ``P(0|-1) = P0``. Then, for every ``k``:

* ``predicted_mean[k] = x(k|k-1)``, ``predicted_covariance[k] = P(k|k-1)``
  (prior of step ``k``: measurements ``0 .. k-1`` used; row 0 is ``x0, P0``);
* ``mean[k] = x(k|k)``, ``covariance[k] = P(k|k)`` (after measurement ``k``);
* ``SmootherResult.mean[k] = x(k|n_steps-1)`` (all measurements used).

The paper counts differently (``X(0) = E[X0]`` is the estimate at step 0 and the
first measurement is ``u(1)``); to reproduce that exactly pass
``x0 = A X0`` and ``P0 = A P0 Aᵀ + Q``. This is also how filterpy's ``batch_filter``
(which predicts before each update) relates to this module.

Missing samples
---------------
A NaN in ``measurements[k]`` marks that channel as missing at step ``k``: the update
uses only the observed channels (their rows of ``C``, their block of ``R``); a row
that is all NaN is a pure prediction (``x(k|k) = x(k|k-1)``). The innovation of a
missing channel is NaN; the innovation covariance is reported for all channels.

Fast path (time-invariant models)
---------------------------------
The model matrices are constant, so the predicted covariance of the time-varying
filter converges to the stabilising DARE solution ``P̄⁻`` (when it exists). After
each prediction the filter measures::

    d(k) = max_ij |P(k|k-1)_ij − P̄⁻_ij| / sqrt(P̄⁻_ii P̄⁻_jj)

(unit-independent: the covariance error in units of the stationary standard
deviations). When ``d(k) <= convergence_tolerance`` the covariance is set to
``P̄⁻`` and, as long as the measurement rows are complete, the gain stays the
stationary gain and the mean obeys the constant linear recursion
``x(k) = (I − K C) A x(k−1) + K u(k)``. That recursion runs in the one modal-IIR
engine :class:`hcobs.lti.iir.LinearRecursion`: one first-order IIR filter per mode of
``(I − K C) A`` in its eigenvector basis, or a cascade of such filters in its Schur
basis when the eigenvectors are ill conditioned (the engine's conditioning rule), so
it costs no Python-level matrix loop per sample.
At a missing sample the filter returns to the exact loop and switches back once
the covariance has re-converged. The smoother does the same backwards with the
stationary smoother gain and the stationary smoothed covariance.

Batched transients
------------------
Before the switch, a run of at least 32 complete rows (from step 0, or after a
gap) is not stepped one matrix at a time either: with ``Ā = A (I − K̄ C)``,
``W = Cᵀ S̄⁻¹ C`` and ``Δ_k = P(k|k-1) − P̄⁻`` the Riccati difference equation has the
closed form ``Δ_k = Ā^k (I + Δ_0 G_k)⁻¹ Δ_0 (Āᵀ)^k``, ``G_k = Σ_{j<k} (Āᵀ)^j W Ā^j``
(Kailath, Sayed & Hassibi 2000, §14.7), evaluated for every 8th step by doubling and
one batched solve; the steps between, the gains, the Joseph-form filtered
covariances and the log-likelihood terms are batched products, and the mean is a
strided scan. The batch ends at the step the loop would switch at (the same test on
the same matrices), and is refused (the loop runs instead) when the closed form
misses the loop's own step ``P(k+1|k) = A P(k|k) Aᵀ + Q`` by more than 1e-11
stationary standard deviations squared, or a solve fails. The smoother's transients
are batched the same way: its time-varying run as strided scans of
``P̂(k) = B_k + F_k P̂(k+1) F_kᵀ`` and ``x̂(k) = c_k + F_k x̂(k+1)``, its end transient in
closed form, ``P̂(k) − P̂ss = F^i (P̂(k+i) − P̂ss) (Fᵀ)^i``. Results equal the
step-by-step loop to rounding (on the 12-state model of a 13 km drive: means 2e-12
std, covariances 3e-11 std², the same switch steps; ``tests/test_kalman_transient.py``).
``convergence_tolerance=0`` keeps the filter a pure loop.
``convergence_tolerance=0`` disables the switch (exact equality only): a pure loop.
The cost in accuracy is bounded by the tolerance: covariances are off by at most
``~tol`` stationary standard deviations squared, and means by a similar relative
amount (measured in ``tests/test_kalman.py``).

References
----------
Zhao, Nagayama & Xue, J. Sound Vib. 457 (2019) 92–117, Eq. 33–39 and 47–51.
Rauch, Tung & Striebel, AIAA J. 3 (1965) 1445–1450.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
from scipy.linalg.blas import idamax as _idamax
from scipy.linalg.lapack import dgesv as _dgesv
from scipy.linalg.lapack import dpotrf as _dpotrf

from hcobs._validation import (
    InputError,
    as_finite_array,
    check_choice,
    check_int,
    check_positive,
)
from hcobs.lti.iir import LinearRecursion, rows_times

__all__ = [
    "DEFAULT_CONVERGENCE_TOLERANCE",
    "CovarianceSequence",
    "FilterResult",
    "SmootherResult",
    "StateEstimate",
    "SteadyStateSolution",
    "estimate_states",
    "kalman_filter",
    "model_matrices",
    "posterior_samples",
    "rts_smoother",
    "steady_state",
    "steady_state_filter",
    "steady_state_response",
]

#: Default switch to the stationary gains: covariance error <= 1e-10 stationary
#: standard deviations squared (see the module docstring).
DEFAULT_CONVERGENCE_TOLERANCE = 1e-10

_LOG_2PI = float(np.log(2.0 * np.pi))


# --------------------------------------------------------------------------- results


@dataclass(frozen=True, eq=False)
class CovarianceSequence:
    """A time series of covariance matrices stored compactly (shared stationary value).

    Behaves like a read-only ndarray of shape ``(n_steps, n, n)``: ``seq[k]`` is the
    matrix of step ``k``, ``numpy.asarray(seq)`` materialises the full array (only do
    that when needed: 156 000 steps of a 12-state model are 180 MB), and
    :meth:`diagonal` / :meth:`std` give the per-step variances cheaply. Steps that
    share a value (every stationary step) share one stored matrix.

    Attributes
    ----------
    values : ndarray of shape (n_unique, n, n)
        The distinct matrices (read-only).
    index : ndarray of int, shape (n_steps,)
        ``seq[k] = values[index[k]]``.
    """

    values: np.ndarray
    index: np.ndarray

    @property
    def shape(self) -> tuple[int, int, int]:
        return (self.index.size, *self.values.shape[1:])

    ndim = 3

    def __len__(self) -> int:
        return self.index.size

    def __getitem__(self, key):
        return self.values[self.index[key]]

    def __array__(self, dtype=None, copy=None):
        full = self.values[self.index]
        return full if dtype is None else full.astype(dtype)

    def diagonal(self, states=None) -> np.ndarray:
        """Variances, ndarray of shape ``(n_steps, n)``, or ``(n_steps, len(states))`` for
        the given state indices (only those are gathered)."""
        diagonal = np.diagonal(self.values, axis1=1, axis2=2)
        return (diagonal if states is None else diagonal[:, states])[self.index]

    def std(self, states=None) -> np.ndarray:
        """Standard deviations ``sqrt(max(diag, 0))``, ndarray of shape ``(n_steps, n)``,
        or ``(n_steps, len(states))`` for the given state indices."""
        diagonal = np.diagonal(self.values, axis1=1, axis2=2)
        chosen = diagonal if states is None else diagonal[:, states]
        return np.sqrt(np.maximum(chosen, 0.0))[self.index]


class _SequenceBuilder:
    """Collects per-step matrices in blocks; slot 0 holds the stationary value (if any)."""

    def __init__(self, n_steps: int, stationary: np.ndarray | None):
        self.blocks = [] if stationary is None else [stationary[None]]
        self.count = len(self.blocks)
        self.index = np.full(n_steps, -1, dtype=np.int64)

    def set(self, k: int, value: np.ndarray) -> None:
        # one matrix is kept 2-D (a (1, n, n) view would be a second object per loop step)
        self.index[k] = self.count
        self.blocks.append(value)
        self.count += 1

    def set_block(self, start: int, values: np.ndarray) -> None:
        """Steps ``start .. start + len(values) - 1`` take ``values`` (shape (len, n, n))."""
        stop = start + values.shape[0]
        self.index[start:stop] = np.arange(self.count, self.count + values.shape[0])
        self.blocks.append(values)
        self.count += values.shape[0]

    def set_stationary(self, start: int, stop: int) -> None:
        self.index[start:stop] = 0

    def build(self) -> CovarianceSequence:
        blocks: list[np.ndarray] = []
        singles: list[np.ndarray] = []  # a run of loop steps' matrices, stacked at once
        for block in self.blocks:
            if block.ndim == 2:
                singles.append(block)
                continue
            if singles:
                blocks.append(np.array(singles))
                singles = []
            blocks.append(block)
        if singles:
            blocks.append(np.array(singles))
        values = np.concatenate(blocks) if blocks else np.empty((0, 0, 0))
        values.flags.writeable = False
        return CovarianceSequence(values=values, index=self.index)


@dataclass(frozen=True)
class SteadyStateSolution:
    """Stationary Kalman filter and RTS smoother quantities of a time-invariant model.

    Attributes
    ----------
    gain : ndarray of shape (n_states, n_outputs)
        Filter-form gain ``K = P̄⁻ Cᵀ (C P̄⁻ Cᵀ + R)⁻¹`` (Eq. 37 at convergence):
        ``x(k|k) = x(k|k-1) + K (u(k) − C x(k|k-1))``.
    predictor_gain : ndarray of shape (n_states, n_outputs)
        ``A K``, the gain of the one-step predictor ``x(k+1|k) = A x(k|k-1) + A K e(k)``.
        This (not ``K``) is what ``control.dlqe(A, I, C, Q, R)`` returns as ``L``.
    predicted_covariance : ndarray of shape (n_states, n_states)
        ``P̄⁻``, the stabilising solution of the DARE
        ``P = A P Aᵀ − A P Cᵀ (C P Cᵀ + R)⁻¹ C P Aᵀ + Q`` (also ``control.dlqe``'s ``P``).
    covariance : ndarray of shape (n_states, n_states)
        Filtered covariance ``P̄ = (I − K C) P̄⁻ (I − K C)ᵀ + K R Kᵀ``.
    innovation_covariance : ndarray of shape (n_outputs, n_outputs)
        ``C P̄⁻ Cᵀ + R``.
    smoother_gain : ndarray of shape (n_states, n_states)
        ``F = P̄ Aᵀ (P̄⁻)⁻¹`` (Eq. 48 at convergence; LU solve).
    smoothed_covariance : ndarray of shape (n_states, n_states)
        Fixed point of Eq. 49 far from the end of the record:
        ``P̂ = F P̂ Fᵀ + P̄ − F P̄⁻ Fᵀ`` (a Stein equation).
    riccati_residual : float
        ``max_ij |DARE residual_ij| / sqrt(P̄⁻_ii P̄⁻_jj)`` of the solution (the DARE is
        solved in coordinates scaled by the stationary standard deviations).
    """

    gain: np.ndarray
    predictor_gain: np.ndarray
    predicted_covariance: np.ndarray
    covariance: np.ndarray
    innovation_covariance: np.ndarray
    smoother_gain: np.ndarray
    smoothed_covariance: np.ndarray
    riccati_residual: float


@dataclass(frozen=True)
class FilterResult:
    """Output of :func:`kalman_filter` or :func:`steady_state_filter`.

    Attributes
    ----------
    mean : ndarray of shape (n_steps, n_states)
        ``x(k|k)``, the estimate after measurement ``k`` (state units).
    covariance : CovarianceSequence of shape (n_steps, n_states, n_states)
        ``P(k|k)`` (``numpy.asarray`` for the full array; ``.std()`` for the std).
    predicted_mean : ndarray of shape (n_steps, n_states)
        ``x(k|k-1)``; row 0 is ``x0``.
    predicted_covariance : CovarianceSequence of shape (n_steps, n_states, n_states)
        ``P(k|k-1)``; row 0 is ``P0``.
    innovation : ndarray of shape (n_steps, n_outputs)
        ``u(k) − C x(k|k-1)`` (measurement units); NaN for a missing channel.
    innovation_covariance : CovarianceSequence of shape (n_steps, n_outputs, n_outputs)
        ``C P(k|k-1) Cᵀ + R`` for all channels.
    log_likelihood : float
        ``Σ_k log N(e_k; 0, S_k)`` over the observed channels of each step
        (the exact Gaussian log-likelihood of the measurements, natural log).
    stationary : ndarray of bool, shape (n_steps,)
        True where step ``k`` used the stationary gain and covariances
        (``P(k|k-1) = P̄⁻`` and ``P(k|k) = P̄``).
    converged_step : int or None
        First stationary step (None if the filter never became stationary).
    steady_state : SteadyStateSolution or None
        The stationary solution used (None if the DARE has no stabilising solution).
    transition_matrix : ndarray of shape (n_states, n_states)
        ``A``, kept for the smoother.
    method : str
        ``"time-varying"`` or ``"steady-state"``.
    convergence_tolerance : float
        The tolerance used for the switch to the stationary gains.
    """

    mean: np.ndarray
    covariance: CovarianceSequence
    predicted_mean: np.ndarray
    predicted_covariance: CovarianceSequence
    innovation: np.ndarray
    innovation_covariance: CovarianceSequence
    log_likelihood: float
    stationary: np.ndarray
    converged_step: int | None
    steady_state: SteadyStateSolution | None
    transition_matrix: np.ndarray
    method: str
    convergence_tolerance: float


@dataclass(frozen=True)
class SmootherResult:
    """Output of :func:`rts_smoother`.

    Attributes
    ----------
    mean : ndarray of shape (n_steps, n_states)
        ``x(k|N-1)``, the estimate from all measurements (Eq. 51).
    covariance : CovarianceSequence of shape (n_steps, n_states, n_states)
        ``P(k|N-1)`` (Eq. 49); ``.std()`` gives the standard deviations.
    stationary : ndarray of bool, shape (n_steps,)
        True where the constant smoother gain ``F`` was used (step ``k`` uses
        ``F(k)``; the last step has none and is False).
    filtered : FilterResult
        The filter result that was smoothed.
    convergence_tolerance : float
        Tolerance of the switch to the stationary smoothed covariance.
    """

    mean: np.ndarray
    covariance: CovarianceSequence
    stationary: np.ndarray
    filtered: FilterResult
    convergence_tolerance: float


# --------------------------------------------------------------------------- validation


def _symmetric(name: str, value, n: int, *, definite: bool, what: str) -> np.ndarray:
    M = as_finite_array(name, value)
    if M.ndim == 0 and n == 1:
        M = M.reshape(1, 1)
    if M.shape != (n, n):
        got = "x".join(map(str, M.shape)) or "a scalar"
        raise InputError(f"{name} must be {n}x{n} ({what}), got {got}")
    scale = max(float(np.max(np.abs(M))), np.finfo(float).tiny)
    if np.max(np.abs(M - M.T)) > 1e-10 * scale:
        raise InputError(
            f"{name} must be symmetric, got max |{name} - {name}ᵀ| = {np.max(np.abs(M - M.T)):.3g}"
        )
    M = 0.5 * (M + M.T)
    lowest = float(np.linalg.eigvalsh(M)[0])
    if definite and lowest <= 0:
        raise InputError(f"{name} must be positive definite, got smallest eigenvalue {lowest:.3g}")
    if not definite and lowest < -1e-10 * scale:
        raise InputError(
            f"{name} must be positive semi-definite, got smallest eigenvalue {lowest:.3g}"
        )
    return M


def _check_model(A, C, Q, R):
    A = as_finite_array("A", A)
    if A.ndim != 2 or A.shape[0] != A.shape[1]:
        raise InputError(f"A must be a square matrix (n_states x n_states), got shape {A.shape}")
    n = A.shape[0]
    C = as_finite_array("C", C)
    if C.ndim == 1 and C.shape[0] == n:
        C = C.reshape(1, n)
    if C.ndim != 2 or C.shape[1] != n:
        raise InputError(f"C must be n_outputs x {n} (one column per state), got shape {C.shape}")
    m = C.shape[0]
    Q = _symmetric("Q", Q, n, definite=False, what="one row per state")
    R = _symmetric("R", R, m, definite=True, what="one row per measured channel")
    return A, C, Q, R


def _check_measurements(measurements, m: int) -> np.ndarray:
    try:
        Y = np.asarray(measurements, dtype=float)
    except (TypeError, ValueError):
        raise InputError("measurements must be an array of numbers") from None
    if Y.ndim == 1 and m == 1:
        Y = Y[:, None]
    if Y.ndim != 2 or Y.shape[1] != m:
        raise InputError(
            f"measurements must have shape (n_steps, {m}) (time first, one column "
            f"per channel), got {Y.shape}"
        )
    if Y.shape[0] < 1:
        raise InputError("measurements must have at least 1 step, got 0")
    if np.isinf(Y).any():
        raise InputError(
            f"measurements must be finite or NaN (missing), got "
            f"{int(np.isinf(Y).sum())} infinite value(s)"
        )
    return Y


def _check_tolerance(tol) -> float:
    return check_positive("convergence_tolerance", tol, allow_zero=True)


def model_matrices(sys) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(A, C)`` of a discrete-time :class:`control.StateSpace`.

    ``B`` is ignored (the process noise enters through the discrete covariance ``Q``,
    Eq. 22); a non-zero feedthrough ``D`` is refused (it would correlate process and
    measurement noise, which these filters do not model).

    Parameters
    ----------
    sys : control.StateSpace
        Discrete-time model (``sys.dt > 0``), e.g. ``hcobs.models.statespace.discretize(...)``.

    Returns
    -------
    A : ndarray of shape (n_states, n_states)
    C : ndarray of shape (n_outputs, n_states)

    Raises
    ------
    InputError
        If ``sys`` is not a discrete-time StateSpace or has a non-zero ``D``.

    Examples
    --------
    >>> import control
    >>> A, C = model_matrices(control.ss([[1.0]], [[1.0]], [[2.0]], [[0.0]], dt=0.01))
    >>> A.shape, C.tolist()
    ((1, 1), [[2.0]])
    """
    import control

    if not isinstance(sys, control.StateSpace):
        raise InputError(f"sys must be a control.StateSpace, got {type(sys).__name__}")
    if not control.isdtime(sys, strict=True) or sys.dt is True:
        raise InputError(f"sys must be discrete time with a numeric dt, got dt={sys.dt!r}")
    D = np.asarray(sys.D, dtype=float)
    if D.size and np.any(D != 0):
        raise InputError("sys must have D = 0 (noise inputs only), got a non-zero feedthrough")
    return np.array(sys.A, dtype=float), np.array(sys.C, dtype=float)


# --------------------------------------------------------------------------- helpers


def _sym(P: np.ndarray) -> np.ndarray:
    # == 0.5 * (P + P.T) bit for bit; a contiguous copy of P.T adds faster than the view
    return (P.T.copy() + P) * 0.5


def _inverse_scale(P: np.ndarray) -> np.ndarray:
    d = np.abs(np.diag(P))
    floor = np.finfo(float).eps * max(float(d.max(initial=0.0)), np.finfo(float).tiny)
    s = 1.0 / np.sqrt(np.maximum(d, floor))
    return np.outer(s, s)


def _distance(P: np.ndarray, Pref: np.ndarray, inv_scale: np.ndarray) -> float:
    return float(np.max(np.abs(P - Pref) * inv_scale))


def _within(P: np.ndarray, Pref: np.ndarray, inv_scale: np.ndarray, tol: float) -> bool:
    """``_distance(P, Pref, inv_scale) <= tol``, cheaply (called once per loop step).

    The largest scaled difference is found by BLAS ``idamax`` (one call instead of a
    NumPy reduction); only when it passes is the exact :func:`_distance` evaluated,
    so NaNs (which ``idamax`` may skip) never count as converged.
    """
    d = P - Pref
    d *= inv_scale  # |a - b| s == |(a - b) s| for s > 0
    flat = d.ravel()
    if abs(flat[_idamax(flat)]) > tol:
        return False
    return _distance(P, Pref, inv_scale) <= tol


def _next_false(mask: np.ndarray) -> np.ndarray:
    """``out[k]`` = smallest ``j >= k`` with ``mask[j]`` False (``len(mask)`` if none)."""
    n = mask.size
    idx = np.where(~mask, np.arange(n), n)
    return np.minimum.accumulate(idx[::-1])[::-1] if n else idx


def _runs_start(mask: np.ndarray) -> np.ndarray:
    """``out[k]``: first index of the run of True in ``mask`` that contains ``k``."""
    idx = np.where(mask, -1, np.arange(mask.size))
    return np.maximum.accumulate(idx) + 1


def _sym_stack(P: np.ndarray) -> np.ndarray:
    """:func:`_sym` of each matrix of a stack of shape (L, n, n)."""
    return (P.transpose(0, 2, 1).copy() + P) * 0.5


def _extend_powers(powers: np.ndarray, filled: int, stop: int) -> None:
    """Fill ``powers[filled:stop]`` with ``M^filled .. M^(stop-1)``, given ``powers[:filled]``
    (``M^0 = I``, ``M^1 = M``, .., ``filled >= 2``), by doubling: ``M^(i+f) = M^i M^f``,
    one batched product per doubling."""
    while filled < stop:
        take = min(filled, stop - filled)
        step = powers[filled - 1] @ powers[1]  # M^filled
        np.matmul(powers[:take], step, out=powers[filled : filled + take])
        filled += take


def _lower_inverse(L: np.ndarray) -> np.ndarray:
    """Inverses of a stack of lower-triangular matrices (b, n, n), by halves:
    ``[[L11, 0], [L21, L22]]⁻¹ = [[L11⁻¹, 0], [−L22⁻¹ L21 L11⁻¹, L22⁻¹]]`` (batched products
    only: NumPy's batched LU solve of 12x12 matrices costs ~50 batched products)."""
    n = L.shape[-1]
    if n == 1:
        return 1.0 / L
    h = n // 2
    top, bottom = _lower_inverse(L[:, :h, :h]), _lower_inverse(L[:, h:, h:])
    out = np.zeros_like(L)
    out[:, :h, :h], out[:, h:, h:] = top, bottom
    out[:, h:, :h] = -(bottom @ L[:, h:, :h] @ top)
    return out


def _spd_solve(P: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``P⁻¹ B`` for a stack of symmetric positive definite ``P`` (b, n, n): Cholesky
    ``P = L Lᵀ`` (raises ``numpy.linalg.LinAlgError`` if not positive definite), then
    ``L⁻ᵀ (L⁻¹ B)`` with :func:`_lower_inverse`."""
    inverse = _lower_inverse(np.linalg.cholesky(P))
    return inverse.transpose(0, 2, 1) @ (inverse @ B)


#: Block length of the strided scans (:func:`_affine_scan`, :func:`_congruence_scan`).
_SCAN_BLOCK = 32


def _scan_blocks(values: np.ndarray) -> tuple[np.ndarray, int]:
    """``values`` (L, ...) padded to whole blocks and shaped (blocks, _SCAN_BLOCK, ...); the
    padding (identity maps are not needed: padded steps come after the last real one)."""
    L = values.shape[0]
    blocks = -(-L // _SCAN_BLOCK)
    padded = np.zeros((blocks * _SCAN_BLOCK, *values.shape[1:]))
    padded[:L] = values
    return padded.reshape(blocks, _SCAN_BLOCK, *values.shape[1:]), L


def _affine_scan(M: np.ndarray, b: np.ndarray, x0: np.ndarray) -> np.ndarray:
    """``x_i = M_i x_{i-1} + b_i`` for ``i = 0 .. L-1`` from ``x_{-1} = x0``: shape (L, n).

    Strided, not step by step: within blocks of ``_SCAN_BLOCK`` steps the composed maps
    ``x_{b,r} = Φ_{b,r} x_in + c_{b,r}`` are built batched across the blocks, then the
    blocks are chained (one product each) and filled in (one batched product): Python
    work per block, not per step. Equal to the sequential recursion up to rounding.
    """
    Mb, L = _scan_blocks(M)
    cb, _ = _scan_blocks(b)
    Phi, c = np.empty_like(Mb), np.empty_like(cb)
    Phi[:, 0], c[:, 0] = Mb[:, 0], cb[:, 0]
    for r in range(1, _SCAN_BLOCK):
        np.matmul(Mb[:, r], Phi[:, r - 1], out=Phi[:, r])
        c[:, r] = (Mb[:, r] @ c[:, r - 1, :, None])[:, :, 0] + cb[:, r]
    starts = np.empty((Mb.shape[0], M.shape[1]))
    x = x0
    for block in range(Mb.shape[0]):
        starts[block] = x
        x = Phi[block, -1].dot(x) + c[block, -1]
    out = (Phi @ starts[:, None, :, None])[..., 0] + c
    return out.reshape(-1, M.shape[1])[:L]


def _congruence_scan(F: np.ndarray, B: np.ndarray, X0: np.ndarray) -> np.ndarray:
    """``X_i = F_i X_{i-1} F_iᵀ + B_i`` for ``i = 0 .. L-1`` from ``X_{-1} = X0``: (L, n, n).

    Strided as :func:`_affine_scan`: within a block ``X_{b,r} = Φ_{b,r} X_in Φ_{b,r}ᵀ +
    E_{b,r}`` with ``Φ_{b,r} = F_{b,r} Φ_{b,r-1}``, ``E_{b,r} = F_{b,r} E_{b,r-1} F_{b,r}ᵀ +
    B_{b,r}``. Equal to the sequential recursion up to rounding.
    """
    Fb, L = _scan_blocks(F)
    Bb, _ = _scan_blocks(B)
    Phi, E = np.empty_like(Fb), np.empty_like(Bb)
    Phi[:, 0], E[:, 0] = Fb[:, 0], Bb[:, 0]
    for r in range(1, _SCAN_BLOCK):
        np.matmul(Fb[:, r], Phi[:, r - 1], out=Phi[:, r])
        E[:, r] = Fb[:, r] @ E[:, r - 1] @ Fb[:, r].transpose(0, 2, 1) + Bb[:, r]
    starts = np.empty((Fb.shape[0], *X0.shape))
    X = X0
    for block in range(Fb.shape[0]):
        starts[block] = X
        X = Phi[block, -1].dot(X).dot(Phi[block, -1].T) + E[block, -1]
    out = Phi @ starts[:, None] @ Phi.transpose(0, 1, 3, 2) + E
    return out.reshape(-1, *X0.shape)[:L]


#: Longest batch of closed-form transient steps (memory: ~10 (n, n) stacks of this length).
_BATCH_STEPS = 4096
#: Shortest run of complete rows given to the batch (a short run is cheaper in the loop).
_MIN_BATCH_STEPS = 32
#: Largest scaled one-step residual of the batched covariances accepted (else the loop).
_BATCH_RESIDUAL = 1e-11
#: First batch size; each further batch at most doubles it (log2 batches per transient).
_FIRST_BATCH = 64
#: The closed form gives every _STRIDE-th step; the loop's step (batched across those)
#: the ones between: 1/_STRIDE of the batched 12x12 LU solves (NumPy's batched LU costs
#: ~50 batched products of the same size).
_STRIDE = 8


def _transient_model(ss: SteadyStateSolution, A, C, inv_scale, stride: int):
    """``(Ā^m, G_m)`` in coordinates scaled by the stationary standard deviations
    (``D⁻¹ Ā^m D``, ``D G_m D``; ``m = stride``): the model of :func:`_riccati_transient`
    for every ``m``-th step."""
    s = np.sqrt(np.diag(inv_scale))  # 1 / stationary standard deviations
    closed = (A - ss.predictor_gain @ C) * np.outer(s, 1.0 / s)  # D⁻¹ Ā D
    W = C.T @ np.linalg.solve(ss.innovation_covariance, C) / inv_scale  # D W D
    power, G = np.eye(A.shape[0]), np.zeros_like(A)
    for _ in range(stride):
        G += power.T @ W @ power
        power = power @ closed
    return power, G


def _riccati_transient(Pp0, P_ss, closed, W, inv_scale, tol: float, limit: int):
    """``P(k|k-1)`` of ``k = 0 .. L-1`` steps of complete rows from ``P(0|-1) = Pp0``, in
    closed form.

    With ``P̄⁻ = P_ss`` the DARE solution, ``S̄ = C P̄⁻ Cᵀ + R``, ``Ā = A (I − K̄ C)`` and
    ``Δ_k = P(k|k-1) − P̄⁻``, one Riccati step is ``Δ_{k+1} = Ā Δ_k (I + W Δ_k)⁻¹ Āᵀ``
    (``W = Cᵀ S̄⁻¹ C``, the push-through identity), and by induction::

        Δ_k = Ā^k (I + Δ_0 G_k)⁻¹ Δ_0 (Āᵀ)^k,    G_k = Σ_{j<k} (Āᵀ)^j W Ā^j

    (Kailath, Sayed & Hassibi, *Linear Estimation*, 2000, §14.7). Every ``m``-th step
    obeys the same form with ``Ā^m`` and ``G_m`` for ``Ā`` and ``W``, so ``closed`` and
    ``W`` may be those of a stride (:func:`_transient_model`; then "step" below means
    every ``m``-th step). The powers come by doubling, ``G_k`` by a cumulative sum,
    ``Δ_k`` from one batched LU solve, all in coordinates scaled by the stationary
    standard deviations (``closed``, ``W`` given so). Batches grow from
    ``_FIRST_BATCH`` steps until one holds a step within ``tol`` of ``P̄⁻`` (the loop's
    test, :func:`_within`): ``L - 1`` is that step, or ``L = limit``.

    Returns the stack of shape (L, n, n) (row 0 is ``Pp0``), or None when a solve is
    singular or a value not finite (the caller falls back to the loop).
    """
    n = P_ss.shape[0]
    D0 = (Pp0 - P_ss) * inv_scale
    powers, G, Pp = (np.empty((limit, n, n)) for _ in range(3))
    powers[0], G[0], Pp[0] = np.eye(n), 0.0, Pp0
    if limit > 1:
        powers[1] = closed
    rate = float(np.max(np.abs(np.linalg.eigvals(closed)))) ** 2  # of the distance
    filled, size = 1, min(_FIRST_BATCH, limit)
    while filled < limit:
        _extend_powers(powers, max(filled, 2), size)
        block = powers[filled - 1 : size - 1]
        G[filled:size] = G[filled - 1] + np.cumsum(block.transpose(0, 2, 1) @ W @ block, axis=0)
        try:
            M = np.linalg.solve(np.eye(n) + D0 @ G[filled:size], D0)
        except np.linalg.LinAlgError:
            return None
        block = powers[filled:size]
        Pp[filled:size] = _sym_stack(P_ss + (block @ M @ block.transpose(0, 2, 1)) / inv_scale)
        if not np.isfinite(Pp[filled:size]).all():
            return None
        distance = np.max(np.abs(Pp[filled:size] - P_ss) * inv_scale, axis=(1, 2))
        hits = np.flatnonzero(distance <= tol)
        if hits.size:
            return Pp[: filled + int(hits[0]) + 1]
        filled, size = size, _next_size(size, float(distance[-1]), tol, rate, limit)
    return Pp


def _next_size(size: int, distance: float, tol: float, rate: float, limit: int) -> int:
    """The next batch's end: the step where ``distance · rate^j`` reaches ``tol`` (the
    asymptotic decay, ``rate`` = spectral radius² of the closed loop), 5 % + 2 steps
    beyond, at most twice the batch so far."""
    if 0.0 < rate < 1.0 and distance > tol > 0.0:
        ahead = np.log(tol / distance) / np.log(rate)
        return min(size + int(1.05 * ahead) + 2, 2 * size, limit)
    return min(2 * size, limit)


# --------------------------------------------------------------------------- stationary


def _stationary_prior(A, C, Q, R) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """``(P̄⁻, S, K, relative Riccati residual)`` of the filtering DARE (:func:`steady_state`):
    the predictor's part alone, without the smoother's Lyapunov equation."""
    Pp = _sym(scipy.linalg.solve_discrete_are(A.T, C.T, Q, R))
    if not np.all(np.isfinite(Pp)):
        raise np.linalg.LinAlgError("non-finite Riccati solution")
    # Solve again in coordinates scaled by the stationary standard deviations: the
    # unscaled solution is accurate relative to max |P| only (small-variance states
    # were off by ~1e-10 of their own std² on the 12-state model; scaled: ~1e-12).
    d = np.sqrt(
        np.maximum(
            np.abs(np.diag(Pp)), np.finfo(float).eps * max(float(np.abs(np.diag(Pp)).max()), 1e-300)
        )
    )
    scale = np.outer(d, d)
    Pps = scipy.linalg.solve_discrete_are(
        (A * d[None, :] / d[:, None]).T, (C * d[None, :]).T, Q / scale, R
    )
    Pp = _sym(Pps * scale)
    if not np.all(np.isfinite(Pp)):
        raise np.linalg.LinAlgError("non-finite Riccati solution")
    S = _sym(C @ Pp @ C.T + R)
    K = np.linalg.solve(S, C @ Pp).T
    resid = A @ Pp @ A.T - A @ Pp @ C.T @ np.linalg.solve(S, C @ Pp @ A.T) + Q - Pp
    return Pp, S, K, float(np.max(np.abs(resid) / scale))


def _steady_state(A, C, Q, R) -> SteadyStateSolution:
    Pp, S, K, rel = _stationary_prior(A, C, Q, R)
    IKC = np.eye(A.shape[0]) - K @ C
    P = _sym(IKC @ Pp @ IKC.T + K @ R @ K.T)
    closed = np.abs(np.linalg.eigvals(A - A @ K @ C))
    if closed.max(initial=0.0) >= 1.0:
        raise np.linalg.LinAlgError("Riccati solution is not stabilising")
    F = np.linalg.solve(Pp, A @ P).T  # F = P Aᵀ (P⁻)⁻¹, LU solve
    Ps = _sym(scipy.linalg.solve_discrete_lyapunov(F, _sym(P - F @ Pp @ F.T)))
    return SteadyStateSolution(
        gain=K,
        predictor_gain=A @ K,
        predicted_covariance=Pp,
        covariance=P,
        innovation_covariance=S,
        smoother_gain=F,
        smoothed_covariance=Ps,
        riccati_residual=rel,
    )


def steady_state(A, C, Q, R) -> SteadyStateSolution:
    """Stationary Kalman gain and covariances from the discrete algebraic Riccati equation.

    Solves (with :func:`scipy.linalg.solve_discrete_are`) the filtering DARE::

        P̄⁻ = A P̄⁻ Aᵀ − A P̄⁻ Cᵀ (C P̄⁻ Cᵀ + R)⁻¹ C P̄⁻ Aᵀ + Q

    the limit of Eq. 34–36, and forms the filter-form gain of Eq. 37,
    ``K = P̄⁻ Cᵀ (C P̄⁻ Cᵀ + R)⁻¹``. ``control.dlqe(A, I, C, Q, R)`` solves the same
    DARE but returns the *predictor* gain ``L = A K`` (stored here as
    ``predictor_gain``) and ``P̄⁻``.

    Parameters
    ----------
    A : array_like of shape (n_states, n_states)
        Discrete transition matrix.
    C : array_like of shape (n_outputs, n_states)
        Measurement matrix.
    Q : array_like of shape (n_states, n_states)
        Discrete process noise covariance (symmetric PSD), state units squared.
    R : array_like of shape (n_outputs, n_outputs)
        Measurement noise covariance (symmetric positive definite), channel units squared.

    Returns
    -------
    SteadyStateSolution

    Raises
    ------
    InputError
        For malformed matrices, or if the DARE has no stabilising solution
        (``(A, C)`` not detectable, or a marginal mode of ``A`` not driven by ``Q``).

    Examples
    --------
    Random walk observed in noise (``q = r = 1``): ``P̄⁻ = (1 + √5)/2``.

    >>> s = steady_state([[1.0]], [[1.0]], [[1.0]], [[1.0]])
    >>> round(float(s.predicted_covariance[0, 0]), 6), round(float(s.gain[0, 0]), 6)
    (1.618034, 0.618034)
    """
    A, C, Q, R = _check_model(A, C, Q, R)
    try:
        return _steady_state(A, C, Q, R)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise InputError(
            f"(A, C, Q, R) has no stabilising Riccati solution ({exc}); the pair "
            f"(A, C) must be detectable and every marginal mode of A driven by Q"
        ) from None


def _check_solution(solution, C: np.ndarray) -> SteadyStateSolution:
    """A given stationary solution, checked against the model's sizes."""
    if not isinstance(solution, SteadyStateSolution):
        raise InputError(
            f"solution must be a SteadyStateSolution (from steady_state), got "
            f"{type(solution).__name__}"
        )
    if solution.gain.shape != C.T.shape:
        raise InputError(
            f"solution must have a {C.shape[1]}x{C.shape[0]} gain (n_states x n_outputs), "
            f"got {'x'.join(map(str, solution.gain.shape))}"
        )
    return solution


def _try_steady_state(A, C, Q, R) -> SteadyStateSolution | None:
    try:
        return _steady_state(A, C, Q, R)
    except (np.linalg.LinAlgError, ValueError):
        return None


# --------------------------------------------------------------------------- filter core


class _FilterPass:
    """One pass of the filter over a record: the arrays it fills and the work of each step.

    The loop steps (:meth:`update`) run until the gains converge (~1250 steps on the
    12-state model) and at every gap, so their cost matters: LAPACK is called directly
    (dpotrf, dgesv: no NumPy wrapper), ndarray.dot instead of the matmul ufunc, and the
    log-likelihood terms are summed at the end (:meth:`result`).
    """

    def __init__(
        self,
        A,
        C,
        Q,
        R,
        Y,
        ss: SteadyStateSolution | None,
        tol: float,
        method: str,
        lean: bool = False,
        batched: bool = True,
    ):
        N, m = Y.shape
        n = A.shape[0]
        self.A, self.C, self.Q, self.R, self.Y = A, C, Q, R, Y
        self.At, self.Ct = A.T, C.T
        self.eye = np.eye(n)
        self.ss, self.tol, self.method = ss, tol, method
        self.fixed_gain = method == "steady-state"
        self.observed = ~np.isnan(Y)
        # per-row reductions over a short axis run row by row (61 ms on 156 001 x 4; the
        # transposed copy's column reductions are elementwise: 1.6 ms)
        observed_t = np.ascontiguousarray(self.observed.T)
        self.full: np.ndarray = np.logical_and.reduce(observed_t, axis=0)
        self.any_obs: np.ndarray = np.logical_or.reduce(observed_t, axis=0)
        self.next_gap = _next_false(self.full)
        self.mean = np.empty((N, n))
        # lean: the stationary runs store neither predictions (but a run's first) nor
        # innovations; zeros (calloc) there, whose pages are never touched
        self.lean = lean
        self.pmean = np.zeros((N, n)) if lean else np.empty((N, n))
        self.innov = np.zeros((N, m)) if lean else np.full((N, m), np.nan)
        self.cov = _SequenceBuilder(N, None if ss is None else ss.covariance)
        self.pcov = _SequenceBuilder(N, None if ss is None else ss.predicted_covariance)
        self.icov = _SequenceBuilder(N, None if ss is None else ss.innovation_covariance)
        self.stationary = np.zeros(N, dtype=bool)
        self.loglik = 0.0  # the stationary runs' terms; the loop's are summed at the end
        self.quad: list[float] = []
        self.logdiag: list[np.ndarray] = []
        self.n_obs = 0
        self.rhs = np.empty((m, n + 1))  # [C P(k|k-1), e(k)] for a complete row
        # tol = 0 is the pure loop (module docstring): no batch either
        self.batched = batched and ss is not None and not self.fixed_gain and tol > 0
        self.loop_until = 0  # after a refused batch: loop steps up to here
        if ss is not None:
            self._setup_stationary(ss)

    def _setup_stationary(self, ss: SteadyStateSolution) -> None:
        self.Pp_ss, self.K_ss, self.S_ss = (
            ss.predicted_covariance,
            ss.gain,
            ss.innovation_covariance,
        )
        self.inv_scale = _inverse_scale(self.Pp_ss)
        self.IKC_ss = self.eye - self.K_ss @ self.C
        # x(k|k) = (I − K C) A x(k−1|k−1) + K u(k): the stationary runs' recursion
        self.recursion = LinearRecursion(self.IKC_ss @ self.A, self.K_ss)
        L_ss = np.linalg.cholesky(self.S_ss)
        self.logdet_ss = 2.0 * float(np.sum(np.log(np.diag(L_ss))))
        # e S⁻¹ eᵀ = |e L⁻ᵀ|²: the whitening of each innovation row, one product
        self.whitening_ss = np.linalg.inv(L_ss).T
        self.CPp_ss = self.C.dot(self.Pp_ss)

    def predict(self, k: int, x, P, filtered_stationary: bool, x0, P0):
        """``(x(k|k-1), P(k|k-1), stationary)`` (Eq. 33-34), switching to ``P̄⁻`` once within tol."""
        if k == 0:
            xp, Pp, p_stationary = x0, P0, False
        else:
            xp = self.A.dot(x)
            if filtered_stationary:
                Pp, p_stationary = self.Pp_ss, True
            else:
                Pp = self.A.dot(P).dot(self.At)
                Pp += self.Q
                Pp = _sym(Pp)
                p_stationary = False
        if self.ss is not None and not p_stationary:
            if _within(Pp, self.Pp_ss, self.inv_scale, self.tol):
                Pp, p_stationary = self.Pp_ss, True
        return xp, Pp, p_stationary

    def stationary_run(self, k: int, xp: np.ndarray) -> int:
        """Steps ``k ..`` up to the next gap with the stationary gain, in compiled code.

        Returns the first step after the run. The long arrays are written in place
        (row-block products, :func:`hcobs.lti.iir.rows_times`): no temporary of the
        run's length but the recursion's modes.
        """
        end = int(self.next_gap[k])
        mean = self.mean
        mean[k] = xp + self.K_ss.dot(self.Y[k] - self.C.dot(xp))
        if end - k > 1:
            self.recursion.run(self.Y[k + 1 : end], mean[k], out=mean[k + 1 : end])
        self.pmean[k] = xp
        quadratic = self._innovations(k, end)
        for sequence in (self.cov, self.pcov, self.icov):
            sequence.set_stationary(k, end)
        self.stationary[k:end] = True
        m = self.Y.shape[1]
        self.loglik -= 0.5 * (quadratic + (end - k) * (m * _LOG_2PI + self.logdet_ss))
        return end

    def _innovations(self, k: int, end: int) -> float:
        """Predictions and innovations of the run ``k..end-1`` in row blocks, stored unless
        lean; returns ``Σ e S⁻¹ eᵀ``. ``x(j|j-1) = A x(j-1|j-1)`` after the run's first row."""
        total, step = 0.0, 2048
        for a in range(k, end, step):
            b = min(a + step, end)
            pm = self.pmean[a:b] if not self.lean or a == k else np.empty((b - a, self.A.shape[0]))
            start = max(a, k + 1)
            rows_times(self.mean[start - 1 : b - 1], self.At, out=pm[start - a :])
            e = np.empty((b - a, self.Y.shape[1])) if self.lean else self.innov[a:b]
            rows_times(pm, self.Ct, out=e)
            np.subtract(self.Y[a:b], e, out=e)
            w = rows_times(e, self.whitening_ss).ravel()
            total += float(w.dot(w))
        return total

    def batch_from(self, k: int) -> bool:
        """Whether step ``k`` starts a transient for :meth:`transient_run` (complete rows)."""
        return (
            self.batched and k >= self.loop_until and int(self.next_gap[k]) - k >= _MIN_BATCH_STEPS
        )

    def transient_run(self, k: int, xp: np.ndarray, Pp: np.ndarray):
        """Steps ``k ..`` of complete rows before the covariance converges, batched.

        The covariances come in closed form (:meth:`_transient_covariances`), the gains
        and filtered covariances (Joseph form, as :meth:`update`) as stacks, so only the
        mean ``x(k|k) = (I − K_k C) A x(k−1|k−1) + K_k u(k)`` is stepped in Python (one
        product per step). When the batch is refused the caller runs the loop up to the
        next gap. Returns ``(next step, x(end-1|end-1), P(end-1|end-1))`` or None.
        """
        gap = int(self.next_gap[k])
        batch = self._transient_covariances(Pp, min(gap, k + _BATCH_STEPS) - k)
        if batch is None:
            self.loop_until = gap
            return None
        Pp_all, S, L_S, K, Pf = batch
        end = k + Pp_all.shape[0]
        self._transient_means(k, end, xp, K)
        for sequence, values in ((self.pcov, Pp_all), (self.icov, S), (self.cov, Pf)):
            sequence.set_block(k, values)
        pm, e = self.pmean[k:end], self.innov[k:end]
        pm[0] = xp
        rows_times(self.mean[k : end - 1], self.At, out=pm[1:])
        rows_times(pm, self.Ct, out=e)
        np.subtract(self.Y[k:end], e, out=e)
        whitened = (_lower_inverse(L_S) @ e[:, :, None])[:, :, 0]  # L⁻¹ e: e S⁻¹ eᵀ = |L⁻¹ e|²
        quadratic = np.einsum("ki,ki->k", whitened, whitened)
        self.quad.extend(quadratic.tolist())
        self.logdiag.append(np.diagonal(L_S, axis1=1, axis2=2).ravel())
        self.n_obs += e.size
        return end, self.mean[end - 1], Pf[-1]

    def _transient_covariances(self, Pp0: np.ndarray, limit: int):
        """``(P(k|k-1), S, chol S, K, P(k|k))`` stacks of at most ``limit`` steps, up to the
        first within tol of ``P̄⁻`` (excluded: it is stationary), or None if refused.

        Every ``_STRIDE``-th predicted covariance comes from :func:`_riccati_transient`,
        the ones between from the loop's step ``P(k+1|k) = A P(k|k) Aᵀ + Q``, batched
        across the strides. The batch is refused when a solve fails or the closed form
        disagrees with the loop's step from the step before it by more than
        ``_BATCH_RESIDUAL`` (scaled as the convergence test).
        """
        m, n = _STRIDE, self.A.shape[0]
        if self.ss is None:
            return None
        closed, W = _transient_model(self.ss, self.A, self.C, self.inv_scale, m)
        anchors = _riccati_transient(
            Pp0, self.Pp_ss, closed, W, self.inv_scale, self.tol, -(-limit // m)
        )
        if anchors is None:
            return None
        Pp = np.empty((anchors.shape[0], m, n, n))
        Pp[:, 0] = anchors
        columns = []
        for r in range(m):
            gains = self._gains(Pp[:, r])
            if gains is None:
                return None
            columns.append(gains)
            if r + 1 < m:
                Pp[:, r + 1] = _sym_stack(self.A @ gains[3] @ self.At + self.Q)
        step = _sym_stack(self.A @ columns[-1][3][:-1] @ self.At + self.Q)
        if not np.max(np.abs(step - anchors[1:]) * self.inv_scale, initial=0.0) <= _BATCH_RESIDUAL:
            return None
        Pp = Pp.reshape(-1, n, n)
        distance = np.max(np.abs(Pp[1:] - self.Pp_ss) * self.inv_scale, axis=(1, 2))
        hits = np.flatnonzero(distance <= self.tol)
        stop = int(hits[0]) + 1 if hits.size else min(Pp.shape[0], limit)
        stacks = [np.stack(part, axis=1) for part in zip(*columns)]
        return (Pp[:stop], *(x.reshape(-1, *x.shape[2:])[:stop] for x in stacks))

    def _gains(self, Pp: np.ndarray):
        """``(S, chol S, K, P(k|k))`` of a stack of predicted covariances (Joseph form), or
        None if an ``S`` is not positive definite."""
        CPp = self.C @ Pp
        S = _sym_stack(CPp @ self.Ct + self.R)
        try:
            L_S = np.linalg.cholesky(S)
        except np.linalg.LinAlgError:
            return None
        inverse = _lower_inverse(L_S)  # S⁻¹ C P = L⁻ᵀ L⁻¹ C P
        K = (inverse.transpose(0, 2, 1) @ (inverse @ CPp)).transpose(0, 2, 1)
        IKC = self.eye - K @ self.C
        Pf = _sym_stack(IKC @ Pp @ IKC.transpose(0, 2, 1) + K @ self.R @ K.transpose(0, 2, 1))
        return S, L_S, K, Pf

    def _transient_means(self, k: int, end: int, xp: np.ndarray, K: np.ndarray) -> None:
        """``x(j|j)`` of the batch into ``self.mean[k:end]`` (:func:`_affine_scan` of
        ``x(j|j) = (I − K_j C) A x(j−1|j−1) + K_j u(j)``; the first from ``x(k|k-1)``)."""
        Y, C = self.Y[k:end], self.C
        forced = (K @ Y[:, :, None])[:, :, 0]  # K_j u(j)
        IKC = self.eye - K @ C
        transition = IKC @ self.A
        transition[0] = IKC[0]  # step k starts from x(k|k-1), not from x(k-1|k-1)
        self.mean[k:end] = _affine_scan(transition, forced, xp)

    def update(self, k: int, xp: np.ndarray, Pp: np.ndarray, p_stationary: bool):
        """One loop step (Eq. 35-39, Joseph form); returns ``(x(k|k), P(k|k))``."""
        self.pmean[k] = xp
        if p_stationary:
            self.pcov.set_stationary(k, k + 1)
            CPp, S_full = self.CPp_ss, self.S_ss
            self.icov.set_stationary(k, k + 1)
        else:
            self.pcov.set(k, Pp)
            CPp = self.C.dot(Pp)
            S_full = CPp.dot(self.Ct)
            S_full += self.R
            S_full = _sym(S_full)
            self.icov.set(k, S_full)
        if self.any_obs[k]:
            x, P = self._correct(k, xp, Pp, CPp, S_full)
        else:
            x, P = xp, Pp
        self.mean[k] = x
        self.cov.set(k, P)
        return x, P

    def _correct(self, k: int, xp, Pp, CPp, S_full):
        """The measurement update of step k over its observed channels."""
        n = self.A.shape[0]
        K_fixed = self.K_ss if self.fixed_gain else None
        if self.full[k]:
            Co, So, Ro, Kf, rhs = self.C, S_full, self.R, K_fixed, self.rhs
            e = self.Y[k] - self.C.dot(xp)
            self.innov[k] = e
        else:
            obs = self.observed[k]
            sub = np.ix_(obs, obs)
            Co, So, Ro, CPp = self.C[obs], S_full[sub], self.R[sub], CPp[obs]
            Kf = None if K_fixed is None else K_fixed[:, obs]
            rhs = np.empty((CPp.shape[0], n + 1))
            e = self.Y[k, obs] - Co.dot(xp)
            self.innov[k, obs] = e
        Lo, info = _dpotrf(So, lower=1)
        if info != 0:
            raise np.linalg.LinAlgError(
                f"innovation covariance at step {k} is not positive definite"
            )
        rhs[:, :n] = CPp
        rhs[:, n] = e
        _, _, sol, _ = _dgesv(So, rhs)  # S⁻¹ [C P(k|k-1), e], LU as np.linalg.solve
        K = sol[:, :n].T if Kf is None else Kf
        x = xp + K.dot(e)
        IKC = self.eye - K.dot(Co)
        P = IKC.dot(Pp).dot(IKC.T)
        P += K.dot(Ro).dot(K.T)
        P = _sym(P)
        self.quad.append(e.dot(sol[:, n]))
        self.logdiag.append(Lo.diagonal())
        self.n_obs += e.shape[0]
        return x, P

    def result(self) -> FilterResult:
        loglik = self.loglik
        if self.quad:
            loglik -= 0.5 * (
                float(np.sum(self.quad))
                + self.n_obs * _LOG_2PI
                + 2.0 * float(np.sum(np.log(np.concatenate(self.logdiag))))
            )
        conv = np.flatnonzero(self.stationary)
        return FilterResult(
            mean=self.mean,
            covariance=self.cov.build(),
            predicted_mean=self.pmean,
            predicted_covariance=self.pcov.build(),
            innovation=self.innov,
            innovation_covariance=self.icov.build(),
            log_likelihood=float(loglik),
            stationary=self.stationary,
            converged_step=int(conv[0]) if conv.size else None,
            steady_state=self.ss,
            transition_matrix=self.A,
            method=self.method,
            convergence_tolerance=self.tol,
        )


def _run_filter(
    A,
    C,
    Q,
    R,
    Y,
    x0,
    P0,
    ss: SteadyStateSolution | None,
    tol: float,
    method: str,
    lean=False,
    batched=True,
) -> FilterResult:
    """The filter pass; ``batched=False`` runs every transient step in the loop."""
    run = _FilterPass(A, C, Q, R, Y, ss, tol, method, lean, batched)
    x = P = None
    filtered_stationary = False
    k = 0
    while k < Y.shape[0]:
        xp, Pp, p_stationary = run.predict(k, x, P, filtered_stationary, x0, P0)
        if p_stationary and run.full[k]:
            k = run.stationary_run(k, xp)
            x, filtered_stationary = run.mean[k - 1], True
            continue
        batch = run.transient_run(k, xp, Pp) if not p_stationary and run.batch_from(k) else None
        if batch is not None:
            k, x, P = batch
            filtered_stationary = False
            continue
        x, P = run.update(k, xp, Pp, p_stationary)
        filtered_stationary = False
        k += 1
    return run.result()


def kalman_filter(
    A,
    C,
    Q,
    R,
    measurements,
    *,
    P0,
    x0=None,
    convergence_tolerance: float = DEFAULT_CONVERGENCE_TOLERANCE,
    solution: SteadyStateSolution | None = None,
) -> FilterResult:
    """Time-varying Kalman filter (Eq. 33–39) with a converged constant-gain fast path.

    For each step ``k`` (indexing: module docstring)::

        x(k|k-1) = A x(k-1|k-1),        P(k|k-1) = A P(k-1|k-1) Aᵀ + Q      (Eq. 33–34)
        S(k)     = C P(k|k-1) Cᵀ + R,   G(k) = P(k|k-1) Cᵀ S(k)⁻¹          (Eq. 35–36)
        x(k|k)   = x(k|k-1) + G(k) [u(k) − C x(k|k-1)]                      (Eq. 37–38)
        P(k|k)   = (I − G C) P(k|k-1) (I − G C)ᵀ + G R Gᵀ                   (Eq. 39, Joseph)

    with ``x(0|-1) = x0``, ``P(0|-1) = P0``; covariances are symmetrised after each
    step and ``S`` is factorised (Cholesky), never inverted. Missing channels (NaN)
    are skipped. Once ``P(k|k-1)`` is within ``convergence_tolerance`` of the DARE
    solution (scaled distance, module docstring), complete rows are processed with
    constant gains in compiled code.

    Parameters
    ----------
    A : array_like of shape (n_states, n_states)
        Discrete transition matrix (e.g. ``expm(Aca dt)``, Eq. 25).
    C : array_like of shape (n_outputs, n_states)
        Measurement matrix.
    Q : array_like of shape (n_states, n_states)
        Discrete process noise covariance, symmetric PSD (``blkdiag(Q, S)``, see
        :mod:`hcobs.estimation.noise`), state units squared.
    R : array_like of shape (n_outputs, n_outputs)
        Measurement noise covariance, symmetric positive definite, channel units squared.
    measurements : array_like of shape (n_steps, n_outputs)
        ``u(k)``, time first; NaN marks a missing channel.
    P0 : array_like of shape (n_states, n_states), keyword-only
        Prior covariance of the state at the first measurement.
    x0 : array_like of shape (n_states,), keyword-only, optional
        Prior mean at the first measurement (default zeros).
    convergence_tolerance : float, keyword-only, default 1e-10
        Switch to the stationary gains when the predicted covariance is within this
        many stationary standard-deviation products of the DARE solution. 0: never
        switch unless exactly equal (a pure loop).
    solution : SteadyStateSolution, keyword-only, optional
        The stationary solution of these ``A, C, Q, R`` (:func:`steady_state`), if the
        caller has it already (e.g. for ``P0``): the DARE is then not solved again.
        Default: solved here (None when it has no stabilising solution).

    Returns
    -------
    FilterResult

    Raises
    ------
    InputError
        For malformed matrices or measurements, or a ``solution`` that is not a
        :class:`SteadyStateSolution` of ``n_states`` states and ``n_outputs`` outputs.
    numpy.linalg.LinAlgError
        If an innovation covariance is not positive definite.

    Examples
    --------
    A constant observed in unit noise: after ``n`` samples the variance is ``1/(n+1)``
    (prior variance 1).

    >>> r = kalman_filter([[1.0]], [[1.0]], [[0.0]], [[1.0]], [[1.0], [3.0], [2.0]], P0=[[1.0]])
    >>> r.mean[:, 0].round(3).tolist(), float(r.covariance[-1][0, 0])
    ([0.5, 1.333, 1.5], 0.25)
    """
    A, C, Q, R = _check_model(A, C, Q, R)
    n = A.shape[0]
    Y = _check_measurements(measurements, C.shape[0])
    x0 = np.zeros(n) if x0 is None else as_finite_array("x0", x0, shape=(n,))
    P0 = _symmetric("P0", P0, n, definite=False, what="one row per state")
    tol = _check_tolerance(convergence_tolerance)
    ss = _try_steady_state(A, C, Q, R) if solution is None else _check_solution(solution, C)
    return _run_filter(A, C, Q, R, Y, x0, P0, ss, tol, "time-varying")


def steady_state_filter(
    A,
    C,
    Q,
    R,
    measurements,
    *,
    x0=None,
    P0=None,
    convergence_tolerance: float = DEFAULT_CONVERGENCE_TOLERANCE,
) -> FilterResult:
    """Steady-state Kalman filter: Eq. 37–38 with the constant DARE gain from step 0.

    ``x(k|k) = x(k|k-1) + K [u(k) − C x(k|k-1)]``, ``K`` from :func:`steady_state`.
    At a step with missing channels the columns of ``K`` for those channels are
    dropped (an all-NaN row is a pure prediction). The reported covariances are the
    exact error covariances of this fixed-gain estimator (Joseph form, valid for any
    gain): the stationary values, except after ``P0 != P̄⁻`` or a gap until they
    re-converge within ``convergence_tolerance``. Complete rows at the stationary
    covariance run in compiled code.

    Parameters
    ----------
    A, C, Q, R, measurements
        As for :func:`kalman_filter`.
    x0 : array_like of shape (n_states,), keyword-only, optional
        Prior mean at the first measurement (default zeros).
    P0 : array_like of shape (n_states, n_states), keyword-only, optional
        Prior covariance (default the stationary ``P̄⁻``: stationary from step 0).
    convergence_tolerance : float, keyword-only, default 1e-10
        As for :func:`kalman_filter`.

    Returns
    -------
    FilterResult
        ``method == "steady-state"``.

    Raises
    ------
    InputError
        For malformed input or if the DARE has no stabilising solution.

    Examples
    --------
    >>> r = steady_state_filter([[1.0]], [[1.0]], [[1.0]], [[1.0]], [[1.0], [2.0]])
    >>> r.mean[:, 0].round(4).tolist(), bool(r.stationary.all())
    ([0.618, 1.4721], True)
    """
    A, C, Q, R = _check_model(A, C, Q, R)
    n = A.shape[0]
    Y = _check_measurements(measurements, C.shape[0])
    ss = steady_state(A, C, Q, R)
    x0 = np.zeros(n) if x0 is None else as_finite_array("x0", x0, shape=(n,))
    if P0 is None:
        P0 = ss.predicted_covariance
    else:
        P0 = _symmetric("P0", P0, n, definite=False, what="one row per state")
    tol = _check_tolerance(convergence_tolerance)
    return _run_filter(A, C, Q, R, Y, x0, P0, ss, tol, "steady-state")


# --------------------------------------------------------------------------- smoother


class _SmootherPass:
    """One backward pass of the RTS smoother over a :class:`FilterResult`.

    ``constant[k]``: ``F(k)`` is the stationary gain (k = 0 .. N-2); ``cov_stat[k]``:
    moreover the filter covariances are stationary, so ``P̂`` may switch to its
    stationary value. The per-step work calls LAPACK directly (dgesv, the LU solve)
    and ndarray.dot, as the filter's loop does.
    """

    def __init__(self, filtered: FilterResult, tol: float, in_place: bool = False):
        xf, Pf, Pp = filtered.mean, filtered.covariance, filtered.predicted_covariance
        N, n = xf.shape
        ss = filtered.steady_state
        self.constant = np.zeros(N, dtype=bool)
        if ss is not None and N > 1:
            fixed_gain = filtered.method == "steady-state"
            self.constant[:-1] = True if fixed_gain else filtered.stationary[:-1]
        self.cov_stat = self.constant & filtered.stationary
        self.const_start = _runs_start(self.constant)
        self.varying_start = _runs_start(~self.constant)
        self.cov_start = _runs_start(self.cov_stat)
        self.A, self.xf, self.xp, self.tol = (
            filtered.transition_matrix,
            xf,
            filtered.predicted_mean,
            tol,
        )
        self.Pf_vals, self.Pf_idx = Pf.values, Pf.index
        self.Pp_vals, self.Pp_idx = Pp.values, Pp.index
        # in place: x̂(k) needs x(k|k) and x̂(k+1) only, so it may overwrite x(k|k)
        self.xs = xf if in_place else np.empty_like(xf)
        self.xs[-1] = xf[-1]
        self.Ps = _SequenceBuilder(N, None if ss is None else ss.smoothed_covariance)
        self.Ps_next = Pf[N - 1]
        self.Ps.set(N - 1, self.Ps_next)
        if ss is not None and self.constant.any():
            self.F_ss, self.Ps_ss = ss.smoother_gain, ss.smoothed_covariance
            self.F_ssT = self.F_ss.T
            # decay per step of the distance to P̂ss (batch sizes of _stationary_transient)
            self.rate = float(np.max(np.abs(np.linalg.eigvals(self.F_ss)))) ** 2
            self.inv_scale = _inverse_scale(self.Ps_ss)
            # x̂(k) = F x̂(k+1) + (I − F A) x(k|k), run backwards (reverse=True)
            self.recursion = LinearRecursion(self.F_ss, np.eye(n) - self.F_ss @ self.A)

    def varying_run(self, k: int) -> int:
        """Steps ``k, k-1, ..`` with their own gains ``F(k)`` (Eq. 48-51), down to the next
        constant-gain step; returns it (or -1).

        The gains and the data-free terms come as stacks (``_BATCH_STEPS`` at most at a
        time): ``Fᵀ = P(j+1|j)⁻¹ A P(j|j)`` (batched LU), ``B_j = P(j|j) − F P(j+1|j) Fᵀ``
        and ``c_j = x(j|j) − F x(j+1|j)``, so each step is ``P̂(j) = B_j + F P̂(j+1) Fᵀ``,
        ``x̂(j) = c_j + F x̂(j+1)`` (Eq. 49-51 regrouped), two strided scans
        (:func:`_congruence_scan`, :func:`_affine_scan`; symmetrised as a stack after).
        """
        lo = max(int(self.varying_start[k]), k - _BATCH_STEPS + 1)
        Pf = self.Pf_vals[self.Pf_idx[lo : k + 1]]
        Pp = self.Pp_vals[self.Pp_idx[lo + 1 : k + 2]]
        try:
            Ft = _spd_solve(Pp, self.A @ Pf)  # Fᵀ = P(j+1|j)⁻¹ A P(j|j), Cholesky
        except np.linalg.LinAlgError:
            Ft = np.linalg.solve(Pp, self.A @ Pf)  # LU: "Singular matrix" if it is
        F = Ft.transpose(0, 2, 1)
        B = Pf - F @ Pp @ Ft
        c = self.xf[lo : k + 1] - (F @ self.xp[lo + 1 : k + 2, :, None])[:, :, 0]
        # backwards in time: the scans run over the reversed stacks
        self.xs[lo : k + 1] = _affine_scan(F[::-1], c[::-1], self.xs[k + 1])[::-1]
        Ps = _sym_stack(_congruence_scan(F[::-1], B[::-1], self.Ps_next)[::-1])
        self.Ps.set_block(lo, Ps)
        self.Ps_next = Ps[0]
        return lo - 1

    def constant_run(self, k: int) -> int:
        """The run ``a..k`` of constant gain, means in compiled code; returns ``a - 1``."""
        a = int(self.const_start[k])
        self.recursion.run(self.xf[a : k + 1], self.xs[k + 1], out=self.xs[a : k + 1], reverse=True)
        j = k
        while j >= a:
            if self.cov_stat[j]:
                if _within(self.Ps_next, self.Ps_ss, self.inv_scale, self.tol):
                    start = max(int(self.cov_start[j]), a)
                    self.Ps.set_stationary(start, j + 1)
                    self.Ps_next = self.Ps_ss
                    j = start - 1
                else:
                    j = self._stationary_transient(max(int(self.cov_start[j]), a), j)
                continue
            Pp_next = self.Pp_vals[self.Pp_idx[j + 1]]
            Ps = self.Pf_vals[self.Pf_idx[j]] - self.F_ss.dot(Pp_next - self.Ps_next).dot(
                self.F_ssT
            )
            self.Ps_next = _sym(Ps)
            self.Ps.set(j, self.Ps_next)
            j -= 1
        return a - 1

    def _stationary_transient(self, start: int, j: int) -> int:
        """``P̂`` of steps ``j, j-1, .. >= start`` (stationary filter covariances) until it is
        within tol of ``P̂ss``, in closed form; returns the next step down.

        There Eq. 49 reads ``P̂(i) = P̄ − F (P̄⁻ − P̂(i+1)) Fᵀ``, whose fixed point is
        ``P̂ss``, so ``P̂(j+1-i) − P̂ss = F^i (P̂(j+1) − P̂ss) (Fᵀ)^i``: the powers by
        doubling, the convergence test per step as the loop's (batches grow as in
        :func:`_riccati_transient`).
        """
        limit = min(j - start + 1, _BATCH_STEPS)
        n = self.F_ss.shape[0]
        E0 = self.Ps_next - self.Ps_ss
        powers = np.empty((limit + 1, n, n))
        powers[0], powers[1] = np.eye(n), self.F_ss
        filled, size = 1, min(_FIRST_BATCH, limit) + 1
        while True:
            _extend_powers(powers, max(filled, 2), size)
            block = powers[filled:size]
            Ps = _sym_stack(self.Ps_ss + block @ E0 @ block.transpose(0, 2, 1))
            distance = np.max(np.abs(Ps - self.Ps_ss) * self.inv_scale, axis=(1, 2))
            hits = np.flatnonzero(distance <= self.tol)
            stop = filled + int(hits[0]) + 1 if hits.size else size
            self.Ps.set_block(j - (stop - 1 - filled), Ps[: stop - filled][::-1])
            j -= stop - filled
            self.Ps_next = Ps[stop - filled - 1]
            if hits.size or size > limit:
                return j
            last = float(distance[-1])
            filled, size = size, _next_size(size, last, self.tol, self.rate, limit + 1)


def _smooth(filtered: FilterResult, tol: float, in_place: bool = False) -> _SmootherPass:
    run = _SmootherPass(filtered, tol, in_place)
    k = filtered.mean.shape[0] - 2
    while k >= 0:
        k = run.constant_run(k) if run.constant[k] else run.varying_run(k)
    return run


def _psd_root(M: np.ndarray) -> np.ndarray:
    """``S`` with ``S Sᵀ = M`` for a symmetric PSD ``M`` (eigenvalues below 0, rounding,
    clipped to 0): a singular conditional covariance (a state the data fix) has one."""
    values, vectors = np.linalg.eigh(_sym(M))
    return vectors * np.sqrt(np.maximum(values, 0.0))


class _Deviations:
    """Posterior draws minus the smoothed mean, backwards in time (forward filtering,
    backward sampling).

    Given all measurements, ``x(k)`` conditioned on ``x(k+1)`` is Gaussian with mean
    ``x(k|k) + F(k) [x(k+1) − x(k+1|k)]`` and covariance
    ``Σ(k) = P(k|k) − F(k) P(k+1|k) F(k)ᵀ`` (the RTS gain ``F(k)``, Eq. 48). Subtracting
    the smoothed mean (Eq. 50–51, the same form) leaves a recursion that does not
    involve the data::

        δ(N-1) ~ N(0, P(N-1|N-1)),   δ(k) = F(k) δ(k+1) + Σ(k)^½ w(k),  w(k) ~ N(0, I)

    so a draw is ``x̂(k) + δ(k)``. Where the smoother ran with the stationary gain on
    stationary covariances, ``F`` and ``Σ`` are constant and the recursion runs in the
    modal-IIR engine; elsewhere step by step, with every draw as a column at once.
    """

    def __init__(self, run: _SmootherPass, filtered: FilterResult):
        self.run, self.A = run, filtered.transition_matrix
        self.n_steps, self.n = filtered.mean.shape
        self.start_root = _psd_root(run.Pf_vals[run.Pf_idx[-1]])
        ss = filtered.steady_state
        if ss is not None and run.cov_stat.any():
            F = ss.smoother_gain
            root = _psd_root(ss.covariance - F @ ss.predicted_covariance @ F.T)
            self.recursion = LinearRecursion(F, root)

    def _step(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """``(F(k), Σ(k)^½)`` of a step outside the stationary runs."""
        run = self.run
        Pf, Pp_next = run.Pf_vals[run.Pf_idx[k]], run.Pp_vals[run.Pp_idx[k + 1]]
        F = run.F_ss if run.constant[k] else np.linalg.solve(Pp_next, self.A @ Pf).T
        return F, _psd_root(Pf - F @ Pp_next @ F.T)

    def draw(self, count: int, rows: list[int], rng: np.random.Generator) -> np.ndarray:
        """``count`` deviations of the states ``rows``: shape (count, n_steps, len(rows))."""
        run, n = self.run, self.n
        out = np.empty((count, self.n_steps, len(rows)))
        delta = self.start_root @ rng.standard_normal((n, count))  # (n, count)
        out[:, -1] = delta[rows].T
        k = self.n_steps - 2
        while k >= 0:
            if run.cov_stat[k]:
                a = int(run.cov_start[k])
                for j in range(count):
                    noise = rng.standard_normal((k + 1 - a, n))
                    states = self.recursion.run(noise, delta[:, j], reverse=True)
                    out[j, a : k + 1] = states[:, rows]
                    delta[:, j] = states[0]
                k = a - 1
                continue
            F, root = self._step(k)
            delta = F @ delta + root @ rng.standard_normal((n, count))
            out[:, k] = delta[rows].T
            k -= 1
        return out


def posterior_samples(
    smoothed: SmootherResult, count: int, *, rng: np.random.Generator | None = None
) -> np.ndarray:
    """Draws of the whole state trajectory from the smoother's joint posterior.

    Forward filtering, backward sampling (Frühwirth-Schnatter 1994; Carter & Kohn
    1994): each draw is a trajectory ``x(0..N-1)`` distributed as the states given
    every measurement, under the model. Its mean is the RTS mean and its per-step
    covariance the RTS covariance; unlike independent draws at each step it has the
    posterior's correlation in time, so any function of the trajectory (the IRI of
    a profile window, a slope) gets a proper posterior distribution (docs/method.md
    §15: the deviation from the smoothed mean obeys a data-free backward recursion).

    Parameters
    ----------
    smoothed : SmootherResult
        From :func:`rts_smoother`.
    count : int
        Number of draws (≥ 1).
    rng : numpy.random.Generator, keyword-only, optional
        Default: a fresh generator.

    Returns
    -------
    ndarray of shape (count, n_steps, n_states)
        State units; time second.

    Examples
    --------
    A constant observed three times: every draw is one value for all steps, spread
    as the posterior (variance ``1/4``).

    >>> f = kalman_filter([[1.0]], [[1.0]], [[0.0]], [[1.0]], [[1.0], [3.0], [2.0]], P0=[[1.0]])
    >>> draws = posterior_samples(rts_smoother(f), 4000, rng=np.random.default_rng(1))
    >>> bool(np.ptp(draws[:, :, 0], axis=1).max() < 1e-12), round(float(draws.std()), 1)
    (True, 0.5)
    """
    if not isinstance(smoothed, SmootherResult):
        raise InputError(f"smoothed must be a SmootherResult, got {type(smoothed).__name__}")
    count = check_int("count", count, minimum=1)
    filtered = smoothed.filtered
    run = _SmootherPass(filtered, smoothed.convergence_tolerance)
    rows = list(range(filtered.mean.shape[1]))
    rng = np.random.default_rng() if rng is None else rng
    return _Deviations(run, filtered).draw(count, rows, rng) + smoothed.mean[None]


def rts_smoother(
    filtered: FilterResult, *, convergence_tolerance: float | None = None
) -> SmootherResult:
    """Rauch–Tung–Striebel smoother (Eq. 47–51) of a :class:`FilterResult`.

    Backwards from the last step ``N-1``::

        x̂(N-1) = x(N-1|N-1),   P̂(N-1) = P(N-1|N-1)                          (Eq. 47)
        F(k)   = P(k|k) Aᵀ P(k+1|k)⁻¹                                        (Eq. 48, LU solve)
        P̂(k)   = P(k|k) − F(k) [P(k+1|k) − P̂(k+1)] F(k)ᵀ                     (Eq. 49)
        x̂(k)   = x(k|k) + F(k) [x̂(k+1) − x(k+1|k)]                           (Eq. 50–51)

    Where the filter was stationary (and always for a steady-state filter result)
    ``F(k)`` is the constant stationary gain and the mean recursion runs backwards
    in compiled code; ``P̂`` is set to the stationary smoothed covariance once it is
    within ``convergence_tolerance`` of it. (For a steady-state filter result with
    gaps the covariance near the gaps is the RTS formula with the constant gain, an
    approximation: the fixed-gain filter is suboptimal there.)

    Parameters
    ----------
    filtered : FilterResult
        From :func:`kalman_filter` or :func:`steady_state_filter`.
    convergence_tolerance : float, keyword-only, optional
        Default: the filter's tolerance.

    Returns
    -------
    SmootherResult

    Examples
    --------
    A constant observed three times: every smoothed estimate is the posterior mean
    ``(0 + 1 + 3 + 2)/4``.

    >>> f = kalman_filter([[1.0]], [[1.0]], [[0.0]], [[1.0]], [[1.0], [3.0], [2.0]], P0=[[1.0]])
    >>> rts_smoother(f).mean[:, 0].round(3).tolist()
    [1.5, 1.5, 1.5]
    """
    if not isinstance(filtered, FilterResult):
        raise InputError(f"filtered must be a FilterResult, got {type(filtered).__name__}")
    tol = (
        filtered.convergence_tolerance
        if convergence_tolerance is None
        else _check_tolerance(convergence_tolerance)
    )
    run = _smooth(filtered, tol)
    return SmootherResult(
        mean=run.xs,
        covariance=run.Ps.build(),
        stationary=run.constant,
        filtered=filtered,
        convergence_tolerance=tol,
    )


@dataclass(frozen=True)
class StateEstimate:
    """Output of :func:`estimate_states`: a few states' estimates, time first.

    Attributes
    ----------
    states : tuple of int
        The state indices, in column order.
    mean, std : ndarray of shape (n_steps, len(states))
        Smoothed (or filtered) means and standard deviations of those states.
    log_likelihood : float
        The filter's (as :attr:`FilterResult.log_likelihood`).
    converged_step : int or None
        The filter's first stationary step.
    samples : ndarray of shape (n_samples, n_steps, len(states)) or None
        Draws of those states' trajectories from the smoother's joint posterior
        (:func:`posterior_samples`), when asked for.
    """

    states: tuple[int, ...]
    mean: np.ndarray
    std: np.ndarray
    log_likelihood: float
    converged_step: int | None
    samples: np.ndarray | None = None


def estimate_states(
    A,
    C,
    Q,
    R,
    measurements,
    *,
    states,
    method: str = "time-varying",
    P0=None,
    solution: SteadyStateSolution | None = None,
    smoother: bool = True,
    convergence_tolerance: float = DEFAULT_CONVERGENCE_TOLERANCE,
    samples: int = 0,
    rng: np.random.Generator | None = None,
) -> StateEstimate:
    """:func:`kalman_filter` (or :func:`steady_state_filter`) and :func:`rts_smoother`,
    keeping only the means and standard deviations of ``states``: in about a third of
    their memory.

    The same computation, step for step, as the two functions: only what a caller of a
    few states never reads is not stored (the stationary runs' predictions and
    innovations), and the smoother overwrites the filtered means in place. On a 1-hour
    record at 200 Hz of the 12-state model that is one (720 000, 12) array instead of
    five.

    Parameters
    ----------
    A, C, Q, R, measurements
        As for :func:`kalman_filter`.
    states : sequence of int, keyword-only
        Indices of the states to keep.
    method : {"time-varying", "steady-state"}, keyword-only
    P0 : array_like, keyword-only
        As for the filter of ``method`` (required for ``"time-varying"``).
    solution : SteadyStateSolution, keyword-only, optional
        As for :func:`kalman_filter`.
    smoother : bool, keyword-only
        Smooth (default) or keep the filtered estimates.
    convergence_tolerance : float, keyword-only
    samples : int, keyword-only, default 0
        Also draw this many trajectories of ``states`` from the smoother's joint
        posterior (:func:`posterior_samples`; needs ``smoother=True``).
    rng : numpy.random.Generator, keyword-only, optional
        The draws' generator (default: a fresh one).

    Returns
    -------
    StateEstimate

    Examples
    --------
    >>> e = estimate_states([[1.0]], [[1.0]], [[0.0]], [[1.0]], [[1.0], [3.0], [2.0]],
    ...                     states=[0], P0=[[1.0]])
    >>> e.mean[:, 0].round(3).tolist(), e.std[:, 0].round(3).tolist()
    ([1.5, 1.5, 1.5], [0.5, 0.5, 0.5])
    """
    A, C, Q, R = _check_model(A, C, Q, R)
    n = A.shape[0]
    Y = _check_measurements(measurements, C.shape[0])
    rows = _check_states(states, n)
    method = check_choice("method", method, ("time-varying", "steady-state"))
    tol = _check_tolerance(convergence_tolerance)
    if solution is not None:
        ss: SteadyStateSolution | None = _check_solution(solution, C)
    else:
        ss = steady_state(A, C, Q, R) if method == "steady-state" else _try_steady_state(A, C, Q, R)
    if P0 is None and method == "steady-state" and ss is not None:
        P0 = ss.predicted_covariance
    if P0 is None:
        raise InputError("P0 must be given for the time-varying filter")
    P0 = _symmetric("P0", P0, n, definite=False, what="one row per state")
    n_draws = check_int("samples", samples, minimum=0)
    if n_draws and not smoother:
        raise InputError("samples need the smoother's posterior; got smoother=False")
    filtered = _run_filter(A, C, Q, R, Y, np.zeros(n), P0, ss, tol, method, lean=True)
    draws = None
    if smoother:
        run = _smooth(filtered, tol, in_place=True)
        mean, covariance = run.xs, run.Ps.build()
        if n_draws:
            deviations = _Deviations(run, filtered)
            rng = np.random.default_rng() if rng is None else rng
            draws = deviations.draw(n_draws, rows, rng) + mean[None, :, rows]
    else:
        mean, covariance = filtered.mean, filtered.covariance
    return StateEstimate(
        states=tuple(rows),
        mean=mean[:, rows],
        std=covariance.std(rows),
        log_likelihood=filtered.log_likelihood,
        converged_step=filtered.converged_step,
        samples=draws,
    )


def _check_states(states, n: int) -> list[int]:
    try:
        rows = [int(i) for i in np.atleast_1d(np.asarray(states))]
    except (TypeError, ValueError):
        raise InputError(f"states must be state indices 0..{n - 1}, got {states!r}") from None
    if not rows or min(rows) < 0 or max(rows) >= n:
        raise InputError(f"states must be state indices 0..{n - 1}, got {states!r}")
    return rows


def steady_state_response(
    solution: SteadyStateSolution, A, C, frequency_hz, *, dt_s: float, smoothed: bool = True
) -> np.ndarray:
    """Frequency response of the steady-state filter or smoother, measurements -> estimate.

    The stationary filter is the linear recursion
    ``x(k|k) = (I − K C) A x(k−1|k−1) + K u(k)``, so
    ``X̂(z) = (z I − (I − K C) A)⁻¹ z K U(z)``; the stationary RTS smoother adds the
    anti-causal recursion ``x̂(k) = (I − F A) x(k|k) + F x̂(k+1)``, i.e.
    ``X̂s(z) = (I − F z)⁻¹ (I − F A) X̂(z)``. Both are evaluated on the unit circle,
    ``z = exp(j 2π f dt)``: no simulation, the exact map of a long record far from
    its ends.

    Parameters
    ----------
    solution : SteadyStateSolution
        From :func:`steady_state` for the same ``A, C``.
    A : array_like of shape (n_states, n_states)
    C : array_like of shape (n_outputs, n_states)
    frequency_hz : array_like of shape (n_f,)
        Frequencies, Hz (below the Nyquist frequency ``1 / (2 dt)``).
    dt_s : float, keyword-only
        Sampling interval, s.
    smoothed : bool, keyword-only
        Smoother (default) or filter.

    Returns
    -------
    ndarray of shape (n_f, n_states, n_outputs), complex
        ``H[i]`` maps the measurement spectrum to the estimate's at ``frequency_hz[i]``.

    Examples
    --------
    A random walk observed directly: the filter passes DC with gain 1.

    >>> A, C = np.eye(1), np.eye(1)
    >>> sol = steady_state(A, C, np.eye(1), np.eye(1))
    >>> H = steady_state_response(sol, A, C, [0.0], dt_s=1.0, smoothed=False)
    >>> round(float(abs(H[0, 0, 0])), 12)
    1.0
    """
    A = as_finite_array("A", A, ndim=2)
    C = as_finite_array("C", C, ndim=2)
    dt = check_positive("dt_s", dt_s)
    f = as_finite_array("frequency_hz", frequency_hz, ndim=1)
    n = A.shape[0]
    eye = np.eye(n)
    K = solution.gain
    F_filter = (eye - K @ C) @ A
    z = np.exp(2j * np.pi * f * dt)
    H = np.linalg.solve(z[:, None, None] * eye - F_filter, (z[:, None, None] * K))
    if smoothed:
        J = solution.smoother_gain
        H = np.linalg.solve(eye - z[:, None, None] * J, (eye - J @ A) @ H)
    return H
