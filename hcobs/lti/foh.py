"""Exact first-order-hold simulation of a continuous LTI system from a finely sampled input.

The input ``u`` is given on an internal grid of step ``h = dt / N`` (``N``
substeps per output sample) and held **first-order** (linear) between grid
points; over each internal step the state is propagated **exactly** for that
linear input (the first-order-hold discretisation, from one matrix exponential
of the block matrix ``[[A, B, 0], [0, 0, I], [0, 0, 0]] h``). The N internal
steps of one output interval are lifted into one step,
``x[k+1] = e^{A dt} x[k] + Σ_m W_m u[kN + m]`` (m = 0..N), a linear recursion
whose input is the N + 1 grid samples of the interval. It runs in the one
modal-IIR engine :class:`hcobs.lti.iir.LinearRecursion` (modal coordinates, or
the Schur form or dense blocks when the eigenvectors are ill conditioned: its
conditioning rule), so nothing loops in Python per step; ``recursion="loop"`` runs it
as a Python loop per output sample (not per internal step), the reference.

The only error is that of the piecewise-linear input itself; an input linear in
time is integrated exactly. :func:`hcobs.simulation.drive.simulate_drive` uses
this integrator for a vehicle over a road.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from hcobs._validation import InputError, as_finite_array, check_choice, check_positive
from hcobs.lti.iir import RECURSION_METHODS, LinearRecursion

if TYPE_CHECKING:
    from hcobs.roads.profile import Profile

__all__ = [
    "DEFAULT_SUBSTEPS",
    "MAX_SUBSTEPS",
    "FOHSimulation",
    "auto_substeps",
    "simulate_foh",
]

#: Minimum number of internal steps per output sample.
DEFAULT_SUBSTEPS = 20
#: Upper bound of the automatic number of substeps.
MAX_SUBSTEPS = 1000
#: Output steps per chunk when building the lifted inputs (bounds memory).
_CHUNK = 16384


@dataclass(frozen=True, eq=False)
class FOHSimulation:
    """States and outputs of :func:`simulate_foh`, sampled at the outer rate.

    Attributes
    ----------
    states : ndarray of shape (n_steps, n_states)
        ``x[k]`` at ``t = k dt``.
    outputs : ndarray of shape (n_steps, n_outputs)
        ``y[k] = C x[k] + D u(k dt)``.
    dt_s : float
    substeps : int
    recursion : str
        How the lifted recursion ran: ``"modal"``, ``"schur"``, ``"dense"`` or ``"loop"``
        (:class:`hcobs.lti.iir.LinearRecursion`).
    """

    states: np.ndarray
    outputs: np.ndarray
    dt_s: float
    substeps: int
    recursion: str


def _foh_step(A, B, h):
    """Exact one-step map for an input linear over [0, h]: x1 = Phi x0 + G0 u0 + G1 u1."""
    from scipy.linalg import expm

    n, m = B.shape
    big = np.zeros((n + 2 * m, n + 2 * m))
    big[:n, :n] = A * h
    big[:n, n : n + m] = B * h
    big[n : n + m, n + m :] = np.eye(m) * h
    E = expm(big)
    phi = E[:n, :n]
    gamma_a = E[:n, n : n + m]  # response to a constant input
    gamma_b = E[:n, n + m :] / h  # response to the slope (u1 - u0) / h, times h
    return phi, gamma_a - gamma_b, gamma_b


def _lifted(A, B, dt, substeps):
    """Lift N FOH steps into one: x[k+1] = Phi_N x[k] + sum_m W[m] u[kN + m]."""
    N = substeps
    phi, g0, g1 = _foh_step(A, B, dt / N)
    n, m = B.shape
    powers = [np.eye(n)]
    for _ in range(N):
        powers.append(phi @ powers[-1])
    W = np.zeros((N + 1, n, m))
    for j in range(N + 1):
        if j <= N - 1:
            W[j] += powers[N - 1 - j] @ g0
        if j >= 1:
            W[j] += powers[N - j] @ g1
    return powers[N], W


def _integrate(
    A,
    B,
    C,
    D,
    input_fn: Callable[[int, int], np.ndarray],
    n_steps: int,
    *,
    dt: float,
    substeps: int,
    x0,
    recursion: str,
):
    """Core of :func:`simulate_foh`; ``input_fn(j0, j1)`` returns u on fine indices j0..j1-1.

    Returns ``(states, outputs, u_outer, recursion used)``.
    """
    n, m = B.shape
    N = substeps
    phi_N, W = _lifted(A, B, dt, N)
    # the lifted input of step k: the N + 1 grid samples of its interval, (substep, input)
    engine = LinearRecursion(phi_N, W.transpose(1, 0, 2).reshape(n, (N + 1) * m), method=recursion)
    states = np.empty((n_steps, n))
    states[0] = x0
    u_outer = np.empty((n_steps, m))
    u_outer[0] = input_fn(0, 1)[0]
    for k0 in range(0, n_steps - 1, _CHUNK):
        k1 = min(k0 + _CHUNK, n_steps - 1)
        u = input_fn(k0 * N, k1 * N + 1)  # fine samples of this chunk
        blocks = np.lib.stride_tricks.sliding_window_view(u, N + 1, axis=0)[::N]
        # blocks: (k1 - k0, m, N + 1) -> (k1 - k0, N + 1, m) flattened
        lifted = blocks.transpose(0, 2, 1).reshape(k1 - k0, (N + 1) * m)
        states[k0 + 1 : k1 + 1] = engine.run(lifted, states[k0])
        u_outer[k0 + 1 : k1 + 1] = u[N::N]
    outputs = states @ C.T + u_outer @ D.T
    return states, outputs, u_outer, engine.method


def simulate_foh(
    sys, inputs, *, dt_s: float, substeps: int, initial_state=None, recursion: str = "auto"
) -> FOHSimulation:
    """Simulate a continuous LTI system with a first-order hold of a finely sampled input.

    The input is given on the internal grid ``t_j = j dt / N`` (N = ``substeps``)
    and taken linear between grid points; the state is propagated exactly for
    that input and returned every N internal steps (``t = k dt``). See the module
    docstring for the method.

    Parameters
    ----------
    sys : control.StateSpace
        Continuous-time system with ``n_states`` states and ``n_inputs`` inputs.
    inputs : array_like of shape ((n_steps - 1) * substeps + 1, n_inputs)
        Input on the internal grid.
    dt_s : float
        Output sampling interval, s.
    substeps : int
        Internal steps per output sample (>= 1).
    initial_state : array_like of shape (n_states,), optional
        ``x(0)``; default zero.
    recursion : {"auto", "modal", "schur", "dense", "loop"}
        How the lifted recursion runs (:class:`hcobs.lti.iir.LinearRecursion`):
        ``"auto"``: modal unless the eigenvectors are ill conditioned, then Schur (dense
        blocks above :data:`hcobs.lti.iir.DENSE_MIN_STATES` states); ``"modal"``,
        ``"schur"``, ``"dense"``: that form; ``"loop"``: a Python loop per output sample.

    Returns
    -------
    FOHSimulation

    Examples
    --------
    >>> import control
    >>> sys = control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]])
    >>> t = np.arange(0, 201) * 0.001                  # 0.2 s, dt 0.01 s, 10 substeps
    >>> res = simulate_foh(sys, t[:, None], dt_s=0.01, substeps=10)
    >>> exact = 0.2 - 1 + np.exp(-0.2)                 # response to the ramp u = t
    >>> bool(abs(res.outputs[-1, 0] - exact) < 1e-12)
    True
    """
    import control

    if not isinstance(sys, control.StateSpace) or not control.isctime(sys, strict=True):
        raise InputError("sys must be a continuous-time control.StateSpace")
    dt = check_positive("dt_s", dt_s)
    N = _check_substeps(substeps)
    check_choice("recursion", recursion, RECURSION_METHODS)
    A, B, C, D = (np.asarray(M, dtype=float) for M in (sys.A, sys.B, sys.C, sys.D))
    u = as_finite_array("inputs", inputs)
    if u.ndim == 1 and B.shape[1] == 1:
        u = u[:, None]
    if u.ndim != 2 or u.shape[1] != B.shape[1] or (u.shape[0] - 1) % N or u.shape[0] < N + 1:
        raise InputError(
            f"inputs must have shape ((n_steps - 1) * {N} + 1, {B.shape[1]}) with n_steps >= 2, "
            f"got {u.shape}"
        )
    n_steps = (u.shape[0] - 1) // N + 1
    x0 = (
        np.zeros(A.shape[0])
        if initial_state is None
        else as_finite_array("initial_state", initial_state, shape=(A.shape[0],))
    )
    states, outputs, _, used = _integrate(
        A, B, C, D, lambda j0, j1: u[j0:j1], n_steps, dt=dt, substeps=N, x0=x0, recursion=recursion
    )
    return FOHSimulation(states=states, outputs=outputs, dt_s=dt, substeps=N, recursion=used)


def _check_substeps(substeps) -> int:
    # the message says "positive integer" (not check_int's ">= 1"): callers and tests match it
    if isinstance(substeps, bool) or not isinstance(substeps, (int, np.integer)) or substeps < 1:
        raise InputError(f"substeps must be a positive integer, got {substeps!r}")
    if substeps > MAX_SUBSTEPS:
        raise InputError(f"substeps must be at most {MAX_SUBSTEPS}, got {substeps!r}")
    return int(substeps)


def auto_substeps(profile: Profile, max_speed_mps: float, dt_s: float) -> int:
    """Default substeps: at least 20, and an internal step of travel no longer than the
    shortest profile spacing, ``N = max(20, ceil(V_max dt / min Δx))``, capped at 1000.

    Examples
    --------
    >>> from hcobs.roads.profile import Profile
    >>> auto_substeps(Profile.from_uniform(np.zeros(11), dx_m=0.05), 130 / 3.6, 0.01)
    20
    >>> auto_substeps(Profile.from_uniform(np.zeros(11), dx_m=0.005), 130 / 3.6, 0.01)
    73
    """
    spacing = float(np.min(np.diff(profile.distance_m)))
    need = math.ceil(max_speed_mps * dt_s / spacing * (1 - 1e-9))
    return int(min(MAX_SUBSTEPS, max(DEFAULT_SUBSTEPS, need)))
