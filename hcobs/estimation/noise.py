"""Noise covariances for the Kalman filter: Q, R, S (Eq. 22) and their physical defaults.

The filter (:mod:`hcobs.estimation.kalman`) takes discrete covariances::

    X(k+1) = A X(k) + w(k),  E[w wᵀ] = blkdiag(Q, S)   (Q: 8 vehicle states, S: profile block)
    u(k)   = C X(k) + v(k),  E[v vᵀ] = R

The paper sets these discrete covariances by hand (:func:`process_covariance`
assembles them). This module also derives them from physical quantities so that a
user need not tune by trial:

* :func:`van_loan` — the exact discrete covariance of continuous white noise;
* :func:`measurement_covariance` — ``R`` from per-channel sensor noise levels
  (physical units), and :func:`measurement_covariance_from_percent` — ``R`` from
  the paper's Eq. 55 convention (percent of each channel's standard deviation);
* :func:`iso8608_rate_intensity` and :func:`profile_noise` — the profile noise from
  an ISO 8608 road class and the drive speed (derivation below).

ISO 8608 in time
----------------
ISO 8608 gives the one-sided displacement PSD in space
``Gd(n) = Gd(n0) (n / n0)⁻²`` (m³ = m² per cycle/m), ``n0 = 0.1`` cycle/m. Driving
at a constant speed ``V`` (m/s), ``h(t) = h(x = V t)`` and the temporal frequency
is ``f = V n`` (Eq. 56), so the one-sided temporal PSD (m²/Hz) is::

    G_t(f) = Gd(f / V) / V = Gd(n0) n0² V / f²

The profile *rate* ``ḣ(t)`` has ``(2π f)² G_t(f) = 4π² n0² Gd(n0) V``: a constant, so
**the ISO road is a random walk in time**, ``ḣ = w``, with ``w`` white of two-sided
intensity (``E[w(t) w(s)] = q δ(t − s)``, one-sided PSD ``2q``)::

    q_w = 2 π² n0² Gd(n0) V       (m²/s)

Check in space: the structure function of a ``1/n²`` PSD is
``E[(h(x+Δx) − h(x))²] = 2 ∫ (1 − cos 2πnΔx) Gd(n) dn = 2π² n0² Gd(n0) Δx``,
i.e. ``q_w Δt`` with ``Δx = V Δt``. Class C (``Gd(n0) = 256e-6 m³``) at 30 km/h:
``q_w = 4.2e-4 m²/s``.

Matching the 12-state model
---------------------------
The 12-state model (Eq. 40–44) carries ``[y, ẏ]`` per track with
``y' = ẏ, ẏ' = η``: a double integrator, PSD ``2 q_η / (2πf)⁴``, while the ISO road
falls as ``1/f²``. The two can agree only at one frequency. :func:`profile_noise`
offers:

``model="mixed"`` (default)
    noise on both profile states, ``y' = ẏ + w``, ``ẏ' = η``, with
    ``q_w`` as above and ``q_η = q_w (2π f_low)²``. PSD of ``y``:
    ``2 q_w / (2πf)² · (1 + (f_low/f)²)`` — the ISO PSD exactly, times a factor
    within +3 dB for ``f >= f_low`` (``f_low`` = the 0.15 Hz high-pass by default,
    below which nothing is estimable anyway). The rate noise keeps every marginal
    mode driven, so the Riccati equation has a stabilising solution (steady state
    and fast path available).
``model="double-integrator"``
    the paper's structure: noise on ``ẏ`` only, ``q_η = q_w (2π f_m)²`` with
    ``f_m = sqrt(f_low f_high)``, the best fit in log–log least squares over the
    band ``[f_low, f_high]`` (``f_high`` = Nyquist by default); the PSD ratio
    to ISO is ``(f_m / f)²``: exact at ``f_m``, off by ``(f_high/f_low)^(±1/2)``
    at the band edges.
``model="random-walk"``
    the exact ISO road ``y' = w`` with no noise on ``ẏ`` (for the 10-state model
    use its ``y`` entry only). In the 12-state model ``ẏ`` is then undriven: the
    Riccati equation has no stabilising solution, so no steady-state filter and no
    fast path.

References
----------
ISO 8608:2016 Mechanical vibration — Road surface profiles — Reporting of measured data.
Van Loan, IEEE Trans. Autom. Control 23 (1978) 395–404.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from hcobs._validation import InputError, as_finite_array, check_choice, check_positive

__all__ = [
    "DEFAULT_HIGHPASS_HZ",
    "DiscreteNoise",
    "ProfileNoise",
    "iso8608_rate_intensity",
    "measurement_covariance",
    "measurement_covariance_from_percent",
    "process_covariance",
    "profile_noise",
    "van_loan",
]

#: The paper's high-pass cut-off, Hz: the lower end of the estimable band.
DEFAULT_HIGHPASS_HZ = 0.15

_ISO_N0 = 0.1  # cycle/m


@dataclass(frozen=True)
class DiscreteNoise:
    """Exact discretisation of ``x' = A x + G w`` with white ``w`` (:func:`van_loan`).

    Attributes
    ----------
    transition_matrix : ndarray of shape (n, n)
        ``expm(A dt)``.
    process_covariance : ndarray of shape (n, n)
        ``∫₀^dt expm(A τ) G Qc Gᵀ expm(A τ)ᵀ dτ`` (state units squared).
    dt_s : float
        Sampling interval, s.
    """

    transition_matrix: np.ndarray
    process_covariance: np.ndarray
    dt_s: float


@dataclass(frozen=True)
class ProfileNoise:
    """Profile noise for the 12-state model from an ISO 8608 road (:func:`profile_noise`).

    Attributes
    ----------
    covariance : ndarray of shape (4, 4)
        Exact discrete covariance ``S`` of ``[yf, yf_dot, yr, yr_dot]`` (Van Loan),
        m², m²/s and m²/s² entries; front and rear independent and equal.
    paper_covariance : ndarray of shape (4, 4)
        The paper-style diagonal form: ``q_w dt`` on ``y`` and ``q_η dt`` on ``ẏ``
        (the leading terms of ``covariance``; cross terms and ``q_η dt³/3`` dropped).
    position_intensity : float
        ``q_w``, white-noise intensity on ``y'``, m²/s (0 for ``"double-integrator"``).
    rate_intensity : float
        ``q_η``, white-noise intensity on ``ẏ'``, m²/s³ (0 for ``"random-walk"``).
    iso_intensity : float
        ``2π² n0² Gd(n0) V``, the ISO road's rate intensity, m²/s.
    match_frequency_hz : float or None
        Where the double integrator equals ISO (``"double-integrator"``), or
        ``f_low`` (``"mixed"``, the +3 dB corner), None for ``"random-walk"``.
    model : str
    gd_n0_m3 : float
        ISO 8608 ``Gd(n0)``, m³.
    speed_mps : float
    dt_s : float
    """

    covariance: np.ndarray
    paper_covariance: np.ndarray
    position_intensity: float
    rate_intensity: float
    iso_intensity: float
    match_frequency_hz: float | None
    model: str
    gd_n0_m3: float
    speed_mps: float
    dt_s: float


def _square(name: str, value, n: int | None = None) -> np.ndarray:
    M = as_finite_array(name, value)
    if M.ndim != 2 or M.shape[0] != M.shape[1] or (n is not None and M.shape[0] != n):
        want = f"{n}x{n}" if n is not None else "square"
        raise InputError(f"{name} must be {want}, got shape {M.shape}")
    return M


def _psd(name: str, M: np.ndarray) -> np.ndarray:
    scale = max(float(np.max(np.abs(M))), np.finfo(float).tiny)
    if np.max(np.abs(M - M.T)) > 1e-10 * scale:
        raise InputError(
            f"{name} must be symmetric, got max asymmetry {np.max(np.abs(M - M.T)):.3g}"
        )
    M = 0.5 * (M + M.T)
    if M.size and np.linalg.eigvalsh(M)[0] < -1e-10 * scale:
        raise InputError(
            f"{name} must be positive semi-definite, got smallest eigenvalue "
            f"{np.linalg.eigvalsh(M)[0]:.3g}"
        )
    return M


def van_loan(A, Qc, dt, *, noise_input=None) -> DiscreteNoise:
    """Exact discrete process covariance of continuous white noise (Van Loan's method).

    For ``x'(t) = A x(t) + G w(t)``, ``E[w(t) w(s)ᵀ] = Qc δ(t − s)``, sampling every
    ``dt`` gives ``x(k+1) = Ad x(k) + w_k`` with::

        Ad = expm(A dt),   Qd = ∫₀^dt expm(A τ) G Qc Gᵀ expm(A τ)ᵀ dτ

    both read from one matrix exponential::

        expm([[−A, G Qc Gᵀ], [0, Aᵀ]] dt) = [[·, F12], [0, F22]],
        Ad = F22ᵀ,  Qd = Ad F12

    Parameters
    ----------
    A : array_like of shape (n, n)
        Continuous state matrix, 1/s.
    Qc : array_like of shape (p, p)
        Intensity of the white noise ``w`` (symmetric PSD), (state units)²·s per
        column of ``G`` — e.g. m²/s³ for noise on a velocity in m/s.
    dt : float
        Sampling interval, s.
    noise_input : array_like of shape (n, p), keyword-only, optional
        ``G`` (default the identity, ``p = n``).

    Returns
    -------
    DiscreteNoise

    Raises
    ------
    InputError
        For non-square or mismatched matrices, a non-PSD ``Qc`` or ``dt <= 0``.

    Examples
    --------
    Double integrator with intensity ``q = 3``: ``Qd = q [[dt³/3, dt²/2], [dt²/2, dt]]``.

    >>> d = van_loan([[0.0, 1.0], [0.0, 0.0]], [[3.0]], 0.1, noise_input=[[0.0], [1.0]])
    >>> d.process_covariance.round(6).tolist()
    [[0.001, 0.015], [0.015, 0.3]]
    """
    A = _square("A", A)
    n = A.shape[0]
    G = np.eye(n) if noise_input is None else as_finite_array("noise_input", noise_input, ndim=2)
    if G.shape[0] != n:
        raise InputError(f"noise_input must have {n} rows (one per state), got shape {G.shape}")
    Qc = _psd("Qc", _square("Qc", Qc, G.shape[1]))
    dt = check_positive("dt (s)", dt)
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n] = -A
    M[:n, n:] = G @ Qc @ G.T
    M[n:, n:] = A.T
    E = scipy.linalg.expm(M * dt)
    Ad = E[n:, n:].T
    Qd = Ad @ E[:n, n:]
    return DiscreteNoise(transition_matrix=Ad, process_covariance=0.5 * (Qd + Qd.T), dt_s=dt)


def process_covariance(Q, S) -> np.ndarray:
    """The augmented model's process covariance ``blkdiag(Q, S)`` (Eq. 22, paper style).

    Parameters
    ----------
    Q : array_like of shape (8, 8)
        Discrete covariance of the vehicle states' noise (model error), state units².
    S : array_like of shape (4, 4) or (2, 2)
        Discrete covariance of the profile block (``[yf, yf_dot, yr, yr_dot]`` for the
        12-state model, ``[yf, yr]`` for the 10-state one), e.g.
        ``profile_noise(...).covariance``.

    Returns
    -------
    ndarray of shape (12, 12) or (10, 10)

    Raises
    ------
    InputError
        If a block is not square, symmetric and PSD.

    Examples
    --------
    >>> process_covariance(np.zeros((8, 8)), np.eye(4)).shape
    (12, 12)
    """
    Q = _psd("Q", _square("Q", Q))
    S = _psd("S", _square("S", S))
    return scipy.linalg.block_diag(Q, S)


def measurement_covariance(noise_std, *, channels=None) -> np.ndarray:
    """``R = diag(σ²)`` from the sensor noise level of each channel, in physical units.

    Parameters
    ----------
    noise_std : array_like of shape (n_channels,)
        Standard deviation of each channel's white noise per sample, in the channel's
        unit: m/s² (acc), rad/s (gyro), m (disp), rad (angle). For a datasheet noise
        density ``ρ`` (unit/√Hz) behind an anti-alias filter of bandwidth ``B`` Hz,
        ``σ = ρ √B``.
    channels : sequence of str, keyword-only, optional
        Channel names, only used in error messages.

    Returns
    -------
    ndarray of shape (n_channels, n_channels)

    Raises
    ------
    InputError
        If a level is not finite and positive.

    Examples
    --------
    >>> measurement_covariance([0.01, 0.001]).tolist()
    [[0.0001, 0.0], [0.0, 1e-06]]
    """
    std = as_finite_array("noise_std", noise_std, ndim=1)
    names = list(channels) if channels is not None else [str(i) for i in range(std.size)]
    if len(names) != std.size:
        raise InputError(f"channels must name {std.size} channel(s), got {len(names)}")
    for name, s in zip(names, std):
        check_positive(f"noise_std of channel {name}", s)
    return np.diag(std**2)


def measurement_covariance_from_percent(responses, percent) -> np.ndarray:
    """``R`` from the paper's noise convention (Eq. 55), percent of each channel's std.

    Eq. 55 adds ``(Ep/100) N σ(x)`` to each response ``x`` (``N`` standard normal,
    ``σ(x)`` the standard deviation of the noise-free response), so
    ``R = diag((Ep/100 · σ(x_i))²)``.

    Parameters
    ----------
    responses : array_like of shape (n_steps, n_channels)
        The (noise-free or measured) responses, time first, channel units.
    percent : float or array_like of shape (n_channels,)
        ``Ep``, percent (10 in the paper's Case 2).

    Returns
    -------
    ndarray of shape (n_channels, n_channels)

    Raises
    ------
    InputError
        If a channel is constant, or ``percent`` is not positive.

    Examples
    --------
    >>> x = np.column_stack([np.sin(np.arange(1000.0)), 2 * np.sin(np.arange(1000.0))])
    >>> (measurement_covariance_from_percent(x, 10) / 0.005).round(3).tolist()
    [[1.0, 0.0], [0.0, 4.0]]
    """
    X = as_finite_array("responses", responses, ndim=2)
    if X.shape[0] < 2:
        raise InputError(f"responses must have at least 2 steps, got {X.shape[0]}")
    p = np.broadcast_to(as_finite_array("percent", percent), (X.shape[1],))
    for i, value in enumerate(p):
        check_positive(f"percent of channel {i}", value)
    sigma = X.std(axis=0)
    if np.any(sigma == 0):
        raise InputError(
            f"responses must vary in every channel, got a constant channel "
            f"{int(np.flatnonzero(sigma == 0)[0])}"
        )
    return np.diag((p / 100.0 * sigma) ** 2)


def _gd_n0(road_class, gd_n0_m3) -> float:
    if (road_class is None) == (gd_n0_m3 is None):
        raise InputError(
            "give exactly one of road_class (ISO 8608 A-H) or gd_n0_m3 (m³), got "
            + ("both" if road_class is not None else "neither")
        )
    if gd_n0_m3 is not None:
        return check_positive("gd_n0_m3", gd_n0_m3)
    from hcobs.roads.iso8608 import iso8608_gd_n0

    return float(iso8608_gd_n0(road_class))


def iso8608_rate_intensity(speed_mps, *, road_class=None, gd_n0_m3=None) -> float:
    """White-noise intensity of the profile rate of an ISO 8608 road driven at a speed.

    ``q_w = 2 π² n0² Gd(n0) V`` (m²/s), derived in the module docstring: at speed
    ``V`` the ISO road ``Gd(n) = Gd(n0)(n/n0)⁻²`` is a random walk in time,
    ``ḣ = w`` with ``E[w(t) w(s)] = q_w δ(t − s)``.

    Parameters
    ----------
    speed_mps : float
        Drive speed, m/s.
    road_class : str, keyword-only, optional
        ISO 8608 class ``"A"`` … ``"H"`` (via :func:`hcobs.roads.iso8608_gd_n0`).
    gd_n0_m3 : float, keyword-only, optional
        ``Gd(n0)`` at ``n0 = 0.1`` cycle/m, m³ (instead of ``road_class``).

    Returns
    -------
    float
        ``q_w``, m²/s.

    Raises
    ------
    InputError
        For a non-positive speed, or not exactly one of ``road_class``/``gd_n0_m3``.

    Examples
    --------
    Class C (256e-6 m³) at 30 km/h:

    >>> round(iso8608_rate_intensity(30 / 3.6, gd_n0_m3=256e-6), 7)
    0.0004211
    """
    V = check_positive("speed_mps", speed_mps)
    gd = _gd_n0(road_class, gd_n0_m3)
    return 2.0 * np.pi**2 * _ISO_N0**2 * gd * V


def profile_noise(
    speed_mps,
    dt_s,
    *,
    road_class=None,
    gd_n0_m3=None,
    model: str = "mixed",
    band_hz=(DEFAULT_HIGHPASS_HZ, None),
) -> ProfileNoise:
    """Profile noise ``S`` of the 12-state model matched to an ISO 8608 road and a speed.

    ``q_w = 2π² n0² Gd(n0) V`` (:func:`iso8608_rate_intensity`); the three matches of
    the double-integrator structure to the ISO random walk are described in the
    module docstring (``"mixed"`` default: ``q_η = q_w (2π f_low)²`` on ``ẏ`` plus
    ``q_w`` on ``y``). The discrete covariance is exact (Van Loan) for
    ``[y, ẏ]`` with ``Qc = diag(q_w, q_η)``::

        S_track = [[q_w dt + q_η dt³/3, q_η dt²/2], [q_η dt²/2, q_η dt]]

    Parameters
    ----------
    speed_mps : float
        Drive speed, m/s.
    dt_s : float
        Sampling interval, s.
    road_class, gd_n0_m3 : keyword-only
        As for :func:`iso8608_rate_intensity` (exactly one).
    model : {"mixed", "double-integrator", "random-walk"}, keyword-only
    band_hz : (float, float or None), keyword-only
        ``(f_low, f_high)`` in Hz: default the 0.15 Hz high-pass and the Nyquist
        frequency ``1 / (2 dt)``.

    Returns
    -------
    ProfileNoise

    Raises
    ------
    InputError
        For bad speeds, intervals, bands or model names.

    Examples
    --------
    >>> s = profile_noise(30 / 3.6, 0.01, road_class="C")
    >>> s.model, round(s.rate_intensity / s.iso_intensity, 4)  # (2π 0.15 Hz)²
    ('mixed', 0.8883)
    >>> s.covariance.shape
    (4, 4)
    """
    model = check_choice("model", model, ("mixed", "double-integrator", "random-walk"))
    V = check_positive("speed_mps", speed_mps)
    dt = check_positive("dt_s", dt_s)
    gd = _gd_n0(road_class, gd_n0_m3)
    try:
        f_low, f_high = band_hz
    except (TypeError, ValueError):
        raise InputError(f"band_hz must be (f_low, f_high or None), got {band_hz!r}") from None
    f_low = check_positive("band_hz[0] (Hz)", f_low)
    f_high = 0.5 / dt if f_high is None else check_positive("band_hz[1] (Hz)", f_high)
    if f_high <= f_low:
        raise InputError(f"band_hz must have f_low < f_high, got ({f_low}, {f_high})")
    q_iso = 2.0 * np.pi**2 * _ISO_N0**2 * gd * V
    if model == "mixed":
        q_w, q_eta, f_match = q_iso, q_iso * (2 * np.pi * f_low) ** 2, f_low
    elif model == "double-integrator":
        f_match = float(np.sqrt(f_low * f_high))
        q_w, q_eta = 0.0, q_iso * (2 * np.pi * f_match) ** 2
    else:
        q_w, q_eta, f_match = q_iso, 0.0, None
    track = np.array(
        [[q_w * dt + q_eta * dt**3 / 3, q_eta * dt**2 / 2], [q_eta * dt**2 / 2, q_eta * dt]]
    )
    paper = np.diag([q_w * dt, q_eta * dt])
    return ProfileNoise(
        covariance=scipy.linalg.block_diag(track, track),
        paper_covariance=scipy.linalg.block_diag(paper, paper),
        position_intensity=float(q_w),
        rate_intensity=float(q_eta),
        iso_intensity=float(q_iso),
        match_frequency_hz=f_match,
        model=model,
        gd_n0_m3=gd,
        speed_mps=V,
        dt_s=dt,
    )
