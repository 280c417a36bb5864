"""Sensitivity of the phone's responses to the vehicle parameters (Eq. 58), Fisher information."""

from __future__ import annotations

from hcobs.sensitivity.hump import (
    DEFAULT_HUMP_SPEED_MPS,
    FrequencySensitivity,
    HumpSensitivity,
    frequency_sensitivity,
    hump_inputs,
    hump_sensitivity,
)
from hcobs.sensitivity.identifiability import (
    DEFAULT_NOISE_STD,
    Identifiability,
    identifiability,
)
from hcobs.sensitivity.systems import (
    PAPER_LOCATIONS_M,
    PAPER_PARAMETERS,
    SENSITIVITY_PARAMETERS,
    MatrixDerivatives,
    matrix_derivatives,
    sensitivity_name,
    sensitivity_system,
)

__all__ = [
    "DEFAULT_HUMP_SPEED_MPS",
    "DEFAULT_NOISE_STD",
    "PAPER_LOCATIONS_M",
    "PAPER_PARAMETERS",
    "SENSITIVITY_PARAMETERS",
    "FrequencySensitivity",
    "HumpSensitivity",
    "Identifiability",
    "MatrixDerivatives",
    "frequency_sensitivity",
    "hump_inputs",
    "hump_sensitivity",
    "identifiability",
    "matrix_derivatives",
    "sensitivity_name",
    "sensitivity_system",
]
