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
it is evaluated in the modal coordinates of ``ST`` (one member of each of its two
complex-conjugate pairs of modes), in blocks of 32 samples: within a block the
output is a sum of the impulse response over the block's slopes (one matrix
product for all blocks), and only the modal states before each block are carried,
by one first-order filter per mode over the blocks (``scipy.signal.lfilter``). No
Python loop over samples, and no power of a pole above the block's.

Windows in one pass: the Golden Car is linear, so a window that restarts the car
(``segment_state="restart"``) runs ``z = F + ST^m d``: the forced run ``F`` of the
whole profile (filtered once) plus the free response of ``d``, the window's initial
state minus ``F`` just before it. With ``σ = sign(f)`` (``f`` the forced ``z1 - z3``)
its sum of ``|r|`` is ``Σ|f| + Σ σ g`` (a cumulative sum, and per mode the sums
``Σ_{t>=i} σ_t λ^(t-i)`` at the windows' bounds only) plus ``Σ (|f + g| - σ (f + g))``,
which is zero except where the free response ``g`` changes the sign: at the window's
first metres and near the zeros of ``f`` until ``g`` has decayed. Those terms are
found from a bound of ``|g|`` and taken exactly, so the result is the per-window
computation's (to rounding, ~1e-13 relative) at a cost linear in the profile length
and nearly independent of the step.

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
from functools import cached_property, lru_cache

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
    "iri_many",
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


@dataclass(frozen=True, eq=False)
class _Modes:
    """The Golden Car's two complex-conjugate mode pairs at one spacing, one member of each.

    ``V`` (the eigenvectors of the continuous ``A``) diagonalises ``ST = expm(A dt)``
    too: with ``w = V⁻¹ z`` mode p runs ``w_p,i = λ_p w_p,i-1 + β_p s_i`` and
    ``r = z1 - z3 = Re Σ_p out_p w_p`` (``out_p`` twice the output row in modal
    coordinates: the conjugate member adds the conjugate).
    """

    lam: np.ndarray
    beta: np.ndarray
    out: np.ndarray
    slope_state: np.ndarray  # modal coordinates of z = [1, 0, 1, 0] (ASTM state, unit slope)
    #: ``λ_p^m`` for ``m = 1..`` until the slower mode is below 1e-18, shape (count, 2)
    decay: np.ndarray


def _modes(car: GoldenCarDiscrete) -> _Modes:
    a, _ = golden_car_continuous()
    mu, vec = np.linalg.eig(a)
    pair = np.flatnonzero(mu.imag > 0)  # the body and the wheel-hop modes
    to_modal = np.linalg.inv(vec)[pair]
    lam = np.exp(mu[pair] * car.dt_s)
    count = int(np.ceil(np.log(1e-18) / np.log(np.max(np.abs(lam))))) + 1
    return _Modes(
        lam=lam,
        beta=to_modal @ car.pr,
        out=2.0 * (_OUTPUT_ROW @ vec[:, pair]),
        slope_state=to_modal @ np.array([1.0, 0.0, 1.0, 0.0]),
        decay=_powers(lam, count)[1:],
    )


@lru_cache(maxsize=16)
def _discretised(dx_m: float) -> _Modes:
    """The modes of :func:`golden_car_discrete` at ``dx_m``, computed once per spacing."""
    return _modes(golden_car_discrete(dx_m))


def _powers(lam: np.ndarray, count: int) -> np.ndarray:
    """``λ_p^m`` for ``m = 0..count``, shape ``(count + 1, 2)``."""
    return np.exp(np.outer(np.arange(count + 1), np.log(lam)))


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
    segment_table : ndarray of shape (n_windows, 3)
        Per-window ``start_m, end_m, iri_m_per_km`` (no rows without ``segment_m``),
        the data of :attr:`segments` as one array.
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
    segments : tuple of IRISegment
        Per-window IRI (empty without ``segment_m``), built from
        :attr:`segment_table` when first read. The windows start every ``step_m``
        from the first sample, each the length of ``segment_m``.
    """

    iri_m_per_km: float
    segment_table: np.ndarray
    initial: str
    segment_state: str
    spacing_m: float
    base_samples: int
    resampled_from_irregular: bool
    n_slopes: int
    segment_m: float | None
    step_m: float | None

    @cached_property
    def segments(self) -> tuple:
        return tuple(map(IRISegment, *self.segment_table.T.tolist()))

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


#: Levels of the window corrections: thresholds ``max|f| · _RATIO^l`` (down to ~1e-19 of it).
_LEVELS = 64
_RATIO = 0.5
#: The first level that selects its candidates: above ``max|f| / 8`` lie most samples,
#: and taking all of them (a superset) costs less than selecting them.
_FIRST_SELECTIVE_LEVEL = 3
#: Largest (windows x steps) block of :func:`_dense_head`, elements.
_DENSE_ELEMENTS = 2_000_000
#: Elements of the block that :func:`_dense_head` forms at once: its temporaries stay
#: in the cache, and its (windows, 4) @ (4, steps) product (262 144 multiply-adds) below
#: OpenBLAS's threshold for threading (threads cost, on a loaded machine, more than the
#: product: ~25 % of the windows' time at 4x this chunk).
_DENSE_CHUNK_ELEMENTS = 65_536


def _initial_samples(dx: float) -> int:
    """Samples over which the ASTM initial slope is taken: ``nint(11 m / dx)``."""
    return math.floor(IRI_INITIAL_LENGTH_M / dx + 0.5 + 1e-9)


def _check_length(n_samples: int, dx: float, k: int, initial: str, name: str) -> None:
    """InputError unless ``n_samples`` of ``dx`` are enough for an IRI (``name`` says whose)."""
    if n_samples - k < 1:
        raise InputError(
            f"{name} is too short for an IRI: {n_samples} samples of {dx:g} m, "
            f"the 250 mm moving average needs at least {k + 1}"
        )
    if initial == "astm" and _initial_samples(dx) > n_samples - 1:
        raise InputError(
            f"{name} is too short for an IRI with initial='astm': "
            f"{(n_samples - 1) * dx:.6g} m, the initial slope needs "
            f"{IRI_INITIAL_LENGTH_M:g} m (use initial='zero')"
        )


@dataclass(frozen=True, eq=False)
class _Plan:
    """One profile's IRI, checked and laid out: its slopes and its windows (sample indices)."""

    profile: Profile  # uniform (resampled if the input was irregular)
    resampled: bool
    k: int
    initial: str
    segment_state: str
    slopes: np.ndarray
    seg: float | None
    step: float | None
    starts: np.ndarray  # first sample of each window
    window_slopes: np.ndarray  # slopes inside each window (the last one may be short)
    per_window: int

    @property
    def dx(self) -> float:
        return self.profile.spacing_m

    def initial_slopes(self, starts: np.ndarray) -> np.ndarray:
        """The initial slope ``z1 = z3`` of a run from each sample of ``starts`` (0: at rest)."""
        if self.initial == "zero":
            return np.zeros(starts.size)
        i11 = _initial_samples(self.dx)
        y = np.asarray(self.profile.elevation_m)
        return (y[starts + i11] - y[starts]) / (i11 * self.dx)


def _windows(n_samples: int, dx: float, k: int, segment_m, step_m):
    """(segment, step, first sample, slopes, samples per window) of the windows; checked."""
    if segment_m is None:
        if step_m is not None:
            raise InputError("step_m needs segment_m")
        return None, None, np.zeros(0, dtype=int), np.zeros(0, dtype=int), 0
    seg = check_positive("segment_m", segment_m)
    step = seg if step_m is None else check_positive("step_m", step_m)
    total = (n_samples - 1) * dx
    if seg > total * (1 + 1e-9):
        raise InputError(f"segment_m must not exceed the profile length {total:.6g} m, got {seg:g}")
    n_windows = math.floor((total - seg) / step + 1e-9) + 1
    per_window = round(seg / dx)
    if per_window < k + 1:
        raise InputError(f"segment_m must hold at least {k + 1} samples of {dx:g} m")
    starts = np.round(np.arange(n_windows) * step / dx).astype(int)
    # the rounding of a start and of the length can put a last window one sample past
    # the end: it holds the samples there are (as a slice would)
    sizes = np.minimum(per_window + 1, n_samples - starts)
    return seg, step, starts, sizes - k, per_window


def _plan(profile, segment_m, step_m, initial, segment_state, irregular_dx_m) -> _Plan:
    """Check the options and lay out the slopes and windows of one profile."""
    if not isinstance(profile, Profile):
        raise InputError(f"profile must be a Profile, got {type(profile).__name__}")
    check_choice("initial", initial, _INITIAL)
    check_choice("segment_state", segment_state, _SEGMENT_STATE)
    resampled = not profile.is_uniform
    if resampled:
        grid_dx = check_positive("irregular_dx_m", irregular_dx_m)
        profile = profile.resample(grid_dx, method="linear")
    dx = profile.spacing_m
    y = np.asarray(profile.elevation_m)
    k = _base_samples(dx)
    _check_length(y.size, dx, k, initial, "the profile")
    seg, step, starts, window_slopes, per_window = _windows(y.size, dx, k, segment_m, step_m)
    if segment_state == "restart":  # each window is a profile of its own: long enough?
        sizes = window_slopes + k
        short = (window_slopes < 1) | ((initial == "astm") & (_initial_samples(dx) > sizes - 1))
        for w in np.flatnonzero(short)[:1]:
            _check_length(int(sizes[w]), dx, k, initial, f"segment {w}")
    slopes = (y[k:] - y[:-k]) / (k * dx)
    return _Plan(
        profile, resampled, k, initial, segment_state, slopes, seg, step, starts,
        window_slopes, per_window,
    )  # fmt: skip


def _reach(log_alpha: np.ndarray, log_radius: np.ndarray, threshold: float, end: np.ndarray):
    """First step ``m`` of each window from which ``|g(m)| <= threshold``, at most ``end``.

    ``|g(m)| <= Σ_p |α_p| |λ_p|^m``, below the threshold once the slowest mode's term
    is below 0.9 of it and the other's below 0.1 (the other decays ~8 times faster,
    so the slow mode sets the reach); one step of margin against the rounding of
    the logarithms (a later start is safe: the level before takes more candidates).
    """
    shares = np.where(log_radius == log_radius.max(), 0.9, 0.1)
    steps = np.ones(end.size)
    for p in range(log_radius.size):
        bound = math.log(threshold * shares[p])
        steps = np.maximum(steps, np.ceil((bound - log_alpha[:, p]) / log_radius[p]) + 1.0)
    return np.minimum(steps, end).astype(int)


def _pairs(first: np.ndarray, stop: np.ndarray, candidates):
    """(window, flat index) of every candidate in ``[first, stop)`` of each window
    (``candidates`` sorted flat indices, or None for every sample)."""
    if candidates is None:
        lo, hi = first, stop
    else:
        lo, hi = np.searchsorted(candidates, first), np.searchsorted(candidates, stop)
    counts = np.maximum(hi - lo, 0)
    window = np.repeat(np.arange(first.size), counts)
    position = np.repeat(lo - (np.cumsum(counts) - counts), counts) + np.arange(counts.sum())
    return window, (position if candidates is None else candidates[position])


def _dense_head(forced, sign, first, n_w, alpha: list, power: list, steps: int):
    """``(Σ |h| - σ h, next step)`` of each window over its steps ``1..steps`` (``h = f + g``).

    Every sample of a window's first steps may change sign: they are taken as one
    (windows, steps) block (``g`` one small matrix product), not pair by pair, in
    chunks of windows of at most :data:`_DENSE_CHUNK_ELEMENTS` (each window's sum is
    the same; the temporaries stay small). Windows whose block would pass the row's
    end start at step 1 (the levels take them).
    """
    totals, start = np.zeros(first.size), np.ones(first.size, dtype=int)
    inside = np.flatnonzero(first + steps <= forced.size)
    if steps < 1 or not inside.size:
        return totals, start
    modal = np.column_stack([alpha[0].real, -alpha[0].imag, alpha[1].real, -alpha[1].imag])
    waves = np.array([power[0].real, power[0].imag, power[1].real, power[1].imag])
    waves = waves[:, 1 : steps + 1]
    chunk = max(1, _DENSE_CHUNK_ELEMENTS // steps)
    for a in range(0, inside.size, chunk):
        rows = inside[a : a + chunk]
        index = first[rows, None] + np.arange(steps)  # step m of a window: sample first-1+m
        response = modal[rows] @ waves
        response += np.take(forced, index)
        terms = np.abs(response)
        terms -= np.take(sign, index) * response
        if np.any(n_w[rows] < steps):
            terms[np.arange(1, steps + 1) > n_w[rows, None]] = 0.0  # past a short window's end
        totals[rows] = terms.sum(axis=1)
        start[rows] = np.minimum(steps + 1, n_w[rows] + 1)
    return totals, start


def _corrections(forced, absf, sign, first: np.ndarray, n_w, alpha, lam) -> np.ndarray:
    """``Σ |f + g| - |f| - σ g`` over each window (``f`` forced, ``σ = sign(f)``, ``g`` free).

    ``absf`` is ``|f|``, overwritten at the two samples at rest (the caller's sums are done).

    A term is zero wherever ``|g| < |f|`` (no change of sign), so only samples with
    ``|f_i| <= |g_w(m)|`` count: the window's first steps, where its free response
    is large, and the few samples near a zero of ``f`` afterwards. Level ``l`` takes
    the steps where ``|g| <= max|f| 2^-l`` and, of these, the samples with
    ``|f| <= max|f| 2^-l`` (every sample at the first levels; once few samples are
    left, they take the rest of every window): every term that can be nonzero, each
    exactly once.
    """
    top = max(float(absf.max()), np.finfo(float).tiny)
    absf[:2] = np.inf  # the two samples at rest before the row are in no window: never candidates
    power = [np.ascontiguousarray(column) for column in _powers(lam, int(n_w.max())).T]
    alpha = [np.ascontiguousarray(column) for column in alpha.T]
    with np.errstate(divide="ignore"):  # a mode the window does not excite: log 0
        log_alpha = np.log(np.abs(np.column_stack(alpha)))
    log_radius = np.log(np.abs(lam))
    end = n_w + 1
    # the steps every sample of which the first levels would take: one dense block
    dense_steps = _reach(log_alpha, log_radius, top * _RATIO**_FIRST_SELECTIVE_LEVEL, end)
    steps = min(int(dense_steps.max()) - 1, _DENSE_ELEMENTS // first.size)
    totals, start = _dense_head(forced, sign, first, n_w, alpha, power, steps)
    candidates = None  # every sample
    for level in range(_LEVELS):
        threshold = top * _RATIO**level
        if level >= _FIRST_SELECTIVE_LEVEL:
            candidates = (
                np.flatnonzero(absf <= threshold)
                if candidates is None
                else candidates[absf[candidates] <= threshold]
            )
            if candidates.size == 0:
                break  # the later levels take subsets of these
        # few candidates left (or the last level): they take the rest of every window
        final = level == _LEVELS - 1 or (
            candidates is not None and 8 * candidates.size < first.size
        )
        stop = (
            end
            if final
            else np.maximum(start, _reach(log_alpha, log_radius, threshold * _RATIO, end))
        )
        if np.any(stop > start):
            window, index = _pairs(first - 1 + start, first - 1 + stop, candidates)
            m = index - np.take(first, window) + 1
            g = (np.take(alpha[0], window) * np.take(power[0], m)).real
            g += (np.take(alpha[1], window) * np.take(power[1], m)).real
            response = np.take(forced, index) + g
            # |f + g| - |f| - σ g = |h| - σ h for h = f + g: exactly 0 where h keeps σ's sign
            terms = np.abs(response) - np.take(sign, index) * response
            totals += np.bincount(window, weights=terms, minlength=first.size)
        if final:
            break
        start = stop
    return totals


def _window_sums(values: np.ndarray, first: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """``Σ values[first:end]`` of each window: the sums between the windows' bounds, once."""
    bounds, where = np.unique(np.concatenate([first, ends]), return_inverse=True)
    between = np.concatenate(([0.0], np.cumsum(np.add.reduceat(values, bounds))))
    return between[where[first.size :]] - between[where[: first.size]]


#: Samples per block of :func:`_ahead_sums` (a block's sums are one product of this width;
#: the carried sums are a filter over ``1 / _AHEAD_BLOCK`` of the row).
_AHEAD_BLOCK = 64


def _padded_signs(forced: np.ndarray) -> np.ndarray:
    """``σ = sign(f)`` followed by zeros: a whole number of :data:`_AHEAD_BLOCK` blocks,
    at least one of them past the row (the layout :func:`_ahead_sums` reads)."""
    b = _AHEAD_BLOCK
    sign = np.zeros((forced.size // b + 2) * b)
    np.sign(forced, out=sign[: forced.size])
    return sign


def _ahead_sums(sign: np.ndarray, lam: np.ndarray, at: np.ndarray) -> np.ndarray:
    """``P_p(i) = Σ_{t>=i} σ_t λ_p^(t-i)`` at the indices ``at``, shape ``(len(at), 2)``;
    ``sign`` as :func:`_padded_signs` lays it out (``at`` inside the row).

    Only these few values are needed, not the backward filter of the whole row: the
    row's blocks of ``b`` samples give ``P`` at each block's start, ``Σ_j σ_j λ^j``
    over the block (one product) plus ``λ^b`` times the next block's (a first-order
    filter over the blocks, backwards); an index inside a block adds the block's
    samples from it on, ``<= b`` terms (the indices grouped by their place in the
    block). Every power is ``|λ|^k <= 1``: nothing grows.
    """
    from scipy.signal import lfilter

    from hcobs.lti.iir import rows_times  # single-threaded products (a threaded one, loaded: 10x)

    b = _AHEAD_BLOCK
    n_blocks = sign.size // b
    powers = _powers(lam, b)  # (b + 1, 2): λ^0 .. λ^b
    weights = np.column_stack([powers[:b].real, powers[:b].imag])  # (b, 4): re 0, 1; im 0, 1
    sums = rows_times(sign.reshape(n_blocks, b), weights)
    block_sums = sums[:, :2] + 1j * sums[:, 2:]  # Σ_j σ_(Bb+j) λ^j, (n_blocks, 2)
    starts = np.empty_like(block_sums)  # P at each block's first sample
    for p in range(2):
        starts[::-1, p] = lfilter([1.0], [1.0, -powers[b, p]], block_sums[::-1, p])
    block, offset = np.divmod(at, b)
    ahead = np.take(powers, b - offset, axis=0) * starts[block + 1]
    windows = np.lib.stride_tricks.sliding_window_view(sign, b)
    for r in np.unique(offset):
        group = np.flatnonzero(offset == r)
        partial = rows_times(windows[at[group], : b - r], weights[: b - r])
        ahead[group] += partial[:, :2] + 1j * partial[:, 2:]
    return ahead


def _restart_windows(forced, absf, run: _ForcedRun, first, n_w, initial_slopes) -> np.ndarray:
    """Mean ``|r|`` of each restart window: forced response plus each window's free one.

    The window's run is ``z = F + ST^m d`` with ``F`` the forced run of the whole row
    and ``d`` its initial state minus ``F`` before its first slope. With ``σ = sign(f)``
    its ``Σ|r|`` is ``Σ|f| + Σ σ g`` plus the corrections where ``g`` changes the sign
    (:func:`_corrections`); ``Σ σ_i λ^i`` over a window from the sums ahead of its
    bounds (:func:`_ahead_sums`).
    """
    modes = run.modes
    delta = initial_slopes[:, None] * modes.slope_state - run.modal_at(first - 1)
    alpha = modes.out * delta
    ends = first + n_w
    total = _window_sums(absf, first, ends)
    sign = _padded_signs(forced)
    from_bounds = _ahead_sums(sign, modes.lam, np.concatenate([first, ends]))
    from_first, from_end = from_bounds[: first.size], from_bounds[first.size :]
    for p, lam in enumerate(modes.lam):
        ahead = from_first[:, p] - np.exp(n_w * np.log(lam)) * from_end[:, p]
        total += (alpha[:, p] * lam * ahead).real
    total += _corrections(forced, absf, sign, first, n_w, alpha, modes.lam)
    return total / n_w


#: Samples per block of :class:`_ForcedRun` (a block is one row of a product of
#: ``b + 4`` columns; the modal states are carried over ``1 / b`` of the row).
_FORCED_STEPS = 32


class _ForcedRun:
    """The Golden Car's forced run over the row from rest, in blocks of ``b`` samples.

    Mode ``p`` runs ``w_p,i = λ_p w_p,i-1 + β_p s_i`` and ``f_i = Re Σ_p out_p w_p,i``
    (:class:`_Modes`). Within a block ``f`` is the sum of the impulse response
    ``h_d = Re Σ_p out_p β_p λ_p^d`` (``d < b``) over the block's slopes plus the modes'
    response to their state before the block, ``Re Σ_p out_p λ_p^(i+1) w_p``: one
    product of ``[slopes, Re w, Im w]`` per block. The states before the blocks come
    from one first-order filter per mode (pole ``λ^b``) over the blocks' end forcing
    ``Σ_j β λ^(b-1-j) s_j``. No power above ``λ^b`` is formed (``|λ| < 1``: every term
    is bounded by its input), so the rounding is that of a run step by step.

    Attributes
    ----------
    forced : ndarray
        ``f`` of every sample of the row (``f_0 = 0``: the row starts at rest).
    """

    def __init__(self, row: np.ndarray, modes: _Modes):
        from scipy.signal import lfilter

        from hcobs.lti.iir import rows_times  # single-threaded products

        b, lam = _FORCED_STEPS, modes.lam
        self.modes, self.row = modes, row
        n_blocks = -(-row.size // b)
        padded = np.zeros(n_blocks * b)
        padded[: row.size] = row
        blocks = padded.reshape(n_blocks, b)
        powers = _powers(lam, b)  # (b + 1, 2): λ^0 .. λ^b
        to_end = modes.beta * powers[b - 1 :: -1]  # (b, 2): slope j -> state at the block's end
        forcing = rows_times(blocks, np.column_stack([to_end.real, to_end.imag]))
        before = np.zeros((n_blocks, 2), dtype=complex)  # w before each block
        for p in range(2):
            drive = forcing[:-1, p] + 1j * forcing[:-1, p + 2]
            before[1:, p] = lfilter([1.0], [1.0, -powers[b, p]], drive)
        self.before, self.powers = before, powers
        self.forced = self._fill(blocks, before)[: row.size]
        self.forced[0] = 0.0  # at rest

    def _fill(self, blocks: np.ndarray, before: np.ndarray) -> np.ndarray:
        """``f`` of every block: ``[slopes, Re w, Im w] @ [T; H]``, a chunk at a time."""
        from hcobs.lti.iir import rows_times

        b, modes, powers = _FORCED_STEPS, self.modes, self.powers
        impulse = (modes.out * modes.beta * powers[:b]).sum(axis=1).real  # h_0 .. h_(b-1)
        lag = np.arange(b)[None, :] - np.arange(b)[:, None]  # [j, i] = i - j
        toeplitz = np.where(lag >= 0, impulse[np.maximum(lag, 0)], 0.0)
        ahead = modes.out * powers[1:]  # (b, 2): w before the block -> f at step i
        product = np.vstack([toeplitz, ahead.real.T, -ahead.imag.T])
        forced = np.empty(blocks.size)
        rows = np.empty((min(_FORCED_CHUNK, blocks.shape[0]), b + 4))
        for start in range(0, blocks.shape[0], _FORCED_CHUNK):
            stop = min(start + _FORCED_CHUNK, blocks.shape[0])
            chunk = rows[: stop - start]
            chunk[:, :b] = blocks[start:stop]
            chunk[:, b : b + 2], chunk[:, b + 2 :] = (
                before[start:stop].real,
                before[start:stop].imag,
            )
            into = forced[start * b : stop * b].reshape(stop - start, b)
            rows_times(chunk, product, out=into)
        return forced

    def modal_at(self, flat: np.ndarray) -> np.ndarray:
        """Modal states ``w_p`` after the samples ``flat`` of the row, ``(len(flat), 2)``:
        ``λ^(r+1)`` times the state before the sample's block plus the block's slopes up
        to it, ``Σ_(j<=r) β λ^(r-j) s_j`` (the indices grouped by their place ``r``)."""
        b, beta, powers = _FORCED_STEPS, self.modes.beta, self.powers
        block, place = np.divmod(flat, b)
        states = np.take(powers, place + 1, axis=0) * self.before[block]
        for r in np.unique(place):
            group = np.flatnonzero(place == r)
            slopes = self.row[flat[group, None] - np.arange(r, -1, -1)]  # s_(Bb) .. s_(Bb+r)
            states[group] += slopes @ (beta * powers[r::-1])
        return states


#: Blocks of :class:`_ForcedRun` copied into one buffer of the product's rows at a time.
_FORCED_CHUNK = 4096


def _evaluate(plans: list, dx_m: float) -> list:
    """(whole IRI in m/m, slopes averaged, window IRIs in m/m) of each plan.

    The slopes of all plans are laid end to end (after two samples at rest) and run
    through the modal filters once; each profile and each restart window is then a
    run from its own initial state (:func:`_restart_windows`).
    """
    modes = _discretised(dx_m)
    offsets = 2 + np.cumsum([0] + [p.slopes.size for p in plans])
    row = np.zeros(int(offsets[-1]) + 2)
    for plan, offset in zip(plans, offsets):
        row[offset : offset + plan.slopes.size] = plan.slopes
    run = _ForcedRun(row, modes)
    forced = run.forced
    absf = np.abs(forced)
    out = [_whole(plan, offset, forced, absf, run) for plan, offset in zip(plans, offsets)]
    restart = [i for i, p in enumerate(plans) if p.segment_state == "restart" and p.starts.size]
    if restart:
        first = np.concatenate([offsets[i] + plans[i].starts for i in restart])
        n_w = np.concatenate([plans[i].window_slopes for i in restart])
        slopes0 = np.concatenate([plans[i].initial_slopes(plans[i].starts) for i in restart])
        values = _restart_windows(forced, absf, run, first, n_w, slopes0)
        bounds = np.cumsum([0] + [plans[i].starts.size for i in restart])
        for i, a, b in zip(restart, bounds[:-1], bounds[1:]):
            out[i] = (out[i][0], out[i][1], values[a:b])
    return out


def _whole(plan: _Plan, offset: int, forced, absf, run: _ForcedRun):
    """(IRI in m/m, slopes averaged, continuous window IRIs) of one plan's whole run.

    ``|r|`` is ``absf`` (the forced ``|f|``) but where the run's free response has not
    decayed below 1e-18 of its start: those first samples are taken on their own.
    """
    n, modes = plan.slopes.size, run.modes
    start = np.array([offset])
    delta = plan.initial_slopes(np.array([0]))[:, None] * modes.slope_state
    delta = (delta - run.modal_at(start - 1))[0]
    # its free response, over the samples where it exceeds 1e-18 of its start
    count = min(n, modes.decay.shape[0])
    alpha = modes.out * delta
    free = (modes.decay[:count, 0] * alpha[0]).real + (modes.decay[:count, 1] * alpha[1]).real
    head = np.abs(forced[offset : offset + count] + free)
    whole = (float(np.sum(head)) + float(np.sum(absf[offset + count : offset + n]))) / n
    values = np.zeros(0)  # restart windows: :func:`_restart_windows`
    if plan.segment_state == "continuous" and plan.starts.size:
        r = absf[offset : offset + n].copy()
        r[:count] = head
        csum = np.concatenate(([0.0], np.cumsum(r)))
        # slope j spans samples j..j+k: the window from sample i0 holds its n_w slopes from i0
        values = (csum[plan.starts + plan.window_slopes] - csum[plan.starts]) / plan.window_slopes
    return whole, n, values


def _result(plan: _Plan, whole: float, n_slopes: int, values) -> IRIResult:
    dx, x0 = plan.dx, float(plan.profile.distance_m[0])
    starts_m = x0 + plan.starts * dx
    table = np.column_stack([starts_m, starts_m + plan.per_window * dx, 1000.0 * values])
    return IRIResult(
        iri_m_per_km=1000.0 * whole,
        segment_table=table,
        initial=plan.initial,
        segment_state=plan.segment_state,
        spacing_m=dx,
        base_samples=plan.k,
        resampled_from_irregular=plan.resampled,
        n_slopes=n_slopes,
        segment_m=plan.seg,
        step_m=plan.step,
    )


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
    plan = _plan(profile, segment_m, step_m, initial, segment_state, irregular_dx_m)
    (outcome,) = _evaluate([plan], plan.dx)
    return _result(plan, *outcome)


def iri_many(
    profiles,
    *,
    segment_m: float | None = None,
    step_m: float | None = None,
    initial: str = "astm",
    segment_state: str = "restart",
    irregular_dx_m: float = 0.05,
) -> list:
    """:func:`iri` of each profile, the profiles on one spacing through one filter pass.

    For several profiles on the same grid (the front, rear and track profiles of an
    estimate and their stretches between holes): their slopes are laid end to end and
    filtered once, each profile and window then runs from its own initial state, as
    in :func:`iri` (equal to it within 1e-12 relative: profiles whose spacings agree to
    12 digits share one discretisation).

    Parameters
    ----------
    profiles : sequence of Profile
    segment_m, step_m, initial, segment_state, irregular_dx_m
        As :func:`iri`, the same for every profile.

    Returns
    -------
    list of IRIResult or InputError
        One item per profile, in order: its result, or the :class:`InputError` that
        :func:`iri` raises for it (e.g. a stretch too short for an IRI).

    Examples
    --------
    >>> x = np.arange(0, 30.001, 0.25)
    >>> bump = Profile(x, np.interp(x, [0, 1, 3, 5, 30], [0, 0, 0.02, 0, 0]))
    >>> out = iri_many([bump, Profile(x[:20], bump.elevation_m[:20])])  # 30 m and 4.75 m
    >>> round(out[0].iri_m_per_km, 5), type(out[1]).__name__
    (2.04955, 'InputError')
    """
    results: list = [None] * len(profiles)
    groups: dict = {}
    for i, profile in enumerate(profiles):
        try:
            plan = _plan(profile, segment_m, step_m, initial, segment_state, irregular_dx_m)
        except InputError as exc:
            results[i] = exc
            continue
        groups.setdefault(float(f"{plan.dx:.12g}"), []).append((i, plan))
    for members in groups.values():
        plans = [plan for _, plan in members]
        for (i, plan), outcome in zip(members, _evaluate(plans, plans[0].dx)):
            results[i] = _result(plan, *outcome)
    return results
