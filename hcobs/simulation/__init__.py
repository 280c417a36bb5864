"""Simulated drives: a vehicle over a profile at a (varying) speed, recorded by a phone."""

from __future__ import annotations

from .drive import (
    APPROACH_RANGE_M,
    DriveSimulation,
    HumpDriveSimulation,
    simulate_drive,
    simulate_hump_drive,
)

__all__ = [
    "APPROACH_RANGE_M",
    "DriveSimulation",
    "HumpDriveSimulation",
    "simulate_drive",
    "simulate_hump_drive",
]
