"""Phone recordings: the measurement types and their files."""

from __future__ import annotations

from .recording import (
    RECORDING_COLUMNS,
    Recording,
    format_recording,
    read_recording,
    write_recording,
)

__all__ = [
    "RECORDING_COLUMNS",
    "Recording",
    "format_recording",
    "read_recording",
    "write_recording",
]
