"""Zero-phase high-pass and integration of phone channels (the paper's section 4).

The paper high-passes acceleration and pitch rate at 0.15 Hz
(:data:`hcobs.constants.HIGHPASS_CUTOFF_HZ`) and integrates them to the vertical
displacement and the pitch angle. Resampling jittered time stamps onto a uniform
grid is :mod:`hcobs.signals.resample`; which raw sensor and how many integrations
lie behind each filter channel is :mod:`hcobs.signals.channels`.

* :func:`highpass` — zero-phase Butterworth high-pass (``scipy.signal.butter`` +
  ``sosfiltfilt``). Forward-backward filtering squares the magnitude: an order-``N``
  design acts as order ``2N`` with zero phase, and the gain at the cut-off is
  ``1/2`` (−6 dB), not ``1/√2``.
* :func:`integrate` — "high-pass, integrate, high-pass again": the high-pass, then
  per integration an exact spectral integrator (default) or the trapezoid rule,
  followed by the high-pass. :func:`acceleration_to_displacement` and
  :func:`angular_rate_to_angle` are the two uses.
* :func:`preparation_response` — the resulting gain relative to ideal integration,
  so that a reference (e.g. the true profile) can be band-limited identically;
  :func:`integrator_response` — the integrator's part of it (1, or ``(θ cot θ)^p``).

The integrator matters (``docs/method.md``): the trapezoid rule has the response
``(θ cot θ) / (jω)``, ``θ = π f / fs``, so at 10 Hz and 100 Hz it keeps 96.7 % of
the amplitude per integration, 93.5 % after two (a 6.5 % loss on displacement at
the axle-hop frequencies). The spectral integrator divides the discrete Fourier
transform by ``(j 2π f)`` exactly at every frequency below Nyquist; the record is
zero-padded to twice its length so the circular convolution does not wrap
(the high-passed kernel decays within a few ``1 / cutoff``).
"""

from __future__ import annotations

import numpy as np

from hcobs._validation import InputError, check_choice, check_positive
from hcobs.constants import HIGHPASS_CUTOFF_HZ, HIGHPASS_ORDER

__all__ = [
    "MIN_CUTOFF_PERIODS",
    "acceleration_to_displacement",
    "angular_rate_to_angle",
    "highpass",
    "integrate",
    "integrate_highpassed",
    "integrator_response",
    "preparation_response",
]

#: A record must last at least this many periods of the cut-off frequency.
MIN_CUTOFF_PERIODS = 2.0


def _sos(sample_rate_hz, cutoff_hz, order):
    import scipy.signal

    fs = check_positive("sample_rate_hz", sample_rate_hz)
    fc = check_positive("cutoff_hz", cutoff_hz)
    if not isinstance(order, int | np.integer) or isinstance(order, bool) or order < 1:
        raise InputError(f"order must be a positive integer, got {order!r}")
    if fc >= fs / 2:
        raise InputError(f"cutoff_hz must be below the Nyquist frequency {fs / 2:g} Hz, got {fc:g}")
    return fs, fc, scipy.signal.butter(int(order), fc, btype="highpass", fs=fs, output="sos")


def _check_series(name: str, values, fs: float, fc: float) -> np.ndarray:
    x = np.asarray(values, dtype=float)
    if x.ndim not in (1, 2):
        raise InputError(
            f"{name} must have shape (n_steps,) or (n_steps, n_channels), got {x.shape}"
        )
    if not np.isfinite(x).all():  # one pass; which value is bad only when one is
        if np.isnan(x).any():
            i = int(np.flatnonzero(np.isnan(x).reshape(x.shape[0], -1).any(axis=1))[0])
            raise InputError(f"{name} must not contain NaN (resample first), got NaN at row {i}")
        raise InputError(f"{name} must be finite, got infinite value(s)")
    need = int(np.ceil(MIN_CUTOFF_PERIODS * fs / fc))
    if x.shape[0] < need:
        raise InputError(
            f"{name} is too short for a {fc:g} Hz high-pass: need at least "
            f"{need} samples ({MIN_CUTOFF_PERIODS:g}/cutoff = "
            f"{MIN_CUTOFF_PERIODS / fc:.3g} s), got {x.shape[0]}"
        )
    return x


