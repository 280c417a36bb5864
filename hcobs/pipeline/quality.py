"""Front against rear: the two axles' estimates of the one wheel path, compared.

The pitch half-car estimates the road twice: under the front tyre and, a
wheelbase later, under the rear one, through different dynamic paths
(:mod:`hcobs.pipeline.tyres`). With the right model and a firm mount the two
agree within their posterior band; a wrong model moves response from one axle to
the other, and pitch rate the model cannot produce (a rocking cradle,
:mod:`hcobs.phone.motion`) is read as opposite road inputs under the two tyres.
:func:`front_rear_agreement` measures, where both tyres have passed:

* ``correlation``: of the two profiles band-passed (brick-wall, FFT) to
  :data:`AGREEMENT_BAND_CYCLE_PER_M`, the IRI's band, each contiguous run
  on its own;
* ``fraction_beyond``: the fraction of the grid where ``|front − rear|``
  exceeds :data:`~hcobs.phone.quality.FRONT_REAR_BAND_SIGMAS` times their
  combined posterior standard deviation ``sqrt(σf² + σr²)`` (about 5 % if the two
  errors were independent and Gaussian with those deviations);
* ``iri_ratio``: the IRI of the front profile over the rear's, on the same stretch.

``front-rear-disagreement`` is flagged when ``fraction_beyond`` exceeds
:data:`~hcobs.phone.quality.FRONT_REAR_FRACTION_LIMIT` or the IRI ratio is outside
``[1 / r, r]``, ``r`` = :data:`~hcobs.phone.quality.FRONT_REAR_IRI_RATIO_LIMIT`.
The thresholds come from simulation (``docs/quality.md``: the true model, the
paper's Table 6 model error, a badly wrong model and a rocking cradle, ISO classes
A–D, 30–100 km/h). A one-tyre model (the quarter-car) has nothing to compare: None.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hcobs.phone.quality import (
    FRONT_REAR_BAND_SIGMAS,
    FRONT_REAR_FRACTION_LIMIT,
    FRONT_REAR_IRI_RATIO_LIMIT,
)
from hcobs.recordings.quality import QualityWarning

__all__ = [
    "AGREEMENT_BAND_CYCLE_PER_M",
    "FrontRear",
    "front_rear_agreement",
]

#: Band of the correlation, cycle/m: the wavelengths of 1–20 m that carry the IRI
#: (the Golden Car's response peaks at 0.065 and 0.42 cycle/m at 80 km/h).
AGREEMENT_BAND_CYCLE_PER_M = (0.05, 1.0)

#: Runs shorter than this many wavelengths of the band's lower edge are not
#: band-passed (too short to hold the band).
_MIN_RUN_WAVELENGTHS = 2.0


@dataclass(frozen=True)
class FrontRear:
    """What :func:`front_rear_agreement` measured.

    Attributes
    ----------
    correlation : float
        Of the band-passed front and rear profiles (NaN: no run long enough).
    fraction_beyond : float
        Fraction of the common grid where the two differ by more than
        :data:`~hcobs.phone.quality.FRONT_REAR_BAND_SIGMAS` combined standard deviations.
    iri_ratio : float
        Front IRI over rear IRI on the common stretch (NaN if too short).
    common_m : float
        Length of road both tyres estimated, m.
    warning : QualityWarning or None
        ``front-rear-disagreement`` past a threshold.
    """

    correlation: float
    fraction_beyond: float
    iri_ratio: float
    common_m: float
    warning: QualityWarning | None

    def as_dict(self) -> dict:
        """JSON-ready numbers (NaN as None)."""

        def number(value: float) -> float | None:
            return None if math.isnan(value) else float(value)

        return {
            "front_rear_correlation": number(self.correlation),
            "front_rear_fraction_beyond": number(self.fraction_beyond),
            "front_rear_iri_ratio": number(self.iri_ratio),
            "front_rear_common_m": self.common_m,
        }


def _runs(mask: np.ndarray) -> list[slice]:
    """The contiguous runs of True in a boolean array."""
    padded = np.concatenate([[False], mask, [False]]).astype(np.int8)
    edges = np.flatnonzero(np.diff(padded))
    return [slice(int(a), int(b)) for a, b in zip(edges[::2], edges[1::2])]


def _dirichlet(m: np.ndarray, n: int, padded: int) -> np.ndarray:
    """``E(m) = Σ_{j<n} exp(2πi j m / padded)`` for integers ``m`` (``n`` where ``m ≡ 0``).

    ``exp(iπ (n-1) m / N) sin(π n m / N) / sin(π m / N)``, the angles reduced in
    integers first (no loss for large ``n m``).
    """
    m = (np.asarray(m, dtype=np.int64) + padded // 2) % padded - padded // 2  # |m| <= N/2
    period = 2 * padded
    out = np.full(m.shape, complex(n))
    nonzero = m != 0
    m = m[nonzero]
    angle = np.pi * (((n - 1) * m) % period) / padded
    size = np.sin(np.pi * ((n * m) % period) / padded) / np.sin(np.pi * m / padded)
    out[nonzero] = size * np.cos(angle) + 1j * (size * np.sin(angle))
    return out


#: At most this many polyphase components in :func:`_band_bins`.
_MAX_PHASES = 16


def _band_bins(values: np.ndarray, padded: int, inside: np.ndarray) -> np.ndarray:
    """``scipy.fft.rfft(values, padded)[inside]`` for bins well below Nyquist, computed from
    ``P`` transforms of ``padded / P`` points.

    The bins of the band lie below ``padded / P`` for ``P`` up to :data:`_MAX_PHASES`
    (1 cycle/m at a 0.05 m grid: ``P < 20``), so ``X_k = Σ_r ω^(-rk) Y_r(k)``, ``Y_r`` the
    transform of the polyphase component ``values[r::P]`` (``ω = exp(2πi / padded)``,
    Horner in ``r``): the same sums as one long transform, in transforms that fit the
    cache (~3x faster at 2^19 points).
    """
    from scipy import fft

    highest = int(inside[-1])
    phases = max(p for p in range(1, _MAX_PHASES + 1) if padded % p == 0 and p * highest < padded)
    size = padded // phases
    # row r holds values[r::phases], zero-padded to ``size``: each transform reads one
    # contiguous row (transforms along the columns of a (size, phases) grid took ~2x);
    # filled in place, only the padding zeroed
    full = values.size // phases  # components with a sample in every row
    components = np.empty((phases, size))
    components[:, :full] = values[: full * phases].reshape(full, phases).T
    components[:, full:] = 0.0
    tail = values[full * phases :]  # the last, partial row of the grid
    components[: tail.size, full] = tail
    spectra = fft.rfft(components, axis=-1)
    first, half = int(inside[0]), size // 2
    angle = -2.0 * np.pi * inside / padded
    twiddle = np.cos(angle) + 1j * np.sin(angle)
    # the bins are contiguous: those above size / 2 are conjugates of bins below it
    # (real input, Y(k) = conj(Y(size - k))), read backwards; their sum
    # Σ_r ω^(-rk) conj(Y_r) is the conjugate of Σ_r conj(ω^(-rk)) Y_r (exactly: IEEE
    # negation), so each part runs its Horner on the spectra as they are
    below = spectra[:, first : min(highest, half) + 1]
    above = spectra[:, size - highest : size - max(first, half + 1) + 1][:, ::-1]
    bins = np.empty(inside.size, dtype=complex)
    for part, rows, factor in (
        (slice(0, below.shape[1]), below, twiddle[: below.shape[1]]),
        (slice(below.shape[1], None), above, np.conj(twiddle[below.shape[1] :])),
    ):
        total = rows[phases - 1]
        for r in range(phases - 2, -1, -1):
            total = total * factor + rows[r]
        bins[part] = total
    bins[below.shape[1] :] = np.conj(bins[below.shape[1] :])
    return bins


def _band_moments(front_m: np.ndarray, rear_m: np.ndarray, dx_m: float) -> np.ndarray:
    """``Σa, Σb, Σa², Σb², Σab`` of one run's band-passed front ``a`` and rear ``b``.

    ``a`` is :func:`hcobs.roads.accuracy.band_limit` of the run with the 0/1 gain of
    :data:`AGREEMENT_BAND_CYCLE_PER_M` (mean removed, zero-padded to
    ``N = next_fast_len(2n)``): ``a_j = (2/N) Re U_j``, ``U_j = Σ_k w_k A_k ω^(jk)`` over
    the bins ``k`` in the band (``w`` 1/2 at DC and Nyquist, else 1). Its sums over
    ``j < n`` need no inverse transform of length ``N``: ``Σ_j U_j V_j`` and
    ``Σ_j U_j conj(V_j)`` are the convolution and correlation of the in-band bins
    (``2K`` of them, ~1/20 of ``N``) weighted by the sums ``E`` of :func:`_dirichlet`.
    """
    from scipy import fft

    low, high = AGREEMENT_BAND_CYCLE_PER_M
    n = front_m.size
    padded = fft.next_fast_len(2 * n, real=True)
    wavenumber = fft.rfftfreq(padded, dx_m)
    inside = np.flatnonzero((wavenumber >= low) & (wavenumber <= high))
    if not inside.size:
        return np.zeros(5)
    weight = np.where((inside == 0) | (2 * inside == padded), 0.5, 1.0)
    bins = [
        weight * _band_bins(values - values.mean(), padded, inside) for values in (front_m, rear_m)
    ]
    count, first = inside.size, int(inside[0])
    size = fft.next_fast_len(2 * count - 1)
    shifts = np.arange(2 * count - 1)
    table = _dirichlet(np.arange(2 * int(inside[-1]) + 1), n, padded)  # E(m), m >= 0
    lags = shifts - (count - 1)  # E(-m) = conj(E(m))
    plus = fft.ifft(table[2 * first + shifts], size)  # Σ_j U V
    minus = fft.ifft(np.where(lags < 0, np.conj(table[np.abs(lags)]), table[np.abs(lags)]), size)
    forward = [fft.fft(b, size) for b in bins]
    reversed_conj = [fft.fft(np.conj(b[::-1]), size) for b in bins]

    def product_sum(p: int, q: int) -> float:
        both = np.sum(forward[p] * reversed_conj[q] * minus + forward[p] * forward[q] * plus)
        return float(2.0 / padded**2 * both.real)

    at_bins = table[inside]
    sums = [2.0 / padded * float(np.sum(b * at_bins).real) for b in bins]
    return np.array([*sums, product_sum(0, 0), product_sum(1, 1), product_sum(0, 1)])


def _band_correlation(front_m, rear_m, runs, dx_m) -> float:
    """Correlation of the front and rear band-passed run by run and laid end to end
    (runs too short left out; NaN without one, or where either is constant)."""
    shortest = _MIN_RUN_WAVELENGTHS / (AGREEMENT_BAND_CYCLE_PER_M[0] * dx_m)
    kept = [run for run in runs if run.stop - run.start >= shortest]
    n = sum(run.stop - run.start for run in kept)
    if n < 2:
        return float("nan")
    moments = [_band_moments(front_m[run], rear_m[run], dx_m) for run in kept]
    sum_a, sum_b, sum_aa, sum_bb, sum_ab = np.sum(moments, axis=0)
    var_a, var_b = sum_aa - sum_a**2 / n, sum_bb - sum_b**2 / n
    if not (var_a > 0 and var_b > 0):
        return float("nan")
    return float(np.clip((sum_ab - sum_a * sum_b / n) / math.sqrt(var_a * var_b), -1.0, 1.0))


def _iri_ratio(distance_m, front_m, rear_m, runs) -> float:
    """Front over rear IRI: the length-weighted mean IRI of the runs long enough for one.

    The front and rear profiles of every run go through one filter pass
    (:func:`hcobs.roads.roughness.iri_many`).
    """
    from hcobs.roads.profile import Profile
    from hcobs.roads.roughness import IRI_INITIAL_LENGTH_M, iri_many

    kept = [distance_m[run] for run in runs]
    kept = [
        (run, x)
        for run, x in zip(runs, kept)
        if x.size >= 2 and x[-1] - x[0] >= 2 * IRI_INITIAL_LENGTH_M
    ]
    if not kept:
        return float("nan")
    profiles = [Profile(x, values[run]) for values in (front_m, rear_m) for run, x in kept]
    results = iri_many(profiles)
    for result in results:
        if isinstance(result, Exception):
            raise result
    lengths = np.array([x[-1] - x[0] for _, x in kept])
    sums = np.array([r.iri_m_per_km for r in results]).reshape(2, -1) @ lengths
    return float(sums[0] / sums[1]) if sums[1] > 0 else float("nan")


def _warning(correlation, fraction, ratio) -> QualityWarning | None:
    ratio_out = not math.isnan(ratio) and abs(math.log(ratio)) > math.log(
        FRONT_REAR_IRI_RATIO_LIMIT
    )
    if fraction <= FRONT_REAR_FRACTION_LIMIT and not ratio_out:
        return None
    return QualityWarning(
        "front-rear-disagreement",
        f"the front and rear tyres' profiles of the one wheel path differ beyond their "
        f"{FRONT_REAR_BAND_SIGMAS:g}-sigma posterior band on {100 * fraction:.0f} % of the road "
        f"(limit {100 * FRONT_REAR_FRACTION_LIMIT:.0f} %), IRI front/rear {ratio:.2f} (limit "
        f"{FRONT_REAR_IRI_RATIO_LIMIT:g}x), correlation {correlation:.2f} at "
        f"{AGREEMENT_BAND_CYCLE_PER_M[0]:g}-{AGREEMENT_BAND_CYCLE_PER_M[1]:g} cycle/m: "
        "the vehicle model or the mount is wrong",
    )


def front_rear_agreement(estimate) -> FrontRear | None:
    """Compare the two axles' estimates of the one wheel path where both exist.

    Parameters
    ----------
    estimate : hcobs.pipeline.estimate.ProfileEstimate
        Its tyres are on one road-distance grid (the rear tyre's estimate at a
        distance is the same road as the front's there); NaN where a tyre did not
        pass or a hole was left empty.

    Returns
    -------
    FrontRear or None
        None for a one-tyre model. With no common stretch, NaN numbers and no
        warning.

    Examples
    --------
    >>> from hcobs.pipeline.estimate import estimate_profile
    >>> from hcobs.roads import generate_iso8608
    >>> from hcobs.simulation.drive import simulate_drive
    >>> from hcobs.vehicles import preset
    >>> car = preset("table3")
    >>> road = generate_iso8608(length_m=400.0, road_class="C", seed=5).profile
    >>> drive = simulate_drive(car, road, speed_mps=10.0, noise_percent=10, seed=5)
    >>> agreement = front_rear_agreement(estimate_profile(drive.recording, car))
    >>> bool(agreement.correlation > 0.9), agreement.warning is None
    (True, True)
    """
    if len(estimate.axles) != 2:
        return None
    front, rear = estimate.tyre("front"), estimate.tyre("rear")
    std = np.hypot(front.std_m, rear.std_m)
    both = np.isfinite(front.profile_m) & np.isfinite(rear.profile_m) & np.isfinite(std)
    runs = _runs(both)
    if not runs:
        return FrontRear(float("nan"), float("nan"), float("nan"), 0.0, None)
    difference = np.abs(front.profile_m[both] - rear.profile_m[both])
    fraction = float(np.mean(difference > FRONT_REAR_BAND_SIGMAS * std[both]))
    correlation = _band_correlation(front.profile_m, rear.profile_m, runs, estimate.dx_m)
    ratio = _iri_ratio(estimate.distance_m, front.profile_m, rear.profile_m, runs)
    return FrontRear(
        correlation=correlation,
        fraction_beyond=fraction,
        iri_ratio=ratio,
        common_m=float(np.count_nonzero(both) * estimate.dx_m),
        warning=_warning(correlation, fraction, ratio),
    )
