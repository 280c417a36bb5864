"""Simulated drives: a vehicle over a profile at a (varying) speed, recorded by a phone."""

from __future__ import annotations

from hcobs.simulation.drive import (
    DriveSimulation,
    simulate_drive,
)
from hcobs.simulation.hump import (
    APPROACH_RANGE_M,
    HumpDriveSimulation,
    simulate_hump_drive,
)
from hcobs.simulation.speed import (
    SpeedProfile,
    read_speed_profile,
)

__all__ = [
    "APPROACH_RANGE_M",
    "DriveSimulation",
    "HumpDriveSimulation",
    "SpeedProfile",
    "read_speed_profile",
    "simulate_drive",
    "simulate_hump_drive",
]
