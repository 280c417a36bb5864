"""The pitch half-car: parameters (Table 1), matrices M, C, K, P (Eq. 1–7), the paper's cars.

Generalised coordinates ``q = [x, theta, xf, xr]``: body heave at the centre of
gravity (m, up positive), body pitch (rad, positive when the rear rises: a body
point ``d`` metres behind the front axle moves by ``x + (d - Lf) theta``), front
and rear axle heave (m). Inputs: the road profile under the front and rear tyre,
``y = [yf, yr]`` (m). Equation of motion (Eq. 1)::

    M q'' + C q' + K q = P y

All quantities are SI: kg, kg m², N/m, N s/m, m.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import ClassVar

import numpy as np

from hcobs._validation import InputError
from hcobs.vehicles.base import VehicleModel

__all__ = [
    "COORDINATES",
    "MODE_LABELS",
    "PARAMETER_NAMES",
    "PLANT_STATES",
    "HalfCar",
    "coupling_matrix",
    "table3",
    "table6",
]

#: Names of the generalised coordinates, in the order of ``q``.
COORDINATES = ("x", "theta", "xf", "xr")

#: Parameter names of a vehicle file, in Table 1's order (SI units).
PARAMETER_NAMES = ("mH", "mf", "mr", "cf", "cr", "kf", "kr", "ktf", "ktr", "Iz", "Lf", "L")

_UNITS = {
    "mH": "kg",
    "mf": "kg",
    "mr": "kg",
    "cf": "N s/m",
    "cr": "N s/m",
    "kf": "N/m",
    "kr": "N/m",
    "ktf": "N/m",
    "ktr": "N/m",
    "Iz": "kg m^2",
    "Lf": "m",
    "L": "m",
}
_DESCRIPTIONS = {
    "mH": "sprung (body) mass",
    "mf": "front unsprung (axle) mass",
    "mr": "rear unsprung (axle) mass",
    "cf": "front suspension damping",
    "cr": "rear suspension damping",
    "kf": "front suspension stiffness",
    "kr": "rear suspension stiffness",
    "ktf": "front tyre stiffness",
    "ktr": "rear tyre stiffness",
    "Iz": "body pitch moment of inertia",
    "Lf": "distance from the front axle to the centre of gravity",
    "L": "wheelbase",
}

#: Mode labels, indexed like :data:`COORDINATES` (the coordinate that dominates the mode).
MODE_LABELS = ("bounce", "pitch", "front axle hop", "rear axle hop")

#: Names of the 8 states of the half-car's first-order form: the coordinates, then their rates.
PLANT_STATES = COORDINATES + tuple(f"{name}_dot" for name in COORDINATES)


def coupling_matrix(Lf, Lr, front, rear, tyre_front, tyre_rear) -> np.ndarray:
    """The stiffness (or damping) pattern of Eq. 1 over ``q = [x, theta, xf, xr]``.

    ``front``/``rear`` are the suspension coefficients (kf, kr or cf, cr) and
    ``tyre_front``/``tyre_rear`` the tyre ones (ktf, ktr; 0 for damping). Linear in
    the four coefficients. Arguments broadcast: arrays of shape ``s`` give an array
    of shape ``s + (4, 4)`` (a population of cars at once).

    Examples
    --------
    >>> coupling_matrix(1.0, 2.0, 10.0, 20.0, 0.0, 0.0)[1]
    array([ 30., 90., 10., -40.])
    """
    Lf, Lr, f, r, tf, tr = np.broadcast_arrays(
        *(np.asarray(v, dtype=float) for v in (Lf, Lr, front, rear, tyre_front, tyre_rear))
    )
    zero = np.zeros_like(f)
    rows = [
        [f + r, Lr * r - Lf * f, -f, -r],
        [Lr * r - Lf * f, Lf**2 * f + Lr**2 * r, Lf * f, -Lr * r],
        [-f, Lf * f, f + tf, zero],
        [-r, -Lr * r, zero, r + tr],
    ]
    return np.moveaxis(np.array(rows), (0, 1), (-2, -1))


@dataclasses.dataclass(frozen=True)
class HalfCar(VehicleModel):
    """Pitch half-car parameters (Table 1 of the paper), validated and immutable.

    Parameters
    ----------
    mH, mf, mr : float
        Body (sprung) mass and front/rear axle (unsprung) masses, kg; positive.
    cf, cr : float
        Front/rear suspension damping, N s/m; non-negative.
    kf, kr : float
        Front/rear suspension stiffness, N/m; positive.
    ktf, ktr : float
        Front/rear tyre stiffness, N/m; positive (tyres are undamped).
    Iz : float
        Body pitch moment of inertia about the centre of gravity, kg m²; positive.
    Lf : float
        Distance from the front axle back to the centre of gravity, m; ``0 < Lf < L``.
    L : float
        Wheelbase, m; positive. ``Lr = L - Lf``.
    name : str, optional
        A label used in reports.
    meta : mapping, optional
        Provenance (for example a calibration's speed, objective and seed); kept
        and written back to vehicle files, ignored by the model.

    Raises
    ------
    InputError
        If a value is not a finite number, a mass, stiffness or inertia is not
        positive, a damping is negative, or ``Lf`` is not strictly between 0 and ``L``.

    Examples
    --------
    >>> car = table3()
    >>> car.Lr
    1.47
    >>> car.total_mass
    1098.0
    """

    mH: float
    mf: float
    mr: float
    cf: float
    cr: float
    kf: float
    kr: float
    ktf: float
    ktr: float
    Iz: float
    Lf: float
    L: float
    name: str = "vehicle"
    meta: Mapping = dataclasses.field(default_factory=dict, compare=False, repr=False)

    model_kind: ClassVar[str] = "half-car"
    parameter_names: ClassVar[tuple[str, ...]] = PARAMETER_NAMES
    parameter_units: ClassVar[Mapping[str, str]] = _UNITS
    parameter_descriptions: ClassVar[Mapping[str, str]] = _DESCRIPTIONS
    non_negative_parameters: ClassVar[frozenset[str]] = frozenset({"cf", "cr"})

    def __post_init__(self):
        self._validate()
        if not 0 < self.Lf < self.L:
            raise InputError(
                "vehicle parameter Lf must be strictly between 0 and the wheelbase "
                f"L = {self.L!r} m, got {self.Lf!r} m"
            )

    # -- labels and body geometry (the VehicleModel interface) -----------------------------
    @property
    def coordinates(self) -> tuple[str, ...]:
        return COORDINATES

    @property
    def road_inputs(self) -> tuple[str, ...]:
        return ("yf", "yr")

    @property
    def road_input_descriptions(self) -> tuple[str, ...]:
        return ("front profile", "rear profile")

    @property
    def body_description(self) -> str:
        return "the body and axles"

    @property
    def tyre_positions_m(self) -> tuple[float, ...]:
        return (0.0, self.L)

    @property
    def mode_labels(self) -> tuple[str, ...]:
        return MODE_LABELS

    @property
    def mass_parameters(self) -> tuple[str, ...]:
        return ("mH", "mf", "mr")

    @property
    def has_pitch(self) -> bool:
        return True

    def body_point_row(self, location_m: float | None) -> np.ndarray:
        """``[1, d - Lf, 0, 0]``: a body point ``d`` m behind the front axle."""
        if location_m is None:
            raise InputError(
                "a half-car body point needs a location in metres behind the front axle"
            )
        return np.array([1.0, float(location_m) - self.Lf, 0.0, 0.0])

    def pitch_row(self) -> np.ndarray:
        return np.array([0.0, 1.0, 0.0, 0.0])

    # -- derived quantities ------------------------------------------------------------------
    @property
    def Lr(self) -> float:
        """Distance from the centre of gravity back to the rear axle, m."""
        return self.L - self.Lf

    def replace(self, **changes) -> HalfCar:
        """A copy with some parameters changed (validated again)."""
        return dataclasses.replace(self, **changes)

    # -- matrices (Eq. 1–7) -----------------------------------------------------------------
    def mass_matrix(self) -> np.ndarray:
        """M = diag(mH, Iz, mf, mr), ndarray of shape (4, 4)."""
        return np.diag([self.mH, self.Iz, self.mf, self.mr])

    def stiffness_matrix(self) -> np.ndarray:
        """K of Eq. 1 (suspension and tyre stiffness), ndarray of shape (4, 4), N/m and N m/rad."""
        return coupling_matrix(self.Lf, self.Lr, self.kf, self.kr, self.ktf, self.ktr)

    def damping_matrix(self) -> np.ndarray:
        """C of Eq. 1 (suspension damping; tyres undamped), ndarray of shape (4, 4)."""
        return coupling_matrix(self.Lf, self.Lr, self.cf, self.cr, 0.0, 0.0)

    def input_matrix(self) -> np.ndarray:
        """P of Eq. 1: tyre forces from the profiles [yf, yr], ndarray of shape (4, 2)."""
        return np.array([[0.0, 0.0], [0.0, 0.0], [self.ktf, 0.0], [0.0, self.ktr]])

    def to_dict(self) -> dict:
        """Name, model, the twelve parameters, ``Lr``, total mass and units (for JSON reports)."""
        data = super().to_dict()
        units = data.pop("units")
        total = data.pop("total_mass")
        return {**data, "Lr": self.Lr, "total_mass": total, "units": units}


# -- the paper's vehicles ----------------------------------------------------------------------


def table3() -> HalfCar:
    """Table 3: the paper's simulation vehicle (preset ``table3``).

    Examples
    --------
    >>> table3().total_mass
    1098.0
    """
    return HalfCar(
        mH=840,
        mf=106,
        mr=152,
        cf=2500,
        cr=2500,
        kf=20000,
        kr=26000,
        ktf=400000,
        ktr=400000,
        Iz=1100,
        Lf=1.4,
        L=2.87,
        name="table3",
    )


def table6() -> HalfCar:
    """Table 6: the vehicle the paper's GA identified, used as model error in Case 2.

    Eight of its printed estimates are taken as printed: mH 833, mf 114, mr 151,
    kf 21900, ktf 346800, ktr 416000, Iz 1168, Lf 1.48 (L = 2.87). The other three,
    cf 368, cr 391 and kr 21660, cannot be estimates of Table 3's 2500, 2500 and
    26000 (errors of 85 %, 84 % and 17 %; used as printed, they ruin Case 2's IRI:
    ``python -m analysis.table6_readings`` prints it beside the other readings).
    They match the printed relative errors, to the printed digits, against round
    values of another vehicle: 400 (1 − 0.081) = 367.6,
    400 (1 − 0.022) = 391.2, 20000 (1 + 0.083) = 21660. So the paper's errors were
    measured against cf = cr = 400 N s/m and kr = 20000 N/m, and they say which way
    each estimate was off. hcobs applies the printed relative errors, with those signs, to
    Table 3: cf = 2500 (1 − 0.081) = 2297.5, cr = 2500 (1 − 0.022) = 2445,
    kr = 26000 (1 + 0.083) = 28158. ``python -m analysis.table6_readings`` shows
    how much Case 2 depends on these three signs.

    Examples
    --------
    >>> table6().cr
    2445.0
    """
    return HalfCar(
        mH=833,
        mf=114,
        mr=151,
        cf=2297.5,
        cr=2445,
        kf=21900,
        kr=28158,
        ktf=346800,
        ktr=416000,
        Iz=1168,
        Lf=1.48,
        L=2.87,
        name="table6",
    )
