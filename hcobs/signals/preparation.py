"""Signal preparation for phone recordings: resampling, high-pass, integration.

The paper (section 4) resamples the phone's jittered ~100 Hz samples by time stamp,
high-passes acceleration and pitch rate at 0.15 Hz and integrates them to the
vertical displacement and the pitch angle; all four channels feed the filter.

* :func:`resample_uniform` — jittered time stamps to a uniform rate (cubic spline
  by default, or linear), with clear errors for bad time stamps and long gaps.
* :func:`highpass` — zero-phase Butterworth high-pass (``scipy.signal.butter`` +
  ``sosfiltfilt``). Forward-backward filtering squares the magnitude: an order-``N``
  design acts as order ``2N`` with zero phase, and the gain at the cut-off is
  ``1/2`` (−6 dB), not ``1/√2``.
* :func:`integrate` — "high-pass, integrate, high-pass again": the high-pass, then
  per integration an exact spectral integrator (default) or the trapezoid rule,
  followed by the high-pass. :func:`acceleration_to_displacement` and
  :func:`angular_rate_to_angle` are the two uses.
* :func:`preparation_response` — the resulting gain relative to ideal integration,
  so that a reference (e.g. the true profile) can be band-limited identically.

The integrator matters (SPEC section 7): the trapezoid rule has the response
``(θ cot θ) / (jω)``, ``θ = π f / fs``, so at 10 Hz and 100 Hz it keeps 96.7 % of
the amplitude per integration, 93.5 % after two (a 6.5 % loss on displacement at
the axle-hop frequencies). The spectral integrator divides the discrete Fourier
transform by ``(j 2π f)`` exactly at every frequency below Nyquist; the record is
zero-padded to twice its length so the circular convolution does not wrap
(the high-passed kernel decays within a few ``1 / cutoff``).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import scipy.fft
import scipy.interpolate
import scipy.signal

from hcobs._validation import InputError, as_finite_array, check_choice, check_positive

__all__ = [
    "DEFAULT_CUTOFF_HZ",
    "DEFAULT_ORDER",
    "ResampledSignal",
    "SignalWarning",
    "acceleration_to_displacement",
    "angular_rate_to_angle",
    "highpass",
    "integrate",
    "preparation_response",
    "resample_uniform",
]

#: The paper's high-pass cut-off, Hz.
DEFAULT_CUTOFF_HZ = 0.15
#: Butterworth design order (zero-phase filtering doubles it to an effective 4).
DEFAULT_ORDER = 2
#: A record must last at least this many periods of the cut-off frequency.
MIN_CUTOFF_PERIODS = 2.0


class SignalWarning(UserWarning):
    """A recording was repaired in a documented way (e.g. a short gap interpolated)."""


@dataclass(frozen=True)
class ResampledSignal:
    """Output of :func:`resample_uniform`.

    Attributes
    ----------
    time_s : ndarray of shape (n_out,)
        Uniform time stamps ``t0 + k / rate_hz``, s.
    values : ndarray of shape (n_out, n_channels) or (n_out,)
        Resampled values (same units as the input; 1-D if the input was 1-D).
    rate_hz : float
    method : str
    n_gaps_filled : int
        Number of gaps (missing samples, NaN rows or late stamps) longer than 2
        nominal intervals that were interpolated over.
    """

    time_s: np.ndarray
    values: np.ndarray
    rate_hz: float
    method: str
    n_gaps_filled: int


def _check_time(time_s) -> np.ndarray:
    t = as_finite_array("time_s", time_s, ndim=1)
    dt = np.diff(t)
    bad = np.flatnonzero(dt <= 0)
    if bad.size:
        i = int(bad[0])
        kind = "duplicated" if dt[i] == 0 else "decreasing"
        raise InputError(
            f"time_s must be strictly increasing, got a {kind} time stamp at "
            f"index {i + 1} ({t[i]!r} s then {t[i + 1]!r} s)"
        )
    return t


def resample_uniform(
    time_s, values, *, rate_hz: float = 100.0, method: str = "cubic", max_gap_s: float = 0.1
) -> ResampledSignal:
    """Resample jittered samples onto a uniform time grid by their time stamps.

    The grid is ``t_k = time_s[0] + k / rate_hz`` up to the last stamp. Each channel
    is interpolated through the valid samples: ``method="cubic"`` (default) is a
    not-a-knot cubic spline (:class:`scipy.interpolate.CubicSpline`; error
    ``O(h⁴ f⁴)``, far below the linear interpolation's attenuation of up to
    ``1 − cos(π f / fs)``: 4.9 % at 10 Hz and 100 Hz half a sample off the stamps);
    ``method="linear"`` is :func:`numpy.interp`. A row with a NaN is dropped; a gap
    between valid samples longer than ``max_gap_s`` is an error, a shorter one
    (longer than 2 nominal intervals) is interpolated over with a
    :class:`SignalWarning`.

    Parameters
    ----------
    time_s : array_like of shape (n_samples,)
        Time stamps, s, strictly increasing.
    values : array_like of shape (n_samples,) or (n_samples, n_channels)
        Samples, time first; NaN marks a missing sample.
    rate_hz : float, keyword-only
        Output rate, Hz (default 100).
    method : {"cubic", "linear"}, keyword-only
    max_gap_s : float, keyword-only
        Longest gap interpolated over, s (default 0.1 s = 10 samples at 100 Hz).

    Returns
    -------
    ResampledSignal

    Raises
    ------
    InputError
        For non-monotonic or duplicated stamps, a gap (or NaN run) longer than
        ``max_gap_s``, fewer than 4 valid samples, or mismatched shapes.

    Examples
    --------
    >>> t = np.array([0.0, 0.011, 0.019, 0.031, 0.040, 0.052])
    >>> r = resample_uniform(t, 2 * t, rate_hz=100)
    >>> r.time_s.round(2).tolist(), r.values.round(6).tolist()
    ([0.0, 0.01, 0.02, 0.03, 0.04, 0.05], [0.0, 0.02, 0.04, 0.06, 0.08, 0.1])
    """
    t = _check_time(time_s)
    method = check_choice("method", method, ("cubic", "linear"))
    fs = check_positive("rate_hz", rate_hz)
    max_gap = check_positive("max_gap_s", max_gap_s)
    try:
        x = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise InputError("values must be an array of numbers") from None
    one_d = x.ndim == 1
    X = x[:, None] if one_d else x
    if X.ndim != 2 or X.shape[0] != t.size:
        raise InputError(
            f"values must have shape ({t.size},) or ({t.size}, n_channels) "
            f"(one row per time stamp), got {x.shape}"
        )
    if np.isinf(X).any():
        raise InputError("values must be finite or NaN (missing), got infinite value(s)")
    ok = ~np.isnan(X).any(axis=1)
    tv, Xv = t[ok], X[ok]
    if tv.size < 4:
        raise InputError(f"values must have at least 4 valid samples, got {tv.size}")
    gaps = np.diff(tv)
    long = np.flatnonzero(gaps > max_gap)
    if long.size:
        i = int(long[0])
        raise InputError(
            f"values have a gap of {gaps[i]:.3g} s without valid samples from "
            f"t = {tv[i]:.6g} s to {tv[i + 1]:.6g} s; at most max_gap_s = "
            f"{max_gap:g} s is interpolated over"
        )
    n_filled = int(np.count_nonzero(gaps > 2.0 / fs))
    if n_filled:
        warnings.warn(
            f"interpolated over {n_filled} gap(s) of up to {gaps.max():.3g} s "
            f"(missing or NaN samples)",
            SignalWarning,
            stacklevel=2,
        )
    n_out = int(np.floor((tv[-1] - t[0]) * fs + 1e-9)) + 1
    grid = t[0] + np.arange(n_out) / fs
    grid = grid[grid >= tv[0]] if tv[0] > t[0] else grid
    if method == "cubic":
        out = scipy.interpolate.CubicSpline(tv, Xv, axis=0)(grid)
    else:
        out = np.column_stack([np.interp(grid, tv, Xv[:, j]) for j in range(Xv.shape[1])])
    return ResampledSignal(
        time_s=grid,
        values=out[:, 0] if one_d else out,
        rate_hz=fs,
        method=method,
        n_gaps_filled=n_filled,
    )


def _sos(sample_rate_hz, cutoff_hz, order):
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
    if np.isnan(x).any():
        i = int(np.flatnonzero(np.isnan(x).reshape(x.shape[0], -1).any(axis=1))[0])
        raise InputError(f"{name} must not contain NaN (resample first), got NaN at row {i}")
    if np.isinf(x).any():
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
    extension shifts the local mean by twice the end value. Mirroring keeps the mean;
    measured on sines (1–10 Hz, 60 s), the edge error 5 s in is 4–30x smaller.
    Still, the first and last ~10 s of a record carry edge transients, which a
    double integration amplifies: discard them or treat them as less reliable.
    """
    padlen = min(x.shape[0] - 1, int(np.ceil(3.0 * fs / fc)))
    return scipy.signal.sosfiltfilt(sos, x, axis=0, padtype="even", padlen=padlen)


