"""Noise covariances from a filter's innovations: autocovariance least squares (ALS).

The method of Odelson, Rajamani & Rawlings (2006) and Rajamani & Rawlings (2009),
implemented from the papers (``docs/method.md §14``). The model, discrete time::

    x[k+1] = A x[k] + G w[k],   w[k] ~ (0, Q)   (white, g components)
    y[k]   = C x[k] + v[k],     v[k] ~ (0, R)   (white, p components, independent of w)

and any *stable* one-step predictor with gain ``L`` (not necessarily the Kalman
gain)::

    x̂[k+1|k] = A x̂[k|k-1] + L e[k],   e[k] = y[k] - C x̂[k|k-1]

Its estimation error ``ε[k] = x[k] - x̂[k|k-1]`` obeys the *error system*
``ε[k+1] = Ā ε[k] + G w[k] - L v[k]``, ``e[k] = C ε[k] + v[k]`` with ``Ā = A - L C``
Schur stable. In steady state ``P = Ā P Āᵀ + G Q Gᵀ + L R Lᵀ`` and the innovation
autocovariances ``C_j = E[e[k+j] e[k]ᵀ]`` are::

    C_0 = C P Cᵀ + R
    C_j = C Ā^j P Cᵀ - C Ā^(j-1) L R        (j >= 1)

linear in ``(Q, R)``. Stacking the unique entries of ``C_0`` (its lower triangle)
and every entry of ``C_1 .. C_(N-1)`` (row-major) gives ``D θ = b``, where the columns
of ``D`` (:func:`als_design`) are the autocovariances produced by unit directions of
the unknowns, each computed by one discrete Lyapunov solve on ``Ā`` and the
recursion ``C Ā^j`` (no ``n² x n²`` Kronecker matrix). ALS estimates ``θ`` from the
sample autocovariances ``b̂`` by least squares:

* full structure (``Q_basis`` and ``R_basis`` None): ``Q`` and ``R`` symmetric positive
  semidefinite, a semidefinite program (cvxpy, Clarabel);
* structured: ``Q = Σ θ_i Q_i``, ``R = Σ φ_j R_j`` with ``θ, φ >= 0``, a non-negative
  least squares (:func:`scipy.optimize.nnls`) on unit-norm columns. One of the two
  given and the other None mixes both (an SDP).

Time indexing: arrays are time first, row ``k`` of ``innovations`` is ``e[k]``. Units:
whatever the model's are (``Q`` in the units of ``w`` squared, ``R`` in the outputs'
units squared).

Weighting
---------
By default (``weighting="channels"``) each stacked entry ``(a, b)`` of every lag, and
the matching row of ``D``, is multiplied by ``1 / sqrt(Ĉ_0[a, a] Ĉ_0[b, b])``: the fit
is then to innovation *correlations*, and the estimate does not depend on the units of
the output channels (m/s² against rad/s). Unweighted (``"none"``, the papers' form), the
channel with the largest innovations dominates the fit and the others' noises are
badly determined: on a simulated 12-state road model (acc, gyro, disp, angle, 300 s)
unweighted ALS set the gyro and disp noises to 0 and the angle noise 12x too high,
where the weighted fit recovered the road intensity and all four noises within 3 %
on average over 6 records (spread 1–3 %; ``docs/method.md §14``).

Uniqueness and identifiability
------------------------------
The estimate is unique when ``D`` has full column rank. On the unit-norm columns
``d_i`` of ``D``, parameter ``i`` is *identifiable* when the distance of ``d_i`` from
the span of the other columns (the sine of its angle to them) exceeds
``rtol · σ_max`` (``σ_max`` the largest singular value of the scaled ``D``): a
parameter whose direction lies (numerically) in the null space is reported as such,
with a NaN standard error, and the map is unique exactly when every parameter is
identifiable. The value of a parameter that is not identifiable is arbitrary (the
solver stops somewhere in the set of equally good fits). Identifiability is a
property of the map, not of the record: :meth:`AlsResult.determined` also asks that
the standard error be small against the value (a channel with a tiny noise is
identifiable yet not determined by a record of finite length).

Standard errors
---------------
For the linearised (unconstrained) estimator ``θ = D⁺ b̂``, two ways:

``"batch"``
    The default of :func:`als` when the record holds at least :data:`MIN_BATCHES`
    blocks of ``4 N`` samples. The record is cut into
    ``B = min(MAX_BATCHES, n_samples // 4N)`` consecutive blocks; each gives
    ``θ_b = D⁺ b̂_b`` and ``se = std_b(θ_b) / √B``. Assumes a
    stationary record and blocks much longer than the innovations' correlation time
    (nearly independent blocks). On the papers' example it follows the spread over
    repeated records within 10 %; on a simulated 12-state road model (200 lags) it
    was 1–2x the spread, while the residual formula below was 0.6–1.7x it (and 4–10x
    too small without the channel weighting).
``"residual"`` (fed autocovariances, or a shorter record)
    Ordinary least squares: the entries of ``b̂ - b`` treated as uncorrelated with a
    common variance ``s² = |D θ̂ - b̂|² / (M - rank D)``, so
    ``se(θ_i) = s / (|D_i| dist_i)`` with ``|D_i|`` the column's norm and ``dist_i``
    the distance above. A first-order measure, optimistic when the autocovariance
    errors are correlated.

Neither is the optimally weighted covariance of Rajamani & Rawlings (2009).

Innovations from hcobs's Kalman filter
--------------------------------------
With hcobs's Kalman filter (:mod:`hcobs.estimation.kalman`, filter form with gain
``K``) the predictor gain is ``L = A K`` (``steady_state(...).predictor_gain``): use the
innovations of :func:`hcobs.estimation.kalman.steady_state_filter` (constant gain) or
of :func:`predictor_innovations`, after the start-up transient.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.fft
import scipy.linalg
import scipy.optimize

from hcobs._validation import InputError, as_finite_array, check_choice, check_int
from hcobs.lti.iir import LinearRecursion

__all__ = [
    "AlsResult",
    "als",
    "als_design",
    "als_from_autocovariance",
    "innovation_autocovariance",
    "predictor_innovations",
]

#: Conic solvers (cvxpy names) accepted for the semidefinite program.
SDP_SOLVERS = ("CLARABEL", "SCS")

#: Default of :meth:`AlsResult.determined`: a standard error at most half the value.
DETERMINED_RELATIVE_ERROR = 0.5

#: Accepted ``weighting`` values of :func:`als`.
WEIGHTINGS = ("channels", "none")

#: Batch standard errors: at most MAX_BATCHES consecutive blocks of the record, and at
#: least MIN_BATCHES (else the residual standard errors are used).
MAX_BATCHES = 20
MIN_BATCHES = 5

#: Tighter than the solvers' defaults (Clarabel's 1e-8 left 8e-9 relative errors on an
#: exact fit): the objective is the residual norm, so its gap is the fit's accuracy.
SOLVER_OPTIONS = {
    "CLARABEL": {"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10},
    "SCS": {"eps_abs": 1e-9, "eps_rel": 1e-9},
}

#: A solution's eigenvalue below ``-PSD_TOLERANCE · max |eigenvalue|`` means the SDP
#: solver returned an infeasible point; smaller negative ones are rounding, set to 0.
PSD_TOLERANCE = 1e-7


@dataclass(frozen=True)
class AlsResult:
    """The ALS estimate of ``(Q, R)`` (module docstring for the method and conventions).

    Attributes
    ----------
    Q : ndarray of shape (g, g)
        Process noise covariance (of ``w``; ``G Q Gᵀ`` enters the state).
    R : ndarray of shape (p, p)
        Measurement noise covariance.
    parameters : ndarray of shape (m,)
        The estimated unknowns in the order of :func:`als_design`: structured, ``θ``
        (weights of ``Q_basis``) then ``φ`` (of ``R_basis``); full structure, the
        upper-triangle entries of ``Q`` then of ``R`` (row by row). A parameter that
        is not identifiable still holds the solver's value (any value fits equally):
        report "not identifiable" rather than the number.
    std_errors : ndarray of shape (m,)
        Standard errors (module docstring, *Standard errors*); NaN where not
        identifiable or not computable.
    identifiable : ndarray of bool, shape (m,)
        Whether the stacked map determines that parameter (relative to ``rtol``).
    unique : bool
        The stacked map has full column rank (every parameter identifiable).
    residual_norm : float
        ``|W (D θ̂ - b̂)|₂``, ``W`` the row weights (module docstring, *Weighting*):
        correlation units by default, autocovariance units with ``weighting="none"``.
    lags : int
        ``N``: autocovariances at lags ``0 .. N-1`` were fitted.
    n_samples : int or None
        Innovation samples used (None when fed autocovariances directly).
    solver : str
        ``"nnls"`` or the SDP solver in lower case (``"clarabel"``).
    status : str
        The solver's status (``"optimal"``: nothing else is accepted).
    names : tuple of str
        The parameters' names (as :func:`als_design` returns them).
    relative_residual : float
        ``residual_norm / |b̂|₂``: 0 for a perfect fit.
    std_error_method : str
        ``"batch"`` (from the spread over consecutive blocks of the record) or
        ``"residual"`` (from the fit's residual; fed autocovariances, or a record too
        short for :data:`MIN_BATCHES` blocks).

    Notes
    -----
    ``identifiable`` is a property of the map (of the model, the gain and the lags),
    not of the record: a parameter whose contribution to the autocovariances is tiny
    (a channel with a very small noise) is identifiable yet not *determined* by a
    record of finite length. :meth:`determined` adds that test.
    """

    Q: np.ndarray
    R: np.ndarray
    parameters: np.ndarray
    std_errors: np.ndarray
    identifiable: np.ndarray
    unique: bool
    residual_norm: float
    lags: int
    n_samples: int | None
    solver: str
    status: str
    names: tuple[str, ...] = field(default=())
    relative_residual: float = float("nan")
    std_error_method: str = "residual"

    def determined(self, max_relative_error: float = DETERMINED_RELATIVE_ERROR) -> np.ndarray:
        """Whether the record determines each parameter: identifiable, and its standard
        error at most ``max_relative_error`` times its magnitude (default 0.5: the
        estimate is at least two standard errors from zero).

        Returns
        -------
        ndarray of bool, shape (m,)
        """
        if isinstance(max_relative_error, bool) or not max_relative_error > 0:
            raise InputError(
                f"max_relative_error must be a positive number, got {max_relative_error!r}"
            )
        with np.errstate(invalid="ignore"):
            precise = self.std_errors <= max_relative_error * np.abs(self.parameters)
        return self.identifiable & precise

    def to_dict(self) -> dict:
        """JSON-ready: matrices as nested lists, NaN standard errors as None; each
        parameter's ``determined`` is :meth:`determined` at its default."""
        return {
            "Q": self.Q.tolist(),
            "R": self.R.tolist(),
            "parameters": {
                name: {
                    "value": float(value),
                    "std_error": None if not np.isfinite(se) else float(se),
                    "identifiable": bool(ok),
                    "determined": bool(known),
                }
                for name, value, se, ok, known in zip(
                    self.names,
                    self.parameters,
                    self.std_errors,
                    self.identifiable,
                    self.determined(),
                )
            },
            "unique": self.unique,
            "residual_norm": self.residual_norm,
            "relative_residual": self.relative_residual,
            "lags": self.lags,
            "n_samples": self.n_samples,
            "solver": self.solver,
            "status": self.status,
            "std_error_method": self.std_error_method,
        }


