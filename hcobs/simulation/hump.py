"""A calibration drive: a vehicle over a single hump on a flat (or ISO-rough) road.

:func:`simulate_hump_drive` builds the road (the car at rest, an approach whose
length the seed draws, the hump, a free-vibration run-out) and drives over it with
:func:`hcobs.simulation.drive.simulate_drive`. Where the hump lies is simulation
truth: kept in the result and, under ``truth_`` keys, in the recording's metadata
(for validation only; a calibrator must not use it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from hcobs._validation import InputError, check_choice, check_finite, check_positive, seed_sequence
from hcobs.constants import DEFAULT_DT_S, DEFAULT_LOCATION_M, HUMP_HEIGHT_M, HUMP_LENGTH_M
from hcobs.recordings.recording import Recording
from hcobs.roads.profile import Profile
from hcobs.simulation.drive import DriveSimulation, simulate_drive
from hcobs.simulation.speed import SpeedProfile
from hcobs.vehicles.base import VehicleModel

__all__ = ["APPROACH_RANGE_M", "HumpDriveSimulation", "simulate_hump_drive"]

#: Default range of the approach length drawn from the seed, m.
APPROACH_RANGE_M = (5.0, 15.0)


@dataclass(frozen=True, eq=False)
class HumpDriveSimulation:
    """A simulated calibration drive over a hump (:func:`simulate_hump_drive`).

    Attributes
    ----------
    drive : DriveSimulation
    profile : Profile
        The whole road (approach, hump, free-vibration run-out).
    shape : str
    hump_length_m, hump_height_m : float
    hump_start_m : float
        Road distance where the hump starts, m (the wheelbase plus ``approach_m``).
    approach_m : float
        Distance the front tyre travels before it reaches the hump, m.
    after_m : float
        Distance the last tyre travels after leaving the hump, m.
    front_hump_time_s, rear_hump_time_s : float
        Times at which the front and the last tyre reach the start of the hump, s
        (equal for a one-tyre model).
    road_class : str or None
        ISO 8608 class of the rough road under the hump, or None (flat).
    seed : int or None
    """

    drive: DriveSimulation
    profile: Profile
    shape: str
    hump_length_m: float
    hump_height_m: float
    hump_start_m: float
    approach_m: float
    after_m: float
    front_hump_time_s: float
    rear_hump_time_s: float
    road_class: str | None
    seed: int | None

    @property
    def recording(self) -> Recording:
        """The phone recording (same as ``drive.recording``)."""
        return self.drive.recording

    def describe(self) -> str:
        """One line: hump, road, where and when the tyres meet it."""
        road = (
            "a flat road"
            if self.road_class is None
            else f"an ISO 8608 class {self.road_class} road"
        )
        return (
            f"{self.shape} hump {self.hump_length_m:g} m x {self.hump_height_m:g} m at "
            f"{self.hump_start_m:.4g} m on {road} of {self.profile.length_m:.4g} m; front tyre "
            f"at {self.front_hump_time_s:.3f} s, rear at {self.rear_hump_time_s:.3f} s; "
            f"{self.after_m:g} m after it"
        )


def _approach_m(approach_m, approach_range_m, seq) -> float:
    """The front tyre's run-up: given, or drawn uniformly from the range by ``seq``."""
    if approach_m is not None:
        return check_positive("approach_m", approach_m, allow_zero=True)
    try:
        lo, hi = (check_positive("approach_range_m", a, allow_zero=True) for a in approach_range_m)
    except TypeError:
        raise InputError(
            f"approach_range_m must be two numbers (low, high), got {approach_range_m!r}"
        ) from None
    if lo > hi:
        raise InputError(f"approach_range_m must have low <= high, got {approach_range_m!r}")
    return float(np.random.default_rng(seq).uniform(lo, hi))


def _hump_road(road_class, seq, *, total_m, dx_m, start_m, shape, length_m, height_m, ramp_m):
    """The road: flat, or ISO 8608 rough of ``road_class``, with the hump at ``start_m``."""
    from hcobs.roads import add_hump, generate_iso8608, hump

    if road_class is None:
        return hump(
            shape=shape,
            length_m=length_m,
            height_m=height_m,
            start_m=start_m,
            road_length_m=total_m,
            dx_m=dx_m,
            ramp_length_m=ramp_m,
        )
    rough = generate_iso8608(length_m=total_m, dx_m=dx_m, road_class=road_class, seed=seq).profile
    return add_hump(
        rough,
        start_m=start_m,
        shape=shape,
        length_m=length_m,
        height_m=height_m,
        ramp_length_m=ramp_m,
    )


