"""Noise covariances for the Kalman filter: Q, R, S (Eq. 22) and their physical defaults.

The filter (:mod:`hcobs.estimation.kalman`) takes discrete covariances::

    X(k+1) = A X(k) + w(k),  E[w wᵀ] = blkdiag(Q, S)   (Q: vehicle states, S: profile block)
    u(k)   = C X(k) + v(k),  E[v vᵀ] = R

The paper sets these discrete covariances by hand (:func:`process_covariance`
assembles them). This module is the one home of every builder of ``Q``, ``R`` and
``S``, and derives them from physical quantities so that a user need not tune by
trial:

* :func:`van_loan` — the exact discrete covariance of continuous white noise;
* :func:`measurement_covariance` — ``R`` from per-channel sensor noise levels
  (physical units), and :func:`measurement_covariance_from_percent` — ``R`` from
  the paper's Eq. 55 convention (percent of each channel's standard deviation);
* :func:`measurement_noise` — ``R`` of the prepared phone channels from the sensor
  noise carried through each channel's preparation chain (:func:`noise_variances`,
  :func:`preparation_gain`);
* :func:`iso8608_rate_intensity` and :func:`profile_noise` — the profile noise from
  an ISO 8608 road class and the drive speed (derivation below), for any number of
  tyres;
* :func:`default_process_noise` — ``Q`` on the vehicle states as an unmodelled
  force (model error);
* :func:`augmented_process_covariance` — the augmented model's full process
  covariance, each block placed by state label.

ISO 8608 in time
----------------
ISO 8608 gives the one-sided displacement PSD in space
``Gd(n) = Gd(n0) (n / n0)⁻²`` (m³ = m² per cycle/m), ``n0 = 0.1`` cycle/m
(:data:`hcobs.constants.ISO8608_N0_CYCLE_PER_M`). Driving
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

Matching the augmented model
----------------------------
The augmented model (Eq. 40–44; 12 states for the half-car) carries ``[y, ẏ]`` per tyre with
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
    use its ``y`` entry only). In the augmented model ``ẏ`` is then undriven: the
    Riccati equation has no stabilising solution, so no steady-state filter and no
    fast path.

References
----------
ISO 8608:2016 Mechanical vibration — Road surface profiles — Reporting of measured data.
Van Loan, IEEE Trans. Autom. Control 23 (1978) 395–404.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg

from hcobs._validation import (
    InputError,
    as_finite_array,
    check_choice,
    check_int,
    check_positive,
)
from hcobs.constants import DEFAULT_NOISE_PERCENT, HIGHPASS_CUTOFF_HZ, ISO8608_N0_CYCLE_PER_M
from hcobs.signals.channels import CHANNEL_SOURCES

if TYPE_CHECKING:
    from hcobs.recordings.recording import Recording
    from hcobs.vehicles.base import VehicleModel

__all__ = [
    "DiscreteNoise",
    "ProfileNoise",
    "augmented_process_covariance",
    "default_process_noise",
    "iso8608_rate_intensity",
    "measurement_covariance",
    "measurement_covariance_from_percent",
    "measurement_noise",
    "noise_variances",
    "preparation_gain",
    "process_covariance",
    "profile_noise",
    "van_loan",
    "vehicle_state_labels",
]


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
    """Profile noise of the augmented model from an ISO 8608 road (:func:`profile_noise`).

    Attributes
    ----------
    covariance : ndarray of shape (2 n_tyres, 2 n_tyres)
        Exact discrete covariance ``S`` of ``[y1, y1_dot, y2, y2_dot, ...]`` (Van
        Loan; ``[yf, yf_dot, yr, yr_dot]`` for the half-car), m², m²/s and m²/s²
        entries; the tyres independent and equal.
    tyre_covariance : ndarray of shape (2, 2)
        The block of one tyre, ``[y, y_dot]``.
    paper_covariance : ndarray of shape (2 n_tyres, 2 n_tyres)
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
    n_tyres : int
    """

    covariance: np.ndarray
    tyre_covariance: np.ndarray
    paper_covariance: np.ndarray
    position_intensity: float
    rate_intensity: float
    iso_intensity: float
    match_frequency_hz: float | None
    model: str
    gd_n0_m3: float
    speed_mps: float
    dt_s: float
    n_tyres: int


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
    Q : array_like of shape (n_vehicle, n_vehicle)
        Discrete covariance of the vehicle states' noise (model error), state units²
        (8 x 8 for the half-car).
    S : array_like of shape (n_profile, n_profile)
        Discrete covariance of the profile block (for the half-car
        ``[yf, yf_dot, yr, yr_dot]`` in the 12-state model, ``[yf, yr]`` in the
        10-state one), e.g. ``profile_noise(...).covariance``.

    Returns
    -------
    ndarray of shape (n_vehicle + n_profile, n_vehicle + n_profile)

    For an augmented model whose states are not ordered vehicle first, profile
    after, :func:`augmented_process_covariance` places the blocks by label.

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
    return 2.0 * np.pi**2 * ISO8608_N0_CYCLE_PER_M**2 * gd * V


def profile_noise(
    speed_mps,
    dt_s,
    *,
    road_class=None,
    gd_n0_m3=None,
    model: str = "mixed",
    band_hz=(HIGHPASS_CUTOFF_HZ, None),
    n_tyres: int = 2,
) -> ProfileNoise:
    """Profile noise ``S`` of the augmented model matched to an ISO 8608 road and a speed.

    ``q_w = 2π² n0² Gd(n0) V`` (:func:`iso8608_rate_intensity`); the three matches of
    the double-integrator structure to the ISO random walk are described in the
    module docstring (``"mixed"`` default: ``q_η = q_w (2π f_low)²`` on ``ẏ`` plus
    ``q_w`` on ``y``). The discrete covariance is exact (Van Loan) for
    ``[y, ẏ]`` with ``Qc = diag(q_w, q_η)``::

        S_tyre = [[q_w dt + q_η dt³/3, q_η dt²/2], [q_η dt²/2, q_η dt]]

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
    n_tyres : int, keyword-only
        Number of tyres, each with its own independent ``[y, ẏ]`` block (default 2,
        the half-car; ``len(vehicle.road_inputs)`` in general).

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
    tyres = check_int("n_tyres", n_tyres, minimum=1)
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
    q_iso = 2.0 * np.pi**2 * ISO8608_N0_CYCLE_PER_M**2 * gd * V
    if model == "mixed":
        q_w, q_eta, f_match = q_iso, q_iso * (2 * np.pi * f_low) ** 2, f_low
    elif model == "double-integrator":
        f_match = float(np.sqrt(f_low * f_high))
        q_w, q_eta = 0.0, q_iso * (2 * np.pi * f_match) ** 2
    else:
        q_w, q_eta, f_match = q_iso, 0.0, None
    tyre = np.array(
        [[q_w * dt + q_eta * dt**3 / 3, q_eta * dt**2 / 2], [q_eta * dt**2 / 2, q_eta * dt]]
    )
    paper = np.diag([q_w * dt, q_eta * dt])
    return ProfileNoise(
        covariance=scipy.linalg.block_diag(*[tyre] * tyres),
        tyre_covariance=tyre,
        paper_covariance=scipy.linalg.block_diag(*[paper] * tyres),
        position_intensity=float(q_w),
        rate_intensity=float(q_eta),
        iso_intensity=float(q_iso),
        match_frequency_hz=f_match,
        model=model,
        gd_n0_m3=gd,
        speed_mps=V,
        dt_s=dt,
        n_tyres=tyres,
    )


