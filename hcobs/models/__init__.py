"""State-space models of a vehicle with its phone: channels, plant, augmented, discrete."""

from __future__ import annotations

from .sensors import (
    CHANNELS,
    DEFAULT_LOCATION_M,
    PAPER_SENSORS,
    TYPICAL_NOISE_STD,
    Channel,
    SensorSet,
    parse_sensors,
)
from .statespace import (
    DEFAULT_DT_S,
    PLANT_STATES,
    augmented,
    augmented_state_names,
    discretize,
    first_order,
    plant,
)

__all__ = [
    "CHANNELS",
    "DEFAULT_DT_S",
    "DEFAULT_LOCATION_M",
    "PAPER_SENSORS",
    "PLANT_STATES",
    "TYPICAL_NOISE_STD",
    "Channel",
    "SensorSet",
    "augmented",
    "augmented_state_names",
    "discretize",
    "first_order",
    "parse_sensors",
    "plant",
]
