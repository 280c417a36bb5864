"""Observability of a linear model: exact rank, PBH per mode, unobservable directions.

Why not ``matrix_rank(obsv(A, C))``
-----------------------------------
The observability matrix of the 12-state half-car spans ~21–40 orders of
magnitude (the axle-hop eigenvalues, ~63 rad/s, raised to the 11th power), so
its numerical rank is meaningless: ``acc,gyro,disp,angle`` comes out 7 instead
of 12, and the discrete pair's rank changes with the units and the sampling
interval (``docs/method.md`` §4 and §12).

Method used here
----------------
The unobservable subspace is invariant under ``A``, so it splits into its parts
in the generalised eigenspaces of ``A``. hcobs therefore works one eigenvalue
cluster at a time, never forming powers of the whole ``A``:

1. *Scaling.* ``(A, C)`` is scaled by Curtis–Reid (log least-squares) scaling of
   its states and outputs, which makes a diagonal change of state units
   (``A -> D^-1 A D``, ``C -> C D``) or of output units drop out exactly (up to
   rounding): the scaled pair, hence every number below, does not depend on units.
2. *Clusters.* Eigenvalues closer than ``cluster_rtol`` times the spectral radius are grouped (a
   Jordan block, such as the profile integrators at 0, splits by ~sqrt(eps) under
   rounding; the cluster gathers it again).
3. *Restriction.* For each cluster an ordered complex Schur form gives an
   orthonormal basis ``V`` of its invariant subspace, ``A V = V T``. With
   ``N = (T - lambda I) / s`` (``s = ||A_s - lambda I||``, so it is dimensionless
   and does not depend on the time unit or on ``dt``), the small stack
   ``O_c = [C V; C V N; ...; C V N^(m-1)]`` (``m`` the cluster size) is the
   observability matrix of the restricted pair. Its singular values, relative to
   ``||C_s||``, below ``rtol`` are unobservable directions of that cluster. For
   a simple eigenvalue this is the PBH test ``C v = 0``; for a repeated one it
   also accounts for the Jordan chains, so the dimension is right.

The rank is ``n`` minus the sum of the clusters' unobservable dimensions. It is
the dimension of the observable subspace of the pair given: for a discrete
model built by :func:`hcobs.models.statespace.discretize` it equals that of the continuous
pair (no pathological sampling for the half-car: ``exp(lambda dt)`` keeps the
modes distinct), and hcobs reports the continuous pair in its tables.
Tests check every sensor subset against exact rational arithmetic (sympy) for
several vehicles and locations, under random diagonal scalings over 1e-6…1e6
and at several sampling intervals.

Degree of observability
-----------------------
For each eigenvalue cluster, ``degree`` is the smallest singular value above
``rtol`` of its restricted stack, relative to ``||C_s||``: the relative size of the
smallest change of the (scaled) output matrix that would make one more direction
of that mode unobservable (a distance to unobservability, as in the PBH
literature). It is 0 for a wholly unobservable cluster, lies in (0, 1] otherwise,
and, being computed on the Curtis–Reid-scaled pair with a dimensionless ``N``,
does not depend on the units of states or outputs or on the time unit.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence

import numpy as np

from hcobs._validation import InputError, check_positive

__all__ = [
    "DirectionWords",
    "ModeObservability",
    "ObservabilityResult",
    "UnobservableDirection",
    "describe_direction",
    "naive_rank",
    "observability",
]


@dataclasses.dataclass(frozen=True)
class DirectionWords:
    """Words for the unobservable directions of one kind of model, supplied by the caller.

    Without them a direction is written out as a combination of named states. The
    model's side knows what its states mean (for a vehicle,
    :func:`hcobs.models.statespace.direction_words`); the conventions read here are
    only that a state named ``s_dot`` is the rate of ``s``.

    Attributes
    ----------
    inputs : mapping of str to str
        The states that drive the rest (e.g. the road profiles ``yf``, ``yr``), each
        with its name in words (``front profile``), in the order to pivot on them;
        their rates ``<input>_dot`` are pivots next.
    settled : str
        What settles on a constant offset of the inputs (e.g. ``the body and axles``).
    together : str
        All the inputs at once (e.g. ``both profiles``).
    mover : str
        What follows a ramp of the inputs (e.g. ``the car``).
    rotation_rates : mapping of str to str
        Rate states of rotations, in words (e.g. ``{"theta_dot": "pitch rate"}``):
        a ramp that leaves one at rest says so.
    """

    inputs: Mapping[str, str]
    settled: str = "the other states"
    together: str = "the inputs"
    mover: str = "the other states"
    rotation_rates: Mapping[str, str] = dataclasses.field(default_factory=dict)

    def pivots(self) -> tuple[str, ...]:
        """Input states, then their rates: the preferred pivots of the unobservable basis."""
        return (*self.inputs, *(f"{name}_dot" for name in self.inputs))


@dataclasses.dataclass(frozen=True)
class ModeObservability:
    """PBH result for one eigenvalue cluster of ``A``.

    Attributes
    ----------
    eigenvalue : complex
        Mean of the cluster (rad/s for a continuous model; dimensionless for a
        discrete one).
    multiplicity : int
        Algebraic multiplicity (cluster size).
    unobservable_dimension : int
        Dimension of the unobservable subspace inside this generalised eigenspace.
    singular_values : ndarray
        Singular values of the restricted observability stack relative to
        ``||C_s||`` (descending; ``multiplicity`` of them).
    degree : float
        Smallest relative singular value above ``rtol`` (0 if the whole cluster
        is unobservable): a unit-independent distance to unobservability; see the
        module docstring.
    dominant_states : tuple of str
        States carrying most of the cluster's eigenvector weight (scaled realisation).
    """

    eigenvalue: complex
    multiplicity: int
    unobservable_dimension: int
    singular_values: np.ndarray
    degree: float
    dominant_states: tuple[str, ...]

    @property
    def observable(self) -> bool:
        return self.unobservable_dimension == 0


@dataclasses.dataclass(frozen=True)
class UnobservableDirection:
    """A basis vector of the unobservable subspace, with its meaning in words."""

    vector: np.ndarray
    components: dict
    description: str


@dataclasses.dataclass(frozen=True)
class ObservabilityResult:
    """Result of :func:`observability`.

    Attributes
    ----------
    rank : int
        Dimension of the observable subspace.
    n_states : int
    observable : bool
        ``rank == n_states``.
    modes : tuple of ModeObservability
        One per eigenvalue cluster, in order of increasing ``|eigenvalue|``.
    unobservable_basis : ndarray of shape (n_states, n_states - rank)
        Real basis of the unobservable subspace in the model's own coordinates,
        in reduced echelon form, pivoting first on the driving states of the
        :class:`DirectionWords` given (for readability; the road profiles of a vehicle).
    directions : tuple of UnobservableDirection
        The columns of ``unobservable_basis`` with named components and words.
    state_names, output_names : tuple of str
    rtol, cluster_rtol : float
        The tolerances used (see :func:`observability`).
    method : str
    """

    rank: int
    n_states: int
    observable: bool
    modes: tuple[ModeObservability, ...]
    unobservable_basis: np.ndarray
    directions: tuple[UnobservableDirection, ...]
    state_names: tuple[str, ...]
    output_names: tuple[str, ...]
    rtol: float
    cluster_rtol: float
    method: str = "restricted observability per eigenvalue cluster, Curtis-Reid scaled"


def naive_rank(sys) -> int:
    """``numpy.linalg.matrix_rank(control.obsv(A, C))``: shown for comparison only.

    It is wrong for the half-car (see the module docstring); use :func:`observability`.
    """
    import control

    return int(np.linalg.matrix_rank(control.obsv(sys.A, sys.C)))


def _scale(A: np.ndarray, C: np.ndarray):
    """Curtis–Reid scaling of (A, C); returns A_s, C_s and the state scale d (x = d * x_s).

    State scales ``d`` and output scales ``e`` minimise the sum over the non-zero
    off-diagonal entries of ``log|a_ij d_j / d_i|^2`` and ``log|c_ij d_j / e_i|^2``
    (a linear least-squares problem in the logarithms, minimum-norm solution). A
    prior diagonal scaling of states or outputs only shifts the logarithms within
    the range of the problem, so the scaled matrices, and everything computed
    from them, do not depend on the units (up to rounding). The canonical pair is
    then balanced (LAPACK ``gebal``) to bring its norm down.
    """
    import scipy.linalg

    n, p = A.shape[0], C.shape[0]
    # One row per non-zero off-diagonal a_ij (+1 at state j, -1 at state i) and per
    # non-zero c_ij (+1 at state j, -1 at output i), in row-major order of A, then C.
    a_i, a_j = np.nonzero(A)
    off = a_i != a_j
    a_i, a_j = a_i[off], a_j[off]
    c_i, c_j = np.nonzero(C)
    plus = np.concatenate([a_j, c_j])
    minus = np.concatenate([a_i, n + c_i])
    rhs = -np.log(np.abs(np.concatenate([A[a_i, a_j], C[c_i, c_j]])))
    if plus.size:
        M = np.zeros((plus.size, n + p))
        rows = np.arange(plus.size)
        M[rows, plus] = 1.0
        M[rows, minus] = -1.0
        z = np.linalg.lstsq(M, rhs, rcond=None)[0]
    else:  # pragma: no cover - C has a non-zero entry (checked by the caller)
        z = np.zeros(n + p)
    d, e = np.exp(z[:n]), np.exp(z[n:])
    A_cr, C_cr = A * d[None, :] / d[:, None], C * d[None, :] / e[:, None]
    # Curtis–Reid equalises magnitudes in the log sense, which leaves a large norm when
    # some entries are tiny (a discrete A at a short dt). A LAPACK balancing of the
    # canonical pair then brings the norm down; applied to a unit-independent input,
    # it keeps the result unit-independent.
    S = np.zeros((n + p, n + p))
    S[:n, :n] = A_cr
    S[n:, :n] = C_cr
    balanced, (scale, _) = scipy.linalg.matrix_balance(S, permute=False, separate=True)
    return balanced[:n, :n], balanced[n:, :n], d * scale[:n]


def _clusters(eigenvalues: np.ndarray, radius: float) -> list[np.ndarray]:
    """Group indices of eigenvalues closer than radius (single linkage)."""
    n = eigenvalues.size
    parent = list(range(n))

    def find(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for i in range(n):
        for j in range(i + 1, n):
            if abs(eigenvalues[i] - eigenvalues[j]) <= radius:
                parent[find(i)] = find(j)
    groups: dict[int, list[int]] = {}
    for i in range(n):
        groups.setdefault(find(i), []).append(i)
    return [np.array(g) for g in groups.values()]


def _check_pair(sys):
    """A and C of ``sys`` as float arrays, with the state and output names, or InputError."""
    A = np.asarray(sys.A, dtype=float)
    C = np.asarray(sys.C, dtype=float)
    n = A.shape[0]
    if n == 0:
        raise InputError("sys must have at least one state, got 0")
    if C.shape[0] == 0:
        raise InputError("sys must have at least one output (a channel), got 0")
    if not (np.all(np.isfinite(A)) and np.all(np.isfinite(C))):
        raise InputError("sys must have finite A and C matrices")
    state_names = tuple(getattr(sys, "state_labels", None) or [f"x[{i}]" for i in range(n)])
    output_names = tuple(getattr(sys, "output_labels", None) or [])
    return A, C, state_names, output_names


def _norm2(matrix: np.ndarray) -> float:
    """The spectral norm (largest singular value): ``numpy.linalg.norm(matrix, 2)`` without
    its axis handling, the same LAPACK call and hence the same number."""
    return float(np.linalg.svd(matrix, compute_uv=False)[0])


class _Scaled:
    """The scaled pair of :func:`observability` and what every cluster reads of it.

    ``schur`` and ``vectors`` are one complex Schur form ``A_s = Z T Z^H``, unsorted: each
    cluster reorders it (LAPACK ``trsen``) instead of recomputing it. That is what
    ``scipy.linalg.schur(..., sort=...)`` does inside LAPACK ``gees`` (Schur form, then
    ``trsen`` on the selected eigenvalues), so the cluster's basis is the same, to the bit.
    A plain class: a dataclass would cost more to create at import than it saves here.
    """

    __slots__ = ("A", "C", "norm_A", "norm_C", "schur", "vectors")

    def __init__(self, A_s: np.ndarray, C_s: np.ndarray, norm_C: float):
        import scipy.linalg

        self.A, self.C, self.norm_C = A_s, C_s, norm_C
        self.norm_A = max(_norm2(A_s), np.finfo(float).tiny)
        self.schur, self.vectors = scipy.linalg.schur(A_s.astype(complex), output="complex")


def _cluster_schur(scaled: _Scaled, members: np.ndarray, *, cluster_rtol, spectral_radius):
    """The cluster's mean eigenvalue, and the leading block ``T`` and the columns ``V`` of
    the Schur form reordered so that the cluster leads (``A_s V = V T``).

    The reordering is LAPACK ``trsen`` with ``job='N'``, as ``gees`` calls it.
    """
    from scipy.linalg import lapack

    center = members.mean()
    radius = np.abs(members - center).max() + 1e3 * np.finfo(float).eps * scaled.norm_A
    # The Schur form holds its own eigenvalues: select within a margin of the cluster.
    margin = max(radius, 0.5 * cluster_rtol * spectral_radius)
    select = np.abs(np.diag(scaled.schur) - center) <= margin
    T, Z, _, sdim, _, _, info = lapack.ztrsen(
        select.astype(np.int32), scaled.schur, scaled.vectors, job="N"
    )
    m = members.size
    if info != 0 or sdim != m:  # pragma: no cover - defensive: reordering failed
        raise RuntimeError(f"Schur reordering isolated {sdim} eigenvalues instead of {m}")
    return center, T[:m, :m], Z[:, :m]


def _shift_norms(A_s: np.ndarray, shifts: np.ndarray) -> np.ndarray:
    """``||A_s - lambda I||_2`` for each ``lambda`` of ``shifts`` (at least the tiniest
    float): one batched SVD, each matrix's the same LAPACK call as alone."""
    shifted = A_s - shifts[:, None, None] * np.eye(A_s.shape[0])
    return np.maximum(np.linalg.svd(shifted, compute_uv=False)[:, 0], np.finfo(float).tiny)


