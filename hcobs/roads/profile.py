"""Road profiles: the :class:`Profile` type, ISO 8608 roads, humps, space <-> time, PSD.

Conventions: distances and elevations in metres, spatial frequencies
(wavenumbers) ``n`` in cycle/m, displacement PSDs one-sided in m³
(m² per cycle/m). Every function validates its input once and raises
:class:`hcobs.InputError` for bad values.

References
----------
Zhao, Nagayama & Xue, J. Sound Vib. 457 (2019) 92–117, Eq. 53–57 and Table 7.
ISO 8608:2016, Mechanical vibration — Road surface profiles — Reporting of
measured data.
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

__all__ = [
    "ISO8608_CLASSES",
    "ISO8608_N0",
    "UNIFORM_RTOL",
    "EstimableBand",
    "ISO8608Road",
    "PSDResult",
    "Profile",
    "add_hump",
    "classify",
    "distance_to_time",
    "elevation_at_times",
    "estimable_band",
    "frequency_to_wavenumber",
    "generate_iso8608",
    "hump",
    "hump_elevation",
    "iso8608_gd_n0",
    "iso8608_psd",
    "plot_psd",
    "profile_psd",
    "time_to_distance",
    "wavenumber_to_frequency",
]

#: ISO 8608 road classes, smoothest first.
ISO8608_CLASSES = "ABCDEFGH"
#: ISO 8608 reference spatial frequency n0, cycle/m.
ISO8608_N0 = 0.1
#: A profile is uniform when every distance lies within this fraction of the
#: mean spacing of ``x0 + i * spacing`` (absorbs the rounding of printed distances).
UNIFORM_RTOL = 0.01

_HUMP_SHAPES = ("half-sine", "trapezoid", "circular")
_RESAMPLE_METHODS = ("linear", "cubic")


# --------------------------------------------------------------------------- Profile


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


# ---------------------------------------------------------------------- space <-> time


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
    speed_m_s: float, *, nyquist_hz: float = 50.0, highpass_hz: float = 0.15
) -> EstimableBand:
    """Estimable band at a speed: ``lower = f_hp / V``, ``upper = f_Nyquist / V`` (Table 7).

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


# ------------------------------------------------------------------------- ISO 8608


def iso8608_gd_n0(road_class: str) -> float:
    """Geometric-mean displacement PSD ``Gd(n0)`` of an ISO 8608 class, m³.

    Class A is 16·10⁻⁶ m³ at n0 = 0.1 cycle/m and each class is 4 times the
    previous one: ``Gd(n0) = 16e-6 · 4^k`` for class index k (A = 0 ... H = 7).
    The class bounds are a factor 2 either side (the upper bound of A is 32e-6).

    Examples
    --------
    >>> iso8608_gd_n0("A"), iso8608_gd_n0("C")
    (1.6e-05, 0.000256)
    """
    if not isinstance(road_class, str) or road_class.upper() not in ISO8608_CLASSES:
        raise InputError(
            f"road_class must be one of {', '.join(ISO8608_CLASSES)}; got {road_class!r}"
        )
    return 16e-6 * 4.0 ** ISO8608_CLASSES.index(road_class.upper())


def iso8608_psd(
    wavenumber_cycle_per_m, *, gd_n0_m3: float, waviness: float = 2.0, n0: float = ISO8608_N0
):
    """ISO 8608 displacement PSD ``Gd(n) = Gd(n0) (n / n0)^(-w)`` (Eq. 54), m³.

    Examples
    --------
    >>> iso8608_psd(0.2, gd_n0_m3=256e-6)
    6.4e-05
    """
    g = check_positive("gd_n0_m3", gd_n0_m3)
    w = check_finite("waviness", waviness)
    ref = check_positive("n0", n0)
    n = as_finite_array("wavenumber_cycle_per_m", wavenumber_cycle_per_m)
    if np.any(n <= 0):
        raise InputError("wavenumber_cycle_per_m must be positive")
    out = g * (n / ref) ** (-w)
    return float(out) if out.ndim == 0 else out


def classify(gd_n0_m3: float) -> str:
    """ISO 8608 class of a displacement PSD level ``Gd(n0)`` (m³).

    Class k covers ``[Gd_k / 2, 2 Gd_k)``; below the A band is A, above the H band is H.

    Examples
    --------
    >>> classify(256e-6), classify(31e-6), classify(33e-6)
    ('C', 'A', 'B')
    """
    g = check_positive("gd_n0_m3", gd_n0_m3)
    k = math.floor(math.log(g / 16e-6, 4.0) + 0.5)
    return ISO8608_CLASSES[min(max(k, 0), len(ISO8608_CLASSES) - 1)]


