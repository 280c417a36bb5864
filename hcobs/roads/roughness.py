"""International Roughness Index (ASTM E1926, World Bank Technical Paper 46).

The Golden Car is a quarter car driven at 80 km/h over the profile slope::

    zs'' = -k2 (zs - zu) - c (zs' - zu')
    zu'' = [k2 (zs - zu) + c (zs' - zu') - k1 (zu - y)] / mu

with c = 6.0 s⁻¹, k1 = 653 s⁻², k2 = 63.3 s⁻², mu = 0.15 (per unit sprung
mass). With the slope ``y'`` as input the states are ``z = [zs', zs'', zu', zu'']``
divided by V (Sayers' slope form), and the IRI (Eq. 59) is the mean of
``|z1 - z3|`` over the profile (m/m, reported in m/km).

Discretisation is exact for a slope constant over each sample interval
(zero-order hold in distance): ``ST = expm(A dt)``, ``PR = A⁻¹ (ST - I) B``,
``dt = dx / V``. The recursion ``z_i = ST z_{i-1} + PR s_i`` is a linear filter:
it is evaluated in the modal coordinates of ``ST`` as four first-order complex
IIR filters (``scipy.signal.lfilter``), with no Python loop over samples.

References
----------
ASTM E1926-08, Standard practice for computing International Roughness Index of
roads from longitudinal profile measurements.
Sayers, Gillespie & Paterson, Guidelines for conducting and calibrating road
roughness measurements, World Bank Technical Paper 46 (1986).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hcobs._validation import InputError, check_choice, check_positive
from hcobs.roads.profile import Profile

__all__ = [
    "GOLDEN_CAR_C",
    "GOLDEN_CAR_K1",
    "GOLDEN_CAR_K2",
    "GOLDEN_CAR_MU",
    "IRI_BASE_LENGTH_M",
    "IRI_INITIAL_LENGTH_M",
    "IRI_SPEED_M_S",
    "GoldenCarDiscrete",
    "IRIResult",
    "IRISegment",
    "golden_car_continuous",
    "golden_car_discrete",
    "iri",
]

GOLDEN_CAR_C = 6.0
GOLDEN_CAR_K1 = 653.0
GOLDEN_CAR_K2 = 63.3
GOLDEN_CAR_MU = 0.15
#: Golden Car speed, m/s (80 km/h).
IRI_SPEED_M_S = 80.0 / 3.6
#: Base length of the moving average applied to the profile, m.
IRI_BASE_LENGTH_M = 0.25
#: Distance over which the ASTM initial slope is taken, m.
IRI_INITIAL_LENGTH_M = 11.0

_INITIAL = ("astm", "zero")
_SEGMENT_STATE = ("restart", "continuous")
_OUTPUT_ROW = np.array([1.0, 0.0, -1.0, 0.0])


def golden_car_continuous():
    """Continuous Golden Car ``(A, B)`` in the time domain, state ``[zs, zs', zu, zu']``.

    Returns
    -------
    A : ndarray of shape (4, 4), s⁻¹ and s⁻² entries
    B : ndarray of shape (4,)

    Examples
    --------
    >>> A, B = golden_car_continuous()
    >>> A[1]
    array([-63.3,  -6. ,  63.3,   6. ])
    >>> round(float(B[3]), 4)
    4353.3333
    """
    c, k1, k2, mu = GOLDEN_CAR_C, GOLDEN_CAR_K1, GOLDEN_CAR_K2, GOLDEN_CAR_MU
    a = np.array(
        [
            [0.0, 1.0, 0.0, 0.0],
            [-k2, -c, k2, c],
            [0.0, 0.0, 0.0, 1.0],
            [k2 / mu, c / mu, -(k1 + k2) / mu, -c / mu],
        ]
    )
    b = np.array([0.0, 0.0, 0.0, k1 / mu])
    return a, b


@dataclass(frozen=True, eq=False)
class GoldenCarDiscrete:
    """Golden Car state transition for one sample step: ``z_i = st z_{i-1} + pr s_i``.

    Attributes
    ----------
    dx_m : float
        Sample step, m.
    dt_s : float
        ``dx_m / V``, s.
    st : ndarray of shape (4, 4)
    pr : ndarray of shape (4,)
    """

    dx_m: float
    dt_s: float
    st: np.ndarray
    pr: np.ndarray


def golden_car_discrete(dx_m: float) -> GoldenCarDiscrete:
    """Exact discretisation of the Golden Car over a step ``dx_m`` at 80 km/h.

    ``ST = expm(A dt)``, ``PR = A⁻¹ (ST − I) B`` with ``dt = dx / V`` (the slope
    held constant over the step).

    Examples
    --------
    >>> g = golden_car_discrete(0.25)
    >>> round(float(g.st[0, 0]), 7), round(float(g.pr[3]), 4)
    (0.9966071, 35.7926)
    """
    from scipy.linalg import expm

    dx = check_positive("dx_m", dx_m)
    a, b = golden_car_continuous()
    dt = dx / IRI_SPEED_M_S
    st = expm(a * dt)
    pr = np.linalg.solve(a, (st - np.eye(4)) @ b)
    return GoldenCarDiscrete(dx, dt, st, pr)


def _response(slopes: np.ndarray, car: GoldenCarDiscrete, z0: np.ndarray) -> np.ndarray:
    """``r_i = z1_i - z3_i`` for ``z_i = ST z_{i-1} + PR s_i`` (i = 1..n), modal filters.

    In the eigenbasis of ST each mode is ``w_i = λ w_{i-1} + β s_i``. A complex
    pair contributes ``2 Re(γ w_i)``, a real second-order IIR filter
    ``(2Re(γβ) - 2Re(γβ λ̄) q⁻¹) / (1 - 2Re(λ) q⁻¹ + |λ|² q⁻²)``; a real mode a
    first-order one. The forced response (zero initial state) is the sum of these
    filters (``scipy.signal.lfilter``); the free response ``Σ γ λ^i w0`` of the
    initial state is added over the samples where it exceeds 1e-18 of its start.
    """
    from scipy.signal import lfilter

    lam, vec = np.linalg.eig(car.st)
    beta = np.linalg.solve(vec, car.pr.astype(complex))
    gamma = _OUTPUT_ROW @ vec
    scale = 1e-12 * max(1.0, float(np.max(np.abs(lam))))
    total = np.zeros(slopes.size)
    for m in range(4):
        g = gamma[m] * beta[m]
        if lam[m].imag < -scale:
            continue  # the conjugate of a pair already filtered
        if lam[m].imag > scale:
            num = [2.0 * g.real, -2.0 * (g * np.conj(lam[m])).real]
            den = [1.0, -2.0 * lam[m].real, abs(lam[m]) ** 2]
        else:
            num, den = [g.real], [1.0, -lam[m].real]
        total += lfilter(num, den, slopes)
    if np.any(z0):
        w0 = np.linalg.solve(vec, z0.astype(complex))
        radius = float(np.max(np.abs(lam)))
        if radius < 1.0:
            needed = int(np.ceil(np.log(1e-18) / np.log(radius))) + 1
            count = min(slopes.size, needed)
        else:  # pragma: no cover - the Golden Car is stable
            count = slopes.size
        steps = np.arange(1, count + 1)
        free = np.exp(np.outer(steps, np.log(lam.astype(complex)))) @ (gamma * w0)
        total[:count] += free.real
    return total


def _base_samples(dx: float) -> int:
    """Moving-average base in samples: ``max(1, nint(0.25 m / dx))`` (Sayers' program)."""
    return max(1, math.floor(IRI_BASE_LENGTH_M / dx + 0.5 + 1e-9))


@dataclass(frozen=True)
class IRISegment:
    """IRI of one evaluation window ``[start_m, end_m]``."""

    start_m: float
    end_m: float
    iri_m_per_km: float


@dataclass(frozen=True, eq=False)
class IRIResult:
    """Whole-profile and per-segment IRI with the convention used.

    Attributes
    ----------
    iri_m_per_km : float
        IRI of the whole profile, m/km.
    segments : tuple of IRISegment
        Per-window IRI (empty without ``segment_m``). Only complete windows.
    initial : {"astm", "zero"}
    segment_state : {"restart", "continuous"}
    spacing_m : float
        Sample spacing the Golden Car ran on, m.
    base_samples : int
        Moving-average base in samples (1: no smoothing).
    resampled_from_irregular : bool
        True if the profile was irregular and was interpolated linearly onto
        ``spacing_m``.
    n_slopes : int
        Number of slope samples averaged for the whole-profile IRI.
    """

    iri_m_per_km: float
    segments: tuple
    initial: str
    segment_state: str
    spacing_m: float
    base_samples: int
    resampled_from_irregular: bool
    n_slopes: int
    segment_m: float | None
    step_m: float | None

    def convention(self) -> dict:
        """The computation convention, as plain data (for reports and JSON)."""
        return {
            "standard": "ASTM E1926 / World Bank TP 46 Golden Car, exact state transition",
            "speed_km_h": 80.0,
            "spacing_m": self.spacing_m,
            "moving_average_m": (
                self.base_samples * self.spacing_m if self.base_samples > 1 else 0.0
            ),
            "initial_state": (
                "slope over the first 11 m (ASTM)" if self.initial == "astm" else "zero (WTP-46)"
            ),
            "segment_state": self.segment_state,
            "irregular_profile": (
                f"linear interpolation onto {self.spacing_m:g} m"
                if self.resampled_from_irregular
                else None
            ),
            "segment_m": self.segment_m,
            "step_m": self.step_m,
            "segments": "complete windows only",
        }


def _iri_uniform(y: np.ndarray, dx: float, k: int, car, initial: str, name: str):
    """(IRI in m/m, |r| per slope) for a uniform elevation array."""
    n_slopes = y.size - k
    if n_slopes < 1:
        raise InputError(
            f"{name} is too short for an IRI: {y.size} samples of {dx:g} m, "
            f"the 250 mm moving average needs at least {k + 1}"
        )
    if initial == "astm":
        i11 = math.floor(IRI_INITIAL_LENGTH_M / dx + 0.5 + 1e-9)
        if i11 > y.size - 1:
            raise InputError(
                f"{name} is too short for an IRI with initial='astm': "
                f"{(y.size - 1) * dx:.6g} m, the initial slope needs "
                f"{IRI_INITIAL_LENGTH_M:g} m (use initial='zero')"
            )
        slope0 = (y[i11] - y[0]) / (i11 * dx)
        z0 = np.array([slope0, 0.0, slope0, 0.0])
    else:
        z0 = np.zeros(4)
    slopes = (y[k:] - y[:-k]) / (k * dx)
    r = np.abs(_response(slopes, car, z0))
    return float(np.mean(r)), r


def iri(
    profile: Profile,
    *,
    segment_m: float | None = None,
    step_m: float | None = None,
    initial: str = "astm",
    segment_state: str = "restart",
    irregular_dx_m: float = 0.05,
) -> IRIResult:
    """International Roughness Index of a profile, whole and per segment (Eq. 59).

    .. math:: \\mathrm{IRI} = \\frac{1}{n} \\sum_{i=1}^{n} |z_{1,i} - z_{3,i}|,
              \\qquad z_i = ST\\, z_{i-1} + PR\\, s_i

    The slope input is the 250 mm moving average of the profile slope,
    ``s_j = (y_{j+k} - y_j) / (k dx)`` with ``k = max(1, nint(0.25 / dx))``
    (no smoothing when ``dx`` > 1/6 m), and the car advances ``dx`` per sample.

    Parameters
    ----------
    profile : Profile
        Road profile (m). An irregular profile is first interpolated linearly
        onto a uniform grid of ``irregular_dx_m`` (piecewise-linear road between
        the samples), stated in the result.
    segment_m : float, optional
        Evaluation length, m (e.g. 200). Windows start every ``step_m`` from the
        first sample; only complete windows are reported.
    step_m : float, optional
        Window start spacing, m (default ``segment_m``: adjacent windows; the
        paper uses 200 m every 10 m).
    initial : {"astm", "zero"}
        Golden Car initial state: ``"astm"`` sets ``z1 = z3`` = the profile slope
        over the first 11 m, ``z2 = z4 = 0`` (ASTM E1926, needs ≥ 11 m);
        ``"zero"`` starts at rest (the WTP-46 reference table). Nothing is
        discarded in either case.
    segment_state : {"restart", "continuous"}
        ``"restart"``: each window is an independent profile, the car starts again
        with ``initial`` (ASTM practice; a window's IRI depends only on its own
        profile). ``"continuous"``: one run over the whole profile from its start;
        a window's IRI averages the ``|z1 - z3|`` of the slopes inside it, so the
        state carries over from the road before it.
    irregular_dx_m : float
        Grid for irregular profiles, m.

    Returns
    -------
    IRIResult

    Raises
    ------
    InputError
        Profile too short (for the moving average, for the 11 m initial slope,
        or for one window), bad options.

    Examples
    --------
    A 20 mm high, 4 m long triangular bump (the WTP-46 test profile), 30 m road:

    >>> x = np.arange(0, 30.001, 0.25)
    >>> y = np.interp(x, [0, 1, 3, 5, 30], [0, 0, 0.02, 0, 0])
    >>> round(iri(Profile(x, y), initial="zero").iri_m_per_km, 5)
    2.04955
    >>> res = iri(Profile(x, y), segment_m=10.0, initial="zero")
    >>> [round(s.iri_m_per_km, 3) for s in res.segments]
    [5.087, 0.0, 0.0]
    """
    if not isinstance(profile, Profile):
        raise InputError(f"profile must be a Profile, got {type(profile).__name__}")
    check_choice("initial", initial, _INITIAL)
    check_choice("segment_state", segment_state, _SEGMENT_STATE)
    resampled = not profile.is_uniform
    if resampled:
        grid_dx = check_positive("irregular_dx_m", irregular_dx_m)
        profile = profile.resample(grid_dx, method="linear")
    dx = profile.spacing_m
    x0 = float(profile.distance_m[0])
    y = np.asarray(profile.elevation_m)
    k = _base_samples(dx)
    car = golden_car_discrete(dx)
    whole, r = _iri_uniform(y, dx, k, car, initial, "the profile")

    segments: list[IRISegment] = []
    seg = step = None
    if segment_m is None and step_m is not None:
        raise InputError("step_m needs segment_m")
    if segment_m is not None:
        seg = check_positive("segment_m", segment_m)
        step = seg if step_m is None else check_positive("step_m", step_m)
        total = (y.size - 1) * dx
        if seg > total * (1 + 1e-9):
            raise InputError(
                f"segment_m must not exceed the profile length {total:.6g} m, got {seg:g}"
            )
        n_windows = math.floor((total - seg) / step + 1e-9) + 1
        per_window = round(seg / dx)
        if per_window < k + 1:
            raise InputError(f"segment_m must hold at least {k + 1} samples of {dx:g} m")
        starts_idx = np.round(np.arange(n_windows) * step / dx).astype(int)
        if segment_state == "continuous":
            csum = np.concatenate(([0.0], np.cumsum(r)))
            # slope j spans samples j..j+k; inside window [i0, i0 + per_window] for
            # j = i0 .. i0 + per_window - k.
            first = starts_idx
            last = starts_idx + per_window - k + 1
            values = (csum[last] - csum[first]) / (last - first)
        else:
            values = np.empty(n_windows)
            for w, i0 in enumerate(starts_idx):
                values[w], _ = _iri_uniform(
                    y[i0 : i0 + per_window + 1], dx, k, car, initial, f"segment {w}"
                )
        for w, i0 in enumerate(starts_idx):
            start = x0 + i0 * dx
            segments.append(IRISegment(start, start + per_window * dx, 1000.0 * float(values[w])))

    return IRIResult(
        iri_m_per_km=1000.0 * whole,
        segments=tuple(segments),
        initial=initial,
        segment_state=segment_state,
        spacing_m=dx,
        base_samples=k,
        resampled_from_irregular=resampled,
        n_slopes=int(r.size),
        segment_m=seg,
        step_m=step,
    )
