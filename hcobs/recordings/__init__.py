"""Phone recordings: the measurement types and their files."""

from __future__ import annotations

from .recording import (
    RECORDING_COLUMNS,
    Recording,
    SpeedProfile,
    format_recording,
    read_recording,
    read_speed_profile,
    write_recording,
)

__all__ = [
    "RECORDING_COLUMNS",
    "Recording",
    "SpeedProfile",
    "format_recording",
    "read_recording",
    "read_speed_profile",
    "write_recording",
]