# ------------------------------------------------------------------ checking the model


@dataclass(frozen=True)
class _ErrorSystem:
    """The checked model and its error system ``Ā = A - L C`` (module docstring)."""

    A: np.ndarray
    C: np.ndarray
    L: np.ndarray
    G: np.ndarray
    closed: np.ndarray


def _check_square(name: str, value) -> np.ndarray:
    matrix = as_finite_array(name, value, ndim=2)
    if matrix.shape[0] != matrix.shape[1] or matrix.shape[0] == 0:
        raise InputError(f"{name} must be a non-empty square matrix, got shape {matrix.shape}")
    return matrix


def _check_system(A, C, L, G, *, stable: bool = True) -> _ErrorSystem:
    """The checked model; ``stable=False`` leaves the check that ``A - L C`` is Schur
    stable to the caller (:func:`_check_stable`, e.g. from eigenvalues it has)."""
    A = _check_square("A", A)
    n = A.shape[0]
    C = as_finite_array("C", C, ndim=2, shape=(None, n))
    p = C.shape[0]
    if p == 0:
        raise InputError(f"C must have at least one row (output), got shape {C.shape}")
    L = as_finite_array("L", L, ndim=2, shape=(n, p))
    G = np.eye(n) if G is None else as_finite_array("G", G, ndim=2, shape=(n, None))
    if G.shape[1] == 0:
        raise InputError(f"G must have at least one column (noise input), got shape {G.shape}")
    closed = A - L @ C
    if stable:
        _check_stable(np.linalg.eigvals(closed))
    return _ErrorSystem(A, C, L, G, closed)


