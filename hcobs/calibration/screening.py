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


def feasible(
    params, *, total_mass_kg: float, wheelbase_m: float, screening: Screening | None = None
) -> np.ndarray:
    """Which individuals pass the screening (positive mr, natural frequency bands).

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
    f = natural_frequencies(params, total_mass_kg=total_mass_kg, wheelbase_m=wheelbase_m)
    lo, hi = scr.high_range_hz
    with np.errstate(invalid="ignore"):
        ok = (
            (f[:, 0] < scr.low_max_hz)
            & (f[:, 1] < scr.low_max_hz)
            & (f[:, 2] >= lo)
            & (f[:, 3] <= hi)
        )
    return ok & np.all(np.isfinite(f), axis=1)