def simulate_hump_drive(
    vehicle: VehicleModel,
    *,
    speed_mps: float = 10 / 3.6,
    speed_profile: SpeedProfile | None = None,
    location_m: float = DEFAULT_LOCATION_M,
    shape: str = "half-sine",
    hump_length_m: float = HUMP_LENGTH_M,
    hump_height_m: float = HUMP_HEIGHT_M,
    ramp_length_m: float | None = None,
    approach_m: float | None = None,
    approach_range_m: tuple[float, float] = APPROACH_RANGE_M,
    after_m: float = 15.0,
    road_class: str | None = None,
    dx_m: float = 0.01,
    dt_s: float = DEFAULT_DT_S,
    substeps: int | None = None,
    noise_percent: float = 0.0,
    acc_noise_mps2: float = 0.0,
    gyro_noise_radps: float = 0.0,
    gps_rate_hz: float = 1.0,
    gps_noise_mps: float = 0.0,
    seed=None,
) -> HumpDriveSimulation:
    """Drive over a single hump on a flat (or ISO-rough) road: a calibration record (issue 5).

    The road, from 0, is: the wheelbase ``L`` of road under the car at rest, an approach of
    ``approach_m`` (drawn uniformly from ``approach_range_m`` by the seed when not
    given, so the hump's time in the record is unknown to a calibrator), the hump
    (:func:`hcobs.roads.profile.hump_elevation`), then the wheelbase plus ``after_m`` of
    road so that the last tyre runs ``after_m`` past the hump (free vibration) before
    the front tyre reaches the end. On ``road_class`` the hump sits on a random ISO
    8608 road sampled every ``dx_m``. The hump times are stored in the result and in
    the recording metadata under ``truth_`` keys (validation only).

    Parameters
    ----------
    vehicle : VehicleModel
    speed_mps : float
        Constant speed, m/s (default 10 km/h), unless ``speed_profile`` is given.
    speed_profile : SpeedProfile, optional
    shape : {"half-sine", "trapezoid", "circular"}
    hump_length_m, hump_height_m : float
        Hump length along the road and height, m (default 0.30 x 0.05).
    ramp_length_m : float, optional
        Trapezoid ramps, m.
    approach_m : float, optional
        Front-tyre run-up to the hump, m.
    approach_range_m : (float, float)
        Range of the drawn approach, m (default 5-15 m).
    after_m : float
        Last tyre's run-out after the hump, m (default 15).
    road_class : str, optional
        ISO 8608 class A-H of the road under the hump; default flat.
    dx_m : float
        Profile spacing, m (default 0.01, the paper's).
    dt_s, substeps, noise_percent, acc_noise_mps2, gyro_noise_radps, gps_rate_hz, gps_noise_mps
        As :func:`simulate_drive`.
    seed : int, numpy.random.Generator or None
        One seed for the approach, the rough road and the noise (independent streams).

    Returns
    -------
    HumpDriveSimulation

    Examples
    --------
    >>> from hcobs.vehicles import preset
    >>> hd = simulate_hump_drive(preset("table3"), seed=1)
    >>> round(hd.approach_m, 3), round(hd.front_hump_time_s, 3)
    (11.99, 4.317)
    >>> hd.recording.metadata["truth_front_hump_time_s"]
    '4.31652'
    """
    if not isinstance(vehicle, VehicleModel):
        raise InputError(f"vehicle must be a VehicleModel, got {type(vehicle).__name__}")
    check_choice("shape", shape, ("half-sine", "trapezoid", "circular"))
    ell = check_positive("hump_length_m", hump_length_m)
    height = check_finite("hump_height_m", hump_height_m)
    after = check_positive("after_m", after_m, allow_zero=True)
    dx = check_positive("dx_m", dx_m)
    seq, recorded = seed_sequence(seed)
    approach_seq, road_seq, noise_seq = seq.spawn(3)
    approach = _approach_m(approach_m, approach_range_m, approach_seq)
    L = vehicle.wheelbase_m
    start = L + approach
    profile = _hump_road(
        road_class,
        road_seq,
        total_m=math.ceil((2 * L + approach + ell + after) / dx - 1e-9) * dx,
        dx_m=dx,
        start_m=start,
        shape=shape,
        length_m=ell,
        height_m=height,
        ramp_m=ramp_length_m,
    )
    sp = (
        speed_profile
        if speed_profile is not None
        else SpeedProfile(np.zeros(1), np.array([check_positive("speed_mps", speed_mps)]))
    )
    t_front, t_rear = sp.time_at_distance(approach), sp.time_at_distance(approach + L)
    meta = {
        "source": "hcobs simulate_hump_drive",
        "hump": f"{shape} {ell:g} m long, {height:g} m high",
        "road_under_hump": "flat" if road_class is None else f"ISO 8608 class {road_class}",
        "truth_hump_start_m": f"{start:.6g}",
        "truth_front_hump_time_s": f"{t_front:.6g}",
        "truth_rear_hump_time_s": f"{t_rear:.6g}",
    }
    drive = simulate_drive(
        vehicle,
        profile,
        speed_profile=sp,
        location_m=location_m,
        dt_s=dt_s,
        substeps=substeps,
        noise_percent=noise_percent,
        acc_noise_mps2=acc_noise_mps2,
        gyro_noise_radps=gyro_noise_radps,
        gps_rate_hz=gps_rate_hz,
        gps_noise_mps=gps_noise_mps,
        seed=noise_seq,
        metadata=meta,
    )
    seed_text = "generator" if recorded is None else str(recorded)
    recording = replace(drive.recording, metadata={**drive.recording.metadata, "seed": seed_text})
    return HumpDriveSimulation(
        drive=replace(drive, recording=recording, seed=recorded),
        profile=profile,
        shape=shape,
        hump_length_m=ell,
        hump_height_m=height,
        hump_start_m=start,
        approach_m=approach,
        after_m=after,
        front_hump_time_s=t_front,
        rear_hump_time_s=t_rear,
        road_class=road_class,
        seed=recorded,
    )