def _cluster(scaled: _Scaled, center, T, V, lam, scale, *, rtol, state_names):
    """PBH on one eigenvalue cluster: its :class:`ModeObservability` and unobservable vectors.

    ``T`` and ``V`` are the cluster's block of the reordered Schur form, ``lam`` its mean
    eigenvalue in it and ``scale`` the norm ``||A_s - lam I||``. The vectors are in the
    scaled coordinates, as columns of ``V`` combined by the right singular vectors of the
    restricted observability stack.
    """
    m = T.shape[0]
    N = (T - lam * np.eye(m)) / scale
    blocks, power = [], np.eye(m)
    for _ in range(m):
        blocks.append(scaled.C @ V @ power)
        power = power @ N
    _, sigma, vh = np.linalg.svd(np.vstack(blocks))
    rel = np.zeros(m)
    rel[: sigma.size] = sigma / scaled.norm_C
    n_unobs = int(np.count_nonzero(rel <= rtol))
    observable_count = m - n_unobs
    weights = np.abs(V) ** 2 @ np.ones(m)
    order = np.argsort(weights)[::-1]
    dominant = order[weights[order] >= 0.25 * weights[order[0]]]
    mode = ModeObservability(
        eigenvalue=complex(center),
        multiplicity=int(m),
        unobservable_dimension=n_unobs,
        singular_values=rel,
        degree=float(rel[observable_count - 1]) if observable_count else 0.0,
        dominant_states=tuple(state_names[i] for i in dominant),
    )
    return mode, [V @ vh[k].conj() for k in range(observable_count, m)]