def _check_stable(eigenvalues: np.ndarray) -> None:
    """InputError unless the eigenvalues of ``A - L C`` lie inside the unit circle."""
    radius = float(np.max(np.abs(eigenvalues)))
    if not radius < 1.0:
        raise InputError(
            f"L must make A - L C Schur stable (spectral radius < 1), got spectral radius "
            f"{radius:.6g}"
        )


def _check_basis(name: str, basis, size: int) -> list[np.ndarray]:
    """The basis matrices of one covariance: symmetric, positive semidefinite, (size, size)."""
    if isinstance(basis, np.ndarray) and basis.ndim == 2:
        raise InputError(f"{name} must be a sequence of ({size}, {size}) matrices, got one matrix")
    try:
        items = list(basis)
    except TypeError:
        raise InputError(
            f"{name} must be a sequence of matrices, got {type(basis).__name__}"
        ) from None
    if not items:
        raise InputError(f"{name} must hold at least one matrix, got an empty sequence")
    checked = []
    for i, item in enumerate(items):
        matrix = as_finite_array(f"{name}[{i}]", item, ndim=2, shape=(size, size))
        scale = max(float(np.max(np.abs(matrix))), np.finfo(float).tiny)
        if not np.allclose(matrix, matrix.T, rtol=0, atol=1e-12 * scale):
            raise InputError(f"{name}[{i}] must be symmetric, got an asymmetric matrix")
        eigenvalues = np.linalg.eigvalsh(0.5 * (matrix + matrix.T))
        if eigenvalues.min() < -1e-12 * scale:
            raise InputError(
                f"{name}[{i}] must be positive semidefinite, got eigenvalue {eigenvalues.min():.3g}"
            )
        checked.append(0.5 * (matrix + matrix.T))
    return checked


def _unit_symmetric(size: int) -> list[np.ndarray]:
    """``E_ab = e_a e_bᵀ + e_b e_aᵀ`` (a < b) and ``e_a e_aᵀ``: the coefficient is entry (a, b)."""
    basis = []
    for a, b in zip(*np.triu_indices(size)):
        unit = np.zeros((size, size))
        unit[a, b] = unit[b, a] = 1.0
        basis.append(unit)
    return basis


@dataclass(frozen=True)
class _Unknowns:
    """The columns' directions: ``Q`` directions then ``R`` directions, and how to read them."""

    Q_directions: list[np.ndarray]
    R_directions: list[np.ndarray]
    Q_full: bool
    R_full: bool
    names: tuple[str, ...]


