"""From a recording and a vehicle to a road profile and its IRI."""

from __future__ import annotations

from .estimate import (
    PIPELINE_CHANNELS,
    ProfileEstimate,
    combine_tyres,
    default_process_noise,
    estimate_profile,
    measurement_noise,
    noise_variances,
    preparation_gain,
    prepare_channels,
    uniform_recording,
)

__all__ = [
    "PIPELINE_CHANNELS",
    "ProfileEstimate",
    "combine_tyres",
    "default_process_noise",
    "estimate_profile",
    "measurement_noise",
    "noise_variances",
    "preparation_gain",
    "prepare_channels",
    "uniform_recording",
]
