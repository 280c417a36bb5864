"""The tyres of one wheel path: their road distances, names, and their combined estimate.

Every tyre of a vehicle runs on one wheel path, at ``vehicle.tyre_positions_m``
behind the front tyre. Distance is measured along that path from the position of
the **last** tyre at the first sample (0), which then moves with the GPS speed
(linear between fixes, held outside); a tyre ``p`` metres behind the front one is
``wheelbase − p`` ahead of the last. Each tyre's estimate in time is placed on a
common grid every ``dx_m`` by :func:`fill_grid`:

- **Half a sample ahead.** The state at sample ``k`` estimates the road where the tyre
  is half a sample later, at ``(s_k + s_{k+1}) / 2`` (``s`` the tyre's distance at the
  samples; the last sample half its previous step ahead). The estimated profile at the
  tyre's own distance ``s_k`` is the road at ``s_k + v dt / 2``, measured by
  cross-correlating single drives with the true road (Table 3 half-car, class C,
  10 % noise, IRI band 1–30 m): 0.041 m at 30 km/h and 100 Hz (``v dt / 2`` = 0.042),
  0.083–0.086 at 60 km/h (0.083), 0.139–0.142 at 100 km/h (0.139), 0.041 at 60 km/h and
  200 Hz (0.042). The mechanism: the discrete model puts each step's road noise on the
  road states only (the block-diagonal process covariance of Eq. 22), so the model's
  vehicle feels a step's change of the road one step late, which the smoother
  resolves by placing the road half a step early.
- **Cubic between samples.** The profile (and every posterior draw) is interpolated by
  the interpolating cubic spline through the samples (:func:`on_grid` with
  ``cubic=True``), the standard deviation linearly. Linear interpolation of samples
  ``v dt`` apart acts as a low-pass at the IRI's wavelengths: the exact road sampled at
  100 Hz and read linearly loses 0.5 % of its 100 m IRI at 30 km/h, 1.65 % at 60 km/h
  and 3.8 % at 100 km/h (ISO 8608 roads, 3 seeds); the cubic spline −0.13 %, +0.03 %,
  +0.7 % (the remainder is the road's content beyond the samples' Nyquist wavelength
  ``2 v dt``, which no interpolation recovers).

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
    "state_positions_m",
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


def on_grid(
    position_m: np.ndarray, values: np.ndarray, grid_m: np.ndarray, *, cubic: bool = False
) -> np.ndarray:
    """Values at non-decreasing positions read at grid positions; NaN outside.

    Linear between the positions, or with ``cubic=True`` the interpolating cubic
    B-spline in the sample index (:func:`_cubic_in_index`; linear where fewer than four
    positions or a value is not finite). Repeated positions (a stop) keep their first
    value.
    """
    keep = np.concatenate([[True], np.diff(position_m) > 0])
    x, y = (position_m, values) if keep.all() else (position_m[keep], values[keep])
    inside = (grid_m >= x[0]) & (grid_m <= x[-1])
    if cubic and x.size >= 4 and np.all(np.isfinite(y)):
        out = np.full(grid_m.shape, np.nan)
        out[inside] = _cubic_in_index(y, np.interp(grid_m[inside], x, np.arange(x.size)))
        return out
    out = np.interp(grid_m, x, y)
    out[~inside] = np.nan
    return out


def _cubic_in_index(values: np.ndarray, index: np.ndarray) -> np.ndarray:
    """The interpolating cubic B-spline through ``values`` (at indices 0, 1, …) read at
    fractional ``index``; mirror ends.

    The samples of one segment are uniform in time, so a spline in the sample index is
    a cubic spline in time; the grid's fractional index comes linearly from distance
    (the speed changes little within a sample). It costs an IIR pre-filter
    (:func:`scipy.ndimage.spline_filter1d`) and one cubic per grid point, where a
    :class:`scipy.interpolate.CubicSpline` in distance solves a system and searches
    every point. The two differ by 8e-6 of a 1.3 m wave sampled every 8 cm at a speed
    varying by 5 %, and both lie within 9e-5 of the wave (away from the ends).
    """
    from scipy.ndimage import spline_filter1d

    c = np.pad(spline_filter1d(values, order=3, mode="mirror"), 1, mode="reflect")
    # Each interval's cubic in the power basis of t (a0 + a1 t + a2 t² + a3 t³), from the
    # B-spline weights ((1-t)³, 3t³-6t²+4, -3t³+3t²+3t+1, t³) / 6 of its four coefficients:
    # formed once per sample interval, then gathered and Horner per grid point, one
    # contiguous coefficient at a time (np.take: a gather several times faster than a[i]).
    c0, c1, c2, c3 = c[:-3], c[1:-2], c[2:-1], c[3:]
    i = np.minimum(index.astype(np.intp), values.size - 2)  # index >= 0: truncation floors
    t = index - i
    out = np.take((c3 - c0) / 6.0 + 0.5 * (c1 - c2), i)
    out *= t
    out += np.take(0.5 * (c0 + c2) - c1, i)
    out *= t
    out += np.take(0.5 * (c2 - c0), i)
    out *= t
    out += np.take((c0 + 4.0 * c1 + c2) / 6.0, i)
    return out


def state_positions_m(at_m: np.ndarray) -> np.ndarray:
    """Where the tyre states of consecutive samples estimate the road: half a sample ahead.

    ``at_m`` is the tyre's road distance at the samples; the result is
    ``(at[k] + at[k + 1]) / 2``, and for the last sample ``at[-1]`` plus half its
    previous step (the module docstring).

    Examples
    --------
    >>> state_positions_m(np.array([0.0, 1.0, 3.0])).tolist()
    [0.5, 2.0, 4.0]
    """
    at = np.asarray(at_m, dtype=float)
    if at.size < 2:
        return at.copy()
    half = 0.5 * np.diff(at)
    return at + np.concatenate([half, half[-1:]])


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
    finite_f, finite_r = np.isfinite(f), np.isfinite(r)
    both = finite_f & np.isfinite(sf) & finite_r & np.isfinite(sr)
    # the combination over the whole grid (both tyres pass nearly everywhere), then the
    # rows with only one tyre or none overwritten: no gathers of the rows with both
    with np.errstate(all="ignore"):  # (NaN rows: overwritten below)
        vf = np.maximum(sf * sf, np.finfo(float).tiny)
        vr = np.maximum(sr * sr, np.finfo(float).tiny)
        w = vr / (vf + vr)
        track = w * f
        track += (1.0 - w) * r
        h = np.hypot(sf, sr)
        std = sf * sr
        std /= np.where(h > 0, h, 1.0)
    if not both.all():
        only_f = finite_f & ~both
        only_r = finite_r & ~both
        neither = ~(both | only_f | only_r)
        track[only_f], std[only_f] = f[only_f], sf[only_f]
        track[only_r], std[only_r] = r[only_r], sr[only_r]
        track[neither], std[neither] = np.nan, np.nan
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
        profile, std = _fill_increasing_grid(
            grid, at_m, [mean[:, i] for mean in means], [sd[:, i] for sd in stds]
        )
        tyres.append(
            TyreEstimate(
                name=name,
                road_input=road_input,
                ahead_m=float(ahead),
                profile_m=profile,
                std_m=std,
                time_m=np.concatenate([mean[:, i] for mean in means]),
                time_std_m=np.concatenate([sd[:, i] for sd in stds]),
            )
        )
    return grid, tuple(tyres)


def fill_grid(
    grid_m: np.ndarray,
    at_m: Sequence[np.ndarray],
    values: Sequence[np.ndarray],
    *,
    cubic: bool = True,
):
    """One tyre's in-time values of several segments on the distance grid.

    ``at_m[k]`` is the tyre's road distance at segment ``k``'s samples; each value is
    placed where its state estimates the road (:func:`state_positions_m`, half a
    sample ahead) and the segment interpolated onto the grid (:func:`on_grid`: cubic by
    default, for profiles and their draws; ``cubic=False`` for standard deviations)
    where no earlier segment has filled it; NaN where none passed. The half sample
    between the tyre's first position and its first state's holds the first value, so
    a segment still covers the grid from where the tyre started.
    """
    out = None
    for at, value in zip(at_m, values):
        placed = state_positions_m(at)
        segment = on_grid(placed, value, grid_m, cubic=cubic)
        segment[(grid_m >= at[0]) & (grid_m < placed[0])] = value[0]
        if out is None:  # the first segment fills the grid as it is
            out = segment
        else:
            free = np.isnan(out)
            out[free] = segment[free]
    return np.full(grid_m.shape, np.nan) if out is None else out


def _fill_increasing_grid(grid_m, at_m, means, stds) -> tuple[np.ndarray, np.ndarray]:
    """:func:`fill_grid` of a tyre's profile (cubic) and standard deviation (linear) at
    once, on an increasing grid: each segment's placement (its samples' fractional index
    at the grid points it covers, a slice of the grid) is found once for both."""
    profile = np.full(grid_m.shape, np.nan)
    std = np.full(grid_m.shape, np.nan)
    for k, (at, mean, sd) in enumerate(zip(at_m, means, stds)):
        placed = state_positions_m(at)
        keep = np.concatenate([[True], np.diff(placed) > 0])
        if not keep.all():  # a stop: repeated positions keep their first value
            placed, mean, sd = placed[keep], mean[keep], sd[keep]
        start, lo, hi = np.searchsorted(grid_m, [at[0], placed[0], placed[-1]], side="left")
        hi += np.searchsorted(grid_m[hi:], placed[-1], side="right")
        index = np.interp(grid_m[lo:hi], placed, np.arange(placed.size))
        if placed.size >= 4 and np.all(np.isfinite(mean)):
            profile_part = _cubic_in_index(mean, index)
        else:
            profile_part = np.interp(grid_m[lo:hi], placed, mean)
        std_part = _linear_in_index(sd, index, grid_m[lo:hi], placed)
        for out, part, first in ((profile, profile_part, mean[0]), (std, std_part, sd[0])):
            if k == 0:  # the first segment fills the grid as it is
                out[start:lo], out[lo:hi] = first, part
                continue
            segment = np.full(grid_m.shape, np.nan)
            segment[start:lo], segment[lo:hi] = first, part
            free = np.isnan(out)
            out[free] = segment[free]
    return profile, std


def _linear_in_index(values, index, grid_m, position_m) -> np.ndarray:
    """Linear interpolation of ``values`` at ``position_m`` read at ``grid_m``, whose
    fractional index among the positions is ``index``: np.interp's values (to rounding,
    ~1e-16 of the values) without its search; np.interp itself if a value is not finite."""
    if values.size < 2 or not np.all(np.isfinite(values)):
        return np.interp(grid_m, position_m, values)
    i = np.minimum(index.astype(np.intp), values.size - 2)
    out = np.take(values, i)
    out += (index - i) * (np.take(values, i + 1) - out)
    return out


def track_estimate(tyres: Sequence[TyreEstimate]) -> tuple[np.ndarray, np.ndarray]:
    """The wheel path's estimate: the one tyre's, or both axles combined (:func:`combine_tyres`)."""
    if len(tyres) == 1:
        return tyres[0].profile_m, tyres[0].std_m
    front, rear = (next(t for t in tyres if t.name == name) for name in AXLE_NAMES)
    return combine_tyres(front.profile_m, front.std_m, rear.profile_m, rear.std_m)