def highpass(
    values,
    *,
    sample_rate_hz: float,
    cutoff_hz: float = DEFAULT_CUTOFF_HZ,
    order: int = DEFAULT_ORDER,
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
    cutoff_hz: float = DEFAULT_CUTOFF_HZ,
    order: int = DEFAULT_ORDER,
) -> np.ndarray:
    """Gain of :func:`integrate` relative to ideal integration: ``|H_b(f)|^(2 (p + 1))``.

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
    _, h = scipy.signal.sosfreqz(sos, worN=np.atleast_1d(f), fs=fs)
    gain = np.abs(h) ** (2 * (p + 1))
    return gain.reshape(f.shape)


def _check_integrations(n):
    if not isinstance(n, int | np.integer) or isinstance(n, bool) or n < 1:
        raise InputError(f"n_integrations must be a positive integer, got {n!r}")
    return int(n)


def integrate(
    values,
    *,
    sample_rate_hz: float,
    n_integrations: int = 1,
    cutoff_hz: float = DEFAULT_CUTOFF_HZ,
    order: int = DEFAULT_ORDER,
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
    y = _filtfilt(sos, x, fs, fc)
    if method == "trapezoid":
        dt = 1.0 / fs
        for _ in range(p):
            y = np.concatenate(
                [np.zeros((1, *y.shape[1:])), np.cumsum(0.5 * dt * (y[1:] + y[:-1]), axis=0)]
            )
            y = _filtfilt(sos, y, fs, fc)
        return y
    n = x.shape[0]
    n_fft = scipy.fft.next_fast_len(2 * n, real=True)
    f = scipy.fft.rfftfreq(n_fft, d=1.0 / fs)
    _, h = scipy.signal.sosfreqz(sos, worN=f, fs=fs)
    with np.errstate(divide="ignore", invalid="ignore"):
        op = (np.abs(h) ** 2 / (2j * np.pi * f)) ** p
    op[0] = 0.0
    shape = (-1,) + (1,) * (y.ndim - 1)
    Y = scipy.fft.rfft(y, n=n_fft, axis=0) * op.reshape(shape)
    return scipy.fft.irfft(Y, n=n_fft, axis=0)[:n]


def acceleration_to_displacement(
    acc,
    *,
    sample_rate_hz: float,
    cutoff_hz: float = DEFAULT_CUTOFF_HZ,
    order: int = DEFAULT_ORDER,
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
    cutoff_hz: float = DEFAULT_CUTOFF_HZ,
    order: int = DEFAULT_ORDER,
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
