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


def _band_passed(front_m, rear_m, runs, dx_m):
    """Front and rear band-passed run by run, concatenated (runs too short left out)."""
    from hcobs.roads.accuracy import band_limit

    low, high = AGREEMENT_BAND_CYCLE_PER_M

    def gain(n):
        return ((n >= low) & (n <= high)).astype(float)

    shortest = _MIN_RUN_WAVELENGTHS / (low * dx_m)
    kept = [run for run in runs if run.stop - run.start >= shortest]
    if not kept:
        return np.zeros(0), np.zeros(0)
    front = np.concatenate([band_limit(front_m[run], dx_m, gain) for run in kept])
    rear = np.concatenate([band_limit(rear_m[run], dx_m, gain) for run in kept])
    return front, rear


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
    passed_front, passed_rear = _band_passed(front.profile_m, rear.profile_m, runs, estimate.dx_m)
    varies = passed_front.size > 1 and np.std(passed_front) > 0 and np.std(passed_rear) > 0
    correlation = float(np.corrcoef(passed_front, passed_rear)[0, 1]) if varies else float("nan")
    ratio = _iri_ratio(estimate.distance_m, front.profile_m, rear.profile_m, runs)
    return FrontRear(
        correlation=correlation,
        fraction_beyond=fraction,
        iri_ratio=ratio,
        common_m=float(np.count_nonzero(both) * estimate.dx_m),
        warning=_warning(correlation, fraction, ratio),
    )
