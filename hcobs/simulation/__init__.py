"""Simulated drives: a vehicle over a profile at a (varying) speed, recorded by a phone."""

from __future__ import annotations

from .drive import (
    APPROACH_RANGE_M,
    DEFAULT_SUBSTEPS,
    MAX_SUBSTEPS,
    DriveSimulation,
    FOHSimulation,
    HumpDriveSimulation,
    auto_substeps,
    simulate_drive,
    simulate_foh,
    simulate_hump_drive,
)

__all__ = [
    "APPROACH_RANGE_M",
    "DEFAULT_SUBSTEPS",
    "MAX_SUBSTEPS",
    "DriveSimulation",
    "FOHSimulation",
    "HumpDriveSimulation",
    "auto_substeps",
    "simulate_drive",
    "simulate_foh",
    "simulate_hump_drive",
]
