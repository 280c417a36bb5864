"""Generic linear time-invariant tools: the one modal-IIR engine, first-order-hold simulation,
observability that does not depend on units or sampling."""

from __future__ import annotations

from hcobs.lti.foh import (
    DEFAULT_SUBSTEPS,
    MAX_SUBSTEPS,
    FOHSimulation,
    auto_substeps,
    simulate_foh,
)
from hcobs.lti.iir import (
    DENSE_MAX_BLOCK_STEPS,
    DENSE_MIN_STATES,
    MAX_MODAL_CONDITION,
    RECURSION_METHODS,
    LinearRecursion,
    rows_times,
)
from hcobs.lti.observability import (
    DirectionWords,
    ModeObservability,
    ObservabilityResult,
    UnobservableDirection,
    describe_direction,
    naive_rank,
    observability,
)

__all__ = [
    "DEFAULT_SUBSTEPS",
    "DENSE_MAX_BLOCK_STEPS",
    "DENSE_MIN_STATES",
    "MAX_MODAL_CONDITION",
    "MAX_SUBSTEPS",
    "RECURSION_METHODS",
    "DirectionWords",
    "FOHSimulation",
    "LinearRecursion",
    "ModeObservability",
    "ObservabilityResult",
    "UnobservableDirection",
    "auto_substeps",
    "describe_direction",
    "naive_rank",
    "observability",
    "rows_times",
    "simulate_foh",
]
