"""Vehicle models: the interface, the half-car and the quarter-car, presets, files, modes."""

from __future__ import annotations

from .base import (
    VehicleModel,
)
from .files import (
    MODELS,
    PRESETS,
    load_vehicle,
    preset,
    read_vehicle_toml,
    vehicle_from_mapping,
    vehicle_to_toml,
)
from .halfcar import (
    COORDINATES,
    MODE_LABELS,
    PARAMETER_NAMES,
    PLANT_STATES,
    HalfCar,
    coupling_matrix,
    table3,
    table6,
)
from .modal import (
    ModalAnalysis,
    Mode,
    modal_analysis,
)
from .quartercar import (
    QUARTER_CAR_PARAMETERS,
    QuarterCar,
    golden_car,
)

__all__ = [
    "COORDINATES",
    "MODELS",
    "MODE_LABELS",
    "PARAMETER_NAMES",
    "PLANT_STATES",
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
    "table3",
    "table6",
    "vehicle_from_mapping",
    "vehicle_to_toml",
]
