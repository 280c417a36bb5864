"""Front/rear agreement: how far the two tyres' estimates of one wheel path disagree, per band.

Both tyres of a half-car run on one wheel path, so on a distance grid the rear
tyre's profile is the front's (the rear passes each point ``L / V`` seconds after
the front). A wrong vehicle model filters the recording differently on the way to
each tyre's estimate, and the two estimates of the same elevation disagree. The
criterion (:func:`front_rear_disagreement`) measures that in ``n_bands``
log-spaced bands of spatial frequency (default 12 in 0.05-1 cycle/m)::

    d_b = Σ_{k∈b} |F_k − R_k|² / ( ½ Σ_{k∈b} (|F_k|² + |R_k|²) ),   J = (1/B) Σ_b d_b

``F_k, R_k`` the discrete Fourier coefficients of the front and rear profiles at
the bins ``k`` whose spatial frequency lies in band ``b`` (``[e_b, e_{b+1})``).
``d_b = 0`` where the two agree; two unrelated profiles of equal power give
``d_b ≈ 2``; a rear that is ``a`` times the front gives ``2 (1 − a)² / (1 + a²)``
in every band; a rear delayed by ``δ`` metres (a single wavenumber ``n`` in the
band) gives ``4 sin²(π n δ)``. Each band is normalised by its own power, so the
criterion does not reward a model that only suppresses the noisy upper band (a
broadband ``Σ (f − r)² / ½ Σ (f² + r²)`` does: stiffer tyres, heavier axles and
more damping shrink both estimates there).

A drive's band (:func:`agreement_band`) is the default one cut at
:data:`AGREEMENT_MAX_HZ` = 14 Hz of temporal frequency at the drive's mean speed
(1 cycle/m up to 50 km/h, 0.39 cycle/m at 130 km/h): above the axles' hop
(10-12 Hz for the presets) a body-mounted phone sees little of the road, both
estimates are mostly sensor noise, and there the smoother's memory, longer than the
``L / V`` between the two tyres at motorway speeds, correlates their noise: a model
that stretches that memory "agrees" better. Measured (Table 3 car, Table 6 model,
1 km of class C, 10 % noise, seed 1): with the fixed band self-calibration raised the
IRI error of the track from 2.3 to 9.3 % at 70 km/h and from 1.6 to 24 % at
100 km/h; with the 14 Hz cut it gave 2.9 and 6.7 % (the true model's own: 2.7 and
8.0 %).

The band can also be judged from the drive itself (:func:`signal_to_noise_band`): the
same estimator run on sensor noise alone, drawn from the ``R`` the filter assumes,
gives per band the disagreement its own noise explains (:func:`noise_disagreement`,
``Σ|N − M|² / ½Σ(|F|² + |R|²)``, ``N, M`` the noise run's front and rear). Where the
model is right the estimates' disagreement is their errors', so this is the part the
noise predicts; the band stops below the first default band where it exceeds
:data:`MAX_NOISE_DISAGREEMENT`, and never above the 14 Hz cut. On the true car's
drives it tracks the true car's own disagreement band by band (e.g. 0.42 against 0.71
in the top band at 70 km/h, 1.1 against 1.8 at 100 km/h).

Only the rows where both profiles are finite count: each unbroken run of them
(holes and stops leave NaN; the first and last wheelbase have one tyre only) is
transformed on its own, never across a NaN, and a band's sums run over the bins of
every run. Each run has its mean and the straight line between its end values
removed before the (rectangular-window) FFT: a periodic extension without a jump,
whose leakage falls as ``1/n⁴`` in power against the road's ``1/n²`` (a Hann
window would also do, but it correlates neighbouring bins, and the pseudo
likelihood of :mod:`hcobs.pipeline.self_calibration` counts them as independent).

With the estimator's responses (``responses``: ``h_f, h_r``, how a car's estimator
renders the road at each tyre, :mod:`hcobs.pipeline.estimator_response`), each bin
compares the *cross-relation* ``h_r F_k − h_f R_k`` instead, which holds no road at the
car the responses belong to (both are ``h_r h_f Z_k`` plus noise); with the noise's
responses too (``noise``), each bin is weighted by its own expected noise
``ν_k = E|h_r N_k − h_f M_k|²`` rather than by its band's power (``J ≈ 1`` where the
sensor noise explains the disagreement). :mod:`hcobs.pipeline.self_calibration` uses
both by default.

:func:`band_residuals` returns the same as a real residual vector ``ρ`` (the real
and imaginary parts of ``(F_k − R_k) / sqrt(B E_b)``, ``E_b`` the band's
normalising power), so ``‖ρ‖² = J``; its Jacobian gives the Gauss-Newton Fisher
information of the criterion.

Conventions: profiles in m on one distance grid every ``dx_m`` (front and rear
at the same road distance on the same row), NaN where unknown; spatial frequency in
cycle/m.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from hcobs._validation import InputError, check_int, check_positive
from hcobs.pipeline.quality import AGREEMENT_BAND_CYCLE_PER_M

__all__ = [
    "AGREEMENT_BANDS",
    "AGREEMENT_MAX_HZ",
    "MAX_NOISE_DISAGREEMENT",
    "MIN_BINS_PER_BAND",
    "MIN_COMPARED_BANDS",
    "BandResiduals",
    "agreement_band",
    "agreement_band_edges",
    "band_residuals",
    "front_rear_disagreement",
    "noise_disagreement",
    "signal_to_noise_band",
]

# The band compared is the front/rear quality check's (one home, hcobs.pipeline.quality):
# from 20 m wavelength (longer ones lie near the preparation's 0.15 Hz high-pass at city
# speeds) to 1 m (shorter ones are mostly sensor noise in both estimates at 30-50 km/h).

#: A drive's band stops at this temporal frequency, Hz (:func:`agreement_band`): the
#: default band's top at 50 km/h, the fastest speed where it was validated.
AGREEMENT_MAX_HZ = 14.0

#: Number of log-spaced bands (in the band of
#: :data:`~hcobs.pipeline.quality.AGREEMENT_BAND_CYCLE_PER_M`).
AGREEMENT_BANDS = 12

#: Each band must hold at least this many Fourier bins (over all runs): the lowest of
#: the default bands, 0.0142 cycle/m wide, needs about 140 m of agreeing profile.
MIN_BINS_PER_BAND = 2

#: A band is compared only while the disagreement that the model's own sensor noise
#: predicts in it (:func:`noise_disagreement`) stays at most this (a twentieth of the
#: 2 of unrelated profiles; :func:`signal_to_noise_band`).
MAX_NOISE_DISAGREEMENT = 0.1

#: The signal-to-noise cut keeps at least this many of the default bands.
MIN_COMPARED_BANDS = 3


@dataclass(frozen=True)
class BandResiduals:
    """The criterion's residuals on one pair of profiles (:func:`band_residuals`).

    Attributes
    ----------
    residuals : ndarray of shape (n_residuals,)
        ``ρ``: per band, the real then imaginary parts of ``(F_k − R_k) / sqrt(B E_b)``
        for its bins (runs in order), bands in order; ``‖ρ‖² = J``. Weighted by the
        noise (:attr:`noise_weighted`): ``(F_k − R_k) / sqrt(N ν_k)`` instead.
    band : ndarray of shape (n_residuals,) of int
        The band of each residual, 0 .. n_bands - 1.
    per_band : ndarray of shape (n_bands,)
        ``d_b`` of each band (weighted by the noise: the mean of ``|F_k − R_k|² / ν_k``
        over its bins, 1 where the noise explains all).
    bins_per_band : ndarray of shape (n_bands,) of int
        Fourier bins in each band (over all runs); each band has ``2 ×`` as many residuals.
    edges_cycle_per_m : ndarray of shape (n_bands + 1,)
    noise_weighted : bool
        Each bin weighted by its expected noise (``noise`` of :func:`band_residuals`).
    """

    residuals: np.ndarray
    band: np.ndarray
    per_band: np.ndarray
    bins_per_band: np.ndarray
    edges_cycle_per_m: np.ndarray
    noise_weighted: bool = False

    @property
    def criterion(self) -> float:
        """``J = ‖ρ‖²``: the mean of :attr:`per_band` (over bins where :attr:`noise_weighted`)."""
        if self.noise_weighted:
            return float(np.average(self.per_band, weights=self.bins_per_band))
        return float(np.mean(self.per_band))


def agreement_band(speed_mps: float) -> tuple[float, float]:
    """The band compared on a drive at ``speed_mps``, cycle/m.

    That of :data:`~hcobs.pipeline.quality.AGREEMENT_BAND_CYCLE_PER_M`, with its top at
    most :data:`AGREEMENT_MAX_HZ` / speed.

    Examples
    --------
    >>> agreement_band(30 / 3.6), tuple(round(b, 3) for b in agreement_band(130 / 3.6))
    ((0.05, 1.0), (0.05, 0.388))
    """
    speed = check_positive("speed_mps", speed_mps)
    low, high = AGREEMENT_BAND_CYCLE_PER_M
    return low, min(high, AGREEMENT_MAX_HZ / speed)


def agreement_band_edges(
    band_cycle_per_m=AGREEMENT_BAND_CYCLE_PER_M, n_bands: int = AGREEMENT_BANDS
) -> np.ndarray:
    """The ``n_bands + 1`` log-spaced band edges, cycle/m.

    Examples
    --------
    >>> agreement_band_edges((0.1, 1.0), 2).round(4).tolist()
    [0.1, 0.3162, 1.0]
    """
    n = check_int("n_bands", n_bands, minimum=1)
    try:
        low, high = (float(v) for v in band_cycle_per_m)
    except (TypeError, ValueError):
        raise InputError(
            f"band_cycle_per_m must be two numbers (low, high) in cycle/m, got {band_cycle_per_m!r}"
        ) from None
    if not (np.isfinite(low) and np.isfinite(high) and 0 < low < high):
        raise InputError(
            f"band_cycle_per_m must satisfy 0 < low < high, got ({low!r}, {high!r}) cycle/m"
        )
    return np.geomspace(low, high, n + 1)


def _agreeing_runs(front: np.ndarray, rear: np.ndarray) -> list[tuple[int, int]]:
    """``[start, stop)`` of each unbroken run of rows where both profiles are finite."""
    both = np.concatenate([[False], np.isfinite(front) & np.isfinite(rear), [False]])
    change = np.flatnonzero(np.diff(both.astype(np.int8)))
    return [(int(a), int(b)) for a, b in zip(change[::2], change[1::2]) if b - a >= 4]


def _end_matched(values: np.ndarray) -> np.ndarray:
    """``values`` minus the straight line between its end values, then minus its mean."""
    ramp = np.linspace(values[0], values[-1], values.size)
    out = values - ramp
    return out - out.mean()


def _run_spectra(
    front, rear, runs, dx_m, edges, rear_shift_m: float = 0.0, responses=None, noise=None
):
    """Per run: (band index of each in-band bin, F, R at those bins, the expected
    ``|F − R|²`` of the sensor noise or None); R moved back by ``rear_shift_m``, i.e. times
    ``exp(2πi n rear_shift_m)``; with ``responses``, the cross-relation's pair
    ``h_r F, h_f R`` instead (see :func:`band_residuals`).

    Each run is cut at its end to the longest length with small prime factors
    (:func:`scipy.fft.prev_fast_len`, under 1 % shorter for runs of 1 000 rows or
    more): an FFT of a length with a large prime factor takes many times longer.
    """
    import scipy.fft

    spectra = []
    for a, b in runs:
        n = scipy.fft.prev_fast_len(b - a, real=True)
        wavenumber = scipy.fft.rfftfreq(n, d=dx_m)
        in_band = (wavenumber >= edges[0]) & (wavenumber < edges[-1])
        band = np.searchsorted(edges, wavenumber[in_band], side="right") - 1
        F = scipy.fft.rfft(_end_matched(front[a : a + n]))[in_band]
        R = scipy.fft.rfft(_end_matched(rear[a : a + n]))[in_band]
        shift = np.exp(2j * np.pi * wavenumber[in_band] * rear_shift_m)
        h_front = h_rear = np.ones(F.size)
        if responses is not None:
            h_front, h_rear = responses(a, a + n, wavenumber[in_band])
        expected = None
        if noise is not None:
            r = noise(a, a + n, wavenumber[in_band])  # (n_bins, 2 tyres, n_sources)
            pair = h_rear[:, None] * r[:, 0] - h_front[:, None] * r[:, 1] * shift[:, None]
            expected = np.sum(np.abs(pair) ** 2, axis=1)
        spectra.append((band, h_rear * F, h_front * R * shift, expected))
    return spectra


def _check_profiles(front_m, rear_m, dx_m) -> tuple[np.ndarray, np.ndarray, float]:
    dx = check_positive("dx_m", dx_m)
    front = np.asarray(front_m, dtype=float)
    rear = np.asarray(rear_m, dtype=float)
    if front.ndim != 1 or rear.shape != front.shape:
        raise InputError(
            f"front_m and rear_m must be 1-D profiles on one grid (equal shapes), got "
            f"{front.shape} and {rear.shape}"
        )
    if np.any(np.isinf(front)) or np.any(np.isinf(rear)):
        raise InputError("front_m and rear_m must be finite or NaN (unknown), got an infinity")
    return front, rear, dx


def band_residuals(
    front_m,
    rear_m,
    dx_m: float,
    *,
    band_cycle_per_m=AGREEMENT_BAND_CYCLE_PER_M,
    n_bands: int = AGREEMENT_BANDS,
    rear_shift_m: float = 0.0,
    responses: Callable[[int, int, np.ndarray], tuple[np.ndarray, np.ndarray]] | None = None,
    noise: Callable[[int, int, np.ndarray], np.ndarray] | None = None,
) -> BandResiduals:
    """The per-band disagreement of two profiles of one wheel path and its residual vector.

    See the module docstring for the definitions and conventions.

    Parameters
    ----------
    front_m, rear_m : array_like of shape (n_grid,)
        The two estimates on one distance grid, m; NaN where unknown.
    dx_m : float
        Grid spacing, m.
    band_cycle_per_m : (float, float)
        The compared band, cycle/m.
    n_bands : int
        Number of log-spaced bands.
    rear_shift_m : float
        Compare the rear profile moved back by this distance, m (its Fourier
        coefficients times ``exp(2πi n rear_shift_m)``): a rear that appears ``s``
        metres late on the grid, ``r(x) = f(x − s)``, agrees with ``rear_shift_m = s``.
        A GPS speed biased by ``b`` stretches the grid by ``1 + b`` while the front is
        placed the true wheelbase ahead: the rear appears ``b L`` late (2.9 cm for 1 %
        on a 2.87 m wheelbase, which the criterion would otherwise see as a
        disagreement of ``4 sin²(π n b L)``, 0.03 at 1 cycle/m).
    responses : callable, optional
        ``responses(start, stop, wavenumber_cycle_per_m) -> (h_front, h_rear)``: how the
        estimator renders the road at each tyre (complex, one per in-band bin of the run
        of grid rows ``[start, stop)``; :func:`hcobs.pipeline.estimator_response.tyre_responses`).
        Given, each bin compares the *cross-relation* ``h_r F_k − h_f R_k`` (both
        ``h_r h_f Z_k`` where the model renders the road ``Z`` as it predicts), normalised
        by ``½ (|h_r F_k|² + |h_f R_k|²)`` per band (module docstring).
    noise : callable, optional
        ``noise(start, stop, wavenumber_cycle_per_m) -> r`` of shape (n_bins, 2, n_sources):
        each independent unit noise source's Fourier coefficient in the front and rear
        estimates of the run (complex, scaled so that ``E|N_k|² = Σ_s |r_ks|²``;
        :func:`hcobs.pipeline.estimator_response.estimator_responses`). Given, each bin
        is weighted by its own expected noise disagreement
        ``ν_k = Σ_s |h_r r_fs − h_f r_rs e^{2πi n s}|²`` instead of its band's power:
        ``ρ = (F_k − R_k) / sqrt(N ν_k)`` over the ``N`` bins of all bands (module
        docstring); ``J`` is then near 1 where the noise explains the disagreement.

    Returns
    -------
    BandResiduals

    Raises
    ------
    InputError
        Profiles of different shapes, a bad band, or too little agreeing profile:
        some band with fewer than :data:`MIN_BINS_PER_BAND` Fourier bins (the message
        names the length needed).
    """
    front, rear, dx = _check_profiles(front_m, rear_m, dx_m)
    edges = agreement_band_edges(band_cycle_per_m, n_bands)
    runs = _agreeing_runs(front, rear)
    spectra = _run_spectra(front, rear, runs, dx, edges, float(rear_shift_m), responses, noise)
    n = edges.size - 1
    bins, diff, power = np.zeros(n, dtype=int), np.zeros(n), np.zeros(n)
    for band, F, R, _ in spectra:
        bins += np.bincount(band, minlength=n)
        diff += np.bincount(band, np.abs(F - R) ** 2, minlength=n)
        power += np.bincount(band, 0.5 * (np.abs(F) ** 2 + np.abs(R) ** 2), minlength=n)
    _check_bins(bins, edges, runs, dx)
    if noise is not None:
        return _noise_weighted(spectra, bins, edges)
    safe_power = np.where(power > 0, power, np.inf)
    scale = 1.0 / np.sqrt(n * safe_power)
    parts, labels = [], []
    for b in range(n):
        values = np.concatenate([(F - R)[band == b] for band, F, R, _ in spectra]) * scale[b]
        parts += [values.real, values.imag]
        labels += [np.full(2 * values.size, b)]
    return BandResiduals(
        residuals=np.concatenate(parts) if parts else np.zeros(0),
        band=np.concatenate(labels),
        per_band=np.where(power > 0, diff / safe_power, 0.0),
        bins_per_band=bins,
        edges_cycle_per_m=edges,
    )


def _noise_weighted(spectra, bins: np.ndarray, edges: np.ndarray) -> BandResiduals:
    """Each bin's ``F_k − R_k`` over its own expected noise: ``ρ = (F_k − R_k) / sqrt(N ν_k)``."""
    n, total = bins.size, int(bins.sum())
    per_band = np.zeros(n)
    parts, labels = [], []
    for b in range(n):
        values = np.concatenate(
            [(F - R)[band == b] / np.sqrt(total * nu[band == b]) for band, F, R, nu in spectra]
        )
        per_band[b] = total * float(np.sum(np.abs(values) ** 2)) / bins[b]
        parts += [values.real, values.imag]
        labels += [np.full(2 * values.size, b)]
    return BandResiduals(
        residuals=np.concatenate(parts),
        band=np.concatenate(labels),
        per_band=per_band,
        bins_per_band=bins,
        edges_cycle_per_m=edges,
        noise_weighted=True,
    )


