"""Simulated drives: a vehicle over a profile at a (varying) speed, recorded by a phone."""

from __future__ import annotations

from .drive import (
    DEFAULT_SUBSTEPS,
    MAX_SUBSTEPS,
    DriveSimulation,
    FOHSimulation,
    auto_substeps,
    simulate_drive,
    simulate_foh,
)
from .hump import (
    APPROACH_RANGE_M,
    HumpDriveSimulation,
    simulate_hump_drive,
)
from .speed import (
    SpeedProfile,
    read_speed_profile,
)

__all__ = [
    "APPROACH_RANGE_M",
    "DEFAULT_SUBSTEPS",
    "MAX_SUBSTEPS",
    "DriveSimulation",
    "FOHSimulation",
    "HumpDriveSimulation",
    "SpeedProfile",
    "auto_substeps",
    "read_speed_profile",
    "simulate_drive",
    "simulate_foh",
    "simulate_hump_drive",
]