# -- R: sensor noise through each channel's preparation -----------------------------------------


def preparation_gain(
    kind: str, frequency_hz, *, sample_rate_hz: float, highpass_hz: float = HIGHPASS_CUTOFF_HZ
) -> np.ndarray:
    """Zero-phase gain of a prepared channel relative to the true quantity it stands for.

    ``acc`` and ``gyro`` are high-passed once (``|H_b|²``, zero-phase Butterworth of
    :func:`hcobs.signals.preparation.highpass`); ``vel``, ``angle`` and ``disp`` go through
    :func:`hcobs.signals.preparation.integrate` (``|H_b|^(2 (p + 1))``, ``p`` integrations).

    Parameters
    ----------
    kind : str
        A channel of :data:`hcobs.signals.channels.CHANNEL_SOURCES`.
    frequency_hz : array_like
    sample_rate_hz, highpass_hz : float, keyword-only

    Returns
    -------
    ndarray, same shape as ``frequency_hz``, in [0, 1].
    """
    from hcobs.constants import HIGHPASS_ORDER
    from hcobs.signals.preparation import preparation_response

    f = np.asarray(frequency_hz, dtype=float)
    _, p = CHANNEL_SOURCES[kind]
    if p == 0:
        w = (np.abs(f) / highpass_hz) ** (2 * HIGHPASS_ORDER)
        return w / (1.0 + w)
    return preparation_response(
        np.abs(f), sample_rate_hz=sample_rate_hz, n_integrations=p, cutoff_hz=highpass_hz
    )