def _unknowns(system: _ErrorSystem, Q_basis, R_basis) -> _Unknowns:
    g, p = system.G.shape[1], system.C.shape[0]
    Q_full, R_full = Q_basis is None, R_basis is None
    Q_dirs = _unit_symmetric(g) if Q_full else _check_basis("Q_basis", Q_basis, g)
    R_dirs = _unit_symmetric(p) if R_full else _check_basis("R_basis", R_basis, p)
    names = []
    for letter, full, dirs, size in (("Q", Q_full, Q_dirs, g), ("R", R_full, R_dirs, p)):
        if full:
            names += [f"{letter}[{a},{b}]" for a, b in zip(*np.triu_indices(size))]
        else:
            names += [f"{letter}_basis[{i}]" for i in range(len(dirs))]
    return _Unknowns(Q_dirs, R_dirs, Q_full, R_full, tuple(names))


# ------------------------------------------------------------------ the linear map


def _stack(blocks: np.ndarray) -> np.ndarray:
    """``[C_0; C_1; ..]`` (N, p, p) -> the lower triangle of C_0, then C_1.. row-major."""
    p = blocks.shape[1]
    lower = np.tril_indices(p)
    return np.concatenate([blocks[0][lower], blocks[1:].reshape(-1)])


def _observability_powers(system: _ErrorSystem, lags: int) -> np.ndarray:
    """``C Ā^j`` for ``j = 0 .. lags-1``, shape (lags, p, n), by recursion."""
    C, closed = system.C, system.closed
    powers = np.empty((lags, *C.shape))
    powers[0] = C
    for j in range(1, lags):
        powers[j] = powers[j - 1] @ closed
    return powers


def _design(system: _ErrorSystem, unknowns: _Unknowns, lags: int) -> np.ndarray:
    """The stacked map ``D`` (module docstring): one column per unknown direction."""
    powers = _observability_powers(system, lags)
    C, L, G, closed = system.C, system.L, system.G, system.closed
    # C Ā^(j-1) L for j >= 1: how R at lag 0 reaches the later innovations
    through_gain = powers[:-1] @ L
    columns = []
    for direction in unknowns.Q_directions:
        P = _lyapunov(closed, G @ direction @ G.T)
        columns.append(_stack(powers @ (P @ C.T)))
    for direction in unknowns.R_directions:
        P = _lyapunov(closed, L @ direction @ L.T)
        blocks = powers @ (P @ C.T)
        blocks[0] += direction
        blocks[1:] -= through_gain @ direction
        columns.append(_stack(blocks))
    return np.column_stack(columns)


def _lyapunov(closed: np.ndarray, forcing: np.ndarray) -> np.ndarray:
    """``P = Ā P Āᵀ + forcing`` (the bilinear method: Bartels–Stewart, no Kronecker form)."""
    P = scipy.linalg.solve_discrete_lyapunov(closed, forcing, method="bilinear")
    return 0.5 * (P + P.T)


def als_design(
    A, C, L, lags: int, *, G=None, Q_basis=None, R_basis=None
) -> tuple[np.ndarray, tuple[str, ...]]:
    """The stacked linear map of ALS: innovation autocovariances from the noise parameters.

    See ``docs/method.md §14`` and the module docstring for the equations. The map is
    returned unweighted: :func:`als` multiplies its rows by the record's weights
    (*Weighting*), which changes no rank, so uniqueness can be judged from it.

    Parameters
    ----------
    A : array_like of shape (n, n)
        Transition matrix.
    C : array_like of shape (p, n)
        Measurement matrix.
    L : array_like of shape (n, p)
        Predictor gain (``x̂[k+1|k] = A x̂[k|k-1] + L e[k]``); ``A - L C`` must be
        Schur stable.
    lags : int
        ``N >= 1``: the autocovariances at lags ``0 .. N-1`` are stacked.
    G : array_like of shape (n, g), optional
        Noise input matrix (default the identity).
    Q_basis, R_basis : sequence of array_like, optional
        Structured unknowns (symmetric PSD matrices, (g, g) and (p, p)); None for the
        full symmetric matrix (its upper-triangle entries are the unknowns).

    Returns
    -------
    matrix : ndarray of shape (p(p+1)/2 + (N-1) p², m)
        ``D``: column ``i`` is the stacked autocovariance produced by parameter ``i``
        alone at value 1 (rows: the lower triangle of ``C_0``, then ``C_1 .. C_(N-1)``
        row-major).
    names : tuple of str
        The parameters: ``"Q[a,b]"`` / ``"R[a,b]"`` (full) or ``"Q_basis[i]"`` /
        ``"R_basis[j]"`` (structured), ``Q``'s first.

    Examples
    --------
    A scalar random-walk-like state observed in noise, filtered with gain 0.5:

    >>> D, names = als_design([[0.9]], [[1.0]], [[0.5]], 3, G=[[1.0]])
    >>> D.shape, names
    ((3, 2), ('Q[0,0]', 'R[0,0]'))
    """
    system = _check_system(A, C, L, G)
    lags = check_int("lags", lags, minimum=1)
    unknowns = _unknowns(system, Q_basis, R_basis)
    return _design(system, unknowns, lags), unknowns.names


# ------------------------------------------------------------------ data