def _filtfilt(sos, x, fs, fc):
    """``sosfiltfilt`` with an even (mirror) extension of ``3 / cutoff`` seconds.

    scipy's default (odd extension, 9 samples for order 2) leaves the start-up
    transient of a 0.15 Hz filter (time constant ~1 s) in the record: the odd
    extension shifts the local mean by twice the end value. Mirroring keeps the mean:
    on sines of 1–10 Hz the edge error 5 s in is at least 2x smaller, mostly far more
    (``tests/test_signals.py`` checks it).
    Still, the first and last ~10 s of a record carry edge transients, which a
    double integration amplifies: discard them or treat them as less reliable.
    """
    import scipy.signal

    padlen = min(x.shape[0] - 1, int(np.ceil(3.0 * fs / fc)))
    return scipy.signal.sosfiltfilt(sos, x, axis=0, padtype="even", padlen=padlen)


def highpass(
    values,
    *,
    sample_rate_hz: float,
    cutoff_hz: float = HIGHPASS_CUTOFF_HZ,
    order: int = HIGHPASS_ORDER,
) -> np.ndarray:
    """Zero-phase Butterworth high-pass along time (axis 0).

    ``scipy.signal.butter(order, cutoff_hz, "highpass", output="sos")`` applied
    forwards and backwards (``sosfiltfilt``, even extension of ``3 / cutoff_hz``
    seconds at each end, capped by the record length): gain ``|H_b(f)|²`` with zero phase,
    i.e. effective order ``2 · order`` and −6 dB (gain 1/2) at ``cutoff_hz``.

    Parameters
    ----------
    values : array_like of shape (n_steps,) or (n_steps, n_channels)
        Uniformly sampled signal, time first, any unit.
    sample_rate_hz : float, keyword-only
    cutoff_hz : float, keyword-only, default 0.15
    order : int, keyword-only, default 2
        Butterworth design order (per pass).

    Returns
    -------
    ndarray of the shape of ``values``

    Raises
    ------
    InputError
        For NaN, a record shorter than ``2 / cutoff_hz`` seconds, or a cut-off at or
        above Nyquist.

    Examples
    --------
    >>> x = 1.0 + np.sin(2 * np.pi * 5.0 * np.arange(6000) / 100)
    >>> y = highpass(x, sample_rate_hz=100)
    >>> bool(np.abs(y - (x - 1.0))[2000:-2000].max() < 1e-4)
    True
    """

    fs, fc, sos = _sos(sample_rate_hz, cutoff_hz, order)
    x = _check_series("values", values, fs, fc)
    return _filtfilt(sos, x, fs, fc)


def preparation_response(
    frequency_hz,
    *,
    sample_rate_hz: float,
    n_integrations: int,
    cutoff_hz: float = HIGHPASS_CUTOFF_HZ,
    order: int = HIGHPASS_ORDER,
    method: str = "spectral",
) -> np.ndarray:
    """Gain of :func:`integrate` relative to ideal integration: ``|H_b(f)|^(2 (p + 1))``
    times the integrator's own gain (:func:`integrator_response`).

    :func:`integrate` high-passes once before and once after each of its ``p``
    integrations, each pass zero-phase (``|H_b|²``), so the prepared signal is the
    ideal ``p``-fold integral filtered by this real, zero-phase gain (spectral
    integrator; the trapezoid rule multiplies it by ``(θ cot θ)^p``).

    Parameters
    ----------
    frequency_hz : array_like
        Frequencies, Hz.
    sample_rate_hz : float, keyword-only
    n_integrations : int, keyword-only
        ``p``: 2 for acceleration → displacement, 1 for rate → angle.
    cutoff_hz, order : keyword-only
        As for :func:`highpass`.
    method : {"spectral", "trapezoid"}, keyword-only
        The integrator, as for :func:`integrate`.

    Returns
    -------
    ndarray
        Gain at ``frequency_hz`` (dimensionless).

    Examples
    --------
    >>> float(preparation_response(0.15, sample_rate_hz=100, n_integrations=1))
    0.25
    """
    fs, _, sos = _sos(sample_rate_hz, cutoff_hz, order)
    p = _check_integrations(n_integrations)
    f = np.abs(np.asarray(frequency_hz, dtype=float))
    gain = _sos_gain_squared(sos, np.atleast_1d(f), fs).reshape(f.shape) ** (p + 1)
    return gain * integrator_response(f, sample_rate_hz=fs, n_integrations=p, method=method)