def observability(
    sys,
    *,
    rtol: float = 1e-8,
    cluster_rtol: float = 1e-6,
    words: DirectionWords | None = None,
) -> ObservabilityResult:
    """Dimension of the observable subspace, PBH per mode, and the unobservable directions.

    Parameters
    ----------
    sys : control.StateSpace
        Continuous or discrete model; only ``A`` and ``C`` (and the state names) are used.
    rtol : float, keyword-only, default 1e-8
        A restricted singular value below ``rtol`` (relative to the scaled
        ``||C||``) counts as zero. For the half-car, unobservable directions sit
        near rounding and observable ones far above the default, so the verdict of
        every subset of the five channels is the same for ``rtol`` from 1e-10 to
        1e-6 (``tests/test_observability.py`` checks it).
    cluster_rtol : float, keyword-only, default 1e-6
        Eigenvalues closer than ``cluster_rtol`` times the spectral radius of
        ``A`` form one cluster.
    words : DirectionWords, keyword-only, optional
        What the states mean, for the pivots of the unobservable basis and the
        descriptions of its directions (:func:`describe_direction`); for a vehicle's
        augmented model, :func:`hcobs.models.statespace.direction_words`.

    Returns
    -------
    ObservabilityResult

    Examples
    --------
    Table 2 of the paper, for the 12-state model:

    >>> from hcobs.vehicles import preset
    >>> from hcobs.models.statespace import augmented
    >>> car = preset("table3")
    >>> observability(augmented(car, "acc,gyro")).rank
    9
    >>> observability(augmented(car, "disp,angle")).observable
    True
    >>> observability(augmented(car, "acc,gyro,disp,angle")).rank
    12
    """
    import scipy.linalg

    rtol = check_positive("rtol", rtol)
    cluster_rtol = check_positive("cluster_rtol", cluster_rtol)
    A, C, state_names, output_names = _check_pair(sys)
    n = A.shape[0]
    A_s, C_s, d = _scale(A, C)
    norm_C = _norm2(C_s)
    if norm_C == 0:
        raise InputError("sys must have a non-zero output matrix C")
    eigenvalues = scipy.linalg.eigvals(A_s)
    spectral_radius = max(np.abs(eigenvalues).max(), np.finfo(float).tiny)
    scaled = _Scaled(A_s, C_s, norm_C)
    clusters = [
        _cluster_schur(
            scaled, eigenvalues[group], cluster_rtol=cluster_rtol, spectral_radius=spectral_radius
        )
        for group in _clusters(eigenvalues, cluster_rtol * spectral_radius)
    ]
    lams = np.array([np.trace(T) / T.shape[0] for _, T, _ in clusters])
    modes, null_vectors = [], []
    for (center, T, V), lam, scale in zip(clusters, lams, _shift_norms(A_s, lams), strict=True):
        mode, vectors = _cluster(
            scaled, center, T, V, lam, scale, rtol=rtol, state_names=state_names
        )
        modes.append(mode)
        null_vectors += [d * v for v in vectors]  # back to the model's coordinates
    unobservable_dim = sum(mode.unobservable_dimension for mode in modes)
    pivots = () if words is None else words.pivots()
    basis = _echelon(_real_basis(null_vectors, unobservable_dim, n), state_names, pivots)
    directions = tuple(
        UnobservableDirection(
            vector=basis[:, k],
            components={state_names[i]: float(basis[i, k]) for i in np.flatnonzero(basis[:, k])},
            description=describe_direction(basis[:, k], state_names, words),
        )
        for k in range(basis.shape[1])
    )
    modes.sort(key=lambda mode: (abs(mode.eigenvalue), mode.eigenvalue.imag))
    rank = n - unobservable_dim
    return ObservabilityResult(
        rank=rank,
        n_states=n,
        observable=rank == n,
        modes=tuple(modes),
        unobservable_basis=basis,
        directions=directions,
        state_names=state_names,
        output_names=output_names,
        rtol=rtol,
        cluster_rtol=cluster_rtol,
    )


