"""The vehicle-model interface: what every generic module may ask of a car.

A vehicle is a linear mechanical system over its generalised coordinates ``q``
(labelled by :attr:`VehicleModel.coordinates`), driven by the road profile under
each tyre ``y`` (labelled by :attr:`VehicleModel.road_inputs`)::

    M q'' + C q' + K q = P y

Generic code (state-space builders, observability, noise, Kalman filtering,
simulation, the pipeline, reports, the command line) works only through this
interface and through signal and state *labels*, never through indices or the
parameters of one model. The half-car (:class:`hcobs.vehicles.HalfCar`) and the
quarter-car (:class:`hcobs.vehicles.QuarterCar`) implement it. See
``docs/method.md`` §1 and §10 for the equations of each.

Conventions: SI units; heave positive up; a pitch coordinate is positive when the
rear rises; ``tyre_positions_m`` are distances **behind the front tyre** along the
wheel path (the rear tyre meets the front tyre's road ``L / V`` seconds later);
road inputs are named ``y`` followed by the tyre's suffix (``yf``, ``yr``; ``y``).
``M`` is diagonal (lumped masses, coordinates at the centres of gravity). A body
that does not pitch moves alike at every point, so its channels carry no location.
"""

from __future__ import annotations

import abc
from collections.abc import Mapping
from typing import ClassVar

import numpy as np

from hcobs._validation import InputError, check_finite

__all__ = ["VehicleModel"]


class VehicleModel(abc.ABC):
    """Abstract vehicle model (see the module docstring for the conventions)."""

    #: The model's name in vehicle files (``model = "..."``), e.g. ``"half-car"``.
    model_kind: ClassVar[str] = ""

    #: Names of the model's parameters, in vehicle-file order (SI units).
    parameter_names: ClassVar[tuple[str, ...]] = ()

    #: Unit of each parameter, e.g. ``{"ms": "kg"}``.
    parameter_units: ClassVar[Mapping[str, str]] = {}

    #: What each parameter is, e.g. ``{"ms": "sprung (body) mass"}`` (for messages and files).
    parameter_descriptions: ClassVar[Mapping[str, str]] = {}

    #: Parameters that may be zero (dampings); every other parameter must be positive.
    non_negative_parameters: ClassVar[frozenset[str]] = frozenset()

    name: str
    meta: Mapping

    # -- labels ----------------------------------------------------------------------------
    @property
    @abc.abstractmethod
    def coordinates(self) -> tuple[str, ...]:
        """Labels of the generalised coordinates, in the order of ``q``."""

    @property
    @abc.abstractmethod
    def road_inputs(self) -> tuple[str, ...]:
        """Labels of the road inputs, one per tyre, in the order of ``y`` (e.g. ``yf, yr``)."""

    @property
    @abc.abstractmethod
    def road_input_descriptions(self) -> tuple[str, ...]:
        """The road input in words, in :attr:`road_inputs` order (e.g. ``front profile``)."""

    @property
    @abc.abstractmethod
    def body_description(self) -> str:
        """What settles on a steady road, in words (e.g. ``the body and axles``)."""

    @property
    @abc.abstractmethod
    def tyre_positions_m(self) -> tuple[float, ...]:
        """Distance of each tyre behind the front tyre, m, in :attr:`road_inputs` order."""

    @property
    @abc.abstractmethod
    def mode_labels(self) -> tuple[str, ...]:
        """A mode label per coordinate: the name of the mode that coordinate dominates."""

    @property
    @abc.abstractmethod
    def mass_parameters(self) -> tuple[str, ...]:
        """Names of the parameters that are masses (their sum is the total mass), kg."""

    # -- geometry of the body --------------------------------------------------------------
    @property
    @abc.abstractmethod
    def has_pitch(self) -> bool:
        """Whether the body pitches (gyro and angle channels, and channel locations, apply)."""

    @abc.abstractmethod
    def body_point_row(self, location_m: float | None) -> np.ndarray:
        """Row ``r`` with ``r @ q`` the vertical displacement of a body point, shape (n_q,).

        ``location_m`` is metres behind the front axle; models without pitch take
        ``None`` (every body point moves alike) and refuse a location.
        """

    @abc.abstractmethod
    def pitch_row(self) -> np.ndarray:
        """Row ``r`` with ``r @ q`` the body pitch angle, shape (n_q,); an error without pitch."""

    # -- matrices of M q'' + C q' + K q = P y ----------------------------------------------
    @abc.abstractmethod
    def mass_matrix(self) -> np.ndarray:
        """M, shape (n_q, n_q), diagonal."""

    @abc.abstractmethod
    def damping_matrix(self) -> np.ndarray:
        """C, shape (n_q, n_q)."""

    @abc.abstractmethod
    def stiffness_matrix(self) -> np.ndarray:
        """K, shape (n_q, n_q)."""

    @abc.abstractmethod
    def input_matrix(self) -> np.ndarray:
        """P, shape (n_q, n_y): forces from the road inputs."""

    @abc.abstractmethod
    def replace(self, **changes) -> VehicleModel:
        """A copy with some parameters changed (validated again)."""

    # -- derived, the same for every model -------------------------------------------------
    def parameters(self) -> dict[str, float]:
        """The parameters by name, in :attr:`parameter_names` order."""
        return {key: getattr(self, key) for key in self.parameter_names}

    @property
    def total_mass(self) -> float:
        """Total mass (the sum of the mass parameters), kg."""
        return float(sum(self.parameters()[name] for name in self.mass_parameters))

    @property
    def wheelbase_m(self) -> float:
        """Distance from the front tyre to the last tyre, m (0 for one tyre)."""
        return float(max(self.tyre_positions_m))

    def matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(M, C, K, P) of the equation of motion."""
        return (
            self.mass_matrix(),
            self.damping_matrix(),
            self.stiffness_matrix(),
            self.input_matrix(),
        )

    def to_dict(self) -> dict:
        """Name, model, parameters, total mass and the parameters' units as plain data."""
        return {
            "name": self.name,
            "model": self.model_kind,
            **self.parameters(),
            "total_mass": self.total_mass,
            "units": dict(self.parameter_units),
        }

    def _validate(self) -> None:
        """Check every parameter (finite; positive, or non-negative for dampings), name, meta.

        For ``__post_init__`` of the frozen dataclasses that implement the interface.
        """
        from types import MappingProxyType

        for key in self.parameter_names:
            what = f"vehicle parameter {key} ({self.parameter_descriptions[key]}"
            value = check_finite(f"{what}, {self.parameter_units[key]})", getattr(self, key))
            object.__setattr__(self, key, value)
            zero_allowed = key in self.non_negative_parameters
            if value < 0 or (value == 0 and not zero_allowed):
                least = "non-negative" if zero_allowed else "positive"
                raise InputError(
                    f"{what}) must be {least}, got {value!r} {self.parameter_units[key]}"
                )
        if not isinstance(self.name, str):
            raise InputError(f"vehicle name must be a string, got {self.name!r}")
        if not isinstance(self.meta, Mapping):
            raise InputError(f"vehicle meta must be a mapping, got {type(self.meta).__name__}")
        object.__setattr__(self, "meta", MappingProxyType(dict(self.meta)))
