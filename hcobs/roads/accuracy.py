"""Accuracy of an estimated profile against the truth: the paper's measures (Eq. 60–61).

* :func:`relative_rms_errors` — Eq. 61, ``|rms(est) − rms(true)| / rms(true)`` per
  segment (200 m by default), with truth and estimate band-limited identically;
* :func:`iri_relative_error` — Eq. 60, ``100 % · sqrt(Σ (IRIest − IRItrue)² / Σ IRItrue²)``
  over IRI windows (200 m every 10 m by default);
* :func:`psd_agreement_band` — the band of spatial frequencies where the estimate's
  PSD agrees with the truth's within ±3 dB;
* :func:`compare_profiles` — all three, as plain data for reports.

Band limiting
-------------
A phone survey can only hold the band of Table 7 (``lower = f_hp / V``,
``upper = f_Nyquist / V``): the high-pass of the preparation removes slower
content and the sampling faster content. Comparing an estimate with an unfiltered
truth would count that removed content as error. Two conventions, both stated in
the result:

``band="preparation"`` (default)
    the truth is passed through the same zero-phase gain the estimator's
    displacement channel went through (:func:`hcobs.signals.preparation.preparation_response`
    for a double integration at the high-pass cut-off, mapped to space with the
    speed, ``f = n V``), and both truth and estimate are cut at the Nyquist
    wavenumber ``f_Nyquist / V``: the estimate is judged on the content it could see.
``band=(lower, upper)`` in cycle/m
    truth and estimate are both cut to that band (brick-wall, FFT), e.g. the
    Table 7 band itself.

All profiles are compared on the estimate's uniform grid; the truth is
interpolated linearly onto it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hcobs._validation import InputError, check_positive
from hcobs.constants import DEFAULT_DT_S, HIGHPASS_CUTOFF_HZ
from hcobs.roads.profile import Profile
from hcobs.roads.psd import profile_psd
from hcobs.roads.roughness import iri

__all__ = [
    "ProfileComparison",
    "band_limit",
    "compare_profiles",
    "iri_relative_error",
    "psd_agreement_band",
    "relative_rms_errors",
    "widest_band",
]


def _on_grid(estimate, truth):
    """Estimate and truth on the estimate's uniform grid, inside both."""
    x = estimate.distance_m
    inside = (x >= truth.distance_m[0]) & (x <= truth.distance_m[-1])
    if np.count_nonzero(inside) < 2:
        raise InputError("truth and estimate must overlap in distance; they do not")
    x = x[inside]
    return x, estimate.elevation_m[inside], np.interp(x, truth.distance_m, truth.elevation_m)


def band_limit(values: np.ndarray, dx_m: float, gain) -> np.ndarray:
    """Filter a uniformly sampled profile by a real, zero-phase gain ``gain(n)`` (FFT).

    The record is zero-padded to at least twice its length (no wrap-around), to the
    next length with only small prime factors (an FFT of 2 x 156 001 points, a prime
    factor 2137, takes ~40x longer than one of the next such length), and its mean
    removed first. ``gain`` maps wavenumbers (cycle/m) to gains.
    """
    from scipy import fft

    n = values.size
    padded = fft.next_fast_len(2 * n, real=True)
    spectrum = fft.rfft(values - values.mean(), padded)
    wavenumber = fft.rfftfreq(padded, dx_m)
    return fft.irfft(spectrum * gain(wavenumber), padded)[:n]


def _gains(band, *, speed_mps, highpass_hz, sample_rate_hz):
    """(gain for the truth, gain for the estimate, description)."""
    if isinstance(band, str):
        if band != "preparation":
            raise InputError(
                f"band must be 'preparation' or (lower, upper) in cycle/m, got {band!r}"
            )
        from hcobs.signals.preparation import preparation_response

        v = check_positive("speed_mps", speed_mps)
        upper = 0.5 * sample_rate_hz / v

        def truth_gain(n):
            gain = preparation_response(
                n * v, sample_rate_hz=sample_rate_hz, n_integrations=2, cutoff_hz=highpass_hz
            )
            return np.where(n <= upper, gain, 0.0)

        def estimate_gain(n):
            return (n <= upper).astype(float)

        text = (
            f"truth through the preparation's zero-phase high-pass ({highpass_hz:g} Hz, "
            f"double integration) at {v * 3.6:.4g} km/h; both cut at the Nyquist "
            f"wavenumber {upper:.4g} cycle/m"
        )
        return truth_gain, estimate_gain, text
    try:
        lower, upper = (float(b) for b in band)
    except (TypeError, ValueError):
        raise InputError(
            f"band must be 'preparation' or (lower, upper) in cycle/m, got {band!r}"
        ) from None
    if not 0 <= lower < upper:
        raise InputError(f"band must have 0 <= lower < upper (cycle/m), got {band!r}")

    def both(n):
        return ((n >= lower) & (n <= upper)).astype(float)

    return both, both, f"both cut to {lower:.4g}-{upper:.4g} cycle/m (brick-wall)"


