"""The quarter-car: one body mass on one suspension and one tyre.

Generalised coordinates ``q = [zs, zu]``: body (sprung) and axle (unsprung) heave,
m, up positive. Input: the road profile under the tyre, ``y = [y]`` (m)::

    [ms  0] q'' + [ cs -cs] q' + [ ks    -ks  ] q = [ 0] y
    [ 0 mu]       [-cs  cs]      [-ks  ks + kt]     [kt]

The preset ``golden-car`` is the ASTM E1926 reference quarter-car (the "Golden
Car" of the IRI) at a sprung mass of 250 kg: ``ks/ms = 63.3 s⁻²``,
``kt/ms = 653 s⁻²``, ``cs/ms = 6 s⁻¹``, ``mu/ms = 0.15``. All quantities SI.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import ClassVar

import numpy as np

from hcobs._validation import InputError, check_positive
from hcobs.vehicles.base import VehicleModel

__all__ = ["QUARTER_CAR_PARAMETERS", "QuarterCar", "golden_car"]

#: Parameter names of a quarter-car vehicle file, SI units.
QUARTER_CAR_PARAMETERS = ("ms", "mu", "cs", "ks", "kt")

_UNITS = {"ms": "kg", "mu": "kg", "cs": "N s/m", "ks": "N/m", "kt": "N/m"}
_DESCRIPTIONS = {
    "ms": "sprung (body) mass",
    "mu": "unsprung (axle) mass",
    "cs": "suspension damping",
    "ks": "suspension stiffness",
    "kt": "tyre stiffness",
}


@dataclasses.dataclass(frozen=True)
class QuarterCar(VehicleModel):
    """Quarter-car parameters, validated and immutable.

    Parameters
    ----------
    ms, mu : float
        Sprung and unsprung mass, kg; positive.
    cs : float
        Suspension damping, N s/m; non-negative.
    ks, kt : float
        Suspension and tyre stiffness, N/m; positive (the tyre is undamped).
    name : str, optional
        A label used in reports.
    meta : mapping, optional
        Provenance, kept and written back to vehicle files, ignored by the model.

    Examples
    --------
    >>> car = golden_car()
    >>> car.ks / car.ms, car.kt / car.ms, car.cs / car.ms, car.mu / car.ms
    (63.3, 653.0, 6.0, 0.15)
    >>> car.coordinates, car.road_inputs
    (('zs', 'zu'), ('y',))
    """

    ms: float
    mu: float
    cs: float
    ks: float
    kt: float
    name: str = "quarter-car"
    meta: Mapping = dataclasses.field(default_factory=dict, compare=False, repr=False)

    model_kind: ClassVar[str] = "quarter-car"
    parameter_names: ClassVar[tuple[str, ...]] = QUARTER_CAR_PARAMETERS
    parameter_units: ClassVar[Mapping[str, str]] = _UNITS
    parameter_descriptions: ClassVar[Mapping[str, str]] = _DESCRIPTIONS
    non_negative_parameters: ClassVar[frozenset[str]] = frozenset({"cs"})

    def __post_init__(self):
        self._validate()

    # -- labels ------------------------------------------------------------------------------
    @property
    def coordinates(self) -> tuple[str, ...]:
        return ("zs", "zu")

    @property
    def road_inputs(self) -> tuple[str, ...]:
        return ("y",)

    @property
    def road_input_descriptions(self) -> tuple[str, ...]:
        return ("profile",)

    @property
    def body_description(self) -> str:
        return "the body and axle"

    @property
    def tyre_positions_m(self) -> tuple[float, ...]:
        return (0.0,)

    @property
    def mode_labels(self) -> tuple[str, ...]:
        return ("bounce", "axle hop")

    @property
    def mass_parameters(self) -> tuple[str, ...]:
        return ("ms", "mu")

    # -- body geometry -----------------------------------------------------------------------
    @property
    def has_pitch(self) -> bool:
        return False

    def body_point_row(self, location_m: float | None) -> np.ndarray:
        if location_m is not None:
            raise InputError(
                "a quarter-car has no body length: a channel location is not allowed, "
                f"got {location_m!r} m"
            )
        return np.array([1.0, 0.0])

    def pitch_row(self) -> np.ndarray:
        raise InputError("a quarter-car does not pitch: gyro and angle channels are not available")

    # -- matrices ----------------------------------------------------------------------------
    def mass_matrix(self) -> np.ndarray:
        return np.diag([self.ms, self.mu])

    def damping_matrix(self) -> np.ndarray:
        return self.cs * np.array([[1.0, -1.0], [-1.0, 1.0]])

    def stiffness_matrix(self) -> np.ndarray:
        return np.array([[self.ks, -self.ks], [-self.ks, self.ks + self.kt]])

    def input_matrix(self) -> np.ndarray:
        return np.array([[0.0], [self.kt]])

    def replace(self, **changes) -> QuarterCar:
        return dataclasses.replace(self, **changes)


def golden_car(sprung_mass_kg: float = 250.0) -> QuarterCar:
    """The ASTM E1926 reference quarter-car scaled to a sprung mass (default 250 kg).

    The IRI's Golden Car is defined per unit sprung mass (``ks/ms = 63.3 s⁻²``,
    ``kt/ms = 653 s⁻²``, ``cs/ms = 6 s⁻¹``, ``mu/ms = 0.15``); its responses do not
    depend on the scale, which only sets the units of force.
    """
    ms = check_positive("sprung_mass_kg", sprung_mass_kg)
    return QuarterCar(
        ms=ms, mu=0.15 * ms, cs=6.0 * ms, ks=63.3 * ms, kt=653.0 * ms, name="golden-car"
    )
