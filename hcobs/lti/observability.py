"""Observability of a linear model: exact rank, PBH per mode, unobservable directions.

Why not ``matrix_rank(obsv(A, C))``
-----------------------------------
The observability matrix of the 12-state half-car spans ~21–40 orders of
magnitude (the axle-hop eigenvalues, ~63 rad/s, raised to the 11th power), so
its numerical rank is meaningless: ``acc,gyro,disp,angle`` comes out 7 instead
of 12, and the discrete pair's rank changes with the units and the sampling
interval (SPEC section 4).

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

import numpy as np

from hcobs._validation import InputError, check_positive

__all__ = [
    "ModeObservability",
    "ObservabilityResult",
    "UnobservableDirection",
    "describe_direction",
    "naive_rank",
    "observability",
]

_PREFERRED_PIVOTS = ("yf", "yr", "yf_dot", "yr_dot")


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
        in reduced echelon form on the profile states first (for readability).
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

    It is wrong for the half-car (SPEC section 4); use :func:`observability`.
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
    rows, rhs = [], []
    for i, j in zip(*np.nonzero(A), strict=True):
        if i != j:
            rows.append((j, i))
            rhs.append(-np.log(abs(A[i, j])))
    for i, j in zip(*np.nonzero(C), strict=True):
        rows.append((j, n + i))
        rhs.append(-np.log(abs(C[i, j])))
    if rows:
        M = np.zeros((len(rows), n + p))
        for k, (plus, minus) in enumerate(rows):
            M[k, plus] += 1.0
            M[k, minus] -= 1.0
        z = np.linalg.lstsq(M, np.array(rhs), rcond=None)[0]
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


def observability(sys, *, rtol: float = 1e-8, cluster_rtol: float = 1e-6) -> ObservabilityResult:
    """Dimension of the observable subspace, PBH per mode, and the unobservable directions.

    Parameters
    ----------
    sys : control.StateSpace
        Continuous or discrete model; only ``A`` and ``C`` are used.
    rtol : float, keyword-only, default 1e-8
        A restricted singular value below ``rtol`` (relative to the scaled
        ``||C||``) counts as zero. Unobservable directions of the half-car give
        at most ~4e-17 and the weakest observable ones at least ~1e-5 (every
        subset of the five channels, locations 0–2.87 m, continuous and discrete
        at dt = 1 ms–50 ms), so the verdict is the same for any ``rtol`` between
        about 1e-14 and 1e-6.
    cluster_rtol : float, keyword-only, default 1e-6
        Eigenvalues closer than ``cluster_rtol`` times the spectral radius of
        ``A`` form one cluster.

    Returns
    -------
    ObservabilityResult

    Examples
    --------
    Table 2 of the paper, for the 12-state model:

    >>> from hcobs.vehicles.halfcar import preset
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

    A_s, C_s, d = _scale(A, C)
    norm_A = max(np.linalg.norm(A_s, 2), np.finfo(float).tiny)
    norm_C = np.linalg.norm(C_s, 2)
    if norm_C == 0:
        raise InputError("sys must have a non-zero output matrix C")
    eigenvalues = scipy.linalg.eigvals(A_s)
    spectral_radius = max(np.abs(eigenvalues).max(), np.finfo(float).tiny)
    groups = _clusters(eigenvalues, cluster_rtol * spectral_radius)

    modes = []
    null_vectors = []
    for group in groups:
        members = eigenvalues[group]
        center = members.mean()
        radius = np.abs(members - center).max() + 1e3 * np.finfo(float).eps * norm_A
        # Schur recomputes the eigenvalues: select within a margin of the cluster.
        margin = max(radius, 0.5 * cluster_rtol * spectral_radius)
        T, Z, sdim = scipy.linalg.schur(
            A_s.astype(complex),
            output="complex",
            sort=lambda z, c=center, r=margin: abs(z - c) <= r,
        )
        m = group.size
        if sdim != m:  # pragma: no cover - defensive: reordering failed to isolate the cluster
            raise RuntimeError(f"Schur reordering isolated {sdim} eigenvalues instead of {m}")
        V = Z[:, :m]
        lam = np.trace(T[:m, :m]) / m
        scale = max(np.linalg.norm(A_s - lam * np.eye(n), 2), np.finfo(float).tiny)
        N = (T[:m, :m] - lam * np.eye(m)) / scale
        blocks, power = [], np.eye(m)
        for _ in range(m):
            blocks.append(C_s @ V @ power)
            power = power @ N
        stack = np.vstack(blocks)
        _, sigma, vh = np.linalg.svd(stack)
        sigma_full = np.zeros(m)
        sigma_full[: sigma.size] = sigma
        rel = sigma_full / norm_C
        n_unobs = int(np.count_nonzero(rel <= rtol))
        observable_count = m - n_unobs
        degree = float(rel[observable_count - 1]) if observable_count else 0.0
        weights = np.abs(V) ** 2 @ np.ones(m)
        order = np.argsort(weights)[::-1]
        dominant = tuple(state_names[i] for i in order if weights[i] >= 0.25 * weights[order[0]])
        modes.append(
            ModeObservability(
                eigenvalue=complex(center),
                multiplicity=int(m),
                unobservable_dimension=n_unobs,
                singular_values=rel,
                degree=degree,
                dominant_states=dominant,
            )
        )
        for k in range(observable_count, m):
            null_vectors.append(d * (V @ vh[k].conj()))  # back to the model's coordinates

    unobservable_dim = sum(mode.unobservable_dimension for mode in modes)
    basis = _real_basis(null_vectors, unobservable_dim, n)
    basis = _echelon(basis, state_names)
    directions = tuple(
        UnobservableDirection(
            vector=basis[:, k],
            components={state_names[i]: float(basis[i, k]) for i in np.flatnonzero(basis[:, k])},
            description=describe_direction(basis[:, k], state_names),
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


def _echelon(basis: np.ndarray, state_names, *, tol: float = 1e-9) -> np.ndarray:
    """Reduced column-echelon form, pivoting on the profile states first.

    Each column gets a 1 in its pivot state and 0 in the other columns' pivots;
    entries below ``tol`` times the column's largest are set to exactly zero.
    """
    if basis.shape[1] == 0:
        return basis
    n, k = basis.shape
    order = [state_names.index(s) for s in _PREFERRED_PIVOTS if s in state_names]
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


def describe_direction(vector: np.ndarray, state_names) -> str:
    """Put an unobservable direction of a half-car model into words.

    Recognises the patterns of the augmented models (state names of
    :mod:`hcobs.models.statespace`): a constant offset of a profile with the car settled on
    it, and a steady ramp of both profiles with the car rising with them; any other
    vector is written out as a combination of named states.

    Examples
    --------
    >>> names = ("x", "theta", "xf", "xr", "x_dot", "theta_dot", "xf_dot", "xr_dot",
    ...          "yf", "yf_dot", "yr", "yr_dot")
    >>> v = np.zeros(12); v[[0, 1, 2, 3, 8]] = [0.5, -0.3, 1.0, 0.0, 1.0]
    >>> describe_direction(v, names)
    'a constant offset of the front profile (yf), with the body and axles settled on it'
    """
    names = tuple(state_names)
    vector = np.asarray(vector, dtype=float)
    scale = np.abs(vector).max()
    if scale == 0:
        return "the zero vector"
    nz = {names[i] for i in np.flatnonzero(np.abs(vector) > 1e-9 * scale)}
    idx = {name: i for i, name in enumerate(names)}
    positions = {"x", "theta", "xf", "xr"}
    velocities = {"x_dot", "theta_dot", "xf_dot", "xr_dot"}
    values = {"yf", "yr"}
    rates = {"yf_dot", "yr_dot"}
    known = positions | velocities | values | rates
    if nz <= known:
        profile_values = sorted(nz & values, key=names.index)
        profile_rates = sorted(nz & rates, key=names.index)
        if profile_values and not profile_rates and not (nz & velocities):
            which = {("yf",): "front profile (yf)", ("yr",): "rear profile (yr)"}.get(
                tuple(profile_values),
                "front and rear profiles ("
                + _format_terms(
                    vector / vector[idx[profile_values[0]]], names, [idx[v] for v in profile_values]
                )
                + ")",
            )
            return f"a constant offset of the {which}, with the body and axles settled on it"
        if profile_rates and nz & velocities:
            equal = np.isclose(vector[idx["yf_dot"]], vector[idx["yr_dot"]], rtol=1e-6)
            if set(profile_rates) == rates and equal:
                moving = [v for v in ("x_dot", "xf_dot", "xr_dot") if v in nz]
                tilt = "theta_dot" not in nz
                text = (
                    "a steady ramp of both profiles (yf_dot = yr_dot), with the car rising "
                    f"with them ({' = '.join(moving)}"
                )
                text += ", no pitch rate)" if tilt else ")"
                return text
            return (
                "a steady ramp of the profiles ("
                + _format_terms(vector, names, [idx[r] for r in profile_rates])
                + "), with the car following it"
            )
    order = np.argsort(-np.abs(vector))
    keep = [i for i in order if abs(vector[i]) > 1e-9 * scale]
    return "the combination " + _format_terms(vector / vector[keep[0]], names, keep)