@dataclass(frozen=True, eq=False)
class ISO8608Road:
    """A generated ISO 8608 road and everything needed to reproduce it.

    Attributes
    ----------
    profile : Profile
    road_class : str or None
        The ISO class used, or None for a custom ``Gd(n0)``.
    gd_n0_m3, waviness, n0_cycle_per_m : float
        The target PSD ``Gd(n) = Gd(n0) (n/n0)^-w``.
    delta_n_cycle_per_m : float
        Harmonic spacing Δn = 1 / length.
    n_harmonics : int
        Number of non-zero harmonics (inside the band).
    min_wavenumber_cycle_per_m, max_wavenumber_cycle_per_m : float
        Band actually generated.
    seed : int or None
        Seed (entropy) that reproduces the road, or None if a Generator was given.
    method : str
        ``"fft"`` or ``"sum"``.
    """

    profile: Profile
    road_class: str | None
    gd_n0_m3: float
    waviness: float
    n0_cycle_per_m: float
    delta_n_cycle_per_m: float
    n_harmonics: int
    min_wavenumber_cycle_per_m: float
    max_wavenumber_cycle_per_m: float
    seed: int | None
    method: str

    def describe(self) -> str:
        """One line stating the class, the PSD level and the band."""
        name = f"class {self.road_class}" if self.road_class else "custom"
        seed = "" if self.seed is None else f", seed {self.seed}"
        return (
            f"ISO 8608 {name}: Gd(n0)={self.gd_n0_m3:.4g} m^3 at n0={self.n0_cycle_per_m:g} "
            f"cycle/m, w={self.waviness:g}, {self.n_harmonics} harmonics "
            f"{self.min_wavenumber_cycle_per_m:.4g}-{self.max_wavenumber_cycle_per_m:.4g} "
            f"cycle/m{seed}"
        )


