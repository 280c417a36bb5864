"""Road profiles: the :class:`Profile` type and the conversions between space and time.

Conventions: distances and elevations in metres, spatial frequencies
(wavenumbers) ``n`` in cycle/m, speeds in m/s. Every function validates its
input once and raises :class:`hcobs.InputError` for bad values. ISO 8608 roads
are in :mod:`hcobs.roads.iso8608`, humps in :mod:`hcobs.roads.humps` and the
displacement PSD in :mod:`hcobs.roads.psd`.

References
----------
Zhao, Nagayama & Xue, J. Sound Vib. 457 (2019) 92–117, Eq. 56–57 and Table 7;
``docs/method.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from hcobs._validation import (
    InputError,
    as_finite_array,
    check_choice,
    check_finite,
    check_positive,
)
from hcobs.constants import DEFAULT_DT_S, HIGHPASS_CUTOFF_HZ

__all__ = [
    "UNIFORM_RTOL",
    "EstimableBand",
    "Profile",
    "distance_to_time",
    "elevation_at_times",
    "estimable_band",
    "frequency_to_wavenumber",
    "time_to_distance",
    "wavenumber_to_frequency",
]

#: A profile is uniform when every distance lies within this fraction of the
#: mean spacing of ``x0 + i * spacing`` (absorbs the rounding of printed distances).
UNIFORM_RTOL = 0.01

_RESAMPLE_METHODS = ("linear", "cubic")


@dataclass(frozen=True, eq=False)
class Profile:
    """A longitudinal road profile: elevation (m) against distance (m).

    The spacing may be uniform or irregular; the distance must be finite and
    strictly increasing, with at least two samples. The arrays are stored as
    read-only float copies.

    Parameters
    ----------
    distance_m : array_like of shape (n_samples,)
        Distance along the road, m, strictly increasing.
    elevation_m : array_like of shape (n_samples,)
        Elevation, m.

    Raises
    ------
    InputError
        Non-finite values, mismatched lengths, fewer than two samples, or a
        distance that is not strictly increasing.

    Examples
    --------
    >>> p = Profile([0.0, 0.25, 0.5, 0.75], [0.0, 0.001, 0.0, -0.001])
    >>> p.is_uniform, p.spacing_m, p.length_m
    (True, 0.25, 0.75)
    >>> p.resample(0.125).n_samples
    7
    """

    distance_m: np.ndarray
    elevation_m: np.ndarray

    def __post_init__(self):
        x = as_finite_array("distance_m", self.distance_m, ndim=1)
        y = as_finite_array("elevation_m", self.elevation_m, ndim=1)
        if x.shape != y.shape:
            raise InputError(
                f"distance_m and elevation_m must have the same length, got {x.size} and {y.size}"
            )
        if x.size < 2:
            raise InputError(f"a profile needs at least 2 samples, got {x.size}")
        steps = np.diff(x)
        if not np.all(steps > 0):
            i = int(np.argmax(steps <= 0))
            raise InputError(
                "distance_m must be strictly increasing, got "
                f"{float(x[i])!r} then {float(x[i + 1])!r} at samples {i} and {i + 1}"
            )
        x = x.copy()
        y = y.copy()
        x.flags.writeable = False
        y.flags.writeable = False
        object.__setattr__(self, "distance_m", x)
        object.__setattr__(self, "elevation_m", y)

    @classmethod
    def from_uniform(cls, elevation_m, *, dx_m: float, start_m: float = 0.0) -> Profile:
        """Build a uniform profile from elevations sampled every ``dx_m`` from ``start_m``.

        Examples
        --------
        >>> Profile.from_uniform([0.0, 0.01, 0.0], dx_m=0.5, start_m=10.0).distance_m
        array([10. , 10.5, 11. ])
        """
        dx = check_positive("dx_m", dx_m)
        start = check_finite("start_m", start_m)
        y = as_finite_array("elevation_m", elevation_m, ndim=1)
        return cls(start + dx * np.arange(y.size), y)

    @property
    def n_samples(self) -> int:
        """Number of samples."""
        return int(self.distance_m.size)

    @property
    def length_m(self) -> float:
        """Distance from the first to the last sample, m."""
        return float(self.distance_m[-1] - self.distance_m[0])

    @cached_property
    def is_uniform(self) -> bool:
        """True if every sample lies within ``UNIFORM_RTOL`` spacings of a uniform grid."""
        x = self.distance_m
        mean = self.length_m / (x.size - 1)
        grid = x[0] + mean * np.arange(x.size)
        return bool(np.max(np.abs(x - grid)) <= UNIFORM_RTOL * mean)

    @property
    def spacing_m(self) -> float:
        """The sample spacing of a uniform profile, m (the mean spacing).

        Raises
        ------
        InputError
            If the profile is irregular (use :meth:`resample` first).
        """
        if not self.is_uniform:
            steps = np.diff(self.distance_m)
            raise InputError(
                "spacing_m is defined only for a uniform profile, got spacings from "
                f"{steps.min():.6g} to {steps.max():.6g} m (resample it first)"
            )
        return self.length_m / (self.n_samples - 1)

    def resample(self, dx_m: float, *, method: str = "linear", start_m=None) -> Profile:
        """Interpolate onto a uniform grid ``start_m + k dx_m`` inside the profile.

        Parameters
        ----------
        dx_m : float
            New spacing, m.
        method : {"linear", "cubic"}
            ``"linear"``: piecewise-linear interpolation (``numpy.interp``);
            ``"cubic"``: not-a-knot cubic spline (``scipy.interpolate.CubicSpline``).
        start_m : float, optional
            First grid point; default the first distance of the profile. The grid
            stops at the last point not beyond the end of the profile.

        Returns
        -------
        Profile
        """
        dx = check_positive("dx_m", dx_m)
        check_choice("method", method, _RESAMPLE_METHODS)
        x = self.distance_m
        start = float(x[0]) if start_m is None else check_finite("start_m", start_m)
        if not x[0] <= start < x[-1]:
            raise InputError(f"start_m must lie in [{x[0]}, {x[-1]}) m, got {start!r}")
        count = math.floor((x[-1] - start) / dx * (1 + 1e-12) + 1e-9) + 1
        if count < 2:
            raise InputError(
                f"dx_m must be at most the remaining length {x[-1] - start:.6g} m, got {dx!r}"
            )
        grid = start + dx * np.arange(count)
        grid[-1] = min(grid[-1], x[-1])
        if method == "linear":
            values = np.interp(grid, x, self.elevation_m)
        else:
            from scipy.interpolate import CubicSpline

            values = CubicSpline(x, self.elevation_m)(grid)
        return Profile(grid, values)


def _speed_array(name, speed, shape):
    v = as_finite_array(name, speed)
    if v.ndim == 0:
        v = np.full(shape, float(v))
    elif v.shape != shape:
        raise InputError(f"{name} must be a scalar or have shape {shape}, got {v.shape}")
    if np.any(v <= 0):
        raise InputError(f"{name} must be positive, got minimum {v.min()!r}")
    return v


def time_to_distance(time_s, speed_m_s, *, start_m: float = 0.0) -> np.ndarray:
    """Distance travelled at each time, ``x(t) = x0 + ∫ V dt`` (Eq. 57: dx = V dt).

    Parameters
    ----------
    time_s : array_like of shape (n_steps,)
        Strictly increasing times, s.
    speed_m_s : float or array_like of shape (n_steps,)
        Constant speed, or the speed at each time (integrated by the trapezoid
        rule, exact for a speed linear between the samples), m/s.
    start_m : float
        Distance at ``time_s[0]``, m.

    Returns
    -------
    ndarray of shape (n_steps,)
        Distance, m.

    Examples
    --------
    >>> time_to_distance([0.0, 1.0, 2.0], [10.0, 12.0, 14.0])
    array([ 0., 11., 24.])
    """
    t = as_finite_array("time_s", time_s, ndim=1)
    if t.size and np.any(np.diff(t) <= 0):
        raise InputError("time_s must be strictly increasing")
    v = _speed_array("speed_m_s", speed_m_s, t.shape)
    start = check_finite("start_m", start_m)
    steps = 0.5 * (v[1:] + v[:-1]) * np.diff(t)
    return start + np.concatenate(([0.0], np.cumsum(steps)))


def distance_to_time(distance_m, speed_m_s, *, start_s: float = 0.0) -> np.ndarray:
    """Time of passage at each distance, ``t(x) = t0 + ∫ dx / V`` (Eq. 57).

    Parameters
    ----------
    distance_m : array_like of shape (n_samples,)
        Strictly increasing distances, m.
    speed_m_s : float or array_like of shape (n_samples,)
        Constant speed, or the speed at each distance (``1/V`` integrated by the
        trapezoid rule), m/s.
    start_s : float
        Time at ``distance_m[0]``, s.

    Returns
    -------
    ndarray of shape (n_samples,)
        Time, s.

    Examples
    --------
    >>> distance_to_time([0.0, 5.0, 10.0], 5.0)
    array([0., 1., 2.])
    """
    x = as_finite_array("distance_m", distance_m, ndim=1)
    if x.size and np.any(np.diff(x) <= 0):
        raise InputError("distance_m must be strictly increasing")
    v = _speed_array("speed_m_s", speed_m_s, x.shape)
    start = check_finite("start_s", start_s)
    steps = 0.5 * (1.0 / v[1:] + 1.0 / v[:-1]) * np.diff(x)
    return start + np.concatenate(([0.0], np.cumsum(steps)))


def elevation_at_times(profile: Profile, time_s, speed_m_s, *, start_m=None) -> np.ndarray:
    """Elevation met by a wheel at each time when driving ``profile`` (linear interpolation).

    Parameters
    ----------
    profile : Profile
    time_s : array_like of shape (n_steps,)
        Strictly increasing times, s.
    speed_m_s : float or array_like of shape (n_steps,)
        Speed, m/s (see :func:`time_to_distance`).
    start_m : float, optional
        Position at ``time_s[0]``; default the start of the profile.

    Returns
    -------
    ndarray of shape (n_steps,)
        Elevation, m.

    Raises
    ------
    InputError
        If the drive leaves the profile.

    Examples
    --------
    >>> p = Profile([0.0, 10.0], [0.0, 1.0])
    >>> elevation_at_times(p, [0.0, 0.5, 1.0], 10.0)
    array([0. , 0.5, 1. ])
    """
    start = float(profile.distance_m[0]) if start_m is None else check_finite("start_m", start_m)
    x = time_to_distance(time_s, speed_m_s, start_m=start)
    lo, hi = profile.distance_m[0], profile.distance_m[-1]
    if x.size and (x[0] < lo or x[-1] > hi * (1 + 1e-12) + 1e-12):
        raise InputError(
            f"the drive covers {x[0]:.6g}..{x[-1]:.6g} m, outside the profile {lo:.6g}..{hi:.6g} m"
        )
    return np.interp(x, profile.distance_m, profile.elevation_m)


def wavenumber_to_frequency(wavenumber_cycle_per_m, speed_m_s):
    """Temporal frequency ``f = n V`` (Hz) of a spatial frequency n (cycle/m), Eq. 56.

    Examples
    --------
    >>> wavenumber_to_frequency(0.5, 20.0)
    10.0
    """
    v = check_positive("speed_m_s", speed_m_s)
    n = as_finite_array("wavenumber_cycle_per_m", wavenumber_cycle_per_m)
    out = n * v
    return float(out) if out.ndim == 0 else out


def frequency_to_wavenumber(frequency_hz, speed_m_s):
    """Spatial frequency ``n = f / V`` (cycle/m) of a temporal frequency f (Hz), Eq. 56.

    Examples
    --------
    >>> frequency_to_wavenumber(10.0, 20.0)
    0.5
    """
    v = check_positive("speed_m_s", speed_m_s)
    f = as_finite_array("frequency_hz", frequency_hz)
    out = f / v
    return float(out) if out.ndim == 0 else out


@dataclass(frozen=True)
class EstimableBand:
    """Band of spatial frequencies a phone survey can estimate at a speed (Table 7)."""

    speed_m_s: float
    lower_cycle_per_m: float
    upper_cycle_per_m: float


def estimable_band(
    speed_m_s: float,
    *,
    nyquist_hz: float = 0.5 / DEFAULT_DT_S,
    highpass_hz: float = HIGHPASS_CUTOFF_HZ,
) -> EstimableBand:
    """Estimable band at a speed: ``lower = f_hp / V``, ``upper = f_Nyquist / V`` (Table 7).

    The defaults are the Nyquist frequency of the default sampling interval
    (:data:`hcobs.constants.DEFAULT_DT_S`, 50 Hz) and the preparation's high-pass
    (:data:`hcobs.constants.HIGHPASS_CUTOFF_HZ`, 0.15 Hz).

    Examples
    --------
    >>> band = estimable_band(100 / 3.6)
    >>> round(band.upper_cycle_per_m, 2), round(band.lower_cycle_per_m, 4)
    (1.8, 0.0054)
    """
    v = check_positive("speed_m_s", speed_m_s)
    fn = check_positive("nyquist_hz", nyquist_hz)
    fh = check_positive("highpass_hz", highpass_hz)
    return EstimableBand(v, fh / v, fn / v)