def integrator_response(
    frequency_hz, *, sample_rate_hz: float, n_integrations: int, method: str = "spectral"
) -> np.ndarray:
    """Gain of :func:`integrate`'s integrator alone relative to ideal integration.

    The spectral integrator divides by ``j 2π f`` exactly: gain 1. The trapezoid rule
    ``y[k] = y[k-1] + (x[k-1] + x[k]) dt / 2`` has the transfer
    ``(dt / 2) (1 + z⁻¹) / (1 − z⁻¹)``, at ``z = e^{j 2π f dt}`` equal to
    ``(θ cot θ) / (j 2π f)`` with ``θ = π f / fs``: a real, zero-phase gain
    ``(θ cot θ)^p`` after ``p`` integrations (1 at DC, 0.967 per integration at 10 Hz
    and 100 Hz, 0 at Nyquist). :func:`preparation_response` is this times the
    high-passes' gain.

    Parameters
    ----------
    frequency_hz : array_like
        Frequencies, Hz.
    sample_rate_hz : float, keyword-only
    n_integrations : int, keyword-only
        ``p``.
    method : {"spectral", "trapezoid"}, keyword-only
        The integrator, as for :func:`integrate`.

    Returns
    -------
    ndarray of the shape of ``frequency_hz``
        Gain (dimensionless).

    Examples
    --------
    >>> g = integrator_response(25.0, sample_rate_hz=100, n_integrations=1, method="trapezoid")
    >>> bool(abs(g - np.pi / 4) < 1e-15)  # θ = π/4: θ cot θ = π/4
    True
    """
    fs = check_positive("sample_rate_hz", sample_rate_hz)
    p = _check_integrations(n_integrations)
    method = check_choice("method", method, ("spectral", "trapezoid"))
    f = np.abs(np.asarray(frequency_hz, dtype=float))
    if method == "spectral":
        return np.ones_like(f)
    return (_trapezoid_gain(np.atleast_1d(f), fs) ** p).reshape(f.shape)


def _trapezoid_gain(frequency_hz: np.ndarray, fs: float) -> np.ndarray:
    """``θ cot θ`` at ``θ = π f / fs`` (1, its limit, at DC): :func:`integrator_response`."""
    theta = np.pi * frequency_hz / fs
    with np.errstate(divide="ignore", invalid="ignore"):  # θ = 0: 0 / 0, set below
        gain = theta / np.tan(theta)
    return np.where(theta == 0.0, 1.0, gain)


def _check_integrations(n):
    if not isinstance(n, int | np.integer) or isinstance(n, bool) or n < 1:
        raise InputError(f"n_integrations must be a positive integer, got {n!r}")
    return int(n)


def integrate(
    values,
    *,
    sample_rate_hz: float,
    n_integrations: int = 1,
    cutoff_hz: float = HIGHPASS_CUTOFF_HZ,
    order: int = HIGHPASS_ORDER,
    method: str = "spectral",
) -> np.ndarray:
    """High-pass, integrate, high-pass again (``n_integrations`` times), along time.

    ``y = HP(x)``; then ``n_integrations`` times: ``y = HP(∫ y dt)``. ``HP`` is
    :func:`highpass` (zero-phase). The integrator:

    * ``"spectral"`` (default): exact, ``Y(f) = X(f) / (j 2π f)`` on the discrete
      Fourier transform of the record zero-padded to twice its length, with the
      following high-pass applied as its exact zero-phase gain ``|H_b(f)|²`` in the
      same transform; the DC bin is zero;
    * ``"trapezoid"``: ``y[k] = y[k-1] + (x[k-1] + x[k]) dt / 2`` from 0, then
      :func:`highpass`. Gain ``θ cot θ`` per integration (``θ = π f / fs``):
      −3.3 % at 10 Hz and 100 Hz.

    Parameters
    ----------
    values : array_like of shape (n_steps,) or (n_steps, n_channels)
        Uniformly sampled signal (e.g. m/s² or rad/s), time first.
    sample_rate_hz : float, keyword-only
    n_integrations : int, keyword-only, default 1
    cutoff_hz, order : keyword-only
        The high-pass (:func:`highpass`): 0.15 Hz, order 2 per pass.
    method : {"spectral", "trapezoid"}, keyword-only

    Returns
    -------
    ndarray of the shape of ``values``
        Unit of ``values`` times ``s ** n_integrations``. Its gain relative to
        ideal integration is :func:`preparation_response`.

    Raises
    ------
    InputError
        As for :func:`highpass`.

    Examples
    --------
    A 2 Hz cosine integrates to a sine of amplitude ``1 / (2π 2)``:

    >>> t = np.arange(6000) / 100
    >>> y = integrate(np.cos(2 * np.pi * 2 * t), sample_rate_hz=100)
    >>> bool(np.abs(y - np.sin(2 * np.pi * 2 * t) / (4 * np.pi))[2000:-2000].max() < 1e-5)
    True
    """
    fs, fc, sos = _sos(sample_rate_hz, cutoff_hz, order)
    p = _check_integrations(n_integrations)
    method = check_choice("method", method, ("spectral", "trapezoid"))
    x = _check_series("values", values, fs, fc)
    return _integrals(_filtfilt(sos, x, fs, fc), [p] * _columns(x), fs, fc, sos, method)


