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
``x(k) = (I − K C) A x(k−1) + K u(k)``. That recursion is evaluated in the
eigenvector basis of ``(I − K C) A`` as one first-order IIR filter per mode (real
arithmetic for a real eigenvalue, one complex filter per conjugate pair;
:func:`scipy.signal.lfilter`), or in its complex Schur basis as a cascade of such
filters when the eigenvectors are ill conditioned, so it costs no Python-level matrix
loop per sample.
At a missing sample the filter returns to the exact loop and switches back once
the covariance has re-converged. The smoother does the same backwards with the
stationary smoother gain and the stationary smoothed covariance.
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
import scipy.signal
from scipy.linalg.blas import idamax as _idamax
from scipy.linalg.lapack import dgesv as _dgesv
from scipy.linalg.lapack import dpotrf as _dpotrf

from hcobs._validation import InputError, as_finite_array, check_positive

__all__ = [
    "DEFAULT_CONVERGENCE_TOLERANCE",
    "CovarianceSequence",
    "FilterResult",
    "SmootherResult",
    "SteadyStateSolution",
    "kalman_filter",
    "model_matrices",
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

    def diagonal(self) -> np.ndarray:
        """Variances, ndarray of shape ``(n_steps, n)``."""
        return np.diagonal(self.values, axis1=1, axis2=2)[self.index]

    def std(self) -> np.ndarray:
        """Standard deviations ``sqrt(max(diag, 0))``, ndarray of shape ``(n_steps, n)``."""
        return np.sqrt(np.maximum(self.diagonal(), 0.0))


class _SequenceBuilder:
    """Collects per-step matrices; slot 0 holds the stationary value (if any)."""

    def __init__(self, n_steps: int, stationary: np.ndarray | None):
        self.values = [] if stationary is None else [stationary]
        self.index = np.full(n_steps, -1, dtype=np.int64)

    def set(self, k: int, value: np.ndarray) -> None:
        self.index[k] = len(self.values)
        self.values.append(value)

    def set_stationary(self, start: int, stop: int) -> None:
        self.index[start:stop] = 0

    def build(self) -> CovarianceSequence:
        values = np.array(self.values)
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


class _Recursion:
    """``z(j) = Φ z(j-1) + b(j)`` for real ``b``, evaluated by first-order IIR filters.

    Modal form when the eigenvectors of ``Φ`` are well conditioned
    (``cond(V) <= 1e6``): ``w = V⁻¹ z`` decouples into one first-order filter per
    eigenvalue (:func:`scipy.signal.lfilter`), real for a real eigenvalue, complex
    for one of each complex-conjugate pair (real input: the other is its conjugate).
    Otherwise the complex Schur form ``Φ = U T Uᴴ`` (unitary, always well
    conditioned) is used: a triangular cascade of first-order filters.
    """

    MAX_CONDITION = 1e6

    def __init__(self, Phi: np.ndarray):
        n = Phi.shape[0]
        lam, V = np.linalg.eig(Phi)
        self.modal = bool(np.isfinite(lam).all() and np.linalg.cond(V) <= self.MAX_CONDITION)
        if self.modal:
            # Real arithmetic throughout: with ``w = V⁻¹ z`` the input of mode i is
            # ``b @ Re(V⁻¹)_iᵀ (+ 1j b @ Im(V⁻¹)_iᵀ)`` and ``z = Re(Σ_i V_i w_i)``. The
            # mode inputs and outputs are columns of real (L, n_col) arrays, a complex
            # mode as an adjacent (re, im) pair (viewed as complex for its filter), and
            # a real eigenvalue filters real data (its eigenvector is real, so the
            # imaginary part of its input never reaches z). Complex modes come first.
            Vinv = np.linalg.inv(V)
            cplx = np.flatnonzero(lam.imag > 0)  # one of each conjugate pair (weight 2)
            real = np.flatnonzero(lam.imag == 0)
            nc, nr = cplx.size, real.size
            self.lam_c, self.lam_r = lam[cplx], lam[real].real
            M_in = np.empty((n, 2 * nc + nr))
            M_in[:, 0 : 2 * nc : 2] = Vinv[cplx].real.T
            M_in[:, 1 : 2 * nc : 2] = Vinv[cplx].imag.T
            M_in[:, 2 * nc :] = Vinv[real].real.T
            M_out = np.empty((2 * nc + nr, n))
            M_out[0 : 2 * nc : 2] = 2.0 * V[:, cplx].real.T  # Re(2 V w) = 2 (Vr wr − Vi wi)
            M_out[1 : 2 * nc : 2] = -2.0 * V[:, cplx].imag.T
            M_out[2 * nc :] = V[:, real].real.T
            self.M_in, self.M_out = M_in, M_out
        else:
            T, U = scipy.linalg.schur(Phi.astype(complex), output="complex")
            self.T, self.U = T, U
            self.UH = U.conj().T

    def run(self, b: np.ndarray, z_init: np.ndarray | None) -> np.ndarray:
        """Return ``z(0..L-1)`` (shape ``(L, n)``) from inputs ``b`` (``(L, n)``)."""
        if self.modal:
            return self._run_modal(b, z_init)
        return self._run_schur(b, z_init)

    def _run_modal(self, b, z_init):
        nc = self.lam_c.size
        drive = b @ self.M_in  # (L, 2 nc + nr): mode inputs, time first
        w_init = np.zeros(drive.shape[1]) if z_init is None else z_init @ self.M_in
        W = np.empty_like(drive)
        drive_c, W_c = drive[:, : 2 * nc].view(complex), W[:, : 2 * nc].view(complex)
        winit_c = w_init[: 2 * nc].view(complex)
        for i, lam in enumerate(self.lam_c):
            W_c[:, i], _ = scipy.signal.lfilter(
                [1.0], [1.0, -lam], drive_c[:, i], zi=[lam * winit_c[i]]
            )
        for i, lam in enumerate(self.lam_r, start=2 * nc):
            W[:, i], _ = scipy.signal.lfilter([1.0], [1.0, -lam], drive[:, i], zi=[lam * w_init[i]])
        return W @ self.M_out

    def _run_schur(self, b, z_init):
        L, n = b.shape
        T = self.T
        drive = self.UH @ b.T  # (n, L): inputs in the Schur basis w = Uᴴ z
        w_init = np.zeros(n, dtype=complex) if z_init is None else self.UH @ z_init
        W = np.empty((n, L), dtype=complex)
        shifted = np.empty(L, dtype=complex)
        # T is upper triangular: component i depends only on components j > i, so the
        # last component is a first-order IIR filter of its input; each solved
        # component then feeds T[:i, i] times its one-step-delayed sequence into the
        # components above it.
        for i in range(n - 1, -1, -1):
            lam = T[i, i]
            W[i], _ = scipy.signal.lfilter([1.0], [1.0, -lam], drive[i], zi=[lam * w_init[i]])
            if i:
                shifted[0] = w_init[i]
                shifted[1:] = W[i, :-1]
                drive[:i] += T[:i, i, None] * shifted[None, :]
        return (self.U @ W).real.T


# --------------------------------------------------------------------------- stationary


def _steady_state(A, C, Q, R) -> SteadyStateSolution:
    n = A.shape[0]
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
    IKC = np.eye(n) - K @ C
    P = _sym(IKC @ Pp @ IKC.T + K @ R @ K.T)
    resid = A @ Pp @ A.T - A @ Pp @ C.T @ np.linalg.solve(S, C @ Pp @ A.T) + Q - Pp
    rel = float(np.max(np.abs(resid) / scale))
    closed = np.abs(np.linalg.eigvals(A - A @ K @ C))
    if closed.max(initial=0.0) >= 1.0:
        raise np.linalg.LinAlgError("Riccati solution is not stabilising")
    F = np.linalg.solve(Pp, A @ P).T  # F = P Aᵀ (P⁻)⁻¹, LU solve (DESIGN.md)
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


def _try_steady_state(A, C, Q, R) -> SteadyStateSolution | None:
    try:
        return _steady_state(A, C, Q, R)
    except (np.linalg.LinAlgError, ValueError):
        return None


# --------------------------------------------------------------------------- filter core


def _run_filter(
    A, C, Q, R, Y, x0, P0, ss: SteadyStateSolution | None, tol: float, method: str
) -> FilterResult:
    N, m = Y.shape
    n = A.shape[0]
    eye = np.eye(n)
    observed = ~np.isnan(Y)
    full = observed.all(axis=1)
    next_gap = _next_false(full)

    mean = np.empty((N, n))
    pmean = np.empty((N, n))
    innov = np.full((N, m), np.nan)
    cov = _SequenceBuilder(N, None if ss is None else ss.covariance)
    pcov = _SequenceBuilder(N, None if ss is None else ss.predicted_covariance)
    icov = _SequenceBuilder(N, None if ss is None else ss.innovation_covariance)
    stationary = np.zeros(N, dtype=bool)
    loglik = 0.0

    fixed_gain = method == "steady-state"
    if ss is not None:
        Pp_ss, K_ss, S_ss = ss.predicted_covariance, ss.gain, ss.innovation_covariance
        inv_scale = _inverse_scale(Pp_ss)
        recursion = _Recursion((eye - K_ss @ C) @ A)
        L_ss = np.linalg.cholesky(S_ss)
        logdet_ss = 2.0 * float(np.sum(np.log(np.diag(L_ss))))
        IKC_ss = eye - K_ss @ C

    # The loop below runs until the gains converge (~1250 steps on the 12-state model)
    # and at every gap, so its per-step cost matters: LAPACK is called directly
    # (dpotrf, dgesv: no NumPy wrapper), ndarray.dot instead of the matmul ufunc,
    # and the log-likelihood terms summed at the end.
    any_obs = observed.any(axis=1)
    At, Ct = A.T, C.T
    rhs = np.empty((m, n + 1))  # [C P(k|k-1), e(k)] for a complete row
    if ss is not None:
        CPp_ss = C.dot(Pp_ss)
    quad, logdiag, n_obs = [], [], 0  # loop-step log-likelihood terms

    x = P = None
    filtered_stationary = False
    k = 0
    while k < N:
        # ---- prediction (Eq. 33-34)
        if k == 0:
            xp, Pp = x0, P0
            p_stationary = False
        else:
            xp = A.dot(x)
            if filtered_stationary:
                Pp, p_stationary = Pp_ss, True
            else:
                Pp = A.dot(P).dot(At)
                Pp += Q
                Pp = _sym(Pp)
                p_stationary = False
        if ss is not None and not p_stationary and _within(Pp, Pp_ss, inv_scale, tol):
            Pp, p_stationary = Pp_ss, True

        # ---- fast path: a run of complete rows with the stationary gain
        if p_stationary and full[k]:
            end = int(next_gap[k])
            Yr = Y[k:end]
            b = Yr @ K_ss.T
            b[0] += IKC_ss @ xp
            xs = recursion.run(b, None)
            mean[k:end] = xs
            pmean[k] = xp
            pmean[k + 1 : end] = xs[:-1] @ A.T
            e = Yr - pmean[k:end] @ C.T
            innov[k:end] = e
            cov.set_stationary(k, end)
            pcov.set_stationary(k, end)
            icov.set_stationary(k, end)
            stationary[k:end] = True
            w = scipy.linalg.solve_triangular(L_ss, e.T, lower=True)
            loglik -= 0.5 * (float(np.sum(w * w)) + (end - k) * (m * _LOG_2PI + logdet_ss))
            x = xs[-1]
            filtered_stationary = True
            k = end
            continue

        # ---- one step of the loop (Eq. 35-39, Joseph form)
        pmean[k] = xp
        if p_stationary:
            pcov.set_stationary(k, k + 1)
            CPp, S_full = CPp_ss, S_ss
            icov.set_stationary(k, k + 1)
        else:
            pcov.set(k, Pp)
            CPp = C.dot(Pp)
            S_full = CPp.dot(Ct)
            S_full += R
            S_full = _sym(S_full)
            icov.set(k, S_full)
        if not any_obs[k]:
            x, P = xp, Pp
        else:
            if full[k]:
                Co, So, Ro, Kf, rhs_k = C, S_full, R, K_ss if fixed_gain else None, rhs
                e = Y[k] - C.dot(xp)
                innov[k] = e
            else:
                obs = observed[k]
                sub = np.ix_(obs, obs)
                Co, So, Ro, CPp = C[obs], S_full[sub], R[sub], CPp[obs]
                Kf = K_ss[:, obs] if fixed_gain else None
                rhs_k = np.empty((CPp.shape[0], n + 1))
                e = Y[k, obs] - Co.dot(xp)
                innov[k, obs] = e
            Lo, info = _dpotrf(So, lower=1)
            if info != 0:
                raise np.linalg.LinAlgError(
                    f"innovation covariance at step {k} is not positive definite"
                )
            rhs_k[:, :n] = CPp
            rhs_k[:, n] = e
            _, _, sol, _ = _dgesv(So, rhs_k)  # S⁻¹ [C P(k|k-1), e], LU as np.linalg.solve
            K = sol[:, :n].T if Kf is None else Kf
            x = xp + K.dot(e)
            IKC = eye - K.dot(Co)
            P = IKC.dot(Pp).dot(IKC.T)
            P += K.dot(Ro).dot(K.T)
            P = _sym(P)
            quad.append(e.dot(sol[:, n]))
            logdiag.append(Lo.diagonal())
            n_obs += e.shape[0]
        mean[k] = x
        cov.set(k, P)
        filtered_stationary = False
        k += 1
    if quad:
        loglik -= 0.5 * (
            float(np.sum(quad))
            + n_obs * _LOG_2PI
            + 2.0 * float(np.sum(np.log(np.concatenate(logdiag))))
        )

    conv = np.flatnonzero(stationary)
    return FilterResult(
        mean=mean,
        covariance=cov.build(),
        predicted_mean=pmean,
        predicted_covariance=pcov.build(),
        innovation=innov,
        innovation_covariance=icov.build(),
        log_likelihood=float(loglik),
        stationary=stationary,
        converged_step=int(conv[0]) if conv.size else None,
        steady_state=ss,
        transition_matrix=A,
        method=method,
        convergence_tolerance=tol,
    )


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

    Returns
    -------
    FilterResult

    Raises
    ------
    InputError
        For malformed matrices or measurements.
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
    ss = _try_steady_state(A, C, Q, R)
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
    A = filtered.transition_matrix
    xf, Pf = filtered.mean, filtered.covariance
    xp, Pp = filtered.predicted_mean, filtered.predicted_covariance
    N, n = xf.shape
    ss = filtered.steady_state
    fixed_gain = filtered.method == "steady-state"

    # constant[k]: F(k) is the stationary gain (k = 0 .. N-2)
    constant = np.zeros(N, dtype=bool)
    if ss is not None and N > 1:
        constant[:-1] = True if fixed_gain else filtered.stationary[:-1]
    # covariance-stationary step: F(k) constant with stationary filter covariances
    cov_stat = constant & filtered.stationary

    xs = np.empty_like(xf)
    xs[-1] = xf[-1]
    Ps = _SequenceBuilder(N, None if ss is None else ss.smoothed_covariance)
    Ps_next = Pf[N - 1]
    Ps.set(N - 1, Ps_next)

    if ss is not None:
        F_ss = ss.smoother_gain
        Ps_ss = ss.smoothed_covariance
        inv_scale = _inverse_scale(Ps_ss)
        eye = np.eye(n)

    def runs_start(mask):
        """``out[k]``: first index of the run of True in ``mask`` that contains ``k``."""
        idx = np.where(mask, -1, np.arange(N))
        return np.maximum.accumulate(idx) + 1

    const_start = runs_start(constant)
    cov_start = runs_start(cov_stat)
    if constant.any():
        recursion = _Recursion(F_ss)
        IFA = eye - F_ss @ A
        F_ssT = F_ss.T
    # per-step loops: direct LAPACK (dgesv: the LU solve of DESIGN.md), ndarray.dot
    Pf_vals, Pf_idx = Pf.values, Pf.index
    Pp_vals, Pp_idx = Pp.values, Pp.index
    k = N - 2
    while k >= 0:
        if not constant[k]:
            Pf_k, Pp_next = Pf_vals[Pf_idx[k]], Pp_vals[Pp_idx[k + 1]]
            _, _, Ft, info = _dgesv(Pp_next, A.dot(Pf_k))  # Fᵀ = P(k+1|k)⁻¹ A P(k|k), LU
            if info > 0:
                raise np.linalg.LinAlgError("Singular matrix")
            F = Ft.T
            Ps_next = Pf_k - F.dot(Pp_next - Ps_next).dot(Ft)
            Ps_next = _sym(Ps_next)
            Ps.set(k, Ps_next)
            xs[k] = xf[k] + F.dot(xs[k + 1] - xp[k + 1])
            k -= 1
            continue
        # a run a..k of constant gain: x̂(k) = F x̂(k+1) + (I - F A) x(k|k), backwards
        a = int(const_start[k])
        c = xf[a : k + 1][::-1] @ IFA.T
        xs[a : k + 1] = recursion.run(c, xs[k + 1])[::-1]
        j = k
        while j >= a:
            if cov_stat[j] and _within(Ps_next, Ps_ss, inv_scale, tol):
                start = max(int(cov_start[j]), a)
                Ps.set_stationary(start, j + 1)
                Ps_next = Ps_ss
                j = start - 1
                continue
            Ps_next = Pf_vals[Pf_idx[j]] - F_ss.dot(Pp_vals[Pp_idx[j + 1]] - Ps_next).dot(F_ssT)
            Ps_next = _sym(Ps_next)
            Ps.set(j, Ps_next)
            j -= 1
        k = a - 1
    return SmootherResult(
        mean=xs,
        covariance=Ps.build(),
        stationary=constant,
        filtered=filtered,
        convergence_tolerance=tol,
    )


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