def predictor_innovations(A, C, L, y, x0=None) -> np.ndarray:
    """Innovations ``e[k] = y[k] - C x̂[k|k-1]`` of the predictor with gain ``L``.

    ``x̂[k+1|k] = A x̂[k|k-1] + L e[k] = (A - L C) x̂[k|k-1] + L y[k]``, run by
    :class:`hcobs.lti.iir.LinearRecursion` with the output ``C x̂`` (modal form, or for a
    large model with ill-conditioned modes blocks of dense products that never form
    the states). The first innovations carry the
    predictor's start-up transient (``x̂[0|-1] = x0``): drop them before :func:`als`
    when ``x0`` is not a good prior (a few times the slowest time constant of
    ``A - L C``).

    Parameters
    ----------
    A : array_like of shape (n, n)
    C : array_like of shape (p, n)
    L : array_like of shape (n, p)
        Predictor gain, ``A - L C`` Schur stable.
    y : array_like of shape (n_samples, p)
        Measurements, time first (row ``k`` is ``y[k]``).
    x0 : array_like of shape (n,), optional
        ``x̂[0|-1]`` (default zero).

    Returns
    -------
    ndarray of shape (n_samples, p)

    Examples
    --------
    >>> e = predictor_innovations([[0.5]], [[1.0]], [[0.25]], [[1.0], [1.0], [1.0]])
    >>> e.ravel().tolist()
    [1.0, 0.75, 0.6875]
    """
    system = _check_system(A, C, L, None, stable=False)
    n, p = system.L.shape
    y = as_finite_array("y", y, ndim=2, shape=(None, p))
    start = np.zeros(n) if x0 is None else as_finite_array("x0", x0, ndim=1, shape=(n,))
    recursion = LinearRecursion(system.closed, system.L, output_matrix=system.C)
    # its eigenvalues (a large model's second eigendecomposition cost as much as the run)
    _check_stable(recursion.eigenvalues)
    predicted = np.empty((y.shape[0], p))  # C x̂[k|k-1]
    predicted[0] = system.C @ start
    if y.shape[0] > 1:
        recursion.run(y[:-1], start, out=predicted[1:])
    return y - predicted


def innovation_autocovariance(innovations, lags: int) -> np.ndarray:
    """Sample autocovariances ``Ĉ_j = Σ_k e[k+j] e[k]ᵀ / (n - j)``, ``j = 0 .. lags-1``.

    No mean is removed (the innovations of a correct model have zero mean). Computed
    by FFT (zero padded: no wrap-around).

    Parameters
    ----------
    innovations : array_like of shape (n_samples, p)
        Time first.
    lags : int
        ``N``, between 1 and ``n_samples // 4``.

    Returns
    -------
    ndarray of shape (lags, p, p)
        ``[j, a, b]`` estimates ``E[e_a[k+j] e_b[k]]``.

    Examples
    --------
    >>> c = innovation_autocovariance([[1.0], [-1.0], [1.0], [-1.0]], 1)
    >>> c.ravel().tolist()
    [1.0]
    """
    e = _check_innovations(innovations)
    lags = _check_lags(lags, e.shape[0])
    n, p = e.shape
    size = scipy.fft.next_fast_len(n + lags, real=True)
    spectrum = scipy.fft.rfft(e, size, axis=0)
    out = np.empty((lags, p, p))
    for a in range(p):
        cross = scipy.fft.irfft(spectrum[:, a : a + 1] * spectrum.conj(), size, axis=0)
        out[:, a, :] = cross[:lags]
    return out / (n - np.arange(lags))[:, None, None]


def _check_innovations(innovations) -> np.ndarray:
    e = as_finite_array("innovations", innovations, ndim=2)
    if e.shape[1] == 0 or e.shape[0] < 4:
        raise InputError(
            f"innovations must have shape (n_samples >= 4, p >= 1), got shape {e.shape}"
        )
    return e


def _check_lags(lags, n_samples: int) -> int:
    limit = n_samples // 4
    if isinstance(lags, bool) or not isinstance(lags, (int, np.integer)) or not 1 <= lags <= limit:
        raise InputError(
            f"lags must be an integer in 1..{limit} (a quarter of the {n_samples} innovation "
            f"samples), got {lags!r}"
        )
    return int(lags)


# ------------------------------------------------------------------ the estimate