def relative_rms_errors(
    estimate,
    truth,
    *,
    segment_m: float = 200.0,
    band="preparation",
    speed_mps: float | None = None,
    highpass_hz: float = HIGHPASS_CUTOFF_HZ,
    sample_rate_hz: float = 1.0 / DEFAULT_DT_S,
) -> tuple[np.ndarray, np.ndarray, str]:
    """Relative RMS error per segment, Eq. 61: ``|rms(est) − rms(true)| / rms(true)``.

    Parameters
    ----------
    estimate, truth : hcobs.roads.profile.Profile
        The estimate must be uniformly sampled; the truth is interpolated onto it.
    segment_m : float, keyword-only
        Segment length, m (default 200, as in the paper's Table 10).
    band : "preparation" or (float, float), keyword-only
        Band limiting (module docstring).
    speed_mps : float, keyword-only
        Drive speed (needed for ``band="preparation"``).
    highpass_hz, sample_rate_hz : float, keyword-only
        Of the preparation (defaults :data:`hcobs.constants.HIGHPASS_CUTOFF_HZ`, 0.15 Hz,
        and the rate of :data:`hcobs.constants.DEFAULT_DT_S`, 100 Hz).

    Returns
    -------
    starts_m : ndarray of shape (n_segments,)
        Segment starts, m.
    errors : ndarray of shape (n_segments,)
        Eq. 61 per complete segment (fraction, not percent).
    convention : str
        How truth and estimate were band-limited.
    """
    segment_m = check_positive("segment_m", segment_m)
    dx = estimate.spacing_m
    x, est, true = _on_grid(estimate, truth)
    truth_gain, estimate_gain, text = _gains(
        band, speed_mps=speed_mps, highpass_hz=highpass_hz, sample_rate_hz=sample_rate_hz
    )
    true_b = band_limit(true, dx, truth_gain)
    est_b = band_limit(est, dx, estimate_gain)
    per = round(segment_m / dx)
    count = x.size // per
    if count == 0:
        raise InputError(
            f"the profiles overlap over {x[-1] - x[0]:.6g} m, shorter than one "
            f"segment of {segment_m:g} m"
        )
    starts, errors = [], []
    for i in range(count):
        a = true_b[i * per : (i + 1) * per]
        b = est_b[i * per : (i + 1) * per]
        rms_true = np.sqrt(np.mean(a**2))
        errors.append(abs(np.sqrt(np.mean(b**2)) - rms_true) / rms_true)
        starts.append(x[i * per])
    return np.array(starts), np.array(errors), text


def iri_relative_error(
    estimate, truth, *, segment_m: float = 200.0, step_m: float = 10.0, initial: str = "astm"
) -> tuple[float, np.ndarray, np.ndarray]:
    """IRI relative error, Eq. 60, over windows of ``segment_m`` every ``step_m``.

    Both profiles are evaluated on the estimate's grid (the truth interpolated
    linearly onto it), so their windows coincide.

    Returns
    -------
    error_percent : float
        ``100 sqrt(Σ (IRIest − IRItrue)² / Σ IRItrue²)``.
    iri_estimate, iri_truth : ndarray of shape (n_windows,)
        Per-window IRI, m/km.
    """
    x, est, true = _on_grid(estimate, truth)
    a = np.array(
        [
            s.iri_m_per_km
            for s in iri(
                Profile(x, est), segment_m=segment_m, step_m=step_m, initial=initial
            ).segments
        ]
    )
    b = np.array(
        [
            s.iri_m_per_km
            for s in iri(
                Profile(x, true), segment_m=segment_m, step_m=step_m, initial=initial
            ).segments
        ]
    )
    if a.size == 0:
        raise InputError(
            f"the profiles overlap over {x[-1] - x[0]:.6g} m, shorter than one "
            f"IRI window of {segment_m:g} m"
        )
    return float(100.0 * np.sqrt(np.sum((a - b) ** 2) / np.sum(b**2))), a, b