def generate_iso8608(
    *,
    length_m: float,
    dx_m: float = 0.05,
    road_class: str | None = None,
    gd_n0_m3: float | None = None,
    waviness: float = 2.0,
    n0: float = ISO8608_N0,
    min_wavenumber_cycle_per_m: float | None = None,
    max_wavenumber_cycle_per_m: float | None = None,
    seed=None,
    start_m: float = 0.0,
    method: str = "fft",
) -> ISO8608Road:
    """Generate a random ISO 8608 road profile as a sum of harmonics (Eq. 53–54).

    .. math::

        h(x) = \\sum_{i=1}^{D} \\sqrt{2 G_d(n_i) \\Delta n}\\, \\cos(2 \\pi n_i x + \\varphi_i),
        \\qquad G_d(n) = G_d(n_0) (n / n_0)^{-w}

    with ``n_i = i Δn``, ``Δn = 1 / length_m`` and ``D = floor(n_Nyquist / Δn)``,
    ``n_Nyquist = 1 / (2 dx_m)`` (SPEC section 6: the paper's printed D = 10 000
    would exceed the Nyquist frequency of dx = 0.05 m; here D = 5 000 for 500 m).
    Phases φ_i are uniform on [0, 2π), drawn for all D harmonics whatever the band,
    so a band-limited road shares its phases with the full-band road of the same
    seed. Harmonics outside the band are left out.

    With ``method="fft"`` the samples ``x_k = start + k dx`` (k = 0..M, M = length/dx)
    are one inverse real FFT of length M: ``2π n_i x_k = 2π i k / M`` exactly, so the
    result equals the harmonic sum (``method="sum"``, a direct evaluation kept as
    the reference) to rounding error, in O(M log M) instead of O(M D).

    Parameters
    ----------
    length_m : float
        Road length, m; must be a whole number of ``dx_m``.
    dx_m : float
        Sample spacing, m (default 0.05 m, the paper's).
    road_class : str, optional
        ISO class A–H; default ``"C"`` unless ``gd_n0_m3`` is given.
    gd_n0_m3 : float, optional
        Custom PSD level at n0, m³ (excludes ``road_class``).
    waviness : float
        Exponent w (2 in ISO 8608).
    n0 : float
        Reference spatial frequency, cycle/m.
    min_wavenumber_cycle_per_m, max_wavenumber_cycle_per_m : float, optional
        Band limits (default: Δn up to the Nyquist frequency).
    seed : int, numpy.random.Generator or None
        Randomness; None draws fresh entropy and records it in the result.
    start_m : float
        Distance of the first sample, m.
    method : {"fft", "sum"}

    Returns
    -------
    ISO8608Road
        The profile (M + 1 samples) with the class, level, band and seed used.

    Examples
    --------
    >>> road = generate_iso8608(length_m=500.0, seed=1)
    >>> road.road_class, road.n_harmonics, road.profile.n_samples
    ('C', 5000, 10001)
    >>> road.describe()[:40]
    'ISO 8608 class C: Gd(n0)=0.000256 m^3 at'
    """
    length = check_positive("length_m", length_m)
    dx = check_positive("dx_m", dx_m)
    w = check_finite("waviness", waviness)
    ref = check_positive("n0", n0)
    start = check_finite("start_m", start_m)
    check_choice("method", method, ("fft", "sum"))
    if road_class is not None and gd_n0_m3 is not None:
        raise InputError("give road_class or gd_n0_m3, not both")
    if gd_n0_m3 is None:
        road_class = "C" if road_class is None else road_class
        level = iso8608_gd_n0(road_class)
        road_class = road_class.upper()
    else:
        level = check_positive("gd_n0_m3", gd_n0_m3)
    ratio = length / dx
    m = round(ratio)
    if m < 2 or abs(ratio - m) > 1e-9 * max(ratio, 1.0):
        raise InputError(
            f"length_m must be a whole number (>= 2) of dx_m = {dx:g} m, got {length:g} m"
        )
    dn = 1.0 / length
    d_full = m // 2
    lo = (
        dn
        if min_wavenumber_cycle_per_m is None
        else check_positive("min_wavenumber_cycle_per_m", min_wavenumber_cycle_per_m)
    )
    nyquist = 0.5 / dx
    hi = (
        nyquist
        if max_wavenumber_cycle_per_m is None
        else check_positive("max_wavenumber_cycle_per_m", max_wavenumber_cycle_per_m)
    )
    if lo > hi:
        raise InputError(
            "min_wavenumber_cycle_per_m must not exceed max_wavenumber_cycle_per_m, "
            f"got {lo:g} > {hi:g}"
        )

    if isinstance(seed, np.random.Generator):
        rng, recorded = seed, None
    else:
        if seed is None:
            recorded = int(np.random.SeedSequence().entropy)
        else:
            if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
                raise InputError(
                    f"seed must be a non-negative integer or a Generator, got {seed!r}"
                )
            recorded = int(seed)
        rng = np.random.default_rng(recorded)
    phases = rng.uniform(0.0, 2.0 * np.pi, size=d_full)

    index = np.arange(1, d_full + 1)
    n = index * dn
    tol = 1e-9 * dn
    keep = (n >= lo - tol) & (n <= hi + tol)
    amplitude = np.where(keep, np.sqrt(2.0 * level * (n / ref) ** (-w) * dn), 0.0)
    if not np.any(keep):
        raise InputError(
            f"the band {lo:g}-{hi:g} cycle/m contains no harmonic of spacing {dn:g} cycle/m"
        )

    k = np.arange(m + 1)
    if method == "fft":
        spectrum = np.zeros(m // 2 + 1, dtype=complex)
        regular = index < m / 2  # the Nyquist harmonic (M even) is added separately
        spectrum[index[regular]] = 0.5 * m * amplitude[regular] * np.exp(1j * phases[regular])
        periodic = np.fft.irfft(spectrum, n=m)
        if m % 2 == 0 and d_full == m // 2:
            periodic += amplitude[-1] * np.cos(phases[-1]) * np.where(np.arange(m) % 2, -1.0, 1.0)
        elevation = np.concatenate((periodic, periodic[:1]))
    else:
        x_rel = k * dx
        elevation = np.zeros(m + 1)
        chunk = max(1, 2_000_000 // (m + 1))
        active = np.flatnonzero(keep)
        for first in range(0, active.size, chunk):
            sel = active[first : first + chunk]
            arg = 2.0 * np.pi * np.outer(n[sel], x_rel) + phases[sel, None]
            elevation += amplitude[sel] @ np.cos(arg)

    return ISO8608Road(
        profile=Profile(start + dx * k, elevation),
        road_class=road_class if gd_n0_m3 is None else None,
        gd_n0_m3=level,
        waviness=w,
        n0_cycle_per_m=ref,
        delta_n_cycle_per_m=dn,
        n_harmonics=int(np.count_nonzero(keep)),
        min_wavenumber_cycle_per_m=float(n[keep][0]),
        max_wavenumber_cycle_per_m=float(n[keep][-1]),
        seed=recorded,
        method=method,
    )


# --------------------------------------------------------------------------- humps


def hump_elevation(
    distance_m,
    *,
    shape: str = "half-sine",
    length_m: float = 0.30,
    height_m: float = 0.05,
    start_m: float = 0.0,
    ramp_length_m: float | None = None,
) -> np.ndarray:
    """Elevation of a single hump at the given distances (zero outside it), m.

    With ``s = x - start_m`` in [0, ℓ] (ℓ = ``length_m``, h = ``height_m``):

    - ``"half-sine"``: ``h sin(π s / ℓ)``;
    - ``"trapezoid"``: ``h min(1, s / r, (ℓ - s) / r)``, ramps of length r
      (``ramp_length_m``, default ℓ / 4);
    - ``"circular"``: circular segment of chord ℓ and height h (needs h ≤ ℓ/2),
      radius ``R = (ℓ²/4 + h²) / (2h)``: ``sqrt(R² - (s - ℓ/2)²) - (R - h)``.

    Examples
    --------
    >>> hump_elevation([0.0, 0.075, 0.15, 0.3], length_m=0.3, height_m=0.05).round(6)
    array([0.      , 0.035355, 0.05    , 0.      ])
    """
    x = as_finite_array("distance_m", distance_m)
    check_choice("shape", shape, _HUMP_SHAPES)
    ell = check_positive("length_m", length_m)
    h = check_finite("height_m", height_m)
    start = check_finite("start_m", start_m)
    s = x - start
    inside = (s >= 0) & (s <= ell)
    out = np.zeros_like(x)
    si = s[inside]
    if shape == "half-sine":
        out[inside] = h * np.sin(np.pi * si / ell)
    elif shape == "trapezoid":
        r = ell / 4 if ramp_length_m is None else check_positive("ramp_length_m", ramp_length_m)
        if r > ell / 2:
            raise InputError(f"ramp_length_m must be at most length_m / 2 = {ell / 2:g}, got {r:g}")
        out[inside] = h * np.minimum(1.0, np.minimum(si / r, (ell - si) / r))
    else:
        if h == 0:
            return out
        a = abs(h)
        if a > ell / 2:
            raise InputError(
                f"a circular hump needs |height_m| <= length_m / 2 = {ell / 2:g}, got {h:g}"
            )
        radius = (ell**2 / 4 + a**2) / (2 * a)
        rise = np.sqrt(np.maximum(radius**2 - (si - ell / 2) ** 2, 0.0)) - (radius - a)
        out[inside] = np.sign(h) * np.maximum(rise, 0.0)
    return out


def hump(
    *,
    shape: str = "half-sine",
    length_m: float = 0.30,
    height_m: float = 0.05,
    start_m: float = 5.0,
    road_length_m: float | None = None,
    dx_m: float = 0.01,
    ramp_length_m: float | None = None,
) -> Profile:
    """A flat road from 0 with one hump starting at ``start_m`` (see :func:`hump_elevation`).

    The defaults are the paper's calibration hump: 0.30 m long, 0.05 m high,
    half-sine (its shape is only drawn in the paper), sampled every 1 cm.

    Parameters
    ----------
    road_length_m : float, optional
        Total length; default ``2 start_m + length_m`` (as much flat road after as before).

    Examples
    --------
    >>> p = hump()
    >>> p.length_m, float(p.elevation_m.max())
    (10.3, 0.05)
    """
    dx = check_positive("dx_m", dx_m)
    start = check_positive("start_m", start_m, allow_zero=True)
    ell = check_positive("length_m", length_m)
    total = (
        2 * start + ell if road_length_m is None else check_positive("road_length_m", road_length_m)
    )
    if total < start + ell:
        raise InputError(
            f"road_length_m must reach the end of the hump ({start + ell:g} m), got {total:g}"
        )
    count = math.floor(total / dx + 1e-9) + 1
    x = dx * np.arange(count)
    y = hump_elevation(
        x, shape=shape, length_m=ell, height_m=height_m, start_m=start, ramp_length_m=ramp_length_m
    )
    return Profile(x, y)


def add_hump(
    profile: Profile,
    *,
    start_m: float,
    shape: str = "half-sine",
    length_m: float = 0.30,
    height_m: float = 0.05,
    ramp_length_m: float | None = None,
) -> Profile:
    """Place a hump on an existing (e.g. rough) profile, starting at ``start_m``.

    Examples
    --------
    >>> base = Profile.from_uniform([0.001] * 101, dx_m=0.01)
    >>> round(float(add_hump(base, start_m=0.2).elevation_m.max()), 6)
    0.051
    """
    if not isinstance(profile, Profile):
        raise InputError(f"profile must be a Profile, got {type(profile).__name__}")
    start = check_finite("start_m", start_m)
    ell = check_positive("length_m", length_m)
    x = profile.distance_m
    if start < x[0] or start + ell > x[-1]:
        raise InputError(
            f"the hump {start:g}..{start + ell:g} m must lie inside the profile "
            f"{x[0]:g}..{x[-1]:g} m"
        )
    bump = hump_elevation(
        x, shape=shape, length_m=ell, height_m=height_m, start_m=start, ramp_length_m=ramp_length_m
    )
    return Profile(x, profile.elevation_m + bump)


# ----------------------------------------------------------------------------- PSD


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
    n0: float = ISO8608_N0,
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
    >>> road = generate_iso8608(length_m=1000.0, seed=2, road_class="D")
    >>> profile_psd(road.profile).road_class
    'D'
    """
    if not isinstance(profile, Profile):
        raise InputError(f"profile must be a Profile, got {type(profile).__name__}")
    if not profile.is_uniform:
        raise InputError("profile must be uniformly spaced for a PSD; resample it first")
    dx = profile.spacing_m
    n_samples = profile.n_samples
    ov = check_finite("overlap", overlap)
    if not 0 <= ov < 1:
        raise InputError(f"overlap must be in [0, 1), got {ov!r}")
    w = check_finite("waviness", waviness)
    ref = check_positive("n0", n0)
    if segment_length_m is None:
        if n_samples < 32:
            raise InputError(f"a PSD needs at least 32 samples, got {n_samples}")
        nperseg = 2 ** math.floor(math.log2(n_samples / 4))
    else:
        nperseg = round(check_positive("segment_length_m", segment_length_m) / dx)
        if not 8 <= nperseg <= n_samples:
            raise InputError(
                f"segment_length_m must hold 8..{n_samples} samples of {dx:g} m, "
                f"got {segment_length_m!r} ({nperseg} samples)"
            )
    try:
        lo, hi = (float(v) for v in fit_band_cycle_per_m)
    except (TypeError, ValueError):
        raise InputError(
            f"fit_band_cycle_per_m must be two numbers (low, high), got {fit_band_cycle_per_m!r}"
        ) from None
    if not 0 < lo < hi:
        raise InputError(f"fit_band_cycle_per_m must satisfy 0 < low < high, got {(lo, hi)}")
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
    n_segments = (n_samples - noverlap) // (nperseg - noverlap)
    n, psd = n[1:], psd[1:]
    sel = (n >= lo) & (n <= hi)
    if np.count_nonzero(sel) < 2:
        raise InputError(
            f"fewer than 2 PSD bins (spacing {n[0]:.4g} cycle/m) fall in the fit band "
            f"{lo:g}-{hi:g} cycle/m: use a longer profile or segment_length_m"
        )
    ns, ps = n[sel], psd[sel]
    level = float(np.mean(ps * (ns / ref) ** w))
    positive = ps > 0
    if np.count_nonzero(positive) >= 2:
        slope = np.polyfit(np.log(ns[positive]), np.log(ps[positive]), 1)[0]
        fitted_w = float(-slope)
    else:
        fitted_w = float("nan")
    if not level > 0:
        raise InputError("the profile has no roughness in the fit band (flat profile)")
    return PSDResult(
        wavenumber_cycle_per_m=n,
        psd_m3=psd,
        gd_n0_m3=level,
        waviness=w,
        fitted_waviness=fitted_w,
        road_class=classify(level),
        n0_cycle_per_m=ref,
        fit_band_cycle_per_m=(float(ns[0]), float(ns[-1])),
        n_fit_bins=int(ns.size),
        segment_length_m=nperseg * dx,
        n_segments=int(n_segments),
        overlap=noverlap / nperseg,
        window=str(window),
    )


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
        bound = 16e-6 * 4.0**k / 2.0
        ax.plot(grid, bound * (grid / ref) ** -2.0, color="0.75", lw=0.8)
    for k, name in enumerate(ISO8608_CLASSES):
        level = 16e-6 * 4.0**k * (n[-1] / ref) ** -2.0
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
