"""Natural-frequency screening of a population (which individuals the search may evaluate).

An individual is feasible when ``m_total − mH − mf > 0`` and its undamped natural
frequencies (ascending) satisfy ``f1, f2 < 2 Hz`` and ``5 ≤ f3, f4 ≤ 15 Hz``
(:class:`Screening`, configurable). Infeasible individuals get no fitness
(J = inf) and are never selected. In the Table 4 box around the Table 3 car only
~14 % of uniform draws are feasible, so the GA initialises by rejection sampling
and repairs infeasible offspring (:func:`hcobs.calibration.search.run_ga`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hcobs._validation import InputError, check_positive
from hcobs.calibration.parameters import unknown_columns
from hcobs.vehicles.halfcar import coupling_matrix

__all__ = ["Screening", "feasible", "natural_frequencies"]


@dataclass(frozen=True)
class Screening:
    """Constraint screening of individuals (docs/method.md, calibration).

    Parameters
    ----------
    low_max_hz : float
        The 1st and 2nd undamped natural frequencies must be below this, Hz (2).
    high_range_hz : (float, float)
        The 3rd and 4th must lie within this range, Hz (5–15).

    The rear axle mass ``m_total − mH − mf`` must be positive in any case.
    """

    low_max_hz: float = 2.0
    high_range_hz: tuple[float, float] = (5.0, 15.0)

    def __post_init__(self):
        check_positive("low_max_hz", self.low_max_hz)
        try:
            lo, hi = (check_positive("high_range_hz", v) for v in self.high_range_hz)
        except TypeError:
            raise InputError(
                f"high_range_hz must be two numbers, got {self.high_range_hz!r}"
            ) from None
        if lo > hi:
            raise InputError(f"high_range_hz must have low <= high, got {self.high_range_hz!r}")
        object.__setattr__(self, "high_range_hz", (lo, hi))


def natural_frequencies(params, *, total_mass_kg: float, wheelbase_m: float) -> np.ndarray:
    """Undamped natural frequencies of a population, ascending, Hz.

    Eigenvalues of ``M^{-1/2} K M^{-1/2}`` (symmetric, batched ``numpy.linalg.eigvalsh``);
    NaN where ``mr = m_total − mH − mf ≤ 0``.

    Returns
    -------
    ndarray of shape (n, 4)

    Examples
    --------
    >>> from hcobs.vehicles import preset
    >>> car = preset("table3")
    >>> p = [car.kf, car.kr, car.cf, car.cr, car.ktf, car.ktr, car.Lf, car.mH, car.mf, car.Iz, 3]
    >>> natural_frequencies(np.array([p]), total_mass_kg=1098, wheelbase_m=2.87).round(2)
    array([[ 1.11,  1.46,  8.43, 10.02]])
    """
    c = unknown_columns(params)
    kf, kr, ktf, ktr, Lf = (c[k][:, 0] for k in ("kf", "kr", "ktf", "ktr", "Lf"))
    Lr = float(wheelbase_m) - Lf
    mr = float(total_mass_kg) - c["mH"][:, 0] - c["mf"][:, 0]
    ok = mr > 0
    K = coupling_matrix(Lf, Lr, kf, kr, ktf, ktr)  # (n, 4, 4), Eq. 1
    m = np.stack([c["mH"][:, 0], c["Iz"][:, 0], c["mf"][:, 0], np.where(ok, mr, 1.0)], axis=1)
    s = 1.0 / np.sqrt(m)
    lam = np.linalg.eigvalsh(K * s[:, :, None] * s[:, None, :])
    out = np.sqrt(np.maximum(lam, 0.0)) / (2 * np.pi)
    out[~ok] = np.nan
    return out


#: Relative margins below which the inertia count leaves an individual to the eigenvalues: an
#: axle pivot within this share of its terms (so the condensed springs carry at most ~1e-10
#: relative error), and a body determinant within the smaller one of the sum of its terms'
#: magnitudes. Only individuals that close to a band edge take the eigenvalue path.
_PIVOT_MARGIN, _DETERMINANT_MARGIN = 1e-6, 1e-8


def _count_below(c, total_mass_kg: float, wheelbase_m: float, omega2):
    """Eigenvalues of ``M⁻¹K`` below each ``omega2`` (rad²/s²) per individual, and where unsure.

    Sylvester's law of inertia: the count is the number of negative pivots of
    ``K − ω² M`` (``M`` positive definite). The axles are eliminated first (pivots
    ``Df = kf + ktf − ω² mf``, ``Dr``), leaving the body's 2×2 Schur complement with the
    condensed springs ``ef = kf (ktf − ω² mf) / Df`` (``er`` alike)::

        S11 = ef + er − ω² mH,   det S = ef er L² − ω² (mH (Lf² ef + Lr² er) + Iz (ef + er))
                                        + ω⁴ mH Iz

    (the ``(Lr er − Lf ef)²`` of ``S11 S22 − S12²`` cancels into ``ef er L²``). ``det S < 0``:
    one negative eigenvalue of S, ``> 0``: none or two as the sign of ``S11``. ``unsure`` marks
    a pivot or determinant within :data:`_PIVOT_MARGIN`, :data:`_DETERMINANT_MARGIN` of zero.

    Parameters
    ----------
    omega2 : ndarray of shape (m, 1)
        The squared angular frequencies, all at once.

    Returns
    -------
    count : ndarray of int, shape (m, n)
    unsure : ndarray of bool, shape (n,)
        Unsure at any of the ``omega2``.
    """
    kf, kr, ktf, ktr, Lf, mH, mf, Iz = (
        c[k][:, 0] for k in ("kf", "kr", "ktf", "ktr", "Lf", "mH", "mf", "Iz")
    )
    Lr = float(wheelbase_m) - Lf
    mr = float(total_mass_kg) - mH - mf
    count = np.zeros((omega2.shape[0], kf.size), dtype=np.int64)
    unsure = np.zeros(count.shape, dtype=bool)
    springs = []
    for k, kt, m in ((kf, ktf, mf), (kr, ktr, mr)):
        tyre = kt - omega2 * m
        pivot = k + tyre
        count += pivot < 0
        unsure |= np.abs(pivot) <= _PIVOT_MARGIN * (k + kt + omega2 * m)
        with np.errstate(divide="ignore", invalid="ignore"):  # zero pivots are unsure rows
            springs.append(k * tyre / pivot)
    ef, er = springs
    body_f, body_r = Lf * Lf * ef + Lr * Lr * er, ef + er
    product = ef * er * float(wheelbase_m) ** 2
    inertia = omega2 * omega2 * (mH * Iz)
    det = product - omega2 * (mH * body_f + Iz * body_r) + inertia
    size = np.abs(product) + omega2 * (mH * np.abs(body_f) + Iz * np.abs(body_r)) + inertia
    with np.errstate(invalid="ignore"):  # NaN after a zero pivot: unsure
        unsure |= ~(np.abs(det) > _DETERMINANT_MARGIN * size)
    count += np.where(det < 0, 1, np.where(body_r - omega2 * mH < 0, 2, 0))
    return count, np.any(unsure, axis=0)


def feasible(
    params, *, total_mass_kg: float, wheelbase_m: float, screening: Screening | None = None
) -> np.ndarray:
    """Which individuals pass the screening (positive mr, natural frequency bands).

    The bands are tested by counting the eigenvalues of ``M⁻¹K`` below each edge
    (:func:`_count_below`, a closed-form inertia count: no eigenvalues): ``f1, f2 < low``
    is at least two below ``(2π low)²``, ``f3 ≥ lo`` at most two below ``(2π lo)²``,
    ``f4 ≤ hi`` all four below ``(2π hi)²`` (``f4 = hi`` exactly is unsure, see below). An
    individual within rounding of an edge (``unsure``, ~1e-6 of them) is screened by
    :func:`natural_frequencies` as it always was, so the verdict is the eigenvalues' (the
    tests compare the two on populations and on individuals at the edges).

    Returns
    -------
    ndarray of bool, shape (n,)

    Examples
    --------
    >>> from hcobs.vehicles import preset
    >>> car = preset("table3")
    >>> p = [car.kf, car.kr, car.cf, car.cr, car.ktf, car.ktr, car.Lf, car.mH, car.mf, car.Iz, 3]
    >>> heavy = list(p); heavy[7] = 1000.0                    # mH + mf > m_total
    >>> feasible(np.array([p, heavy]), total_mass_kg=1098, wheelbase_m=2.87)
    array([ True, False])
    """
    scr = Screening() if screening is None else screening
    c = unknown_columns(params)
    positive = float(total_mass_kg) - c["mH"][:, 0] - c["mf"][:, 0] > 0
    edges_hz = np.array([[scr.low_max_hz], [scr.high_range_hz[0]], [scr.high_range_hz[1]]])
    count, unsure = _count_below(c, total_mass_kg, wheelbase_m, (2 * np.pi * edges_hz) ** 2)
    ok = positive & (count[0] >= 2) & (count[1] <= 2) & (count[2] == 4)
    redo = np.flatnonzero(unsure & positive)
    if redo.size:
        ok[redo] = _feasible_by_frequencies(
            np.asarray(params, dtype=float).reshape(-1, 11)[redo],
            total_mass_kg=total_mass_kg,
            wheelbase_m=wheelbase_m,
            screening=scr,
        )
    return ok


def _feasible_by_frequencies(params, *, total_mass_kg, wheelbase_m, screening: Screening):
    """The screening from :func:`natural_frequencies` (the eigenvalues themselves)."""
    f = natural_frequencies(params, total_mass_kg=total_mass_kg, wheelbase_m=wheelbase_m)
    lo, hi = screening.high_range_hz
    with np.errstate(invalid="ignore"):
        ok = (
            (f[:, 0] < screening.low_max_hz)
            & (f[:, 1] < screening.low_max_hz)
            & (f[:, 2] >= lo)
            & (f[:, 3] <= hi)
        )
    return ok & np.all(np.isfinite(f), axis=1)