def _columns(x: np.ndarray) -> int:
    return 1 if x.ndim == 1 else x.shape[1]


def _integrals(y: np.ndarray, powers, fs: float, fc: float, sos, method: str) -> np.ndarray:
    """The integrations of :func:`integrate` after its first high-pass, ``powers[j]`` for
    column ``j`` of ``y`` (1-D: one column); all columns in one transform."""
    import scipy.fft
    import scipy.signal

    if method == "trapezoid":
        columns = y[:, None] if y.ndim == 1 else y
        out = np.empty_like(columns)
        dt = 1.0 / fs
        for j, p in enumerate(powers):
            z = columns[:, j]
            for _ in range(p):
                z = np.concatenate([[0.0], np.cumsum(0.5 * dt * (z[1:] + z[:-1]))])
                z = _filtfilt(sos, z, fs, fc)
            out[:, j] = z
        return out.reshape(y.shape)
    n = y.shape[0]
    n_fft = scipy.fft.next_fast_len(2 * n, real=True)
    f = scipy.fft.rfftfreq(n_fft, d=1.0 / fs)
    # 1 / (j 2π f) = -j / (2π f) times the high-pass's gain: its p-th power is the real
    # gain^p / (2π f)^p times (-j)^p, so each column's operator is one real array and a
    # factor 1, -j, -1 or j (the products complex arithmetic gave, without complex powers)
    with np.errstate(divide="ignore", invalid="ignore"):  # the DC bin, set below
        magnitude = _sos_gain_squared(sos, f, fs) / (2.0 * np.pi * f)
    magnitude[0] = 0.0
    Y = scipy.fft.rfft(y, n=n_fft, axis=0)
    columns = Y[:, None] if y.ndim == 1 else Y
    for j, p in enumerate(powers):
        columns[:, j] *= magnitude**p
        columns[:, j] *= (1.0, -1j, -1.0, 1j)[p % 4]
    return scipy.fft.irfft(Y, n=n_fft, axis=0)[:n]


def _sos_gain_squared(sos: np.ndarray, frequency_hz: np.ndarray, fs: float) -> np.ndarray:
    """``|H(e^{jω})|²`` of second-order sections at ``frequency_hz``, in real arithmetic.

    With ``t = sin²(ω/2)`` (``cos ω = 1 − 2t``, ``cos 2ω = 1 − 8t + 8t²``,
    ``sin² ω = 4t (1 − t)``) a section's ``|c0 + c1 e^{-jω} + c2 e^{-2jω}|²`` is
    ``(c0 + c1 + c2 − 2t (c1 + 4 c2) + 8 c2 t²)² + 4t (1 − t) (c1 + 2 c2 − 4 c2 t)²``:
    one sine per frequency, and a high-pass's zeros at DC come out without the
    cancellation of ``cos ω`` near 1. ``scipy.signal.sosfreqz`` (complex polynomials)
    agrees to rounding.
    """
    t = np.sin(np.pi * frequency_hz / fs) ** 2
    gain = np.ones_like(t)
    for b0, b1, b2, a0, a1, a2 in np.asarray(sos, dtype=float):
        gain *= _quadratic_squared(b0, b1, b2, t)
        gain /= _quadratic_squared(a0, a1, a2, t)
    return gain


