"""State estimation: Kalman filters, the RTS smoother and every noise covariance builder."""

from __future__ import annotations

from .kalman import (
    DEFAULT_CONVERGENCE_TOLERANCE,
    CovarianceSequence,
    FilterResult,
    SmootherResult,
    SteadyStateSolution,
    kalman_filter,
    model_matrices,
    rts_smoother,
    steady_state,
    steady_state_filter,
    steady_state_response,
)
from .noise import (
    DEFAULT_HIGHPASS_HZ,
    DiscreteNoise,
    ProfileNoise,
    iso8608_rate_intensity,
    measurement_covariance,
    measurement_covariance_from_percent,
    process_covariance,
    profile_noise,
    van_loan,
)

__all__ = [
    "DEFAULT_CONVERGENCE_TOLERANCE",
    "DEFAULT_HIGHPASS_HZ",
    "CovarianceSequence",
    "DiscreteNoise",
    "FilterResult",
    "ProfileNoise",
    "SmootherResult",
    "SteadyStateSolution",
    "iso8608_rate_intensity",
    "kalman_filter",
    "measurement_covariance",
    "measurement_covariance_from_percent",
    "model_matrices",
    "process_covariance",
    "profile_noise",
    "rts_smoother",
    "steady_state",
    "steady_state_filter",
    "steady_state_response",
    "van_loan",
]
