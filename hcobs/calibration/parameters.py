"""The unknowns of the calibration (Eq. 8) and how an estimate is compared with the truth (Table 6).

The unknowns are the vehicle parameters normalised by the total mass ``m_total``
that the user gives, plus the speed::

    Gv = [kf, kr, cf, cr, ktf, ktr, Lf, mH, mf, Iz] / m_total   (Lf in m, not normalised)
    mr = m_total − mH − mf,   Lr = L − Lf  (the wheelbase L is known and fixed),   V

:data:`UNKNOWNS` lists them in that order (V in m/s). A population is an array of
shape ``(n, 11)`` of physical unknowns in that order, one individual per row.
"""

from __future__ import annotations

import numpy as np

from hcobs._validation import InputError
from hcobs.vehicles.halfcar import HalfCar

__all__ = ["PAPER_TABLE6_ERRORS_PERCENT", "UNKNOWNS", "relative_errors_percent"]

#: The unknowns of Eq. 8 in order, then the speed (SI: N/m, N s/m, m, kg, kg m², m/s).
UNKNOWNS = ("kf", "kr", "cf", "cr", "ktf", "ktr", "Lf", "mH", "mf", "Iz", "V")

#: The unknowns searched per kg of m_total (Eq. 8); Lf and V are searched as they are.
MASS_NORMALISED = ("kf", "kr", "cf", "cr", "ktf", "ktr", "mH", "mf", "Iz")

#: Table 6 of the paper: relative errors (%) of the GA's estimates (noise-free, 10 km/h).
PAPER_TABLE6_ERRORS_PERCENT = {
    "mH": 0.8,
    "mf": 6.9,
    "mr": 0.6,
    "cf": 8.1,
    "cr": 2.2,
    "kf": 9.5,
    "kr": 8.3,
    "ktf": 13.3,
    "ktr": 4.0,
    "Iz": 6.2,
    "Lf": 5.9,
    "V": 0.33,
}


def unknown_columns(params) -> dict[str, np.ndarray]:
    """The columns of a population, each of shape ``(n, 1)``, by name (:data:`UNKNOWNS`).

    A single individual of shape ``(11,)`` is a population of one.
    """
    p = np.asarray(params, dtype=float)
    if p.ndim == 1:
        p = p[None, :]
    if p.ndim != 2 or p.shape[1] != len(UNKNOWNS):
        raise InputError(
            f"params must have shape (n, {len(UNKNOWNS)}) ({' '.join(UNKNOWNS)}), "
            f"got {np.shape(params)}"
        )
    return {name: p[:, i : i + 1] for i, name in enumerate(UNKNOWNS)}


def parameter_dict(params) -> dict[str, float]:
    """One individual (shape ``(11,)``) as ``{name: value}`` for JSON."""
    return {name: float(v) for name, v in zip(UNKNOWNS, np.asarray(params).ravel())}


def relative_errors_percent(
    estimate: HalfCar,
    truth: HalfCar,
    *,
    speed_mps: float | None = None,
    true_speed_mps: float | None = None,
) -> dict[str, float]:
    """Relative errors (%) of the Table 6 parameters (mH mf mr cf cr kf kr ktf ktr Iz Lf, V).

    Examples
    --------
    >>> from hcobs.vehicles import preset
    >>> e = relative_errors_percent(preset("table6"), preset("table3"))
    >>> round(e["mf"], 1), round(e["Lf"], 1)
    (7.5, 5.7)
    """
    out = {}
    for name in ("mH", "mf", "mr", "cf", "cr", "kf", "kr", "ktf", "ktr", "Iz", "Lf"):
        t = getattr(truth, name)
        out[name] = 100.0 * abs(getattr(estimate, name) - t) / abs(t)
    if speed_mps is not None and true_speed_mps is not None:
        out["V"] = 100.0 * abs(speed_mps - true_speed_mps) / true_speed_mps
    return out