def als(
    A,
    C,
    L,
    innovations,
    *,
    lags: int = 15,
    G=None,
    Q_basis=None,
    R_basis=None,
    solver: str = "CLARABEL",
    rtol: float = 1e-9,
    weighting: str = "channels",
) -> AlsResult:
    """Estimate the noise covariances ``Q`` and ``R`` from a stable predictor's innovations.

    Autocovariance least squares (``docs/method.md §14``; module docstring for the
    model, the stacking, uniqueness and the standard errors).

    Parameters
    ----------
    A : array_like of shape (n, n)
        Transition matrix of ``x[k+1] = A x[k] + G w[k]``.
    C : array_like of shape (p, n)
        Measurement matrix of ``y[k] = C x[k] + v[k]``.
    L : array_like of shape (n, p)
        Gain of the predictor that produced ``innovations`` (``A - L C`` Schur stable).
    innovations : array_like of shape (n_samples, p)
        ``e[k] = y[k] - C x̂[k|k-1]``, time first, finite, without the start-up
        transient (:func:`predictor_innovations`).
    lags : int, keyword-only
        ``N``: autocovariances at lags ``0 .. N-1`` (1 .. n_samples // 4). The papers'
        example uses 15; choose ``N`` so that ``(A - L C)^N`` is small (a few of the
        error system's slowest time constants): later lags carry no information.
    G : array_like of shape (n, g), optional
        Noise input matrix (default the identity).
    Q_basis, R_basis : sequence of array_like, optional
        Structured unknowns (see :func:`als_design`); both given: NNLS, else an SDP.
    solver : {"CLARABEL", "SCS"}, keyword-only
        cvxpy solver of the SDP (ignored by the NNLS).
    rtol : float, keyword-only
        Relative tolerance of the rank and identifiability decisions.
    weighting : {"channels", "none"}, keyword-only
        ``"channels"`` (default): each autocovariance entry ``(a, b)`` weighted by
        ``1 / sqrt(Ĉ_0[a, a] Ĉ_0[b, b])`` (module docstring, *Weighting*);
        ``"none"``: the papers' unweighted least squares.

    Returns
    -------
    AlsResult

    Raises
    ------
    InputError
        One line naming the argument: malformed or non-finite matrices or
        innovations, ``A - L C`` not Schur stable, ``lags`` out of range, a basis
        matrix not symmetric positive semidefinite, or an SDP solver status other
        than 'optimal'.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> A, C, L = [[0.9]], [[1.0]], [[0.5]]
    >>> x, y = 0.0, []
    >>> for w, v in zip(rng.normal(0, 1.0, 20000), rng.normal(0, 0.5, 20000)):
    ...     y.append([x + v])
    ...     x = 0.9 * x + w
    >>> e = predictor_innovations(A, C, L, y)[100:]
    >>> res = als(A, C, L, e, lags=10, Q_basis=[[[1.0]]], R_basis=[[[1.0]]])
    >>> res.unique, bool(abs(res.Q[0, 0] - 1.0) < 0.1), bool(abs(res.R[0, 0] - 0.25) < 0.05)
    (True, True, True)
    """
    system = _check_system(A, C, L, G)
    e = _check_innovations(innovations)
    p = system.C.shape[0]
    if e.shape[1] != p:
        raise InputError(
            f"innovations must have {p} columns (one per row of C), got shape {e.shape}"
        )
    blocks = innovation_autocovariance(e, lags)
    return _estimate(system, blocks, e, Q_basis, R_basis, solver, rtol, weighting)


def als_from_autocovariance(
    A,
    C,
    L,
    autocovariances,
    *,
    n_samples: int | None = None,
    G=None,
    Q_basis=None,
    R_basis=None,
    solver: str = "CLARABEL",
    rtol: float = 1e-9,
    weighting: str = "channels",
) -> AlsResult:
    """ALS fed innovation autocovariances directly (theoretical or computed elsewhere).

    The same estimate as :func:`als` (which calls this with
    :func:`innovation_autocovariance`); fed the exact autocovariances of the error
    system it returns the true ``Q`` and ``R`` when the map is unique.

    Parameters
    ----------
    A, C, L, G, Q_basis, R_basis, solver, rtol, weighting
        As for :func:`als` (the weights from the given lag 0).
    autocovariances : array_like of shape (N, p, p)
        ``[j]`` is ``E[e[k+j] e[k]ᵀ]``, ``j = 0 .. N-1`` (``N >= 1``; only the lower
        triangle of lag 0 is used).
    n_samples : int, optional
        Recorded in the result (None: not from a record).

    Returns
    -------
    AlsResult
    """
    system = _check_system(A, C, L, G)
    p = system.C.shape[0]
    blocks = as_finite_array("autocovariances", autocovariances, ndim=3, shape=(None, p, p))
    if blocks.shape[0] == 0:
        raise InputError("autocovariances must hold at least lag 0, got shape (0, p, p)")
    if n_samples is not None:
        n_samples = check_int("n_samples", n_samples, minimum=1)
    return _estimate(system, blocks, n_samples, Q_basis, R_basis, solver, rtol, weighting)


def _estimate(system, blocks, record, Q_basis, R_basis, solver, rtol, weighting) -> AlsResult:
    """The shared core of :func:`als` and :func:`als_from_autocovariance`.

    ``record`` is the innovations (batch standard errors where long enough) or the
    number of samples to report (None or an int: residual standard errors).
    """
    solver = check_choice("solver", str(solver).upper(), SDP_SOLVERS)
    if isinstance(rtol, bool) or not isinstance(rtol, (float, int)) or not 0 < rtol < 1:
        raise InputError(f"rtol must be a number in (0, 1), got {rtol!r}")
    unknowns = _unknowns(system, Q_basis, R_basis)
    weights = _row_weights(blocks[0], blocks.shape[0], weighting)
    design = _design(system, unknowns, blocks.shape[0]) * weights[:, None]
    target = _stack(blocks) * weights
    geometry = _Geometry(design, float(rtol))
    unique = bool(geometry.identifiable.all())
    if unknowns.Q_full or unknowns.R_full:
        parameters, status = _solve_sdp(design, target, unknowns, solver)
        solver_name = solver.lower()
    else:
        parameters, status = _solve_nnls(design, target)
        solver_name = "nnls"
    Q, R = _assemble(parameters, unknowns)
    residual = float(np.linalg.norm(design @ parameters - target))
    target_norm = float(np.linalg.norm(target))
    batches = _batch_count(record, blocks.shape[0])
    if batches:
        std_errors = _batch_std_errors(design, weights, record, batches, blocks.shape[0], geometry)
        method = "batch"
    else:
        std_errors, method = geometry.std_errors(residual), "residual"
    n_samples = record.shape[0] if isinstance(record, np.ndarray) else record
    return AlsResult(
        Q=Q,
        R=R,
        parameters=parameters,
        std_errors=std_errors,
        identifiable=geometry.identifiable,
        unique=unique,
        residual_norm=residual,
        lags=blocks.shape[0],
        n_samples=n_samples,
        solver=solver_name,
        status=status,
        names=unknowns.names,
        relative_residual=residual / target_norm if target_norm > 0 else 0.0,
        std_error_method=method,
    )


