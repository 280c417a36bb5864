"""The tyres of one wheel path: their road distances, names, and their combined estimate.

Every tyre of a vehicle runs on one wheel path, at ``vehicle.tyre_positions_m``
behind the front tyre. Distance is measured along that path from the position of
the **last** tyre at the first sample (0), which then moves with the GPS speed
(linear between fixes, held outside); a tyre ``p`` metres behind the front one is
``wheelbase − p`` ahead of the last. Each tyre's estimate in time is interpolated
linearly onto a common grid every ``dx_m``.

The *track* is the wheel path's profile: the one tyre's estimate for a model with
one tyre (the quarter-car), and for two axles (the pitch half-car) the two
estimates of the same elevation, made a wheelbase apart in time through different
dynamic paths, combined by their inverse posterior variances
(:func:`combine_tyres`). With model error their biases tend to have opposite signs
(a wrong ``Lf`` moves response from one axle to the other): Case 2 at 30 km/h,
Table 6 model, IRI error front 4.5 %, rear 7.7 %, track 3.0 %
(``python -m analysis.estimation_cases``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hcobs._validation import InputError
from hcobs.vehicles.base import VehicleModel

__all__ = [
    "AXLE_NAMES",
    "TyreEstimate",
    "combine_tyres",
    "fill_grid",
    "on_grid",
    "segments_on_grid",
    "track_estimate",
    "tyre_names",
    "tyres_on_grid",
]

#: Names of two axles on one wheel path, front first.
AXLE_NAMES = ("front", "rear")


@dataclass(frozen=True)
class TyreEstimate:
    """One tyre's profile estimate, in time and on the distance grid.

    Attributes
    ----------
    name : str
        ``front`` or ``rear`` for two axles; ``track`` for a model's only tyre.
    road_input : str
        The tyre's road input (and state) label, e.g. ``yf``.
    ahead_m : float
        How far the tyre runs ahead of the last tyre, m (the wheelbase for the
        front tyre, 0 for the last one).
    profile_m, std_m : ndarray of shape (n_grid,)
        Estimate and posterior standard deviation on the grid, m; NaN where the tyre
        did not pass.
    time_m, time_std_m : ndarray of shape (n_steps,)
        The same at each sample (the estimate of the ``road_input`` state).
    """

    name: str
    road_input: str
    ahead_m: float
    profile_m: np.ndarray
    std_m: np.ndarray
    time_m: np.ndarray
    time_std_m: np.ndarray


def tyre_names(vehicle: VehicleModel) -> tuple[str, ...]:
    """Report names of the tyres, in ``road_inputs`` order: ``front, rear`` or ``track``.

    A vehicle with one tyre has no axles to tell apart: that tyre's estimate *is*
    the wheel path's (``track``). Two tyres are named by position. hcobs estimates
    one wheel path on at most two axles.

    Examples
    --------
    >>> from hcobs.vehicles import golden_car, preset
    >>> tyre_names(preset("table3")), tyre_names(golden_car())
    (('front', 'rear'), ('track',))
    """
    positions = np.asarray(vehicle.tyre_positions_m, dtype=float)
    if positions.size == 1:
        return ("track",)
    if positions.size != len(AXLE_NAMES):
        raise InputError(
            f"vehicle must have one tyre or two axles on one wheel path, got "
            f"{positions.size} tyres ({', '.join(vehicle.road_inputs)})"
        )
    order = np.argsort(positions, kind="stable")
    names = [""] * positions.size
    for name, index in zip(AXLE_NAMES, order):
        names[int(index)] = name
    return tuple(names)


def on_grid(position_m: np.ndarray, values: np.ndarray, grid_m: np.ndarray) -> np.ndarray:
    """Linear interpolation of values at non-decreasing positions; NaN outside."""
    keep = np.concatenate([[True], np.diff(position_m) > 0])
    x, y = position_m[keep], values[keep]
    out = np.interp(grid_m, x, y)
    out[(grid_m < x[0]) | (grid_m > x[-1])] = np.nan
    return out


def combine_tyres(front_m, front_std_m, rear_m, rear_std_m) -> tuple[np.ndarray, np.ndarray]:
    """Inverse-variance combination of the two tyres' estimates of one wheel path.

    Where both are finite::

        w = σr² / (σf² + σr²),   track = w front + (1 − w) rear,
        σ_track = σf σr / sqrt(σf² + σr²)

    and where only one is finite, that one (NaN where neither is). The two errors
    are treated as independent. They are not exactly: the front value at a
    distance and the rear value there are estimated ``L/V`` apart, and their
    stationary posterior correlation ``[F^d P]_{yf,yr} / (σf σr)`` (``d`` the
    delay in samples, ``F`` the smoother gain; for the filter ``(I − KC)A`` in
    its place) is small — 0.018 smoothed / 0.002 filtered at 30 km/h, 0.07 /
    0.05 at 130 km/h for the Table 6 model at 1.8 m — so ``σ_track`` is
    optimistic by at most a few percent.

    Parameters
    ----------
    front_m, front_std_m, rear_m, rear_std_m : array_like of shape (n,)
        The estimates and their standard deviations (≥ 0) on one distance grid, m.
        A zero standard deviation takes that estimate alone (both zero: the mean).

    Returns
    -------
    track_m, track_std_m : ndarray of shape (n,)

    Examples
    --------
    >>> t, s = combine_tyres([1.0, 2.0, np.nan], [1.0, 1.0, np.nan],
    ...                      [3.0, np.nan, 5.0], [1.0, np.nan, 2.0])
    >>> t.tolist(), s.round(4).tolist()
    ([2.0, 2.0, 5.0], [0.7071, 1.0, 2.0])
    """
    arrays = [np.asarray(a, dtype=float) for a in (front_m, front_std_m, rear_m, rear_std_m)]
    names = ("front_m", "front_std_m", "rear_m", "rear_std_m")
    for name, a in zip(names, arrays):
        if a.shape != arrays[0].shape or a.ndim != 1:
            raise InputError(
                f"{name} must be 1-D with the shape of front_m "
                f"{arrays[0].shape}; got shape {a.shape}"
            )
    f, sf, r, sr = arrays
    if np.any(sf < 0) or np.any(sr < 0):
        raise InputError("front_std_m and rear_std_m must be >= 0")
    both = np.isfinite(f) & np.isfinite(sf) & np.isfinite(r) & np.isfinite(sr)
    only_f = np.isfinite(f) & ~both
    only_r = np.isfinite(r) & ~both
    vf = np.maximum(sf[both] ** 2, np.finfo(float).tiny)
    vr = np.maximum(sr[both] ** 2, np.finfo(float).tiny)
    w = vr / (vf + vr)
    track = np.full(f.shape, np.nan)
    std = np.full(f.shape, np.nan)
    track[both] = w * f[both] + (1.0 - w) * r[both]
    h = np.hypot(sf[both], sr[both])
    std[both] = sf[both] * sr[both] / np.where(h > 0, h, 1.0)
    track[only_f], std[only_f] = f[only_f], sf[only_f]
    track[only_r], std[only_r] = r[only_r], sr[only_r]
    return track, std


def tyres_on_grid(
    names: Sequence[str],
    road_inputs: Sequence[str],
    ahead_m: Sequence[float],
    travel_m: np.ndarray,
    mean: np.ndarray,
    std: np.ndarray,
    dx_m: float,
) -> tuple[np.ndarray, tuple[TyreEstimate, ...]]:
    """The distance grid and each tyre's estimate on it.

    ``travel_m`` is the last tyre's road distance at each sample; ``mean`` and
    ``std`` hold each tyre's estimate in time as columns, in ``names`` order.
    """
    return segments_on_grid(names, road_inputs, ahead_m, [travel_m], [mean], [std], dx_m)


def segments_on_grid(
    names: Sequence[str],
    road_inputs: Sequence[str],
    ahead_m: Sequence[float],
    travels_m: Sequence[np.ndarray],
    means: Sequence[np.ndarray],
    stds: Sequence[np.ndarray],
    dx_m: float,
) -> tuple[np.ndarray, tuple[TyreEstimate, ...]]:
    """One distance grid for several segments estimated apart, each tyre's estimate on it.

    Each segment ``k`` (in time order) has the last tyre's road distance
    ``travels_m[k]`` at its samples and each tyre's estimate in time as the columns
    of ``means[k]`` and ``stds[k]``. The grid runs every ``dx_m`` from 0 to the front
    tyre's last position; a tyre's values fill the grid where one of its segments
    passed (the first segment where two touch) and are NaN between them (holes,
    stops). The tyre's in-time values are the segments' concatenated.
    """
    total = travels_m[-1][-1] + max(ahead_m)
    grid = np.arange(0.0, total + 0.5 * dx_m, dx_m)
    tyres = []
    for i, (name, road_input, ahead) in enumerate(zip(names, road_inputs, ahead_m)):
        at_m = [travel + ahead for travel in travels_m]
        tyres.append(
            TyreEstimate(
                name=name,
                road_input=road_input,
                ahead_m=float(ahead),
                profile_m=fill_grid(grid, at_m, [mean[:, i] for mean in means]),
                std_m=fill_grid(grid, at_m, [sd[:, i] for sd in stds]),
                time_m=np.concatenate([mean[:, i] for mean in means]),
                time_std_m=np.concatenate([sd[:, i] for sd in stds]),
            )
        )
    return grid, tuple(tyres)


def fill_grid(grid_m: np.ndarray, at_m: Sequence[np.ndarray], values: Sequence[np.ndarray]):
    """One tyre's in-time values of several segments on the distance grid: each segment's
    interpolated (:func:`on_grid`) where no earlier segment has filled the grid; NaN where
    none passed. ``at_m[k]`` is the tyre's road distance at segment ``k``'s samples."""
    out = np.full(grid_m.shape, np.nan)
    for at, value in zip(at_m, values):
        free = np.isnan(out)
        out[free] = on_grid(at, value, grid_m)[free]
    return out


def track_estimate(tyres: Sequence[TyreEstimate]) -> tuple[np.ndarray, np.ndarray]:
    """The wheel path's estimate: the one tyre's, or both axles combined (:func:`combine_tyres`)."""
    if len(tyres) == 1:
        return tyres[0].profile_m, tyres[0].std_m
    front, rear = (next(t for t in tyres if t.name == name) for name in AXLE_NAMES)
    return combine_tyres(front.profile_m, front.std_m, rear.profile_m, rear.std_m)
