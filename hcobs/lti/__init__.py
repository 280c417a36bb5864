"""Generic linear time-invariant tools: observability that does not depend on units or sampling."""

from __future__ import annotations

from .observability import (
    DirectionWords,
    ModeObservability,
    ObservabilityResult,
    UnobservableDirection,
    describe_direction,
    naive_rank,
    observability,
)

__all__ = [
    "DirectionWords",
    "ModeObservability",
    "ObservabilityResult",
    "UnobservableDirection",
    "describe_direction",
    "naive_rank",
    "observability",
]
