"""State estimation: Kalman filters, the RTS smoother and every noise covariance builder."""

from __future__ import annotations

from typing import TYPE_CHECKING

from hcobs._lazy import lazy_namespace

# ``als`` itself is not re-exported here: the name would hide the module
# ``hcobs.estimation.als``; it is ``hcobs.als`` (the package top level) and
# ``hcobs.estimation.als.als``.
if TYPE_CHECKING:
    from hcobs.estimation.als import (
        AlsResult,
        als_design,
        als_from_autocovariance,
        innovation_autocovariance,
        predictor_innovations,
    )
    from hcobs.estimation.kalman import (
        DEFAULT_CONVERGENCE_TOLERANCE,
        CovarianceSequence,
        FilterResult,
        SmootherResult,
        StateEstimate,
        SteadyStateSolution,
        estimate_states,
        kalman_filter,
        model_matrices,
        posterior_samples,
        rts_smoother,
        steady_state,
        steady_state_filter,
        steady_state_response,
    )
    from hcobs.estimation.noise import (
        DiscreteNoise,
        ProfileNoise,
        augmented_process_covariance,
        default_process_noise,
        iso8608_rate_intensity,
        measurement_covariance,
        measurement_covariance_from_percent,
        measurement_noise,
        noise_variances,
        preparation_gain,
        process_covariance,
        profile_noise,
        van_loan,
        vehicle_state_labels,
    )
    from hcobs.estimation.whiteness import (
        NisResult,
        PortmanteauResult,
        highpass_autocorrelation,
        nis_test,
        portmanteau_test,
    )

#: Public name -> the submodule that defines it.
_HOME = {
    "AlsResult": "als",
    "als_design": "als",
    "als_from_autocovariance": "als",
    "innovation_autocovariance": "als",
    "predictor_innovations": "als",
    "DEFAULT_CONVERGENCE_TOLERANCE": "kalman",
    "CovarianceSequence": "kalman",
    "FilterResult": "kalman",
    "SmootherResult": "kalman",
    "StateEstimate": "kalman",
    "SteadyStateSolution": "kalman",
    "estimate_states": "kalman",
    "kalman_filter": "kalman",
    "model_matrices": "kalman",
    "posterior_samples": "kalman",
    "rts_smoother": "kalman",
    "steady_state": "kalman",
    "steady_state_filter": "kalman",
    "steady_state_response": "kalman",
    "DiscreteNoise": "noise",
    "ProfileNoise": "noise",
    "augmented_process_covariance": "noise",
    "default_process_noise": "noise",
    "iso8608_rate_intensity": "noise",
    "measurement_covariance": "noise",
    "measurement_covariance_from_percent": "noise",
    "measurement_noise": "noise",
    "noise_variances": "noise",
    "preparation_gain": "noise",
    "process_covariance": "noise",
    "profile_noise": "noise",
    "van_loan": "noise",
    "vehicle_state_labels": "noise",
    "NisResult": "whiteness",
    "PortmanteauResult": "whiteness",
    "highpass_autocorrelation": "whiteness",
    "nis_test": "whiteness",
    "portmanteau_test": "whiteness",
}

#: The package's public submodules.
_SUBMODULES = frozenset(
    {
        "als",
        "kalman",
        "noise",
        "whiteness",
    }
)

__all__ = [
    "DEFAULT_CONVERGENCE_TOLERANCE",
    "AlsResult",
    "CovarianceSequence",
    "DiscreteNoise",
    "FilterResult",
    "NisResult",
    "PortmanteauResult",
    "ProfileNoise",
    "SmootherResult",
    "StateEstimate",
    "SteadyStateSolution",
    "als_design",
    "als_from_autocovariance",
    "augmented_process_covariance",
    "default_process_noise",
    "estimate_states",
    "highpass_autocorrelation",
    "innovation_autocovariance",
    "iso8608_rate_intensity",
    "kalman_filter",
    "measurement_covariance",
    "measurement_covariance_from_percent",
    "measurement_noise",
    "model_matrices",
    "nis_test",
    "noise_variances",
    "portmanteau_test",
    "posterior_samples",
    "predictor_innovations",
    "preparation_gain",
    "process_covariance",
    "profile_noise",
    "rts_smoother",
    "steady_state",
    "steady_state_filter",
    "steady_state_response",
    "van_loan",
    "vehicle_state_labels",
]

__getattr__, __dir__ = lazy_namespace(__name__, globals(), _HOME, _SUBMODULES)
