"""Sensitivity of the phone's responses to the vehicle parameters (Eq. 58), Fisher information."""

from __future__ import annotations

from .systems import (
    DEFAULT_NOISE_STD,
    PAPER_LOCATIONS_M,
    PAPER_PARAMETERS,
    SENSITIVITY_PARAMETERS,
    FrequencySensitivity,
    HumpSensitivity,
    Identifiability,
    MatrixDerivatives,
    frequency_sensitivity,
    hump_inputs,
    hump_sensitivity,
    identifiability,
    matrix_derivatives,
    sensitivity_name,
    sensitivity_system,
)

__all__ = [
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
