"""Displacement PSD of a road profile (Welch), its fitted ISO 8608 level, class and plot.

Conventions: spatial frequencies ``n`` in cycle/m, one-sided PSDs in m³
(m² per cycle/m), so that ``∫ psd dn`` is the variance of the elevation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hcobs._validation import InputError, check_finite, check_positive
from hcobs.constants import ISO8608_CLASSES, ISO8608_N0_CYCLE_PER_M, iso8608_class_gd_n0
from hcobs.roads.iso8608 import classify
from hcobs.roads.profile import Profile

__all__ = ["PSDResult", "plot_psd", "profile_psd"]


@dataclass(frozen=True, eq=False)
class PSDResult:
    """One-sided displacement PSD of a profile, its fitted ISO 8608 level and class.

    Attributes
    ----------
    wavenumber_cycle_per_m : ndarray of shape (n_bins,)
    psd_m3 : ndarray of shape (n_bins,)
        One-sided PSD, m³ (m² per cycle/m); ``∫ psd dn`` is the variance.
    gd_n0_m3 : float
        Fitted ``Gd(n0)`` with the waviness fixed: the mean of
        ``psd(n) (n / n0)^w`` over the fit band (least squares on the linear scale).
    waviness : float
        The fixed exponent used for ``gd_n0_m3`` (2 for ISO classification).
    fitted_waviness : float
        Exponent of a free log-log straight-line fit over the same band.
    road_class : str
        ISO class of ``gd_n0_m3``.
    n0_cycle_per_m : float
        Reference spatial frequency of ``gd_n0_m3``.
    fit_band_cycle_per_m : tuple of float
        Band of the bins actually used.
    n_fit_bins : int
    segment_length_m : float
    n_segments : int
        Number of Welch segments averaged.
    overlap : float
        Fraction of overlap of the segments.
    window : str
    """

    wavenumber_cycle_per_m: np.ndarray
    psd_m3: np.ndarray
    gd_n0_m3: float
    waviness: float
    fitted_waviness: float
    road_class: str
    n0_cycle_per_m: float
    fit_band_cycle_per_m: tuple
    n_fit_bins: int
    segment_length_m: float
    n_segments: int
    overlap: float
    window: str

    def describe(self) -> str:
        """A short text summary stating the averaging."""
        lo, hi = self.fit_band_cycle_per_m
        return (
            f"Gd(n0)={self.gd_n0_m3:.4g} m^3 at n0={self.n0_cycle_per_m:g} cycle/m "
            f"(w={self.waviness:g} fixed; free fit w={self.fitted_waviness:.3g}) -> ISO 8608 "
            f"class {self.road_class}; fitted on {self.n_fit_bins} bins {lo:.4g}-{hi:.4g} "
            f"cycle/m; Welch: {self.n_segments} {self.window} segments of "
            f"{self.segment_length_m:g} m, {self.overlap:.0%} overlap, linear detrend"
        )


def profile_psd(
    profile: Profile,
    *,
    segment_length_m: float | None = None,
    overlap: float = 0.5,
    window: str = "hann",
    fit_band_cycle_per_m=(0.011, 2.83),
    waviness: float = 2.0,
    n0: float = ISO8608_N0_CYCLE_PER_M,
) -> PSDResult:
    """One-sided displacement PSD by Welch's method, the fitted Gd(n0) and ISO class.

    Segments are linearly detrended and windowed; the periodograms are averaged
    (Welch, ``scipy.signal.welch``, density scaling). Default segment: the
    largest power of two of samples not above a quarter of the profile (≥ 7
    half-overlapping segments). ``Gd(n0)`` is fitted with ``w`` fixed, as

    .. math:: \\hat G_d(n_0) = \\frac{1}{J}\\sum_j \\hat G(n_j) (n_j / n_0)^{w}

    over the J bins inside ``fit_band_cycle_per_m`` (default 0.011–2.83 cycle/m,
    the ISO 8608 classification band, clipped to the bins available).

    Parameters
    ----------
    profile : Profile
        A uniform profile (resample irregular ones first).

    Returns
    -------
    PSDResult

    Raises
    ------
    InputError
        Irregular profile, too few samples, or no bin in the fit band.

    Examples
    --------
    >>> from hcobs.roads.iso8608 import generate_iso8608
    >>> road = generate_iso8608(length_m=1000.0, seed=2, road_class="D")
    >>> profile_psd(road.profile).road_class
    'D'
    """
    if not isinstance(profile, Profile):
        raise InputError(f"profile must be a Profile, got {type(profile).__name__}")
    if not profile.is_uniform:
        raise InputError("profile must be uniformly spaced for a PSD; resample it first")
    dx = profile.spacing_m
    ov = check_finite("overlap", overlap)
    if not 0 <= ov < 1:
        raise InputError(f"overlap must be in [0, 1), got {ov!r}")
    w = check_finite("waviness", waviness)
    ref = check_positive("n0", n0)
    nperseg = _segment_samples(profile.n_samples, dx, segment_length_m)
    lo, hi = _fit_band(fit_band_cycle_per_m)
    from scipy.signal import get_window, welch

    try:
        get_window(window, 8)
    except (ValueError, TypeError):
        raise InputError(f"window must be a scipy.signal window name, got {window!r}") from None
    noverlap = round(ov * nperseg)
    n, psd = welch(
        profile.elevation_m,
        fs=1.0 / dx,
        window=window,
        nperseg=nperseg,
        noverlap=noverlap,
        detrend="linear",
        scaling="density",
        return_onesided=True,
    )
    n, psd = n[1:], psd[1:]  # without the mean (n = 0)
    sel = (n >= lo) & (n <= hi)
    if np.count_nonzero(sel) < 2:
        raise InputError(
            f"fewer than 2 PSD bins (spacing {n[0]:.4g} cycle/m) fall in the fit band "
            f"{lo:g}-{hi:g} cycle/m: use a longer profile or segment_length_m"
        )
    ns, ps = n[sel], psd[sel]
    level = float(np.mean(ps * (ns / ref) ** w))
    if not level > 0:
        raise InputError("the profile has no roughness in the fit band (flat profile)")
    return PSDResult(
        wavenumber_cycle_per_m=n,
        psd_m3=psd,
        gd_n0_m3=level,
        waviness=w,
        fitted_waviness=_free_waviness(ns, ps),
        road_class=classify(level),
        n0_cycle_per_m=ref,
        fit_band_cycle_per_m=(float(ns[0]), float(ns[-1])),
        n_fit_bins=int(ns.size),
        segment_length_m=nperseg * dx,
        n_segments=int((profile.n_samples - noverlap) // (nperseg - noverlap)),
        overlap=noverlap / nperseg,
        window=str(window),
    )


def _segment_samples(n_samples: int, dx: float, segment_length_m) -> int:
    """Samples per Welch segment: given, or the largest power of two <= a quarter of the data."""
    if segment_length_m is None:
        if n_samples < 32:
            raise InputError(f"a PSD needs at least 32 samples, got {n_samples}")
        return 2 ** math.floor(math.log2(n_samples / 4))
    nperseg = round(check_positive("segment_length_m", segment_length_m) / dx)
    if not 8 <= nperseg <= n_samples:
        raise InputError(
            f"segment_length_m must hold 8..{n_samples} samples of {dx:g} m, "
            f"got {segment_length_m!r} ({nperseg} samples)"
        )
    return nperseg


def _fit_band(band) -> tuple[float, float]:
    """``(low, high)`` in cycle/m with ``0 < low < high``."""
    try:
        lo, hi = (float(v) for v in band)
    except (TypeError, ValueError):
        raise InputError(
            f"fit_band_cycle_per_m must be two numbers (low, high), got {band!r}"
        ) from None
    if not 0 < lo < hi:
        raise InputError(f"fit_band_cycle_per_m must satisfy 0 < low < high, got {(lo, hi)}")
    return lo, hi


def _free_waviness(n: np.ndarray, psd: np.ndarray) -> float:
    """Minus the slope of a log-log straight line through the positive bins (NaN if < 2)."""
    positive = psd > 0
    if np.count_nonzero(positive) < 2:
        return float("nan")
    return float(-np.polyfit(np.log(n[positive]), np.log(psd[positive]), 1)[0])


def plot_psd(result: PSDResult, *, ax=None, title: str | None = None):
    """Plot a profile PSD against the ISO 8608 class bands (log-log).

    Class boundaries ``2 Gd_k (n/n0)^-2`` are drawn as grey lines with the class
    letters between them; the fitted level as a dashed line.

    Parameters
    ----------
    result : PSDResult
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; default a new figure (not registered with pyplot).

    Returns
    -------
    matplotlib.axes.Axes

    Examples
    --------
    >>> from hcobs.roads.iso8608 import generate_iso8608
    >>> road = generate_iso8608(length_m=200.0, seed=3)
    >>> ax = plot_psd(profile_psd(road.profile))
    >>> ax.get_xscale(), ax.get_yscale()
    ('log', 'log')
    """
    if not isinstance(result, PSDResult):
        raise InputError(f"result must be a PSDResult, got {type(result).__name__}")
    if ax is None:
        from matplotlib.figure import Figure

        ax = Figure(figsize=(7, 4.5)).add_subplot()
    n = result.wavenumber_cycle_per_m
    ref = result.n0_cycle_per_m
    grid = np.geomspace(n[0], n[-1], 50)
    for k in range(len(ISO8608_CLASSES) + 1):
        bound = iso8608_class_gd_n0(k) / 2.0
        ax.plot(grid, bound * (grid / ref) ** -2.0, color="0.75", lw=0.8)
    for k, name in enumerate(ISO8608_CLASSES):
        level = iso8608_class_gd_n0(k) * (n[-1] / ref) ** -2.0
        ax.text(n[-1], level, f" {name}", va="center", fontsize=8, color="0.4")
    ax.loglog(n, result.psd_m3, lw=1.0, label="profile (Welch)")
    ax.loglog(
        grid,
        result.gd_n0_m3 * (grid / ref) ** -result.waviness,
        "--",
        lw=1.2,
        label=f"fit Gd(n0)={result.gd_n0_m3:.3g} m³ (class {result.road_class})",
    )
    ax.set_xlabel("spatial frequency n (cycle/m)")
    ax.set_ylabel("displacement PSD Gd(n) (m³)")
    ax.set_title(title or "Road profile PSD and ISO 8608 classes")
    ax.legend(loc="lower left", fontsize=8)
    return ax
