"""Phone exports: the apps' files read by content, the mount alignment, the clocks
merged, quality warnings, and the conversion to a recording of the car body.

The app modules (``sensor_logger``, ``phyphox``, ``sensorlog``, ``androsensor``,
``physics_toolbox``, ``generic_csv``) share one interface (``APP``, ``looks_like``,
``read``, ``write``) and are used as modules, e.g. ``hcobs.phone.sensor_logger.write``;
:func:`read_export` picks one by content."""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from hcobs.phone.convert import (
        GPS_MAX_MEDIAN_INTERVAL_S,
        GPS_MIN_FIX_EVERY_S,
        LOW_SAMPLE_RATE_HZ,
        MOUNT_CHANGE_GUARD_S,
        Conversion,
        is_recording_csv,
        load_recording,
        to_recording,
    )
    from hcobs.phone.detect import (
        APP_IDS,
        APPS,
        app_ids,
        read_export,
    )
    from hcobs.phone.export import (
        GpsTrack,
        PhoneExport,
        SensorStream,
    )
    from hcobs.phone.motion import (
        MIN_SPEED_MPS,
        MOTION_BAND_HZ,
        MOTION_WINDOW_S,
        NYQUIST_FRACTION,
        REFERENCE_BAND_HZ,
        MountMotion,
        contiguous_runs,
        deweighted_gyro_noise_radps,
        mount_motion,
    )
    from hcobs.phone.mount import (
        ACC_BIAS_MPS2,
        ACCEL_MIN_FIXES,
        ACCEL_MIN_MPS2,
        CHANGE_DEG,
        GPS_GAP_MAX_S,
        LATERAL_MAX_MPS2,
        MOUNT_WINDOW_S,
        STILL_ACC_STD_MPS2,
        STILL_GRAVITY_TOL_MPS2,
        STILL_GYRO_RMS_RADPS,
        STILL_MIN_S,
        STILL_SPEED_MPS,
        Mount,
        MountEstimate,
        estimate_mount,
        manual_mount,
        parse_mount,
    )
    from hcobs.phone.quality import (
        FRONT_REAR_BAND_SIGMAS,
        FRONT_REAR_FRACTION_LIMIT,
        FRONT_REAR_IRI_RATIO_LIMIT,
        MOUNT_MOTION_RATIO_LIMIT,
    )
    from hcobs.phone.source import (
        MAX_MEMBERS,
        ExportSource,
        open_source,
    )
    from hcobs.phone.text import (
        Table,
        decode_text,
        read_member_table,
        read_table,
    )
    from hcobs.phone.timeline import (
        EARTH_RADIUS_M,
        Timeline,
        grid_rate_hz,
        merge_clocks,
        speed_from_positions,
    )

#: Public name -> the submodule that defines it.
_HOME = {
    "GPS_MAX_MEDIAN_INTERVAL_S": "convert",
    "GPS_MIN_FIX_EVERY_S": "convert",
    "LOW_SAMPLE_RATE_HZ": "convert",
    "MOUNT_CHANGE_GUARD_S": "convert",
    "Conversion": "convert",
    "is_recording_csv": "convert",
    "load_recording": "convert",
    "to_recording": "convert",
    "APPS": "detect",
    "APP_IDS": "detect",
    "app_ids": "detect",
    "read_export": "detect",
    "GpsTrack": "export",
    "PhoneExport": "export",
    "SensorStream": "export",
    "MIN_SPEED_MPS": "motion",
    "MOTION_BAND_HZ": "motion",
    "MOTION_WINDOW_S": "motion",
    "NYQUIST_FRACTION": "motion",
    "REFERENCE_BAND_HZ": "motion",
    "MountMotion": "motion",
    "contiguous_runs": "motion",
    "deweighted_gyro_noise_radps": "motion",
    "mount_motion": "motion",
    "ACCEL_MIN_FIXES": "mount",
    "ACCEL_MIN_MPS2": "mount",
    "ACC_BIAS_MPS2": "mount",
    "CHANGE_DEG": "mount",
    "GPS_GAP_MAX_S": "mount",
    "LATERAL_MAX_MPS2": "mount",
    "MOUNT_WINDOW_S": "mount",
    "STILL_ACC_STD_MPS2": "mount",
    "STILL_GRAVITY_TOL_MPS2": "mount",
    "STILL_GYRO_RMS_RADPS": "mount",
    "STILL_MIN_S": "mount",
    "STILL_SPEED_MPS": "mount",
    "Mount": "mount",
    "MountEstimate": "mount",
    "estimate_mount": "mount",
    "manual_mount": "mount",
    "parse_mount": "mount",
    "FRONT_REAR_BAND_SIGMAS": "quality",
    "FRONT_REAR_FRACTION_LIMIT": "quality",
    "FRONT_REAR_IRI_RATIO_LIMIT": "quality",
    "MOUNT_MOTION_RATIO_LIMIT": "quality",
    "MAX_MEMBERS": "source",
    "ExportSource": "source",
    "open_source": "source",
    "Table": "text",
    "decode_text": "text",
    "read_member_table": "text",
    "read_table": "text",
    "EARTH_RADIUS_M": "timeline",
    "Timeline": "timeline",
    "grid_rate_hz": "timeline",
    "merge_clocks": "timeline",
    "speed_from_positions": "timeline",
}

#: The package's public submodules.
_SUBMODULES = frozenset(
    {
        "androsensor",
        "convert",
        "detect",
        "export",
        "generic_csv",
        "motion",
        "mount",
        "phyphox",
        "physics_toolbox",
        "quality",
        "sensor_logger",
        "sensorlog",
        "source",
        "text",
        "timeline",
        "xlsx",
    }
)

__all__ = [
    "ACCEL_MIN_FIXES",
    "ACCEL_MIN_MPS2",
    "ACC_BIAS_MPS2",
    "APPS",
    "APP_IDS",
    "CHANGE_DEG",
    "EARTH_RADIUS_M",
    "FRONT_REAR_BAND_SIGMAS",
    "FRONT_REAR_FRACTION_LIMIT",
    "FRONT_REAR_IRI_RATIO_LIMIT",
    "GPS_GAP_MAX_S",
    "GPS_MAX_MEDIAN_INTERVAL_S",
    "GPS_MIN_FIX_EVERY_S",
    "LATERAL_MAX_MPS2",
    "LOW_SAMPLE_RATE_HZ",
    "MAX_MEMBERS",
    "MIN_SPEED_MPS",
    "MOTION_BAND_HZ",
    "MOTION_WINDOW_S",
    "MOUNT_CHANGE_GUARD_S",
    "MOUNT_MOTION_RATIO_LIMIT",
    "MOUNT_WINDOW_S",
    "NYQUIST_FRACTION",
    "REFERENCE_BAND_HZ",
    "STILL_ACC_STD_MPS2",
    "STILL_GRAVITY_TOL_MPS2",
    "STILL_GYRO_RMS_RADPS",
    "STILL_MIN_S",
    "STILL_SPEED_MPS",
    "Conversion",
    "ExportSource",
    "GpsTrack",
    "Mount",
    "MountEstimate",
    "MountMotion",
    "PhoneExport",
    "SensorStream",
    "Table",
    "Timeline",
    "app_ids",
    "contiguous_runs",
    "decode_text",
    "deweighted_gyro_noise_radps",
    "estimate_mount",
    "grid_rate_hz",
    "is_recording_csv",
    "load_recording",
    "manual_mount",
    "merge_clocks",
    "mount_motion",
    "open_source",
    "parse_mount",
    "read_export",
    "read_member_table",
    "read_table",
    "speed_from_positions",
    "to_recording",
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
