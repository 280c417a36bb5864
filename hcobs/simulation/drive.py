"""Drive simulation: a half-car over a road profile, recorded by a phone on the body.

Geometry
--------
The rear tyre is at road distance ``s(t)`` and the front tyre at ``s(t) + L``
(L the wheelbase): the rear tyre meets every point of the road exactly ``L`` of
travel after the front one, whatever the speed, so a varying speed is exact. At
``t = 0`` the rear axle stands on the first sample of the profile (distance
``x0``) and the front one ``L`` further; the drive ends at the last phone
sample before the front tyre passes the end of the profile. Both tyres are thus
always on the given profile, which is read as piecewise linear between its
samples (``numpy.interp``), whatever its spacing compared with ``V dt``.

Integration
-----------
The plant is :func:`hcobs.models.statespace.plant` (the same ``control.StateSpace`` the
estimators use). Its inputs ``[yf, yr]`` are evaluated on an internal grid of
step ``h = dt / N`` (``N`` substeps per phone sample) and held **first-order**
(linear) between grid points; over each internal step the state is propagated
**exactly** for that linear input (the first-order-hold discretisation, from
one matrix exponential of the block matrix ``[[A, B, 0], [0, 0, I], [0, 0, 0]] h``).
The N internal steps of one phone interval are lifted into one step,
``x[k+1] = e^{A dt} x[k] + Σ_m W_m u[kN + m]`` (m = 0..N), whose forcing for
all k is one matrix product; the recursion itself runs in modal coordinates
as first-order complex IIR filters (``scipy.signal.lfilter``), so nothing
loops in Python per step. (If the plant is not safely diagonalisable, the
lifted recursion runs as a Python loop per phone sample, not per internal step.)
The only error is the piecewise-linear approximation of the input between
internal grid points where a kink of the road falls inside an internal step:
O(h²). Measured on a class C road (dx 0.05 m) with the default 20 substeps
(h = 0.5 ms), as the largest difference over the channel's standard deviation:
halving h changes acc by 9e-5 and gyro by 4e-5 at 30 km/h (8e-4 and 7e-4 at
100 km/h), and ``scipy.integrate.solve_ivp`` (DOP853, rtol 1e-12, restarted at
every kink) differs by 1.1e-4 (acc) and 6.5e-5 (gyro). Inputs linear in time
(a constant grade) are integrated exactly. A 13 km drive at 30 km/h (156 000
samples, 3.1 million internal steps) takes under a second.

Channels
--------
Sample k is at ``t = k dt``. ``acc`` is the vertical acceleration at the phone,
``x'' + (d − Lf) θ''`` (m/s²), ``gyro`` the pitch rate ``θ'`` (rad/s); the exact
``disp`` ``x + (d − Lf) θ`` (m) and ``angle`` ``θ`` (rad) are kept too (the
paper's Case 1 "exact integration" reference). Noise (Eq. 55):
``x_m = x + (Ep/100) N σ(x)`` with σ the standard deviation of the noise-free
channel over the drive, and/or white noise of a given standard deviation in
physical units (both: the variances add). GPS speed is sampled every
``1 / gps_rate_hz`` s (one row in 100 at 100 Hz and 1 Hz), with optional white
noise, and carried in the recording on the rows of the fixes only (NaN
between, see :mod:`hcobs.recordings.recording`).

Randomness: one ``seed`` gives independent streams (``numpy.random.SeedSequence``
children) for the acc noise, the gyro noise and the GPS noise, in that order; the
standard normals are drawn whatever the noise levels, so changing one level
does not change the others' realisations. The same seed gives the same numbers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from hcobs._validation import (
    InputError,
    as_finite_array,
    check_choice,
    check_finite,
    check_positive,
)
from hcobs.lti.foh import _check_substeps, _integrate, auto_substeps
from hcobs.models.sensors import DEFAULT_LOCATION_M
from hcobs.recordings.recording import Recording, SpeedProfile
from hcobs.roads.profile import Profile
from hcobs.vehicles.halfcar import HalfCar

__all__ = [
    "APPROACH_RANGE_M",
    "DriveSimulation",
    "HumpDriveSimulation",
    "simulate_drive",
    "simulate_hump_drive",
]

_CHANNELS = "acc,gyro,disp,angle"


# ----------------------------------------------------------------------- drives


@dataclass(frozen=True, eq=False)
class DriveSimulation:
    """A simulated drive: the phone's recording and the truth behind it.

    Sample k of every array is at ``time_s[k] = k dt_s``.

    Attributes
    ----------
    recording : Recording
        What the phone records: noisy ``acc_mps2``, ``gyro_radps``, and the GPS
        fixes on their rows (NaN between); metadata describe the simulation.
    time_s : ndarray of shape (n_steps,)
    rear_distance_m, front_distance_m : ndarray of shape (n_steps,)
        Road distance under the rear and front tyre, m (``front = rear + L``).
    speed_mps : ndarray of shape (n_steps,)
        True speed, m/s.
    front_profile_m, rear_profile_m : ndarray of shape (n_steps,)
        True profile under each tyre, m (the plant inputs ``yf``, ``yr``).
    states : ndarray of shape (n_steps, 8)
        Plant states :data:`hcobs.models.statespace.PLANT_STATES` (m, rad, m/s, rad/s).
    acc_mps2, gyro_radps : ndarray of shape (n_steps,)
        Noise-free vertical acceleration at the phone (m/s²) and pitch rate (rad/s).
    disp_m, angle_rad : ndarray of shape (n_steps,)
        Exact vertical displacement at the phone (m) and pitch angle (rad).
    acc_noise_std_mps2, gyro_noise_std_radps : float
        Standard deviation of the noise added to acc and gyro.
    gps_time_s, gps_speed_mps : ndarray of shape (n_fixes,)
        GPS fix times and (noisy) speeds.
    vehicle : HalfCar
    location_m : float
        Phone location, m behind the front axle.
    dt_s : float
    substeps : int
        Internal steps per phone sample.
    recursion : str
        ``"modal"`` or ``"loop"`` (see :func:`simulate_foh`).
    seed : int or None
        Entropy that reproduces the noise (None if a Generator was given).
    """

    recording: Recording
    time_s: np.ndarray
    rear_distance_m: np.ndarray
    front_distance_m: np.ndarray
    speed_mps: np.ndarray
    front_profile_m: np.ndarray
    rear_profile_m: np.ndarray
    states: np.ndarray
    acc_mps2: np.ndarray
    gyro_radps: np.ndarray
    disp_m: np.ndarray
    angle_rad: np.ndarray
    acc_noise_std_mps2: float
    gyro_noise_std_radps: float
    gps_time_s: np.ndarray
    gps_speed_mps: np.ndarray
    vehicle: HalfCar
    location_m: float
    dt_s: float
    substeps: int
    recursion: str
    seed: int | None

    @property
    def n_steps(self) -> int:
        """Number of phone samples."""
        return int(self.time_s.size)

    def recording_with_exact(self) -> Recording:
        """The recording plus the exact ``disp_m`` and ``angle_rad`` columns (Case 1 reference)."""
        return replace(self.recording, disp_m=self.disp_m, angle_rad=self.angle_rad)

    def truth_columns(self) -> dict[str, np.ndarray]:
        """The truth as named columns of shape (n_steps,), for a CSV or a DataFrame."""
        return {
            "t_s": self.time_s,
            "rear_distance_m": self.rear_distance_m,
            "front_distance_m": self.front_distance_m,
            "speed_mps": self.speed_mps,
            "front_profile_m": self.front_profile_m,
            "rear_profile_m": self.rear_profile_m,
            "acc_mps2": self.acc_mps2,
            "gyro_radps": self.gyro_radps,
            "disp_m": self.disp_m,
            "angle_rad": self.angle_rad,
        }

    def describe(self) -> str:
        """One line: vehicle, duration, distance, speeds, noise."""
        v = self.speed_mps
        speed = (
            f"{v[0] * 3.6:.4g} km/h"
            if np.ptp(v) == 0
            else f"{v.min() * 3.6:.4g}-{v.max() * 3.6:.4g} km/h"
        )
        return (
            f"{self.vehicle.name} over {self.rear_distance_m[-1] - self.rear_distance_m[0]:.6g} m "
            f"at {speed}: {self.n_steps} samples at {1 / self.dt_s:g} Hz "
            f"({self.time_s[-1]:.6g} s), phone at {self.location_m:g} m, noise std "
            f"acc {self.acc_noise_std_mps2:.3g} m/s^2, gyro {self.gyro_noise_std_radps:.3g} rad/s, "
            f"{self.gps_time_s.size} GPS fixes, {self.substeps} substeps ({self.recursion})"
        )


def _seed_sequence(seed):
    """(SeedSequence, recorded int or None) from an int, a Generator, a SeedSequence or None."""
    if isinstance(seed, np.random.SeedSequence):
        return seed, None
    if isinstance(seed, np.random.Generator):
        return np.random.SeedSequence(seed.integers(0, 2**63, size=4).tolist()), None
    if seed is None:
        ss = np.random.SeedSequence()
        return ss, int(ss.entropy)
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputError(f"seed must be a non-negative integer or a Generator, got {seed!r}")
    return np.random.SeedSequence(int(seed)), int(seed)


def _noise_level(name, value):
    return check_positive(name, value, allow_zero=True)


def simulate_drive(
    vehicle: HalfCar,
    profile: Profile,
    *,
    speed_mps: float | None = None,
    speed_profile: SpeedProfile | None = None,
    location_m: float = DEFAULT_LOCATION_M,
    dt_s: float = 0.01,
    substeps: int | None = None,
    duration_s: float | None = None,
    noise_percent: float = 0.0,
    acc_noise_mps2: float = 0.0,
    gyro_noise_radps: float = 0.0,
    gps_rate_hz: float = 1.0,
    gps_noise_mps: float = 0.0,
    initial_state="static",
    seed=None,
    metadata=None,
) -> DriveSimulation:
    """Drive a half-car over a profile and record it with a phone (see the module docstring).

    Parameters
    ----------
    vehicle : HalfCar
    profile : Profile
        Road profile; the rear tyre starts on its first sample, the front tyre
        ``vehicle.L`` further. Must be longer than the wheelbase.
    speed_mps : float, optional
        Constant speed, m/s. Give this or ``speed_profile``.
    speed_profile : SpeedProfile, optional
        Speed against time (linear between knots, held after the last).
    location_m : float
        Phone location, m behind the front axle (default 1.8).
    dt_s : float
        Phone sampling interval, s (default 0.01: 100 Hz).
    substeps : int, optional
        Internal steps per phone sample; default :func:`auto_substeps`.
    duration_s : float, optional
        Stop earlier (default: when the front tyre reaches the end of the profile).
    noise_percent : float
        Ep of Eq. 55: noise standard deviation as a percentage of each channel's
        standard deviation (acc and gyro).
    acc_noise_mps2, gyro_noise_radps : float
        Additional white noise standard deviations in physical units.
    gps_rate_hz : float
        GPS fix rate, Hz (default 1); fixes at the rows ``k = round(i / (rate dt))``.
    gps_noise_mps : float
        Standard deviation of the GPS speed noise, m/s (speeds are clipped at 0).
    initial_state : {"static", "zero"} or array_like of shape (8,)
        ``"static"`` (default): at rest in static equilibrium on the initial profile
        heights (``K q = P y(0)``); ``"zero"``: all states zero.
    seed : int, numpy.random.Generator, numpy.random.SeedSequence or None
        Randomness for the noise; None draws fresh entropy (recorded in the result).
    metadata : mapping of str to str, optional
        Extra metadata for the recording.

    Returns
    -------
    DriveSimulation
        ``n_steps`` phone samples, ``n_steps = floor(t_end / dt) + 1``.

    Raises
    ------
    InputError
        Bad values, a profile not longer than the wheelbase, both or neither speed
        options, a duration beyond the end of the profile.

    Examples
    --------
    >>> from hcobs.roads.profile import generate_iso8608
    >>> from hcobs.vehicles.halfcar import preset
    >>> road = generate_iso8608(length_m=100.0, road_class="C", seed=1).profile
    >>> drive = simulate_drive(preset("table3"), road, speed_mps=10.0, noise_percent=10, seed=1)
    >>> drive.n_steps, drive.recording.gps_time_s.size
    (972, 10)
    >>> bool(np.allclose(drive.rear_distance_m + 2.87, drive.front_distance_m))
    True
    """
    if not isinstance(vehicle, HalfCar):
        raise InputError(f"vehicle must be a HalfCar, got {type(vehicle).__name__}")
    if not isinstance(profile, Profile):
        raise InputError(f"profile must be a Profile, got {type(profile).__name__}")
    if (speed_mps is None) == (speed_profile is None):
        raise InputError("give exactly one of speed_mps and speed_profile")
    if speed_profile is None:
        v = check_positive("speed_mps", speed_mps)
        speed_profile = SpeedProfile([0.0], [v])
    elif not isinstance(speed_profile, SpeedProfile):
        raise InputError(
            f"speed_profile must be a SpeedProfile, got {type(speed_profile).__name__}"
        )
    location = check_finite("location_m", location_m)
    dt = check_positive("dt_s", dt_s)
    ep = _noise_level("noise_percent", noise_percent)
    acc_phys = _noise_level("acc_noise_mps2", acc_noise_mps2)
    gyro_phys = _noise_level("gyro_noise_radps", gyro_noise_radps)
    gps_rate = check_positive("gps_rate_hz", gps_rate_hz)
    gps_sigma = _noise_level("gps_noise_mps", gps_noise_mps)
    seq, recorded = _seed_sequence(seed)

    L = vehicle.L
    x_start, x_end = float(profile.distance_m[0]), float(profile.distance_m[-1])
    travel = x_end - x_start - L
    if travel <= 0:
        raise InputError(
            f"profile must be longer than the wheelbase L = {L:g} m, got {profile.length_m:g} m"
        )
    t_end = speed_profile.time_at_distance(travel)
    if duration_s is not None:
        d = check_positive("duration_s", duration_s)
        if d > t_end * (1 + 1e-12):
            raise InputError(
                f"duration_s must be at most {t_end:.6g} s (the front tyre reaches the end of the "
                f"profile), got {d:g}"
            )
        t_end = d
    n_steps = math.floor(t_end / dt * (1 + 1e-12) + 1e-9) + 1
    if n_steps < 2:
        raise InputError(f"the drive is shorter than one sample ({t_end:.3g} s < dt = {dt:g} s)")
    v_max = float(np.max(speed_profile.speed_mps))
    N = auto_substeps(profile, v_max, dt) if substeps is None else _check_substeps(substeps)

    from hcobs.models.statespace import plant

    sys = plant(vehicle, _CHANNELS, location_m=location)
    A, B, C, D = (np.asarray(M, dtype=float) for M in (sys.A, sys.B, sys.C, sys.D))
    xp, yp = profile.distance_m, profile.elevation_m
    h = dt / N
    travel_cap = travel  # rounding guard: never read beyond the end of the profile

    def input_fn(j0, j1):
        s = np.minimum(speed_profile.distance_at(np.arange(j0, j1) * h), travel_cap) + x_start
        return np.column_stack((np.interp(s + L, xp, yp), np.interp(s, xp, yp)))

    if isinstance(initial_state, str):
        check_choice("initial_state", initial_state, ("static", "zero"))
        x0 = np.zeros(8)
        if initial_state == "static":
            _, _, K, P = vehicle.matrices()
            x0[:4] = np.linalg.solve(K, P @ input_fn(0, 1)[0])
    else:
        x0 = as_finite_array("initial_state", initial_state, shape=(8,))

    states, outputs, u_outer, used = _integrate(
        A, B, C, D, input_fn, n_steps, dt=dt, substeps=N, x0=x0, recursion="auto"
    )
    time = np.arange(n_steps) * dt
    rear = np.minimum(speed_profile.distance_at(time), travel_cap) + x_start
    speed = speed_profile.speed_at(time)
    acc, gyro, disp, angle = (outputs[:, i].copy() for i in range(4))

    acc_seq, gyro_seq, gps_seq = seq.spawn(3)
    acc_std = math.hypot(ep / 100.0 * float(np.std(acc)), acc_phys)
    gyro_std = math.hypot(ep / 100.0 * float(np.std(gyro)), gyro_phys)
    acc_meas = acc + acc_std * np.random.default_rng(acc_seq).standard_normal(n_steps)
    gyro_meas = gyro + gyro_std * np.random.default_rng(gyro_seq).standard_normal(n_steps)
    per_fix = 1.0 / (gps_rate * dt)
    n_fix = math.floor((n_steps - 1) / per_fix * (1 + 1e-12) + 1e-9) + 1
    rows = np.unique(np.rint(np.arange(n_fix) * per_fix).astype(int))
    rows = rows[rows < n_steps]
    gps = speed[rows] + gps_sigma * np.random.default_rng(gps_seq).standard_normal(rows.size)
    gps = np.maximum(gps, 0.0)
    speed_column = np.full(n_steps, np.nan)
    speed_column[rows] = gps

    meta = {
        "source": "hcobs simulate_drive",
        "vehicle": vehicle.name,
        "location_m": f"{location:g}",
        "sample_rate_hz": f"{1 / dt:g}",
        "speed": (
            f"constant {speed_profile.speed_mps[0]:.6g} m/s"
            if speed_profile.time_s.size == 1
            else f"profile of {speed_profile.time_s.size} knots, "
            f"{speed.min():.6g}-{speed.max():.6g} m/s"
        ),
        "road": f"{x_start:g}..{x_end:g} m, {profile.n_samples} samples",
        "noise_percent": f"{ep:g}",
        "acc_noise_std_mps2": f"{acc_std:.6g}",
        "gyro_noise_std_radps": f"{gyro_std:.6g}",
        "gps_rate_hz": f"{gps_rate:g}",
        "gps_noise_mps": f"{gps_sigma:g}",
        "seed": "generator" if recorded is None else str(recorded),
        "integrator": f"exact FOH on {N} substeps per sample ({used})",
    }
    if metadata:
        meta.update({str(k): str(v) for k, v in dict(metadata).items()})
    recording = Recording(
        t_s=time, acc_mps2=acc_meas, gyro_radps=gyro_meas, speed_mps=speed_column, metadata=meta
    )
    for array in (states, acc, gyro, disp, angle, rear, speed, u_outer):
        array.flags.writeable = False
    front = rear + L
    front.flags.writeable = False
    gps_t = time[rows]
    gps_t.flags.writeable = False
    gps.flags.writeable = False
    return DriveSimulation(
        recording=recording,
        time_s=recording.t_s,
        rear_distance_m=rear,
        front_distance_m=front,
        speed_mps=speed,
        front_profile_m=u_outer[:, 0],
        rear_profile_m=u_outer[:, 1],
        states=states,
        acc_mps2=acc,
        gyro_radps=gyro,
        disp_m=disp,
        angle_rad=angle,
        acc_noise_std_mps2=acc_std,
        gyro_noise_std_radps=gyro_std,
        gps_time_s=gps_t,
        gps_speed_mps=gps,
        vehicle=vehicle,
        location_m=location,
        dt_s=dt,
        substeps=N,
        recursion=used,
        seed=recorded,
    )


# ----------------------------------------------------------------------- humps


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
        Road distance where the hump starts, m (``L + approach_m``).
    approach_m : float
        Distance the front tyre travels before it reaches the hump, m.
    after_m : float
        Distance the rear tyre travels after leaving the hump, m.
    front_hump_time_s, rear_hump_time_s : float
        Times at which the front and rear tyre reach the start of the hump, s.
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


#: Default range of the approach length drawn from the seed, m.
APPROACH_RANGE_M = (5.0, 15.0)


def simulate_hump_drive(
    vehicle: HalfCar,
    *,
    speed_mps: float = 10 / 3.6,
    speed_profile: SpeedProfile | None = None,
    location_m: float = DEFAULT_LOCATION_M,
    shape: str = "half-sine",
    hump_length_m: float = 0.30,
    hump_height_m: float = 0.05,
    ramp_length_m: float | None = None,
    approach_m: float | None = None,
    approach_range_m: tuple[float, float] = APPROACH_RANGE_M,
    after_m: float = 15.0,
    road_class: str | None = None,
    dx_m: float = 0.01,
    dt_s: float = 0.01,
    substeps: int | None = None,
    noise_percent: float = 0.0,
    acc_noise_mps2: float = 0.0,
    gyro_noise_radps: float = 0.0,
    gps_rate_hz: float = 1.0,
    gps_noise_mps: float = 0.0,
    seed=None,
) -> HumpDriveSimulation:
    """Drive over a single hump on a flat (or ISO-rough) road: a calibration record (issue 5).

    The road, from 0, is: ``L`` of road under the car at rest, an approach of
    ``approach_m`` (drawn uniformly from ``approach_range_m`` by the seed when not
    given, so the hump's time in the record is unknown to a calibrator), the hump
    (:func:`hcobs.roads.profile.hump_elevation`), then the wheelbase plus ``after_m`` of
    road so that the rear tyre runs ``after_m`` past the hump (free vibration) before
    the front tyre reaches the end. On ``road_class`` the hump sits on a random ISO
    8608 road sampled every ``dx_m``. The hump times are stored in the result and in
    the recording metadata under ``truth_`` keys (validation only).

    Parameters
    ----------
    vehicle : HalfCar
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
        Rear-tyre run-out after the hump, m (default 15).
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
    >>> from hcobs.vehicles.halfcar import preset
    >>> hd = simulate_hump_drive(preset("table3"), seed=1)
    >>> round(hd.approach_m, 3), round(hd.front_hump_time_s, 3)
    (11.99, 4.317)
    >>> hd.recording.metadata["truth_front_hump_time_s"]
    '4.31652'
    """
    from hcobs.roads.profile import add_hump, generate_iso8608, hump

    if not isinstance(vehicle, HalfCar):
        raise InputError(f"vehicle must be a HalfCar, got {type(vehicle).__name__}")
    check_choice("shape", shape, ("half-sine", "trapezoid", "circular"))
    ell = check_positive("hump_length_m", hump_length_m)
    height = check_finite("hump_height_m", hump_height_m)
    after = check_positive("after_m", after_m, allow_zero=True)
    dx = check_positive("dx_m", dx_m)
    seq, recorded = _seed_sequence(seed)
    approach_seq, road_seq, noise_seq = seq.spawn(3)
    if approach_m is None:
        try:
            lo, hi = (
                check_positive("approach_range_m", a, allow_zero=True) for a in approach_range_m
            )
        except TypeError:
            raise InputError(
                f"approach_range_m must be two numbers (low, high), got {approach_range_m!r}"
            ) from None
        if lo > hi:
            raise InputError(f"approach_range_m must have low <= high, got {approach_range_m!r}")
        approach = float(np.random.default_rng(approach_seq).uniform(lo, hi))
    else:
        approach = check_positive("approach_m", approach_m, allow_zero=True)
    L = vehicle.L
    start = L + approach
    total = math.ceil((2 * L + approach + ell + after) / dx - 1e-9) * dx
    if road_class is None:
        profile = hump(
            shape=shape,
            length_m=ell,
            height_m=height,
            start_m=start,
            road_length_m=total,
            dx_m=dx,
            ramp_length_m=ramp_length_m,
        )
    else:
        rough = generate_iso8608(
            length_m=total, dx_m=dx, road_class=road_class, seed=np.random.default_rng(road_seq)
        ).profile
        profile = add_hump(
            rough,
            start_m=start,
            shape=shape,
            length_m=ell,
            height_m=height,
            ramp_length_m=ramp_length_m,
        )
    sp = (
        speed_profile
        if speed_profile is not None
        else SpeedProfile([0.0], [check_positive("speed_mps", speed_mps)])
    )
    t_front = sp.time_at_distance(approach)
    t_rear = sp.time_at_distance(approach + L)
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
    drive = replace(
        drive,
        recording=replace(
            drive.recording, metadata={**drive.recording.metadata, "seed": seed_text}
        ),
        seed=recorded,
    )
    return HumpDriveSimulation(
        drive=drive,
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
