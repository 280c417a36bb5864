"""Frequency responses of a population of half-cars driving over the hump (continuous time).

For the model, the acc and gyro spectra at the phone are ``Ŷ(f) = H(f) Yh(f)``,
with the frequency responses ``q(ω) = (−ω²M + jωC + K)⁻¹ P [1, e^{−jωL/V}]ᵀ`` (the
rear tyre meets the hump ``L/V`` later) and the hump's own spectrum at speed V,
``Yh(f) = Hx(2πf/V) / V`` (:meth:`hcobs.calibration.hump.Hump.transform`);
``acc = −ω² (x + (d − Lf) θ)``, ``gyro = jω θ``.

The 4×4 solve is done by condensing the axles out (each axle equation gives its
displacement from the body point above it), leaving a 2×2 system whose entries,
multiplied by the axles' ``Df Dr``, are real polynomials in ``s = jω``: every
individual's transfer functions are ratios of polynomials of degree ≤ 12
(:func:`response_polynomials`, batched polynomial products once per individual),
and evaluating them at all frequencies is two matrix products over the powers of
ω (:func:`evaluate_polynomials`, BLAS) — no Python work per individual or per
frequency. :func:`frequency_response_matrix` is the plain ``numpy.linalg.solve``
of the 4×4 system (the tests compare them to 1e-10 relative).
"""

from __future__ import annotations

import numpy as np

from hcobs.calibration.hump import Hump
from hcobs.calibration.parameters import unknown_columns
from hcobs.vehicles.halfcar import HalfCar

__all__ = [
    "N_COEFFICIENTS",
    "evaluate_polynomials",
    "frequency_response",
    "frequency_response_matrix",
    "lever_arms",
    "response_polynomials",
    "signed_powers",
]


def frequency_response(
    params,
    frequency_hz,
    *,
    total_mass_kg: float,
    wheelbase_m: float,
    location_m: float,
    hump: Hump | None = None,
):
    """Acc and gyro spectra of a population driving over a hump (continuous time, no sampling).

    ``Ŷ(f) = H(f) Yh(f)`` for every individual and frequency, with the front
    profile ``Yh(f) = Hx(2πf/V)/V`` and the rear one delayed by ``L/V``. Solved by
    condensing the axles: with ``zf = kf + jω cf`` and ``Df = zf + ktf − ω² mf``,
    the front suspension force on the body is ``gf yf − ef uf`` with
    ``gf = zf ktf / Df``, ``ef = zf (ktf − ω² mf) / Df`` and ``uf = x − Lf θ``
    (rear alike with ``ur = x + Lr θ``); the body's 2×2 system is solved by
    Cramer's rule as ratios of polynomials in ``s`` (:func:`response_polynomials`).
    Equal to ``(−ω²M + jωC + K)⁻¹ P`` (:func:`frequency_response_matrix`) to ~1e-11
    relative.

    Parameters
    ----------
    params : ndarray of shape (n, 11)
        Physical unknowns in :data:`UNKNOWNS` order (SI, V in m/s).
    frequency_hz : ndarray of shape (n_f,)
        Signed frequencies, Hz (non-zero).
    total_mass_kg, wheelbase_m, location_m : float
        m_total (sets mr), L, and the phone's distance behind the front axle d, m.
    hump : Hump, optional
        Default :class:`Hump` (0.30 x 0.05 m half-sine). ``None`` means a unit
        impulse spectrum (``Yh = 1``: the transfer functions themselves).

    Returns
    -------
    acc, gyro : ndarray of complex, shape (n, n_f)
        Fourier transforms of acc (m/s² · s) and gyro (rad/s · s) at the phone.

    Examples
    --------
    >>> from hcobs.vehicles import preset
    >>> car = preset("table3")
    >>> p = np.array([[car.kf, car.kr, car.cf, car.cr, car.ktf, car.ktr, car.Lf, car.mH,
    ...                car.mf, car.Iz, 10 / 3.6]])
    >>> acc, gyro = frequency_response(p, np.array([1.0, 5.0]), total_mass_kg=1098,
    ...                                wheelbase_m=2.87, location_m=1.8)
    >>> acc.shape
    (1, 2)
    """
    c = unknown_columns(params)
    w = 2 * np.pi * np.asarray(frequency_hz, dtype=float)
    arms = lever_arms(c["Lf"], float(wheelbase_m) - c["Lf"])
    coefficients = response_polynomials(c, arms, total_mass_kg=total_mass_kg, location_m=location_m)
    real, imag = evaluate_polynomials(coefficients, w)
    det, acc_f, acc_r, gyro_f, gyro_r = (real[:, i] + 1j * imag[:, i] for i in range(5))
    V = c["V"]
    rear = np.exp(-1j * w[None, :] * (float(wheelbase_m) / V))  # rear tyre L/V later
    yf = np.ones_like(det) if hump is None else hump.transform(w[None, :] / V) / V
    return yf * (acc_f + acc_r * rear) / det, yf * (gyro_f + gyro_r * rear) / det