def _quadratic_squared(c0: float, c1: float, c2: float, t: np.ndarray) -> np.ndarray:
    """``|c0 + c1 e^{-jω} + c2 e^{-2jω}|²`` at ``t = sin²(ω/2)`` (:func:`_sos_gain_squared`)."""
    real = (c0 + c1 + c2) - 2.0 * (c1 + 4.0 * c2) * t + 8.0 * c2 * t * t
    imaginary = (c1 + 2.0 * c2) - 4.0 * c2 * t
    return real * real + 4.0 * t * (1.0 - t) * imaginary * imaginary


def integrate_highpassed(
    highpassed,
    *,
    sample_rate_hz: float,
    n_integrations,
    cutoff_hz: float = HIGHPASS_CUTOFF_HZ,
    order: int = HIGHPASS_ORDER,
    method: str = "spectral",
) -> np.ndarray:
    """:func:`integrate` of a signal whose first high-pass is done: ``highpass(x)`` in,
    ``integrate(x)`` out, so a channel high-passed for its own use is not filtered twice.

    Parameters
    ----------
    highpassed : array_like of shape (n_steps,) or (n_steps, n_channels)
        :func:`highpass` of the signal (same ``cutoff_hz`` and ``order``).
    n_integrations : int or sequence of int, keyword-only
        One for all columns, or one per column (the columns share one transform).
    sample_rate_hz, cutoff_hz, order, method : keyword-only
        As for :func:`integrate`.

    Examples
    --------
    >>> t = np.arange(6000) / 100
    >>> x = np.column_stack([np.cos(2 * np.pi * 2 * t), np.sin(2 * np.pi * 3 * t)])
    >>> y = integrate_highpassed(highpass(x, sample_rate_hz=100), sample_rate_hz=100,
    ...                          n_integrations=[1, 2])
    >>> bool(np.allclose(y[:, 0], integrate(x[:, 0], sample_rate_hz=100), rtol=0, atol=1e-15))
    True
    """
    fs, fc, sos = _sos(sample_rate_hz, cutoff_hz, order)
    method = check_choice("method", method, ("spectral", "trapezoid"))
    y = _check_series("highpassed", highpassed, fs, fc)
    given = np.atleast_1d(np.asarray(n_integrations, dtype=object))
    if given.size not in (1, _columns(y)):
        raise InputError(
            f"n_integrations must be one integer or one per column ({_columns(y)}), "
            f"got {given.size}"
        )
    powers = [_check_integrations(p) for p in given] * (_columns(y) if given.size == 1 else 1)
    return _integrals(y, powers, fs, fc, sos, method)


def acceleration_to_displacement(
    acc,
    *,
    sample_rate_hz: float,
    cutoff_hz: float = HIGHPASS_CUTOFF_HZ,
    order: int = HIGHPASS_ORDER,
    method: str = "spectral",
) -> np.ndarray:
    """Vertical acceleration (m/s²) → high-passed vertical displacement (m).

    :func:`integrate` with ``n_integrations=2`` (the paper's ``disp`` channel).

    Examples
    --------
    >>> t = np.arange(6000) / 100
    >>> w = 2 * np.pi * 3.0
    >>> d = acceleration_to_displacement(-w**2 * np.sin(w * t), sample_rate_hz=100)
    >>> bool(np.abs(d - np.sin(w * t))[2000:-2000].max() < 1e-3)
    True
    """
    return integrate(
        acc,
        sample_rate_hz=sample_rate_hz,
        n_integrations=2,
        cutoff_hz=cutoff_hz,
        order=order,
        method=method,
    )


def angular_rate_to_angle(
    rate,
    *,
    sample_rate_hz: float,
    cutoff_hz: float = HIGHPASS_CUTOFF_HZ,
    order: int = HIGHPASS_ORDER,
    method: str = "spectral",
) -> np.ndarray:
    """Pitch rate (rad/s, the gyro) → high-passed pitch angle (rad).

    :func:`integrate` with ``n_integrations=1`` (the paper's ``angle`` channel).

    Examples
    --------
    >>> t = np.arange(6000) / 100
    >>> a = angular_rate_to_angle(0.1 * np.cos(t * 2 * np.pi), sample_rate_hz=100)
    >>> bool(np.abs(a - 0.1 * np.sin(t * 2 * np.pi) / (2 * np.pi))[2000:-2000].max() < 1e-4)
    True
    """
    return integrate(
        rate,
        sample_rate_hz=sample_rate_hz,
        n_integrations=1,
        cutoff_hz=cutoff_hz,
        order=order,
        method=method,
    )
