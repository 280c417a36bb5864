"""Frequency responses of a population of half-cars driving over the hump (continuous time).

For the model, the acc and gyro spectra at the phone are ``Ŷ(f) = H(f) Yh(f)``,
with the frequency responses ``q(ω) = (−ω²M + jωC + K)⁻¹ P [1, e^{−jωL/V}]ᵀ`` (the
rear tyre meets the hump ``L/V`` later) and the hump's own spectrum at speed V,
``Yh(f) = Hx(2πf/V) / V`` (:meth:`hcobs.calibration.hump.Hump.transform`);
``acc = −ω² (x + (d − Lf) θ)``, ``gyro = jω θ``.

The 4×4 solve is done by condensing the axles out (each axle equation gives its
displacement from the body point above it), leaving a 2×2 complex system per
individual and frequency solved in closed form — elementwise numpy over arrays of
shape ``(n_individuals, n_frequencies)``; :func:`frequency_response_matrix` is the
plain ``numpy.linalg.solve`` of the same thing (the tests compare them).
"""

from __future__ import annotations

import numpy as np

from hcobs.calibration.hump import Hump
from hcobs.calibration.parameters import unknown_columns
from hcobs.vehicles.halfcar import HalfCar, coupling_matrix

__all__ = ["frequency_response", "frequency_response_matrix"]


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
    Cramer's rule. Identical to ``(−ω²M + jωC + K)⁻¹ P`` (:func:`frequency_response_matrix`).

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
    f = np.asarray(frequency_hz, dtype=float)
    w = 2 * np.pi * f[None, :]
    w2 = w * w
    jw = 1j * w
    L = float(wheelbase_m)
    Lf = c["Lf"]
    Lr = L - Lf
    mr = float(total_mass_kg) - c["mH"] - c["mf"]
    zf = c["kf"] + jw * c["cf"]
    zr = c["kr"] + jw * c["cr"]
    tf = c["ktf"] - w2 * c["mf"]  # real: tyre stiffness less axle inertia
    tr = c["ktr"] - w2 * mr
    gf = zf * c["ktf"] / (zf + tf)  # force on the body per unit front profile
    gr = zr * c["ktr"] / (zr + tr)
    ef = gf * (tf / c["ktf"])  # = zf tf / Df, the body point's dynamic stiffness
    er = gr * (tr / c["ktr"])
    V = c["V"]
    yf = np.ones_like(w2, dtype=complex) if hump is None else hump.transform(w / V) / V
    delay = w * (L / V)  # rear tyre L/V later: e^{-j w L / V}
    Ff = gf * yf
    Fr = gr * yf * (np.cos(delay) - 1j * np.sin(delay))
    # The body block of Eq. 1 is linear in the two suspension coefficients: a unit
    # front spring contributes [[1, −Lf], [−Lf, Lf²]], a unit rear one [[1, Lr], [Lr, Lr²]]
    # (their lever arms and squared arms), and the tyre forces act through the same arms.
    front = coupling_matrix(Lf, Lr, 1.0, 0.0, 0.0, 0.0)  # (n, 1, 4, 4)
    rear = coupling_matrix(Lf, Lr, 0.0, 1.0, 0.0, 0.0)
    arm_f, arm_r = front[..., 0, 1], rear[..., 0, 1]
    a11 = ef + er - w2 * c["mH"]
    a12 = arm_f * ef + arm_r * er
    a22 = front[..., 1, 1] * ef + rear[..., 1, 1] * er - w2 * c["Iz"]
    b1 = Ff + Fr
    b2 = arm_f * Ff + arm_r * Fr
    inv = 1.0 / (a11 * a22 - a12 * a12)
    x = (b1 * a22 - a12 * b2) * inv
    theta = (a11 * b2 - a12 * b1) * inv
    acc = -w2 * (x + (float(location_m) - Lf) * theta)
    gyro = jw * theta
    return acc, gyro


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