def _sensor_sigma(channels: Sequence[str], given: dict[str, float | None]) -> dict[str, float]:
    """The noise std of every raw sensor behind ``channels`` (only those), checked positive."""
    names = {"acc": "acc_noise_mps2", "gyro": "gyro_noise_radps"}
    used = {CHANNEL_SOURCES[kind][0] for kind in channels}
    return {sensor: check_positive(names[sensor], given[sensor]) for sensor in sorted(used)}


def noise_variances(
    channels: Sequence[str],
    *,
    acc_noise_mps2: float | None = None,
    gyro_noise_radps: float | None = None,
    sample_rate_hz: float,
    highpass_hz: float = HIGHPASS_CUTOFF_HZ,
) -> np.ndarray:
    """Variance of white sensor noise after each channel's preparation chain.

    ``σ² (2 / fs) ∫₀^{fs/2} |G_p(f) / (2π f)^p|² df`` with ``G_p`` the
    :func:`preparation_gain` and ``σ`` the acc (m/s²) or gyro (rad/s) noise std;
    only the sensors behind ``channels`` need a level.

    Returns
    -------
    ndarray of shape (n_channels,), channel units squared.
    """
    for kind in channels:
        if kind not in CHANNEL_SOURCES:
            raise InputError(f"channels must be among {', '.join(CHANNEL_SOURCES)}; got {kind!r}")
    sigma = _sensor_sigma(channels, {"acc": acc_noise_mps2, "gyro": gyro_noise_radps})
    fs = check_positive("sample_rate_hz", sample_rate_hz)
    f = np.geomspace(1e-5, 0.5 * fs, 20001)
    out = []
    for kind in channels:
        sensor, p = CHANNEL_SOURCES[kind]
        gain = preparation_gain(kind, f, sample_rate_hz=fs, highpass_hz=highpass_hz)
        gain = gain / (2 * np.pi * f) ** p
        out.append(sigma[sensor] ** 2 * 2.0 / fs * np.trapezoid(gain**2, f))
    return np.array(out)