def _real_basis(vectors, dim: int, n: int) -> np.ndarray:
    """Real orthonormal basis (n x dim) of the span of conjugation-closed complex vectors."""
    if dim == 0:
        return np.zeros((n, 0))
    stacked = np.column_stack(vectors)
    norms = np.linalg.norm(stacked, axis=0)
    stacked = stacked / norms
    real = np.column_stack([stacked.real, stacked.imag])
    u, _, _ = np.linalg.svd(real, full_matrices=False)
    return u[:, :dim]


def _echelon(
    basis: np.ndarray, state_names, pivots: Sequence[str] = (), *, tol: float = 1e-9
) -> np.ndarray:
    """Reduced column-echelon form, pivoting on the named ``pivots`` first, then in state order.

    Each column gets a 1 in its pivot state and 0 in the other columns' pivots;
    entries below ``tol`` times the column's largest are set to exactly zero.
    """
    if basis.shape[1] == 0:
        return basis
    n, k = basis.shape
    order = [state_names.index(s) for s in pivots if s in state_names]
    order += [i for i in range(n) if i not in order]
    W = basis.T.copy()  # rows: basis vectors
    row = 0
    for col in order:
        if row == k:
            break
        pivot = row + int(np.argmax(np.abs(W[row:, col])))
        if abs(W[pivot, col]) <= 1e-8 * np.abs(W[row:]).max():
            continue
        W[[row, pivot]] = W[[pivot, row]]
        W[row] /= W[row, col]
        for other in range(k):
            if other != row:
                W[other] -= W[other, col] * W[row]
        row += 1
    W[np.abs(W) < tol * np.abs(W).max(axis=1, keepdims=True)] = 0.0
    return W.T