def _batch_count(record, lags: int) -> int:
    """Blocks for the batch standard errors: up to MAX_BATCHES, each of >= 4 lags samples;
    0 (residual standard errors) without a record or below MIN_BATCHES blocks."""
    if not isinstance(record, np.ndarray):
        return 0
    count = min(MAX_BATCHES, record.shape[0] // (4 * lags))
    return count if count >= MIN_BATCHES else 0


def _row_weights(lag0: np.ndarray, lags: int, weighting: str) -> np.ndarray:
    """The weight of each stacked entry (a, b): ``1 / sqrt(Ĉ_0[a, a] Ĉ_0[b, b])`` or 1."""
    check_choice("weighting", weighting, WEIGHTINGS)
    p = lag0.shape[0]
    if weighting == "none":
        scale = np.ones(p)
    else:
        variance = np.diag(lag0)
        # a channel with no innovation variance (nothing to fit) keeps weight 1
        scale = np.divide(1.0, np.sqrt(np.abs(variance)), out=np.ones(p), where=variance > 0)
    return _stack(np.broadcast_to(np.outer(scale, scale), (lags, p, p)))


def _batch_std_errors(design, weights, record, batches: int, lags: int, geometry) -> np.ndarray:
    """Standard errors from the spread of the unconstrained estimates of consecutive blocks.

    ``θ_b = D⁺ b̂_b`` (``D`` and ``b̂_b`` weighted) for each of ``batches`` blocks; the
    record's estimate is about their mean, so ``se = std_b(θ_b) / sqrt(batches)``.
    Assumes blocks much longer than the correlation time of the innovations (then
    nearly independent) and a stationary record; NaN where not identifiable.
    """
    # on unit-norm columns (the parameters span decades: an unscaled pseudo-inverse
    # would cut the directions of the large ones as numerically null)
    norms = np.where(geometry.column_norms > 0, geometry.column_norms, 1.0)
    inverse = scipy.linalg.pinv(design / norms, rtol=geometry.rtol) / norms[:, None]
    estimates = np.array(
        [
            inverse @ (_stack(innovation_autocovariance(block, lags)) * weights)
            for block in np.array_split(record, batches)
        ]
    )
    std = estimates.std(axis=0, ddof=1) / np.sqrt(batches)
    return np.where(geometry.identifiable, std, np.nan)


def _assemble(parameters: np.ndarray, unknowns: _Unknowns) -> tuple[np.ndarray, np.ndarray]:
    """``Q = Σ θ_i Q_i`` and ``R = Σ φ_j R_j`` (full structure: the unit symmetric basis)."""
    n_Q = len(unknowns.Q_directions)
    Q = np.tensordot(parameters[:n_Q], np.array(unknowns.Q_directions), axes=1)
    R = np.tensordot(parameters[n_Q:], np.array(unknowns.R_directions), axes=1)
    return Q, R


class _Geometry:
    """Identifiability and standard errors from the columns of ``D`` (module docstring)."""

    def __init__(self, design: np.ndarray, rtol: float):
        self.column_norms = np.linalg.norm(design, axis=0)
        unit = design / np.where(self.column_norms > 0, self.column_norms, 1.0)
        # the triangle of a QR has the columns' geometry (lengths, angles) in m rows
        triangle = scipy.linalg.qr(unit, mode="r")[0]
        singular = scipy.linalg.svdvals(triangle)
        threshold = rtol * max(float(singular[0]), np.finfo(float).tiny)
        self.rank = int(np.count_nonzero(singular > threshold))
        self.distance = np.array(
            [_distance_to_others(triangle, i, rtol) for i in range(design.shape[1])]
        )
        self.identifiable = (self.column_norms > 0) & (self.distance > threshold)
        self.n_equations = design.shape[0]
        self.rtol = rtol

    def std_errors(self, residual_norm: float) -> np.ndarray:
        """``s / (|D_i| dist_i)``, ``s² = |r|² / (M - rank)``; NaN where not identifiable."""
        dof = self.n_equations - self.rank
        if dof <= 0:
            return np.full(self.distance.shape, np.nan)
        spread = residual_norm / np.sqrt(dof)
        std = np.full(self.distance.shape, np.nan)
        ok = self.identifiable
        std[ok] = spread / (self.column_norms[ok] * self.distance[ok])
        return std


def _distance_to_others(triangle: np.ndarray, i: int, rtol: float) -> float:
    """Distance of column ``i`` from the span of the other columns (numerical rank by rtol)."""
    column = triangle[:, i]
    others = np.delete(triangle, i, axis=1)
    if others.shape[1] == 0 or not np.any(others):
        return float(np.linalg.norm(column))
    coefficients = scipy.linalg.lstsq(others, column, cond=rtol)[0]
    return float(np.linalg.norm(column - others @ coefficients))


def _solve_nnls(design: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, str]:
    """Non-negative least squares on unit-norm columns and a unit-norm target."""
    norms = np.linalg.norm(design, axis=0)
    # a zero column (a direction the innovations never see) stays at 0
    scale = np.divide(1.0, norms, out=np.zeros_like(norms), where=norms > 0)
    size = float(np.linalg.norm(target)) or 1.0
    try:
        solution, _ = scipy.optimize.nnls(design * scale, target / size)
    except RuntimeError as exc:
        raise InputError(f"autocovariances: the NNLS did not converge ({exc})") from None
    return solution * scale * size, "optimal"


def _sdp_scaling(design: np.ndarray, unknowns: _Unknowns) -> np.ndarray:
    """Column multipliers: ``s_a s_b`` for a full block (a congruence, so PSD is kept,
    ``s_a = |D_aa|^-1/2``), ``1 / |D_i|`` for a structured weight."""
    norms = np.linalg.norm(design, axis=0)
    inverse = np.divide(1.0, norms, out=np.ones_like(norms), where=norms > 0)
    scale, start = [], 0
    for full, directions in (
        (unknowns.Q_full, unknowns.Q_directions),
        (unknowns.R_full, unknowns.R_directions),
    ):
        block = inverse[start : start + len(directions)]
        if full:
            size = directions[0].shape[0]
            rows, cols = np.triu_indices(size)
            diagonal = np.sqrt(block[rows == cols])
            block = diagonal[rows] * diagonal[cols]
        scale.append(block)
        start += len(directions)
    return np.concatenate(scale)


def _solve_sdp(
    design: np.ndarray, target: np.ndarray, unknowns: _Unknowns, solver: str
) -> tuple[np.ndarray, str]:
    """Least squares with ``Q ⪰ 0, R ⪰ 0`` (full blocks) and ``θ >= 0`` (structured), cvxpy.

    When the map is not unique the optimal set is not a point and the solver stops
    anywhere in it: only the identifiable parameters mean something. (Picking the
    minimum-trace member by a second SDP was tried: Clarabel and SCS both returned
    'optimal_inaccurate' on the papers' example with G = I.)
    """
    import cvxpy as cp  # heavy: imported only when an SDP is solved

    scale = _sdp_scaling(design, unknowns)
    size = float(np.linalg.norm(target)) or 1.0
    # |D z - b|² = |T z - Uᵀ b|² + const (D = U T): the same minimiser in m rows
    orthogonal, triangle = scipy.linalg.qr(design * scale, mode="economic")
    rhs = orthogonal.T @ (target / size)
    z, constraints = _sdp_variables(cp, unknowns)
    problem = cp.Problem(cp.Minimize(cp.norm(triangle @ z - rhs, 2)), constraints)
    try:
        problem.solve(solver=solver, **SOLVER_OPTIONS.get(solver, {}))
    except cp.error.SolverError as exc:
        raise InputError(f"solver {solver} failed on the ALS problem ({exc})") from None
    if problem.status != cp.OPTIMAL:
        raise InputError(
            f"solver {solver} returned status {problem.status!r} on the ALS problem "
            f"(only 'optimal' is accepted)"
        )
    parameters = np.asarray(z.value, dtype=float) * scale * size
    return _project_psd(parameters, unknowns, solver), problem.status


def _sdp_variables(cp, unknowns: _Unknowns):
    """The scaled unknowns ``z`` (a cvxpy expression) and their cone constraints."""
    blocks, constraints = [], []
    for full, directions in (
        (unknowns.Q_full, unknowns.Q_directions),
        (unknowns.R_full, unknowns.R_directions),
    ):
        if full:
            dim = directions[0].shape[0]
            matrix = cp.Variable((dim, dim), symmetric=True)
            constraints.append(matrix >> 0)
            blocks.append(_upper_selector(dim) @ cp.vec(matrix, order="F"))
        else:
            blocks.append(cp.Variable(len(directions), nonneg=True))
    return cp.hstack(blocks), constraints


def _upper_selector(dim: int) -> np.ndarray:
    """The rows picking the upper-triangle entries (row by row) from a column-major vec."""
    rows, cols = np.triu_indices(dim)
    selector = np.zeros((rows.size, dim * dim))
    selector[np.arange(rows.size), rows + cols * dim] = 1.0
    return selector


def _project_psd(parameters: np.ndarray, unknowns: _Unknowns, solver: str) -> np.ndarray:
    """Check the solution's eigenvalues; symmetrise and clip rounding below 0 to 0."""
    out, start = parameters.copy(), 0
    for letter, full, directions in (
        ("Q", unknowns.Q_full, unknowns.Q_directions),
        ("R", unknowns.R_full, unknowns.R_directions),
    ):
        block = slice(start, start + len(directions))
        start += len(directions)
        if not full:
            out[block] = np.maximum(out[block], 0.0)
            continue
        matrix = np.tensordot(out[block], np.array(directions), axes=1)
        eigenvalues, vectors = np.linalg.eigh(matrix)
        largest = float(np.max(np.abs(eigenvalues)))
        if eigenvalues.min() < -PSD_TOLERANCE * largest:
            raise InputError(
                f"solver {solver} returned a {letter} with eigenvalue {eigenvalues.min():.3g} "
                f"(not positive semidefinite; largest {largest:.3g})"
            )
        clipped = (vectors * np.maximum(eigenvalues, 0.0)) @ vectors.T
        out[block] = clipped[np.triu_indices(matrix.shape[0])]
    return out