def lever_arms(Lf, Lr) -> tuple[np.ndarray, ...]:
    """The lever arms and squared arms of the front and rear suspensions on the body, m and m².

    The body block of Eq. 1 is linear in the two suspension coefficients: a unit
    front spring contributes ``[[1, −Lf], [−Lf, Lf²]]``, a unit rear one
    ``[[1, Lr], [Lr, Lr²]]`` (:func:`hcobs.vehicles.halfcar.coupling_matrix`), and
    the tyre forces act through the same arms.

    Those entries, ``−Lf``, ``Lr``, ``Lf²``, ``Lr²``, are written out here (building the
    two unit matrices took longer than the polynomials of 600 individuals); the tests
    hold them equal to the coupling pattern's, bit for bit.

    Returns
    -------
    (arm_f, arm_r, square_f, square_r) : ndarrays of the broadcast shape of Lf, Lr
    """
    Lf, Lr = np.broadcast_arrays(np.asarray(Lf, dtype=float), np.asarray(Lr, dtype=float))
    return -Lf, Lr.copy(), Lf * Lf, Lr * Lr


def _product(a, b):
    """Product of two batches of polynomials (coefficients in ascending powers, one per row)."""
    out = np.zeros((a.shape[0], a.shape[1] + b.shape[1] - 1))
    for i in range(a.shape[1]):
        out[:, i : i + b.shape[1]] += a[:, i : i + 1] * b
    return out


def _sum(*terms):
    """Sum of batches of polynomials of any degrees."""
    out = np.zeros((terms[0].shape[0], max(t.shape[1] for t in terms)))
    for t in terms:
        out[:, : t.shape[1]] += t
    return out


def _times_s(a, power: int):
    """``s^power a(s)``."""
    return np.concatenate([np.zeros((a.shape[0], power)), a], axis=1)


#: Coefficients per polynomial of :func:`response_polynomials` (degree 12 and less).
N_COEFFICIENTS = 13


def response_polynomials(c, arms, *, total_mass_kg: float, location_m: float) -> np.ndarray:
    """The transfer functions of a population as ratios of real polynomials in ``s = jω``.

    Condensing the axles (see :func:`frequency_response`) and multiplying the
    body's 2×2 system by ``Df Dr`` (``Df = zf + ktf + mf s²``, ``zf = kf + cf s``)
    makes every entry polynomial: ``A11 = Ef Dr + Er Df + mH s² Df Dr``,
    ``A12 = −Lf Ef Dr + Lr Er Df``, ``A22 = Lf² Ef Dr + Lr² Er Df + Iz s² Df Dr``
    with ``Ef = zf (ktf + mf s²)``; the forces per unit profile are
    ``Bf = ktf zf Dr`` (front) and ``Br = ktr zr Df`` (rear). By Cramer's rule,
    with ``P = A22 − d' A12``, ``Q = d' A11 − A12`` (``d' = d − Lf``)::

        acc  = Yh (Af + Ar e^{−jωL/V}) / Δ,   Af = s² Bf (P − Lf Q),  Ar = s² Br (P + Lr Q)
        gyro = Yh (Gf + Gr e^{−jωL/V}) / Δ,   Gf = s Bf (−Lf A11 − A12), Gr = s Br (Lr A11 − A12)

    and ``Δ = A11 A22 − A12²``. The lever arms are those of Eq. 1's coupling
    pattern (:func:`lever_arms`).

    Parameters
    ----------
    c : dict of ndarray of shape (n, 1)
        The population's columns (:func:`~hcobs.calibration.parameters.unknown_columns`).
    arms : tuple of ndarray of shape (n, 1)
        :func:`lever_arms` of the population.

    Returns
    -------
    ndarray of shape (n, 5, 13)
        Coefficients of ``Δ, Af, Ar, Gf, Gr`` in ascending powers of s (SI units).
    """
    arm_f, arm_r, square_f, square_r = arms
    n = c["kf"].shape[0]
    zero = np.zeros_like(c["kf"])
    mr = float(total_mass_kg) - c["mH"] - c["mf"]
    # front rows over rear rows: one polynomial product for both axles (rows independent)
    z = np.vstack([np.hstack([c["kf"], c["cf"]]), np.hstack([c["kr"], c["cr"]])])
    tyre = np.vstack([np.hstack([c["ktf"], zero, c["mf"]]), np.hstack([c["ktr"], zero, mr])])
    D = _sum(z, tyre)
    other = np.vstack([D[n:], D[:n]])  # Dr over Df
    EfDr, ErDf = np.split(_product(_product(z, tyre), other), 2)
    inertia = _times_s(_product(D[:n], D[n:]), 2)
    A11 = _sum(EfDr, ErDf, c["mH"] * inertia)
    A12 = arm_f * EfDr + arm_r * ErDf
    A22 = _sum(square_f * EfDr, square_r * ErDf, c["Iz"] * inertia)
    B = np.vstack([c["ktf"], c["ktr"]]) * _product(z, other)  # Bf = ktf zf Dr over Br
    d = float(location_m) - c["Lf"]
    P, Q = _sum(A22, -d * A12), _sum(d * A11, -A12)
    A12_padded = _sum(A12, np.zeros_like(A11))  # as many coefficients as A11, A22
    delta = np.split(_product(np.vstack([A11, A12_padded]), np.vstack([A22, A12_padded])), 2)
    forces = np.vstack([B, B])  # Bf, Br, Bf, Br times the four body factors
    factors = np.vstack(
        [
            _sum(P, arm_f * Q),
            _sum(P, arm_r * Q),
            _sum(arm_f * A11, -A12),
            _sum(arm_r * A11, -A12),
        ]
    )
    Af, Ar, Gf, Gr = np.split(_product(forces, factors), 4)
    polynomials = (
        _sum(delta[0], -delta[1]),
        _times_s(Af, 2),
        _times_s(Ar, 2),
        _times_s(Gf, 1),
        _times_s(Gr, 1),
    )
    out = np.zeros((zero.shape[0], len(polynomials), N_COEFFICIENTS))
    for i, p in enumerate(polynomials):
        out[:, i, : p.shape[1]] = p
    return out