def _check_bins(bins: np.ndarray, edges: np.ndarray, runs, dx: float) -> None:
    """Every band needs :data:`MIN_BINS_PER_BAND` bins: else an error naming the length."""
    if bins.min() < MIN_BINS_PER_BAND:
        narrowest = float(np.min(np.diff(edges)))
        longest = max((b - a for a, b in runs), default=0) * dx
        raise InputError(
            f"front_m and rear_m agree on too little road: every band needs "
            f"{MIN_BINS_PER_BAND} Fourier bins, i.e. about {MIN_BINS_PER_BAND / narrowest:.0f} m "
            f"where both are known, got {longest:.0f} m at most in one piece"
        )


def noise_disagreement(
    front_m,
    rear_m,
    noise_front_m,
    noise_rear_m,
    dx_m: float,
    *,
    band_cycle_per_m=AGREEMENT_BAND_CYCLE_PER_M,
    n_bands: int = AGREEMENT_BANDS,
) -> np.ndarray:
    """Per band, the disagreement the estimate's own noise explains, ``n_bands`` values.

    ``Σ_{k∈b} |N_k − M_k|² / ( ½ Σ_{k∈b} (|F_k|² + |R_k|²) )`` with ``N, M`` the Fourier
    coefficients of ``noise_front_m, noise_rear_m`` (the same estimator run on sensor
    noise alone, drawn from the ``R`` the filter assumes: the model's own error model)
    and ``F, R`` those of the estimates, over the rows where the estimates are finite
    (the module docstring's runs). Where the model is right and the rear follows the
    front, the estimates' disagreement is that of their errors: this is its sensor-noise
    part, which is near 2 where the band holds noise only.

    Examples
    --------
    Noise of a tenth of the signal's amplitude, independent at the two tyres, explains
    about ``2 × 0.1² = 0.02``:

    >>> rng = np.random.default_rng(1)
    >>> x = np.arange(0.0, 2000.0, 0.05)
    >>> road = np.cumsum(rng.standard_normal(x.size)) * 1e-3
    >>> n, m = (0.1 * np.std(np.diff(road)) * rng.standard_normal(x.size) for _ in "nm")
    >>> d = noise_disagreement(road, road, np.cumsum(n), np.cumsum(m), 0.05, n_bands=2)
    >>> bool(np.all(np.abs(d - 0.02) < 0.01))
    True
    """
    front, rear, dx = _check_profiles(front_m, rear_m, dx_m)
    noise_front, noise_rear, _ = _check_profiles(noise_front_m, noise_rear_m, dx)
    if noise_front.shape != front.shape:
        raise InputError(
            f"noise_front_m must lie on the estimates' grid {front.shape}, got {noise_front.shape}"
        )
    edges = agreement_band_edges(band_cycle_per_m, n_bands)
    runs = _agreeing_runs(front, rear)
    n = edges.size - 1
    power, noise = np.zeros(n), np.zeros(n)
    signal = _run_spectra(front, rear, runs, dx, edges)
    for (band, F, R, _), (_, N, M, _) in zip(
        signal, _run_spectra(noise_front, noise_rear, runs, dx, edges)
    ):
        power += np.bincount(band, 0.5 * (np.abs(F) ** 2 + np.abs(R) ** 2), minlength=n)
        noise += np.bincount(band, np.abs(N - M) ** 2, minlength=n)
    return np.where(power > 0, noise / np.where(power > 0, power, np.inf), np.inf)


