"""Signal preparation: resampling onto a uniform grid, zero-phase high-pass, integration."""

from __future__ import annotations

from .preparation import (
    DEFAULT_CUTOFF_HZ,
    DEFAULT_ORDER,
    ResampledSignal,
    SignalWarning,
    acceleration_to_displacement,
    angular_rate_to_angle,
    highpass,
    integrate,
    preparation_response,
    resample_uniform,
)

__all__ = [
    "DEFAULT_CUTOFF_HZ",
    "DEFAULT_ORDER",
    "ResampledSignal",
    "SignalWarning",
    "acceleration_to_displacement",
    "angular_rate_to_angle",
    "highpass",
    "integrate",
    "preparation_response",
    "resample_uniform",
]
