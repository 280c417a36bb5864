"""The filter's channels from a phone recording: which sensor, how many integrations.

A phone records two raw sensors, the vertical acceleration (``acc``, m/s²) and the
pitch rate (``gyro``, rad/s). Every channel the filter can take is one of them
after ``p`` integrations (:data:`CHANNEL_SOURCES`): ``acc`` and ``gyro`` (p = 0),
``vel`` and ``angle`` (p = 1), ``disp`` (p = 2). :func:`prepare_channels` applies
the preparation of :mod:`hcobs.signals.preparation` (high-pass; high-pass,
integrate, high-pass) to build them.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from hcobs._validation import InputError, check_choice
from hcobs.constants import HIGHPASS_CUTOFF_HZ
from hcobs.recordings.recording import Recording

__all__ = ["CHANNEL_SOURCES", "INTEGRATIONS", "PIPELINE_CHANNELS", "prepare_channels"]

#: Raw sensor and number of integrations behind each channel the filter can take.
CHANNEL_SOURCES: dict[str, tuple[str, int]] = {
    "acc": ("acc", 0),
    "gyro": ("gyro", 0),
    "vel": ("acc", 1),
    "disp": ("acc", 2),
    "angle": ("gyro", 1),
}

#: Channels the pipeline can feed the filter from one phone.
PIPELINE_CHANNELS = tuple(CHANNEL_SOURCES)

#: How integrated channels are obtained: exact spectral, trapezoid, or a simulation's
#: exact ``disp_m`` / ``angle_rad`` columns.
INTEGRATIONS = ("spectral", "trapezoid", "exact")


def _raw(recording: Recording, sensor: str) -> np.ndarray:
    return recording.acc_mps2 if sensor == "acc" else recording.gyro_radps


def _exact(recording: Recording, kind: str) -> np.ndarray:
    if kind == "vel":
        raise InputError("integration='exact' has no exact vel column; drop vel")
    exact = recording.disp_m if kind == "disp" else recording.angle_rad
    if exact is None:
        raise InputError(
            "integration='exact' needs a recording with the exact disp_m "
            "and angle_rad columns (a simulation's)"
        )
    return exact


def prepare_channels(
    recording: Recording,
    channels: Sequence[str],
    *,
    highpass_hz: float | None = HIGHPASS_CUTOFF_HZ,
    integration: str = "spectral",
) -> np.ndarray:
    """The filter's measurements from a recording, shape (n_steps, len(channels)).

    ``acc`` and ``gyro`` are high-passed; ``vel`` and ``disp`` are the single and
    double integral of ``acc``, ``angle`` the integral of ``gyro``, each by
    :func:`hcobs.signals.preparation.integrate` (high-pass, integrate, high-pass). With
    ``highpass_hz=None`` nothing is high-passed (only sensible with
    ``integration="exact"``, the noise-free reference of ``docs/method.md``). With
    ``integration="exact"`` the recording's exact ``disp_m`` and ``angle_rad``
    columns (from a simulation) are used for ``disp`` and ``angle``.
    """
    from hcobs.signals.preparation import highpass, integrate_highpassed

    integration = check_choice("integration", integration, INTEGRATIONS)
    fs = recording.sample_rate_hz
    for kind in channels:
        if kind not in CHANNEL_SOURCES:
            raise InputError(f"channels must be among {', '.join(PIPELINE_CHANNELS)}; got {kind!r}")
    integrated = [k for k in channels if CHANNEL_SOURCES[k][1] > 0 and integration != "exact"]

    def filtered(x: np.ndarray) -> np.ndarray:
        return x if highpass_hz is None else highpass(x, sample_rate_hz=fs, cutoff_hz=highpass_hz)

    # each raw sensor is high-passed once: that is its own channel and the first step of
    # its integrals, which then share one transform
    sensors = {
        CHANNEL_SOURCES[k][0] for k in channels if CHANNEL_SOURCES[k][1] == 0 or k in integrated
    }
    names = sorted(sensors)  # the sensors high-passed in one call (columns of one filter)
    passed = {}
    if names:
        raws = filtered(np.column_stack([_raw(recording, sensor) for sensor in names]))
        passed = {sensor: raws[:, j] for j, sensor in enumerate(names)}
    integrals = {}
    if integrated:
        if highpass_hz is None:
            raise InputError("highpass_hz=None needs integration='exact' for vel, disp, angle")
        stacked = integrate_highpassed(
            np.column_stack([passed[CHANNEL_SOURCES[k][0]] for k in integrated]),
            sample_rate_hz=fs,
            n_integrations=[CHANNEL_SOURCES[k][1] for k in integrated],
            cutoff_hz=highpass_hz,
            method=integration,
        )
        integrals = {kind: stacked[:, j] for j, kind in enumerate(integrated)}
    columns = []
    for kind in channels:
        sensor, n = CHANNEL_SOURCES[kind]
        if n == 0:
            columns.append(passed[sensor])
        elif integration == "exact":
            columns.append(filtered(_exact(recording, kind)))
        else:
            columns.append(integrals[kind])
    return np.column_stack(columns)