def signal_to_noise_band(
    front_m,
    rear_m,
    noise_front_m,
    noise_rear_m,
    dx_m: float,
    speed_mps: float,
    *,
    max_noise_disagreement: float = MAX_NOISE_DISAGREEMENT,
) -> tuple[float, float]:
    """The band a drive compares, cut where the estimate's signal stops dominating its noise.

    Of the default bands (:func:`agreement_band_edges`), the lowest run whose
    :func:`noise_disagreement` is at most ``max_noise_disagreement``, at least
    :data:`MIN_COMPARED_BANDS` of them, and never above :func:`agreement_band`'s
    temporal cut. In such bands the criterion's minimum is set by the car, not by how
    a model shapes its own noise (measured, Table 3 car and model, 1 km of class C,
    10 % noise: the noise explains at most 0.02 per band up to 1 cycle/m at 30 km/h and
    0.07 at 50 km/h, but 0.17 and 0.42 in the top two bands at 70 km/h, 1.1 at
    100 km/h and 1.8 at 130 km/h, where the true car's own disagreement is 0.7-2.3).

    Returns
    -------
    (float, float)
        The band, cycle/m.
    """
    low, high = agreement_band(speed_mps)
    edges = agreement_band_edges()
    ratio = noise_disagreement(front_m, rear_m, noise_front_m, noise_rear_m, dx_m)
    failing = np.flatnonzero(
        ratio > check_positive("max_noise_disagreement", max_noise_disagreement)
    )
    first_bad = int(failing[0]) if failing.size else ratio.size
    top = float(edges[max(first_bad, MIN_COMPARED_BANDS)])
    return low, min(high, top)


def front_rear_disagreement(
    front_m,
    rear_m,
    dx_m: float,
    *,
    band_cycle_per_m=AGREEMENT_BAND_CYCLE_PER_M,
    n_bands: int = AGREEMENT_BANDS,
) -> float:
    """``J``: the mean over bands of ``|F − R|² / (½ (|F|² + |R|²))``; 0 where they agree.

    See the module docstring; arguments and errors as :func:`band_residuals`.

    Examples
    --------
    A rear half the front's size disagrees by ``2 (1 − ½)² / (1 + ¼) = 0.4`` in every band:

    >>> x = np.arange(0.0, 400.0, 0.05)
    >>> front = np.sin(2 * np.pi * 0.3 * x) + np.sin(2 * np.pi * 0.07 * x)
    >>> round(front_rear_disagreement(front + 0.01 * np.cos(x), 0.5 * (front + 0.01 * np.cos(x)),
    ...                               0.05), 6)
    0.4
    """
    return band_residuals(
        front_m, rear_m, dx_m, band_cycle_per_m=band_cycle_per_m, n_bands=n_bands
    ).criterion