def _format_terms(vector, names, indices) -> str:
    parts = []
    for i in indices:
        coef = vector[i]
        mag = f"{abs(coef):.3g}"
        term = names[i] if mag == "1" else f"{mag} {names[i]}"
        parts.append(("- " if coef < 0 else "+ ") + term)
    text = " ".join(parts)
    return text[2:] if text.startswith("+ ") else "-" + text[1:]


def _describe_offset(vector, names, words: DirectionWords, values) -> str:
    """A constant offset of driving states, with the rest settled on it."""
    idx = {name: i for i, name in enumerate(names)}
    if len(values) == 1:
        which = f"{words.inputs[values[0]]} ({values[0]})"
    else:
        terms = _format_terms(vector / vector[idx[values[0]]], names, [idx[v] for v in values])
        which = f"{' and '.join(words.inputs[v] for v in values)} ({terms})"
    return f"a constant offset of the {which}, with {words.settled} settled on it"


def _describe_ramp(vector, names, words: DirectionWords, rates, velocities) -> str:
    """A steady ramp of the driving states' rates, with the rest moving along."""
    idx = {name: i for i, name in enumerate(names)}
    terms = [idx[r] for r in rates]
    every_rate = [f"{name}_dot" for name in words.inputs if f"{name}_dot" in idx]
    if rates == every_rate and np.allclose(vector[terms], vector[terms[0]], rtol=1e-6):
        moving = " = ".join(v for v in velocities if v not in words.rotation_rates)
        still = "".join(
            f", no {text}" for rate, text in words.rotation_rates.items() if rate not in velocities
        )
        them = "them" if len(rates) > 1 else "it"
        return (
            f"a steady ramp of {words.together} ({' = '.join(rates)}), "
            f"with {words.mover} rising with {them} ({moving}{still})"
        )
    return (
        f"a steady ramp of {words.together} ({_format_terms(vector, names, terms)}), "
        f"with {words.mover} following it"
    )


