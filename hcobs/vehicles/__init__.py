"""Vehicle models: the interface, the half-car and the quarter-car, presets, files, modes."""

from __future__ import annotations

from .base import (
    VehicleModel,
)
from .halfcar import (
    COORDINATES,
    PARAMETER_NAMES,
    PRESETS,
    HalfCar,
    ModalAnalysis,
    Mode,
    coupling_matrix,
    load_vehicle,
    modal_analysis,
    preset,
    read_vehicle_toml,
    vehicle_to_toml,
)
from .quartercar import (
    QUARTER_CAR_PARAMETERS,
    QuarterCar,
    golden_car,
)

__all__ = [
    "COORDINATES",
    "PARAMETER_NAMES",
    "PRESETS",
    "QUARTER_CAR_PARAMETERS",
    "HalfCar",
    "ModalAnalysis",
    "Mode",
    "QuarterCar",
    "VehicleModel",
    "coupling_matrix",
    "golden_car",
    "load_vehicle",
    "modal_analysis",
    "preset",
    "read_vehicle_toml",
    "vehicle_to_toml",
]