def measurement_noise(
    recording: Recording,
    channels: Sequence[str],
    *,
    noise_percent: float = DEFAULT_NOISE_PERCENT,
    acc_noise_mps2: float | None = None,
    gyro_noise_radps: float | None = None,
    highpass_hz: float | None = HIGHPASS_CUTOFF_HZ,
    prepared: np.ndarray | None = None,
) -> np.ndarray:
    """Measurement covariance ``R`` (diagonal) of the prepared channels, from the sensor noise.

    The sensor noise is white with standard deviation ``σ_acc`` (m/s²) and ``σ_gyro``
    (rad/s): given in physical units, or by the paper's Eq. 55 convention as
    ``noise_percent`` of the recorded signal's standard deviation. Each prepared
    channel carries that noise through its own preparation chain, so its variance is
    the white-noise variance times the chain's noise gain::

        R_ii = σ² · (2 / fs) ∫₀^{fs/2} |G_p(f) / (j 2π f)^p|² df

    with ``G_p`` the zero-phase gain of :func:`hcobs.signals.preparation.preparation_response`
    (``p`` = 0 for acc and gyro, 1 for vel and angle, 2 for disp). The integrated
    channels are thus weighted by the noise they really carry (strongly reduced at
    high frequency, dominated by the band near the high-pass), instead of an
    arbitrary share of their signal. Without a high-pass (``highpass_hz=None``, the
    exact reference variant) the integrated channels get ``noise_percent`` of their
    own standard deviation (``prepared`` must then be given). Only the sensors behind
    ``channels`` are looked at.

    Returns
    -------
    ndarray of shape (n_channels, n_channels)
    """
    pct = check_positive("noise_percent", noise_percent) / 100.0
    recorded = {"acc": recording.acc_mps2, "gyro": recording.gyro_radps}
    given = {"acc": acc_noise_mps2, "gyro": gyro_noise_radps}
    names = {"acc": "acc_noise_mps2", "gyro": "gyro_noise_radps"}
    sigma: dict[str, float] = {}
    for sensor in {CHANNEL_SOURCES[kind][0] for kind in channels}:
        level = given[sensor]
        sigma[sensor] = (
            check_positive(names[sensor], level)
            if level is not None
            else pct * float(np.std(recorded[sensor]))
        )
    if highpass_hz is None:
        if prepared is None:
            raise InputError("highpass_hz=None needs the prepared channels (prepared=...)")
        variances = [
            sigma[CHANNEL_SOURCES[kind][0]] ** 2
            if CHANNEL_SOURCES[kind][1] == 0
            else (pct * float(np.std(prepared[:, i]))) ** 2
            for i, kind in enumerate(channels)
        ]
        return np.diag(variances)
    return np.diag(
        noise_variances(
            channels,
            acc_noise_mps2=sigma.get("acc"),
            gyro_noise_radps=sigma.get("gyro"),
            sample_rate_hz=recording.sample_rate_hz,
            highpass_hz=highpass_hz,
        )
    )


# -- Q: model error on the vehicle states; the augmented model's full covariance --------------


def vehicle_state_labels(vehicle: VehicleModel) -> tuple[str, ...]:
    """The vehicle's state labels in the models: its coordinates, then ``<coordinate>_dot``."""
    return (*vehicle.coordinates, *(f"{c}_dot" for c in vehicle.coordinates))


def default_process_noise(
    vehicle: VehicleModel,
    *,
    speed_mps: float,
    dt_s: float,
    road_class: str,
    model_error_percent: float,
) -> np.ndarray:
    """Model-error covariance ``Q`` on the vehicle states (:func:`vehicle_state_labels` order).

    The paper sets ``Q`` "by reference to the rate of change of the states". hcobs
    makes that concrete: a model error of ``p`` percent shows up as an unmodelled
    force, i.e. an error of about ``p`` percent of each coordinate's acceleration.
    Over one step it changes that coordinate's velocity by ``(p/100) σ_a dt``, so
    ``Q`` is diagonal with ``((p/100) σ_a,i dt)²`` on the velocity states and 0
    on the positions. ``σ_a,i`` is the standard deviation of coordinate ``i``'s
    acceleration on an ISO 8608 road of ``road_class`` at ``speed_mps`` (the tyres'
    profiles independent), from the equation of motion
    ``a(s) = s² (M s² + C s + K)⁻¹ P``: ``σ² = ∫ Σ_tyres |a_i(f)|² G_t(f) df`` with
    ``G_t(f) = Gd(n0) n0² V / f²`` (one-sided, 0.01 Hz to the Nyquist frequency).

    Returns
    -------
    ndarray of shape (2 n_q, 2 n_q), diagonal, SI units squared.
    """
    from hcobs.roads import iso8608_gd_n0

    p = check_positive("model_error_percent", model_error_percent, allow_zero=True)
    n_q = len(vehicle.coordinates)
    Q = np.zeros((2 * n_q, 2 * n_q))
    if p == 0:
        return Q
    M, C, K, P = vehicle.matrices()
    f = np.geomspace(0.01, 0.5 / check_positive("dt_s", dt_s), 2000)
    s = 2j * np.pi * f
    dynamic = s[:, None, None] ** 2 * M + s[:, None, None] * C + K
    acc = s[:, None, None] ** 2 * np.linalg.solve(dynamic, np.broadcast_to(P, (f.size, *P.shape)))
    G = iso8608_gd_n0(road_class) * ISO8608_N0_CYCLE_PER_M**2 * speed_mps / f**2
    sigma2 = np.trapezoid(np.sum(np.abs(acc) ** 2, axis=2) * G[:, None], f, axis=0)
    Q[n_q:, n_q:] = np.diag((p / 100.0 * np.sqrt(sigma2) * dt_s) ** 2)
    return Q


