"""From a recording and a vehicle to a road profile and its IRI.

The public names below are loaded on first use (PEP 562), so that the command line
can read the shared defaults of :class:`EstimateOptions` while it builds its parser
without importing the estimation machinery (start-up stays close to ``import control``).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

#: The package's public submodules.
#: The package's public submodules.
if TYPE_CHECKING:
    from hcobs.pipeline.agreement import (
        AGREEMENT_BANDS,
        AGREEMENT_MAX_HZ,
        MAX_NOISE_DISAGREEMENT,
        MIN_BINS_PER_BAND,
        MIN_COMPARED_BANDS,
        BandResiduals,
        agreement_band,
        agreement_band_edges,
        band_residuals,
        front_rear_disagreement,
        noise_disagreement,
        signal_to_noise_band,
    )
    from hcobs.pipeline.estimate import (
        LOW_RATE_NYQUIST_FACTOR,
        ProfileEstimate,
        check_sample_rate,
        estimate_profile,
        grid_positions,
        phone_sensors,
        stretches,
    )
    from hcobs.pipeline.options import (
        FILTERS,
        INTERVAL_DRAWS,
        PROFILE_MODELS,
        EstimateOptions,
    )
    from hcobs.pipeline.quality import (
        AGREEMENT_BAND_CYCLE_PER_M,
        FrontRear,
        front_rear_agreement,
    )
    from hcobs.pipeline.road_noise import (
        DEFAULT_ROAD_WINDOW_M,
        LAGS_PAST_DELAY,
        MIN_LAGS,
        PASSES,
        RESULT_KEYS,
        ROAD_LEGENDRE_TERMS,
        WHITENESS_LAGS,
        RoadNoise,
        RoadNoiseModel,
        raw_channel_model,
        road_noise_model,
        tune_noise,
    )
    from hcobs.pipeline.self_calibration import (
        BOUND_FACTOR,
        DEFAULT_ADAPT,
        DEFAULT_PRIOR_RELATIVE_STD,
        DIFFERENCE_STEP,
        IDENTIFIABLE_STD_RATIO,
        MASS_PREFERENCE,
        MASS_PRIOR_RELATIVE_STD,
        NOISE_SEED,
        REAR_SHIFT_STD_FRACTION,
        SCALE_MASS,
        STD_META_SUFFIX,
        DriveFit,
        ParameterFit,
        PreparedDrive,
        SelfCalibrationResult,
        criterion_information,
        identifiable_parameters,
        prepare_drive,
        self_calibrate,
    )
    from hcobs.pipeline.tyres import (
        AXLE_NAMES,
        TyreEstimate,
        combine_tyres,
        fill_grid,
        on_grid,
        segments_on_grid,
        state_positions_m,
        track_estimate,
        tyre_names,
        tyres_on_grid,
    )

#: Public name -> the submodule that defines it.
_HOME = {
    "AGREEMENT_BANDS": "agreement",
    "AGREEMENT_MAX_HZ": "agreement",
    "MAX_NOISE_DISAGREEMENT": "agreement",
    "MIN_BINS_PER_BAND": "agreement",
    "MIN_COMPARED_BANDS": "agreement",
    "BandResiduals": "agreement",
    "agreement_band": "agreement",
    "agreement_band_edges": "agreement",
    "band_residuals": "agreement",
    "front_rear_disagreement": "agreement",
    "noise_disagreement": "agreement",
    "signal_to_noise_band": "agreement",
    "LOW_RATE_NYQUIST_FACTOR": "estimate",
    "ProfileEstimate": "estimate",
    "check_sample_rate": "estimate",
    "estimate_profile": "estimate",
    "grid_positions": "estimate",
    "phone_sensors": "estimate",
    "stretches": "estimate",
    "FILTERS": "options",
    "INTERVAL_DRAWS": "options",
    "PROFILE_MODELS": "options",
    "EstimateOptions": "options",
    "AGREEMENT_BAND_CYCLE_PER_M": "quality",
    "FrontRear": "quality",
    "front_rear_agreement": "quality",
    "DEFAULT_ROAD_WINDOW_M": "road_noise",
    "LAGS_PAST_DELAY": "road_noise",
    "MIN_LAGS": "road_noise",
    "PASSES": "road_noise",
    "RESULT_KEYS": "road_noise",
    "ROAD_LEGENDRE_TERMS": "road_noise",
    "WHITENESS_LAGS": "road_noise",
    "RoadNoise": "road_noise",
    "RoadNoiseModel": "road_noise",
    "raw_channel_model": "road_noise",
    "road_noise_model": "road_noise",
    "tune_noise": "road_noise",
    "BOUND_FACTOR": "self_calibration",
    "DEFAULT_ADAPT": "self_calibration",
    "DEFAULT_PRIOR_RELATIVE_STD": "self_calibration",
    "DIFFERENCE_STEP": "self_calibration",
    "IDENTIFIABLE_STD_RATIO": "self_calibration",
    "MASS_PREFERENCE": "self_calibration",
    "MASS_PRIOR_RELATIVE_STD": "self_calibration",
    "NOISE_SEED": "self_calibration",
    "REAR_SHIFT_STD_FRACTION": "self_calibration",
    "SCALE_MASS": "self_calibration",
    "STD_META_SUFFIX": "self_calibration",
    "DriveFit": "self_calibration",
    "ParameterFit": "self_calibration",
    "PreparedDrive": "self_calibration",
    "SelfCalibrationResult": "self_calibration",
    "criterion_information": "self_calibration",
    "identifiable_parameters": "self_calibration",
    "prepare_drive": "self_calibration",
    "self_calibrate": "self_calibration",
    "AXLE_NAMES": "tyres",
    "TyreEstimate": "tyres",
    "combine_tyres": "tyres",
    "fill_grid": "tyres",
    "on_grid": "tyres",
    "segments_on_grid": "tyres",
    "state_positions_m": "tyres",
    "track_estimate": "tyres",
    "tyre_names": "tyres",
    "tyres_on_grid": "tyres",
}

#: The package's public submodules.
_SUBMODULES = frozenset(
    {
        "agreement",
        "estimate",
        "options",
        "quality",
        "road_noise",
        "self_calibration",
        "tyres",
    }
)

__all__ = [
    "AGREEMENT_BANDS",
    "AGREEMENT_BAND_CYCLE_PER_M",
    "AGREEMENT_MAX_HZ",
    "AXLE_NAMES",
    "BOUND_FACTOR",
    "DEFAULT_ADAPT",
    "DEFAULT_PRIOR_RELATIVE_STD",
    "DEFAULT_ROAD_WINDOW_M",
    "DIFFERENCE_STEP",
    "FILTERS",
    "IDENTIFIABLE_STD_RATIO",
    "INTERVAL_DRAWS",
    "LAGS_PAST_DELAY",
    "LOW_RATE_NYQUIST_FACTOR",
    "MASS_PREFERENCE",
    "MASS_PRIOR_RELATIVE_STD",
    "MAX_NOISE_DISAGREEMENT",
    "MIN_BINS_PER_BAND",
    "MIN_COMPARED_BANDS",
    "MIN_LAGS",
    "NOISE_SEED",
    "PASSES",
    "PROFILE_MODELS",
    "REAR_SHIFT_STD_FRACTION",
    "RESULT_KEYS",
    "ROAD_LEGENDRE_TERMS",
    "SCALE_MASS",
    "STD_META_SUFFIX",
    "WHITENESS_LAGS",
    "BandResiduals",
    "DriveFit",
    "EstimateOptions",
    "FrontRear",
    "ParameterFit",
    "PreparedDrive",
    "ProfileEstimate",
    "RoadNoise",
    "RoadNoiseModel",
    "SelfCalibrationResult",
    "TyreEstimate",
    "agreement_band",
    "agreement_band_edges",
    "band_residuals",
    "check_sample_rate",
    "combine_tyres",
    "criterion_information",
    "estimate_profile",
    "fill_grid",
    "front_rear_agreement",
    "front_rear_disagreement",
    "grid_positions",
    "identifiable_parameters",
    "noise_disagreement",
    "on_grid",
    "phone_sensors",
    "prepare_drive",
    "raw_channel_model",
    "road_noise_model",
    "segments_on_grid",
    "self_calibrate",
    "signal_to_noise_band",
    "state_positions_m",
    "stretches",
    "track_estimate",
    "tune_noise",
    "tyre_names",
    "tyres_on_grid",
]


def __getattr__(name: str) -> Any:
    # PEP 562: a public name (or a submodule) is imported on first use, so that importing
    # one submodule does not import the whole package (the CLI's start-up, docs/architecture.md).
    if name in _HOME:
        value = getattr(importlib.import_module(f"{__name__}.{_HOME[name]}"), name)
    elif name in _SUBMODULES:
        value = importlib.import_module(f"{__name__}.{name}")
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_HOME) | set(_SUBMODULES))
