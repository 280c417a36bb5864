"""From a recording and a vehicle to a road profile and its IRI."""

from __future__ import annotations

from .estimate import (
    ProfileEstimate,
    estimate_profile,
    phone_sensors,
)
from .options import (
    FILTERS,
    PROFILE_MODELS,
    EstimateOptions,
)
from .tyres import (
    AXLE_NAMES,
    TyreEstimate,
    combine_tyres,
    on_grid,
    track_estimate,
    tyre_names,
    tyres_on_grid,
)

__all__ = [
    "AXLE_NAMES",
    "FILTERS",
    "PROFILE_MODELS",
    "EstimateOptions",
    "ProfileEstimate",
    "TyreEstimate",
    "combine_tyres",
    "estimate_profile",
    "on_grid",
    "phone_sensors",
    "track_estimate",
    "tyre_names",
    "tyres_on_grid",
]