def psd_agreement_band(
    estimate,
    truth,
    *,
    tolerance_db: float = 3.0,
    bins_per_decade: int = 10,
    segment_length_m: float | None = None,
) -> tuple[float, float] | None:
    """Band of wavenumbers where the estimated PSD is within ±``tolerance_db`` of the truth.

    Welch PSDs (:func:`hcobs.roads.profile_psd`) of both on the estimate's grid are
    averaged in log-spaced bins (``bins_per_decade``); the result is the widest
    contiguous run of bins whose ratio is within the tolerance.

    Returns
    -------
    (lower, upper) in cycle/m, or None if no bin agrees.
    """
    x, est, true = _on_grid(estimate, truth)
    pe = profile_psd(Profile(x, est), segment_length_m=segment_length_m)
    pt = profile_psd(Profile(x, true), segment_length_m=segment_length_m)
    n = pt.wavenumber_cycle_per_m
    keep = n > 0
    n, se, st = n[keep], pe.psd_m3[keep], pt.psd_m3[keep]
    exponents = np.arange(
        np.floor(np.log10(n[0]) * bins_per_decade), np.ceil(np.log10(n[-1]) * bins_per_decade) + 1
    )
    edges = 10.0 ** (exponents / bins_per_decade)
    which = np.digitize(n, edges)
    lows, highs, ok = [], [], []
    for b in np.unique(which):
        sel = which == b
        ratio = np.mean(se[sel]) / np.mean(st[sel])
        lows.append(n[sel][0])
        highs.append(n[sel][-1])
        ok.append(abs(10 * np.log10(ratio)) <= tolerance_db)
    return widest_band(lows, highs, ok)


def widest_band(lows, highs, ok) -> tuple[float, float] | None:
    """The widest (in ratio ``high / low``) contiguous run of bins where ``ok`` holds.

    Bin ``i`` spans ``lows[i]``..``highs[i]``; returns ``(low, high)`` of the run, or
    None if no bin is ok.

    Examples
    --------
    >>> widest_band([1, 2, 4, 8], [2, 4, 8, 16], [True, False, True, True])
    (4.0, 16.0)
    """
    best, start = None, None
    for i, good in enumerate([*ok, False]):
        if good and start is None:
            start = i
        elif not good and start is not None:
            if best is None or (highs[i - 1] / lows[start]) > (best[1] / best[0]):
                best = (float(lows[start]), float(highs[i - 1]))
            start = None
    return best


@dataclass(frozen=True)
class ProfileComparison:
    """Accuracy of one estimated profile (front or rear) against the truth."""

    rms_segment_starts_m: np.ndarray
    relative_rms_errors: np.ndarray
    band_convention: str
    iri_error_percent: float
    iri_estimate_m_per_km: np.ndarray
    iri_truth_m_per_km: np.ndarray
    psd_band_cycle_per_m: tuple[float, float] | None

    def to_dict(self) -> dict:
        return {
            "relative_rms_error_per_segment": [
                {"start_m": float(s), "error": float(e)}
                for s, e in zip(self.rms_segment_starts_m, self.relative_rms_errors)
            ],
            "band_convention": self.band_convention,
            "iri_relative_error_percent": self.iri_error_percent,
            "iri_windows": len(self.iri_truth_m_per_km),
            "psd_agreement_band_cycles_per_m": (
                None if self.psd_band_cycle_per_m is None else list(self.psd_band_cycle_per_m)
            ),
        }


def compare_profiles(
    estimate,
    truth,
    *,
    speed_mps: float,
    band="preparation",
    highpass_hz: float = HIGHPASS_CUTOFF_HZ,
    sample_rate_hz: float = 1.0 / DEFAULT_DT_S,
    rms_segment_m: float = 200.0,
    iri_segment_m: float = 200.0,
    iri_step_m: float = 10.0,
) -> ProfileComparison:
    """Eq. 61 per segment, Eq. 60 over IRI windows and the ±3 dB PSD band, in one result."""
    starts, errors, text = relative_rms_errors(
        estimate,
        truth,
        segment_m=rms_segment_m,
        band=band,
        speed_mps=speed_mps,
        highpass_hz=highpass_hz,
        sample_rate_hz=sample_rate_hz,
    )
    err, a, b = iri_relative_error(estimate, truth, segment_m=iri_segment_m, step_m=iri_step_m)
    return ProfileComparison(
        rms_segment_starts_m=starts,
        relative_rms_errors=errors,
        band_convention=text,
        iri_error_percent=err,
        iri_estimate_m_per_km=a,
        iri_truth_m_per_km=b,
        psd_band_cycle_per_m=psd_agreement_band(estimate, truth),
    )
