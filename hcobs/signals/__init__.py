"""Signal preparation: resampling onto a uniform grid, zero-phase high-pass, integration."""

from __future__ import annotations

from hcobs.signals.channels import (
    CHANNEL_SOURCES,
    INTEGRATIONS,
    PIPELINE_CHANNELS,
    prepare_channels,
)
from hcobs.signals.preparation import (
    MIN_CUTOFF_PERIODS,
    acceleration_to_displacement,
    angular_rate_to_angle,
    highpass,
    integrate,
    integrate_highpassed,
    integrator_response,
    preparation_response,
)
from hcobs.signals.resample import (
    DEFAULT_MAX_GAP_INTERVALS,
    DEFAULT_MAX_GAP_S,
    ResampledSignal,
    SignalWarning,
    resample_uniform,
    uniform_recording,
)

__all__ = [
    "CHANNEL_SOURCES",
    "DEFAULT_MAX_GAP_INTERVALS",
    "DEFAULT_MAX_GAP_S",
    "INTEGRATIONS",
    "MIN_CUTOFF_PERIODS",
    "PIPELINE_CHANNELS",
    "ResampledSignal",
    "SignalWarning",
    "acceleration_to_displacement",
    "angular_rate_to_angle",
    "highpass",
    "integrate",
    "integrate_highpassed",
    "integrator_response",
    "preparation_response",
    "prepare_channels",
    "resample_uniform",
    "uniform_recording",
]