def signed_powers(w, count: int = N_COEFFICIENTS) -> np.ndarray:
    """``Re (jω)^k`` for even k and ``Im (jω)^k`` for odd k, ``k < count``: shape (count, n_f)."""
    k = np.arange(count)
    powers = np.empty((count, np.size(w)))
    powers[0] = 1.0
    powers[1:] = np.asarray(w, dtype=float)
    np.cumprod(powers, axis=0, out=powers)  # ω^k, k rounding steps (pow is ~20x slower)
    return np.where((k // 2) % 2 == 0, 1.0, -1.0)[:, None] * powers


def evaluate_polynomials(coefficients: np.ndarray, w) -> tuple[np.ndarray, np.ndarray]:
    """Real and imaginary parts of polynomials at ``s = jω``: two matrix products.

    ``Re p(jω) = Σ_k even (−1)^{k/2} c_k ω^k`` and ``Im p(jω) = Σ_k odd (−1)^{(k−1)/2} c_k ω^k``.

    Parameters
    ----------
    coefficients : ndarray of shape (n, m, 13)
    w : ndarray of shape (n_f,)
        Angular frequencies, rad/s, or their :func:`signed_powers` (computed once for
        many calls).

    Returns
    -------
    real, imag : ndarray of shape (n, m, n_f)
    """
    signed = signed_powers(w, coefficients.shape[-1]) if np.ndim(w) == 1 else w
    n, m, _ = coefficients.shape
    real = coefficients[..., 0::2].reshape(n * m, -1) @ signed[0::2]
    imag = coefficients[..., 1::2].reshape(n * m, -1) @ signed[1::2]
    return real.reshape(n, m, -1), imag.reshape(n, m, -1)


def frequency_response_matrix(
    vehicle: HalfCar, frequency_hz, *, speed_mps: float, location_m: float, hump: Hump | None = None
):
    """Reference for :func:`frequency_response`: ``(−ω²M + jωC + K)⁻¹ P y`` by linalg.solve.

    Returns
    -------
    acc, gyro : ndarray of complex, shape (n_f,)

    Examples
    --------
    >>> from hcobs.vehicles import preset
    >>> acc, gyro = frequency_response_matrix(preset("table3"), [1.0], speed_mps=2.8,
    ...                                       location_m=1.8)
    >>> acc.shape
    (1,)
    """
    M, C, K, P = vehicle.matrices()
    f = np.asarray(frequency_hz, dtype=float)
    w = 2 * np.pi * f
    V = float(speed_mps)
    yf = np.ones_like(w, dtype=complex) if hump is None else hump.transform(w / V) / V
    y = np.stack([yf, yf * np.exp(-1j * w * vehicle.L / V)], axis=1)  # (n_f, 2)
    Z = -(w**2)[:, None, None] * M + 1j * w[:, None, None] * C + K
    q = np.linalg.solve(Z, (y @ P.T)[..., None])[..., 0]
    acc = -(w**2) * (q[:, 0] + (location_m - vehicle.Lf) * q[:, 1])
    return acc, 1j * w * q[:, 1]
