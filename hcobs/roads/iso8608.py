"""ISO 8608 roads: the class levels, the displacement PSD, classification and random roads.

Conventions: distances and elevations in metres, spatial frequencies ``n`` in
cycle/m, displacement PSDs one-sided in m³ (m² per cycle/m). The reference
frequency n0 and the class levels are those of :mod:`hcobs.constants`.

References
----------
Zhao, Nagayama & Xue, J. Sound Vib. 457 (2019) 92–117, Eq. 53–54; ISO 8608:2016,
Mechanical vibration — Road surface profiles — Reporting of measured data;
``docs/method.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hcobs._validation import (
    InputError,
    as_finite_array,
    check_choice,
    check_finite,
    check_positive,
    seed_sequence,
)
from hcobs.constants import (
    ISO8608_CLASS_A_GD_N0_M3,
    ISO8608_CLASSES,
    ISO8608_N0_CYCLE_PER_M,
    ROAD_DX_M,
    iso8608_class_gd_n0,
)
from hcobs.roads.profile import Profile

__all__ = ["ISO8608Road", "classify", "generate_iso8608", "iso8608_gd_n0", "iso8608_psd"]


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
    return iso8608_class_gd_n0(ISO8608_CLASSES.index(road_class.upper()))


def iso8608_psd(
    wavenumber_cycle_per_m,
    *,
    gd_n0_m3: float,
    waviness: float = 2.0,
    n0: float = ISO8608_N0_CYCLE_PER_M,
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
    k = math.floor(math.log(g / ISO8608_CLASS_A_GD_N0_M3, 4.0) + 0.5)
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
        Seed (entropy) that reproduces the road, or None if a SeedSequence or a
        Generator was given.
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
    dx_m: float = ROAD_DX_M,
    road_class: str | None = None,
    gd_n0_m3: float | None = None,
    waviness: float = 2.0,
    n0: float = ISO8608_N0_CYCLE_PER_M,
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
    ``n_Nyquist = 1 / (2 dx_m)`` (the paper's printed D = 10 000 would exceed the
    Nyquist frequency of dx = 0.05 m; here D = 5 000 for 500 m, see ``docs/method.md`` §6).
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
    seed : int, numpy.random.SeedSequence, numpy.random.Generator or None
        Randomness, by the one seed policy of :func:`hcobs._validation.seed_sequence`:
        an integer is recorded in the result, None draws fresh entropy and records it.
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
    name, level = _road_level(road_class, gd_n0_m3)
    m = _sample_intervals(length, dx)
    dn = 1.0 / length
    lo, hi = _band(min_wavenumber_cycle_per_m, max_wavenumber_cycle_per_m, dn, 0.5 / dx)
    sequence, recorded = seed_sequence(seed)
    # Phases of all D = M // 2 harmonics whatever the band, so that a band-limited road
    # shares its phases with the full-band road of the same seed.
    phases = np.random.default_rng(sequence).uniform(0.0, 2.0 * np.pi, size=m // 2)
    n = np.arange(1, m // 2 + 1) * dn
    tol = 1e-9 * dn
    keep = (n >= lo - tol) & (n <= hi + tol)
    if not np.any(keep):
        raise InputError(
            f"the band {lo:g}-{hi:g} cycle/m contains no harmonic of spacing {dn:g} cycle/m"
        )
    amplitude = np.where(keep, np.sqrt(2.0 * level * (n / ref) ** (-w) * dn), 0.0)
    if method == "fft":
        elevation = _elevation_by_fft(amplitude, phases, m)
    else:
        elevation = _elevation_by_sum(amplitude[keep], phases[keep], n[keep], m, dx)
    return ISO8608Road(
        profile=Profile(start + dx * np.arange(m + 1), elevation),
        road_class=name,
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


def _road_level(road_class, gd_n0_m3) -> tuple[str | None, float]:
    """The class name (None for a custom level) and ``Gd(n0)`` in m³; class C by default."""
    if road_class is not None and gd_n0_m3 is not None:
        raise InputError("give road_class or gd_n0_m3, not both")
    if gd_n0_m3 is not None:
        return None, check_positive("gd_n0_m3", gd_n0_m3)
    name = "C" if road_class is None else road_class
    return name.upper(), iso8608_gd_n0(name)


def _sample_intervals(length: float, dx: float) -> int:
    """M = length / dx, which must be a whole number of at least 2."""
    ratio = length / dx
    m = round(ratio)
    if m < 2 or abs(ratio - m) > 1e-9 * max(ratio, 1.0):
        raise InputError(
            f"length_m must be a whole number (>= 2) of dx_m = {dx:g} m, got {length:g} m"
        )
    return m


def _band(low, high, first: float, nyquist: float) -> tuple[float, float]:
    """The band limits in cycle/m: by default from the first harmonic to the Nyquist frequency."""
    lo = first if low is None else check_positive("min_wavenumber_cycle_per_m", low)
    hi = nyquist if high is None else check_positive("max_wavenumber_cycle_per_m", high)
    if lo > hi:
        raise InputError(
            "min_wavenumber_cycle_per_m must not exceed max_wavenumber_cycle_per_m, "
            f"got {lo:g} > {hi:g}"
        )
    return lo, hi


def _elevation_by_fft(amplitude: np.ndarray, phases: np.ndarray, m: int) -> np.ndarray:
    """The harmonic sum at ``x_k = k dx`` (k = 0..M) as one inverse real FFT of length M.

    ``2π n_i x_k = 2π i k / M`` exactly, so bin i holds ``(M / 2) a_i exp(j φ_i)``; the
    Nyquist harmonic (M even) has no complex partner and is added as ``a cos(φ) (−1)^k``.
    The sum is M-periodic: the last sample (k = M) repeats the first.
    """
    index = np.arange(1, amplitude.size + 1)
    spectrum = np.zeros(m // 2 + 1, dtype=complex)
    regular = index < m / 2
    spectrum[index[regular]] = 0.5 * m * amplitude[regular] * np.exp(1j * phases[regular])
    periodic = np.fft.irfft(spectrum, n=m)
    if m % 2 == 0:
        periodic += amplitude[-1] * np.cos(phases[-1]) * np.where(np.arange(m) % 2, -1.0, 1.0)
    return np.concatenate((periodic, periodic[:1]))


def _elevation_by_sum(
    amplitude: np.ndarray, phases: np.ndarray, n: np.ndarray, m: int, dx: float
) -> np.ndarray:
    """The harmonic sum evaluated directly at ``x_k = k dx`` (the reference for the FFT).

    Summed in chunks of harmonics so that the phase matrix stays near 2·10⁶ entries.
    """
    x_rel = np.arange(m + 1) * dx
    elevation = np.zeros(m + 1)
    chunk = max(1, 2_000_000 // (m + 1))
    for first in range(0, n.size, chunk):
        sel = slice(first, first + chunk)
        arg = 2.0 * np.pi * np.outer(n[sel], x_rel) + phases[sel, None]
        elevation += amplitude[sel] @ np.cos(arg)
    return elevation