def augmented_process_covariance(
    state_labels: Sequence[str],
    vehicle: VehicleModel,
    *,
    profile: ProfileNoise,
    vehicle_covariance: np.ndarray | None = None,
) -> np.ndarray:
    """The augmented model's full process covariance, each block placed by state label.

    ``vehicle_covariance`` (default zero: the model is trusted) goes on the vehicle
    states (:func:`vehicle_state_labels`); ``profile.tyre_covariance`` on each tyre's
    ``[y, y_dot]`` (``y`` each of ``vehicle.road_inputs``), tyres independent. For the
    half-car's 12-state model this is ``blkdiag(Q, S)`` (Eq. 22,
    :func:`process_covariance`).

    Parameters
    ----------
    state_labels : sequence of str
        The model's states (``sys.state_labels`` of :func:`hcobs.models.statespace.augmented`).
    vehicle : VehicleModel
    profile : ProfileNoise
        From :func:`profile_noise`.
    vehicle_covariance : ndarray of shape (2 n_q, 2 n_q), optional

    Returns
    -------
    ndarray of shape (n_states, n_states)

    Raises
    ------
    InputError
        A state of the model that is neither a vehicle state nor a tyre's profile
        state, or a vehicle covariance of the wrong shape or not PSD.

    Examples
    --------
    >>> from hcobs.vehicles import preset
    >>> labels = ["x", "theta", "xf", "xr", "x_dot", "theta_dot", "xf_dot", "xr_dot",
    ...           "yf", "yf_dot", "yr", "yr_dot"]
    >>> S = profile_noise(10.0, 0.01, road_class="C")
    >>> Q = augmented_process_covariance(labels, preset("table3"), profile=S)
    >>> bool(np.array_equal(Q, process_covariance(np.zeros((8, 8)), S.covariance)))
    True
    """
    labels = list(state_labels)
    vehicle_states = vehicle_state_labels(vehicle)
    tyre_states = [(y, f"{y}_dot") for y in vehicle.road_inputs]
    known = set(vehicle_states).union(*tyre_states)
    missing = [name for name in (*vehicle_states, *sum(tyre_states, ())) if name not in labels]
    unknown = [name for name in labels if name not in known]
    if missing or unknown:
        raise InputError(
            f"state_labels must be the vehicle states and each tyre's [y, y_dot]; missing "
            f"{missing or 'none'}, unknown {unknown or 'none'}"
        )
    Qv = np.zeros((len(vehicle_states),) * 2)
    if vehicle_covariance is not None:
        Qv = _psd(
            "vehicle_covariance", _square("vehicle_covariance", vehicle_covariance, Qv.shape[0])
        )
    out = np.zeros((len(labels), len(labels)))
    rows = [labels.index(name) for name in vehicle_states]
    out[np.ix_(rows, rows)] = Qv
    for block in tyre_states:
        rows = [labels.index(name) for name in block]
        out[np.ix_(rows, rows)] = profile.tyre_covariance
    return out