def describe_direction(vector: np.ndarray, state_names, words: DirectionWords | None = None) -> str:
    """Put an unobservable direction into words.

    With ``words`` (what the driving states are, see :class:`DirectionWords`), two
    patterns are recognised: a constant offset of driving states with the rest
    settled on it (no rate state moves), and a steady ramp of their rates with the
    rest moving along; any other vector, or any vector without ``words``, is
    written out as a combination of named states.

    Examples
    --------
    >>> names = ("zs", "zu", "zs_dot", "zu_dot", "y", "y_dot")
    >>> words = DirectionWords({"y": "profile"}, "the body and axle", "the profile", "the car")
    >>> describe_direction(np.array([1.0, 1, 0, 0, 1, 0]), names, words)
    'a constant offset of the profile (y), with the body and axle settled on it'
    >>> describe_direction(np.array([0.0, 0, 1, 1, 0, 1]), names, words)
    'a steady ramp of the profile (y_dot), with the car rising with it (zs_dot = zu_dot)'
    >>> describe_direction(np.array([0.0, 2.0, -1.0]), ("a", "b", "c"))
    'the combination b - 0.5 c'
    """
    names = tuple(state_names)
    vector = np.asarray(vector, dtype=float)
    scale = np.abs(vector).max()
    if scale == 0:
        return "the zero vector"
    nz = [names[i] for i in np.flatnonzero(np.abs(vector) > 1e-9 * scale)]
    if words is not None:
        values = [s for s in nz if s in words.inputs]
        rates = [s for s in nz if s.endswith("_dot") and s[:-4] in words.inputs]
        velocities = [s for s in nz if s.endswith("_dot") and s not in rates]
        if values and not rates and not velocities:
            return _describe_offset(vector, names, words, values)
        if rates and velocities:
            return _describe_ramp(vector, names, words, rates, velocities)
    order = np.argsort(-np.abs(vector))
    keep = [i for i in order if abs(vector[i]) > 1e-9 * scale]
    return "the combination " + _format_terms(vector / vector[keep[0]], names, keep)
