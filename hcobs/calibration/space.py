"""The search space of the calibration: the Table 4 box around a nominal vehicle.

Search ranges (Table 4) are factors of a nominal vehicle's values
(:data:`TABLE4_FACTORS`), applied to the mass-normalised unknowns of Eq. 8
(:mod:`hcobs.calibration.parameters`); the speed range is 6–15 km/h by default.
The optimizers work on coordinates ``u`` in [0, 1] per unknown, mapped linearly
onto the box (:meth:`SearchSpace.to_physical`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from hcobs._validation import InputError, check_finite, check_positive
from hcobs.calibration.parameters import MASS_NORMALISED, UNKNOWNS
from hcobs.calibration.screening import Screening, feasible
from hcobs.vehicles.halfcar import HalfCar

__all__ = ["DEFAULT_SPEED_RANGE_KMH", "TABLE4_FACTORS", "SearchSpace", "search_space"]

#: Table 4: search range of each parameter as factors of the nominal vehicle's value.
TABLE4_FACTORS = {
    "kf": (0.3, 3.0),
    "kr": (0.3, 3.0),
    "cf": (0.3, 3.0),
    "cr": (0.3, 3.0),
    "ktf": (0.3, 3.0),
    "ktr": (0.3, 3.0),
    "Lf": (0.7, 1.3),
    "mH": (0.5, 2.0),
    "mf": (0.5, 2.0),
    "Iz": (0.3, 3.0),
}

#: Table 4: the speed range, km/h.
DEFAULT_SPEED_RANGE_KMH = (6.0, 15.0)


@dataclass(frozen=True, eq=False)
class SearchSpace:
    """The box of unknowns (Table 4) in mass-normalised units, and the fixed quantities.

    Attributes
    ----------
    lower, upper : ndarray of shape (11,)
        Bounds of ``Gv`` (Eq. 8: per-kg values of kf kr cf cr ktf ktr mH mf Iz; Lf in
        m) and V (m/s), in :data:`~hcobs.calibration.parameters.UNKNOWNS` order.
    total_mass_kg, wheelbase_m, location_m : float
    nominal : HalfCar
    screening : Screening
    """

    lower: np.ndarray
    upper: np.ndarray
    total_mass_kg: float
    wheelbase_m: float
    location_m: float
    nominal: HalfCar
    screening: Screening

    @property
    def scale(self) -> np.ndarray:
        """Factor from normalised ``Gv`` to physical units (m_total or 1), shape (11,)."""
        return np.array(
            [self.total_mass_kg if name in MASS_NORMALISED else 1.0 for name in UNKNOWNS]
        )

    def to_physical(self, u) -> np.ndarray:
        """Map coordinates ``u`` in [0, 1]^11 to physical unknowns, shape (n, 11)."""
        u = np.atleast_2d(np.asarray(u, dtype=float))
        return (self.lower + (self.upper - self.lower) * u) * self.scale

    def to_unit(self, params) -> np.ndarray:
        """Inverse of :meth:`to_physical`."""
        p = np.atleast_2d(np.asarray(params, dtype=float))
        return (p / self.scale - self.lower) / (self.upper - self.lower)

    def feasible_unit(self, u) -> np.ndarray:
        """Screening of coordinates ``u`` (inside the box and feasible), shape (n,)."""
        u = np.atleast_2d(u)
        inside = np.all((u >= 0) & (u <= 1), axis=1)
        return inside & feasible(
            self.to_physical(u),
            total_mass_kg=self.total_mass_kg,
            wheelbase_m=self.wheelbase_m,
            screening=self.screening,
        )

    def vehicle(self, params, *, name: str = "calibrated", meta=None) -> HalfCar:
        """The HalfCar of one individual (physical unknowns of shape (11,))."""
        p = dict(zip(UNKNOWNS, np.asarray(params, dtype=float).ravel()))
        return HalfCar(
            mH=p["mH"],
            mf=p["mf"],
            mr=self.total_mass_kg - p["mH"] - p["mf"],
            cf=p["cf"],
            cr=p["cr"],
            kf=p["kf"],
            kr=p["kr"],
            ktf=p["ktf"],
            ktr=p["ktr"],
            Iz=p["Iz"],
            Lf=p["Lf"],
            L=self.wheelbase_m,
            name=name,
            meta={} if meta is None else meta,
        )


def search_space(
    nominal: HalfCar,
    *,
    total_mass_kg: float,
    location_m: float,
    factors: Mapping[str, tuple[float, float]] | None = None,
    speed_range_kmh: tuple[float, float] = DEFAULT_SPEED_RANGE_KMH,
    screening: Screening | None = None,
) -> SearchSpace:
    """Table 4 ranges around a nominal vehicle, normalised by the user-given total mass.

    Parameters
    ----------
    nominal : HalfCar
        The user's guess; its wheelbase L is taken as known and fixed.
    total_mass_kg : float
        m_total, kg (sets the normalisation and mr = m_total − mH − mf).
    location_m : float
        Phone location, m behind the front axle.
    factors : mapping, optional
        Overrides of :data:`TABLE4_FACTORS` (name -> (low, high) factors).
    speed_range_kmh : (float, float)
        Speed range, km/h (Table 4: 6–15).
    screening : Screening, optional

    Returns
    -------
    SearchSpace

    Raises
    ------
    InputError
        Unknown names, non-positive or reversed factors, an Lf range reaching
        outside (0, L), a bad speed range.

    Examples
    --------
    >>> from hcobs.vehicles import preset
    >>> space = search_space(preset("table3"), total_mass_kg=1098, location_m=1.8)
    >>> round(float(space.upper[0] * 1098))        # kf up to 3 x 20000 N/m
    60000
    """
    if not isinstance(nominal, HalfCar):
        raise InputError(f"nominal must be a HalfCar, got {type(nominal).__name__}")
    mt = check_positive("total_mass_kg", total_mass_kg)
    loc = check_finite("location_m", location_m)
    table = dict(TABLE4_FACTORS)
    for name, pair in dict(factors or {}).items():
        if name not in table:
            raise InputError(
                f"range factors: unknown parameter {name!r} (expected one of {' '.join(table)})"
            )
        try:
            lo, hi = (check_positive(f"range factor of {name}", v) for v in pair)
        except TypeError:
            raise InputError(f"range factors of {name} must be (low, high), got {pair!r}") from None
        if lo > hi:
            raise InputError(f"range factors of {name} must have low <= high, got {pair!r}")
        table[name] = (lo, hi)
    try:
        vlo, vhi = (check_positive("speed_range_kmh", v) for v in speed_range_kmh)
    except TypeError:
        raise InputError(f"speed_range_kmh must be (low, high), got {speed_range_kmh!r}") from None
    if vlo >= vhi:
        raise InputError(f"speed_range_kmh must have low < high, got {speed_range_kmh!r}")
    lower, upper = np.empty(11), np.empty(11)
    for i, name in enumerate(UNKNOWNS[:-1]):
        value = getattr(nominal, name)
        norm = value / mt if name in MASS_NORMALISED else value
        lower[i], upper[i] = norm * table[name][0], norm * table[name][1]
    lower[-1], upper[-1] = vlo / 3.6, vhi / 3.6
    lf_upper = upper[UNKNOWNS.index("Lf")]
    if lf_upper >= nominal.L:
        raise InputError(
            f"the Lf range reaches {lf_upper:g} m, beyond the wheelbase "
            f"L = {nominal.L:g} m; narrow its factors"
        )
    scr = Screening() if screening is None else screening
    for array in (lower, upper):
        array.flags.writeable = False
    return SearchSpace(
        lower=lower,
        upper=upper,
        total_mass_kg=mt,
        wheelbase_m=nominal.L,
        location_m=loc,
        nominal=nominal,
        screening=scr,
    )
