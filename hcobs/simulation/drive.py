"""Drive simulation: a vehicle over a road profile, recorded by a phone on the body.

Geometry
--------
Any :class:`hcobs.vehicles.base.VehicleModel`: the last tyre is at road distance
``s(t)`` and a tyre ``p`` metres behind the front one (``vehicle.tyre_positions_m``)
at ``s(t) + L − p`` (L the wheelbase; for the half-car the rear tyre at ``s`` and
the front at ``s + L``): every tyre meets every point of the road a fixed travel
after the front one, whatever the speed, so a varying speed is exact. At ``t = 0``
the last tyre stands on the first sample of the profile (distance ``x0``); the
drive ends at the last phone sample before the front tyre passes the end of the
profile. Every tyre is thus always on the given profile, which is read as
piecewise linear between its samples (``numpy.interp``), whatever its spacing
compared with ``V dt``.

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
all k is one matrix product; the recursion itself runs on the one modal-IIR
engine (:class:`hcobs.lti.iir.LinearRecursion`: first-order complex IIR filters,
``scipy.signal.lfilter``, or its Schur form when the plant is not safely
diagonalisable), so nothing loops in Python per step (:mod:`hcobs.lti.foh`).
The only error is the piecewise-linear approximation of the input between
internal grid points where a kink of the road falls inside an internal step:
O(h²). Measured on a class C road (dx 0.05 m) with the default 20 substeps
(h = 0.5 ms), as the largest difference over the channel's standard deviation:
halving h changes acc by 9e-5 and gyro by 4e-5 at 30 km/h (8e-4 and 7e-4 at
100 km/h), and ``scipy.integrate.solve_ivp`` (DOP853, rtol 1e-12, restarted at
every kink) differs by 1.1e-4 (acc) and 6.5e-5 (gyro). Inputs linear in time
(a constant grade) are integrated exactly.

Channels
--------
Sample k is at ``t = k dt``. ``acc`` is the vertical acceleration at the phone (for
the half-car ``x'' + (d − Lf) θ''``, m/s²), ``gyro`` the pitch rate (``θ'``,
rad/s); the exact ``disp`` (``x + (d − Lf) θ``, m) and ``angle`` (``θ``, rad) are
kept too (the paper's Case 1 "exact integration" reference). A body that does not
pitch (the quarter-car) has ``acc`` and ``disp`` only, the same at every point of
it; its phone records a zero pitch rate (plus the gyro noise). Noise (Eq. 55):
``x_m = x + (Ep/100) N σ(x)`` with σ the standard deviation of the noise-free
channel over the drive, and/or white noise of a given standard deviation in
physical units (both: the variances add). GPS speed is sampled every
``1 / gps_rate_hz`` s (one row in 100 at 100 Hz and 1 Hz), with optional white
noise, and carried in the recording on the rows of the fixes only (NaN
between, see :mod:`hcobs.recordings.recording`).

Randomness: one ``seed`` (the policy of :func:`hcobs._validation.seed_sequence`)
gives independent streams (``numpy.random.SeedSequence`` children) for the acc
noise, the gyro noise and the GPS noise, in that order; the standard normals are
drawn whatever the noise levels, so changing one level does not change the
others' realisations. The same seed gives the same numbers.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace
from types import MappingProxyType

import numpy as np

from hcobs._validation import (
    InputError,
    as_finite_array,
    check_choice,
    check_finite,
    check_positive,
    seed_sequence,
)
from hcobs.constants import DEFAULT_DT_S, DEFAULT_LOCATION_M
from hcobs.lti.foh import _check_substeps, _integrate, auto_substeps
from hcobs.recordings.recording import Recording
from hcobs.roads.profile import Profile
from hcobs.simulation.speed import SpeedProfile
from hcobs.vehicles.base import VehicleModel

__all__ = [
    "DriveSimulation",
    "simulate_drive",
]


# ----------------------------------------------------------------------- drives


@dataclass(frozen=True, eq=False)
class DriveSimulation:
    """A simulated drive: the phone's recording and the truth behind it.

    Sample k of every array is at ``time_s[k] = k dt_s``.

    Attributes
    ----------
    recording : Recording
        What the phone records: noisy ``acc_mps2``, ``gyro_radps`` (a body that does
        not pitch records a zero pitch rate plus the gyro noise), and the GPS fixes
        on their rows (NaN between); metadata describe the simulation.
    time_s : ndarray of shape (n_steps,)
    speed_mps : ndarray of shape (n_steps,)
        True speed, m/s.
    road_inputs : tuple of str
        The vehicle's road-input labels, one per tyre (``yf, yr`` for the half-car).
    tyre_distance_m, tyre_profile_m : ndarray of shape (n_steps, n_tyres)
        Road distance under each tyre and the true profile there (the plant inputs),
        m, columns in ``road_inputs`` order.
    state_labels : tuple of str
    states : ndarray of shape (n_steps, n_states)
        Plant states (m, rad, m/s, rad/s), columns named by ``state_labels``.
    channels : mapping of str to ndarray of shape (n_steps,)
        Noise-free channels at the phone by kind: ``acc`` (m/s²) and the exact
        ``disp`` (m), plus ``gyro`` (rad/s) and ``angle`` (rad) where the body pitches.
    noise_std : mapping of str to float
        Standard deviation of the noise added to each recorded sensor (``acc``, ``gyro``).
    gps_time_s, gps_speed_mps : ndarray of shape (n_fixes,)
        GPS fix times and (noisy) speeds.
    vehicle : VehicleModel
    location_m : float or None
        Phone location, m behind the front axle (None on a body that does not pitch).
    dt_s : float
    substeps : int
        Internal steps per phone sample.
    recursion : str
        ``"modal"``, ``"schur"``, ``"dense"`` or ``"loop"`` (see
        :func:`hcobs.lti.foh.simulate_foh`).
    seed : int or None
        Entropy that reproduces the noise (None if a Generator was given).
    """

    recording: Recording
    time_s: np.ndarray
    speed_mps: np.ndarray
    road_inputs: tuple[str, ...]
    tyre_distance_m: np.ndarray
    tyre_profile_m: np.ndarray
    state_labels: tuple[str, ...]
    states: np.ndarray
    channels: Mapping[str, np.ndarray]
    noise_std: Mapping[str, float]
    gps_time_s: np.ndarray
    gps_speed_mps: np.ndarray
    vehicle: VehicleModel
    location_m: float | None
    dt_s: float
    substeps: int
    recursion: str
    seed: int | None

    @property
    def n_steps(self) -> int:
        """Number of phone samples."""
        return int(self.time_s.size)

    def _channel(self, kind: str) -> np.ndarray:
        if kind in self.channels:
            return self.channels[kind]
        zero = np.zeros(self.n_steps)  # a body that does not pitch
        zero.flags.writeable = False
        return zero

    @property
    def acc_mps2(self) -> np.ndarray:
        """Noise-free vertical acceleration at the phone, m/s²."""
        return self._channel("acc")

    @property
    def gyro_radps(self) -> np.ndarray:
        """Noise-free pitch rate, rad/s (zero where the body does not pitch)."""
        return self._channel("gyro")

    @property
    def disp_m(self) -> np.ndarray:
        """Exact vertical displacement at the phone, m."""
        return self._channel("disp")

    @property
    def angle_rad(self) -> np.ndarray:
        """Exact pitch angle, rad (zero where the body does not pitch)."""
        return self._channel("angle")

    @property
    def acc_noise_std_mps2(self) -> float:
        """Standard deviation of the noise added to acc, m/s²."""
        return self.noise_std["acc"]

    @property
    def gyro_noise_std_radps(self) -> float:
        """Standard deviation of the noise added to gyro, rad/s."""
        return self.noise_std["gyro"]

    def _tyre(self, road_input: str) -> int:
        if road_input not in self.road_inputs:
            raise InputError(
                f"road_input must be one of {', '.join(self.road_inputs)}; got {road_input!r}"
            )
        return self.road_inputs.index(road_input)

    def profile_under(self, road_input: str) -> np.ndarray:
        """The true profile under the tyre of ``road_input`` (e.g. ``yf``), m."""
        return self.tyre_profile_m[:, self._tyre(road_input)]

    def distance_under(self, road_input: str) -> np.ndarray:
        """The road distance under the tyre of ``road_input`` (e.g. ``yr``), m."""
        return self.tyre_distance_m[:, self._tyre(road_input)]

    def recording_with_exact(self) -> Recording:
        """The recording plus the exact ``disp_m`` and ``angle_rad`` columns (Case 1 reference)."""
        return replace(self.recording, disp_m=self.disp_m, angle_rad=self.angle_rad)

    def truth_columns(self) -> dict[str, np.ndarray]:
        """The truth as named columns of shape (n_steps,), for a CSV or a DataFrame.

        Per tyre ``<name>_distance_m`` and ``<name>_profile_m`` with the tyre names of
        :func:`hcobs.pipeline.tyres.tyre_names` (``front``/``rear``, or ``track``).
        """
        from hcobs.pipeline.tyres import tyre_names

        names = tyre_names(self.vehicle)
        behind_first = np.argsort(self.vehicle.tyre_positions_m)[::-1]  # the last tyre first
        columns = {"t_s": self.time_s}
        columns.update({f"{names[i]}_distance_m": self.tyre_distance_m[:, i] for i in behind_first})
        columns["speed_mps"] = self.speed_mps
        columns.update({f"{n}_profile_m": self.tyre_profile_m[:, i] for i, n in enumerate(names)})
        columns.update({f"{k}_{_UNITS[k]}": v for k, v in self.channels.items()})
        return columns

    def describe(self) -> str:
        """One line: vehicle, duration, distance, speeds, noise."""
        v = self.speed_mps
        speed = (
            f"{v[0] * 3.6:.4g} km/h"
            if np.ptp(v) == 0
            else f"{v.min() * 3.6:.4g}-{v.max() * 3.6:.4g} km/h"
        )
        travel = self.tyre_distance_m[:, int(np.argmax(self.vehicle.tyre_positions_m))]
        where = "" if self.location_m is None else f", phone at {self.location_m:g} m"
        return (
            f"{self.vehicle.name} over {travel[-1] - travel[0]:.6g} m "
            f"at {speed}: {self.n_steps} samples at {1 / self.dt_s:g} Hz "
            f"({self.time_s[-1]:.6g} s){where}, noise std "
            f"acc {self.acc_noise_std_mps2:.3g} m/s^2, gyro {self.gyro_noise_std_radps:.3g} rad/s, "
            f"{self.gps_time_s.size} GPS fixes, {self.substeps} substeps ({self.recursion})"
        )


#: Units in the truth column names of each simulated channel.
_UNITS = {"acc": "mps2", "gyro": "radps", "disp": "m", "angle": "rad"}
#: Channels simulated on a body that pitches (acc, gyro recorded; disp, angle exact) ...
_PITCH_CHANNELS = ("acc", "gyro", "disp", "angle")
#: ... and on one that does not (every point of it moves alike).
_HEAVE_CHANNELS = ("acc", "disp")


def _noise_levels(percent, acc_mps2, gyro_radps, gps_rate_hz, gps_mps) -> dict[str, float]:
    """The noise options, checked (non-negative; a positive GPS rate)."""
    return {
        "percent": check_positive("noise_percent", percent, allow_zero=True),
        "acc": check_positive("acc_noise_mps2", acc_mps2, allow_zero=True),
        "gyro": check_positive("gyro_noise_radps", gyro_radps, allow_zero=True),
        "gps_rate_hz": check_positive("gps_rate_hz", gps_rate_hz),
        "gps": check_positive("gps_noise_mps", gps_mps, allow_zero=True),
    }


def _speed_profile(speed_mps, speed_profile) -> SpeedProfile:
    if (speed_mps is None) == (speed_profile is None):
        raise InputError("give exactly one of speed_mps and speed_profile")
    if speed_profile is None:
        return SpeedProfile(np.zeros(1), np.array([check_positive("speed_mps", speed_mps)]))
    if not isinstance(speed_profile, SpeedProfile):
        raise InputError(
            f"speed_profile must be a SpeedProfile, got {type(speed_profile).__name__}"
        )
    return speed_profile


def _drive_steps(vehicle, profile, speed_profile, duration_s, dt) -> tuple[float, int]:
    """(travel of the last tyre to the end of the drive, m; number of phone samples)."""
    L = vehicle.wheelbase_m
    travel = float(profile.distance_m[-1] - profile.distance_m[0]) - L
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
    return travel, n_steps


def _ahead_m(vehicle: VehicleModel) -> dict[str, float]:
    """How far each tyre (by road input) runs ahead of the last tyre, m."""
    last = vehicle.wheelbase_m
    return {y: last - p for y, p in zip(vehicle.road_inputs, vehicle.tyre_positions_m)}


def _road_inputs(profile, speed_profile, travel_m, offsets_m, h_s):
    """``input_fn(j0, j1)``: the road under each tyre at the internal steps ``j0 .. j1 - 1``.

    The last tyre is at ``x0 + s(j h)`` (never beyond ``travel_m``: a rounding guard),
    each tyre ``offsets_m`` ahead of it; the road is linear between its samples.
    """
    x_start, xp, yp = float(profile.distance_m[0]), profile.distance_m, profile.elevation_m

    def input_fn(j0, j1):
        s = np.minimum(speed_profile.distance_at(np.arange(j0, j1) * h_s), travel_m) + x_start
        return np.interp(s[:, None] + offsets_m, xp, yp)

    return input_fn


def _initial_state(initial_state, vehicle, sys, y0) -> np.ndarray:
    """``"static"``: at rest on the first heights (``K q = P y(0)``); ``"zero"``; or given."""
    if not isinstance(initial_state, str):
        return as_finite_array("initial_state", initial_state, shape=(sys.nstates,))
    check_choice("initial_state", initial_state, ("static", "zero"))
    x0 = np.zeros(sys.nstates)
    if initial_state == "static":
        _, _, K, P = vehicle.matrices()
        rows = [sys.find_state(q) for q in vehicle.coordinates]
        x0[rows] = np.linalg.solve(K, P @ y0)
    return x0


def _gps_rows(n_steps: int, dt: float, gps_rate_hz: float) -> np.ndarray:
    per_fix = 1.0 / (gps_rate_hz * dt)
    n_fix = math.floor((n_steps - 1) / per_fix * (1 + 1e-12) + 1e-9) + 1
    rows = np.unique(np.rint(np.arange(n_fix) * per_fix).astype(int))
    return rows[rows < n_steps]


def _phone(channels, speed, dt, noise: dict, seq) -> tuple[dict, dict, np.ndarray, np.ndarray]:
    """Noisy acc and gyro (Eq. 55 and/or physical), the GPS rows and their noisy speeds.

    One stream each for acc, gyro and GPS (spawned in that order), drawn whatever the
    levels, so that changing one level leaves the other realisations unchanged.
    """
    acc_seq, gyro_seq, gps_seq = seq.spawn(3)
    n = speed.size
    std, measured = {}, {}
    for sensor, stream in (("acc", acc_seq), ("gyro", gyro_seq)):
        true = channels.get(sensor, np.zeros(n))
        std[sensor] = math.hypot(noise["percent"] / 100.0 * float(np.std(true)), noise[sensor])
        normal = np.random.default_rng(stream).standard_normal(n)
        measured[sensor] = true + std[sensor] * normal
    rows = _gps_rows(n, dt, noise["gps_rate_hz"])
    normal = np.random.default_rng(gps_seq).standard_normal(rows.size)
    gps = np.maximum(speed[rows] + noise["gps"] * normal, 0.0)
    return measured, std, rows, gps


def _metadata(vehicle, location, dt, speed_profile, speed, profile, noise, std, recorded, N, used):
    knots = speed_profile.time_s.size
    meta = {"source": "hcobs simulate_drive", "vehicle": vehicle.name}
    if location is not None:
        meta["location_m"] = f"{location:g}"
    meta |= {
        "sample_rate_hz": f"{1 / dt:g}",
        "speed": (
            f"constant {speed_profile.speed_mps[0]:.6g} m/s"
            if knots == 1
            else f"profile of {knots} knots, {speed.min():.6g}-{speed.max():.6g} m/s"
        ),
        "road": f"{profile.distance_m[0]:g}..{profile.distance_m[-1]:g} m, "
        f"{profile.n_samples} samples",
        "noise_percent": f"{noise['percent']:g}",
        "acc_noise_std_mps2": f"{std['acc']:.6g}",
        "gyro_noise_std_radps": f"{std['gyro']:.6g}",
        "gps_rate_hz": f"{noise['gps_rate_hz']:g}",
        "gps_noise_mps": f"{noise['gps']:g}",
        "seed": "generator" if recorded is None else str(recorded),
        "integrator": f"exact FOH on {N} substeps per sample ({used})",
    }
    return meta


def _read_only(*arrays: np.ndarray) -> None:
    for array in arrays:
        array.flags.writeable = False


def simulate_drive(
    vehicle: VehicleModel,
    profile: Profile,
    *,
    speed_mps: float | None = None,
    speed_profile: SpeedProfile | None = None,
    location_m: float = DEFAULT_LOCATION_M,
    dt_s: float = DEFAULT_DT_S,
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
    """Drive a vehicle over a profile and record it with a phone (see the module docstring).

    Parameters
    ----------
    vehicle : VehicleModel
        E.g. a half-car or the golden-car; each tyre reads the road at its
        position (``vehicle.tyre_positions_m``).
    profile : Profile
        Road profile; the last tyre starts on its first sample, the front tyre the
        wheelbase further. Must be longer than the wheelbase.
    speed_mps : float, optional
        Constant speed, m/s. Give this or ``speed_profile``.
    speed_profile : SpeedProfile, optional
        Speed against time (linear between knots, held after the last).
    location_m : float
        Phone location, m behind the front axle (default 1.8), where the body
        pitches; every point of a body that does not pitch moves alike.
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
    initial_state : {"static", "zero"} or array_like of shape (n_states,)
        ``"static"`` (default): at rest in static equilibrium on the initial profile
        heights (``K q = P y(0)``); ``"zero"``: all states zero.
    seed : int, numpy.random.Generator, numpy.random.SeedSequence or None
        Randomness for the noise (:func:`hcobs._validation.seed_sequence`); None
        draws fresh entropy (recorded in the result).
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
    >>> from hcobs.roads import generate_iso8608
    >>> from hcobs.vehicles import preset
    >>> road = generate_iso8608(length_m=100.0, road_class="C", seed=1).profile
    >>> drive = simulate_drive(preset("table3"), road, speed_mps=10.0, noise_percent=10, seed=1)
    >>> drive.n_steps, drive.recording.gps_time_s.size
    (972, 10)
    >>> bool(np.allclose(drive.distance_under("yr") + 2.87, drive.distance_under("yf")))
    True
    """
    from hcobs.models.statespace import plant

    if not isinstance(vehicle, VehicleModel):
        raise InputError(f"vehicle must be a VehicleModel, got {type(vehicle).__name__}")
    if not isinstance(profile, Profile):
        raise InputError(f"profile must be a Profile, got {type(profile).__name__}")
    speed_profile = _speed_profile(speed_mps, speed_profile)
    location = check_finite("location_m", location_m) if vehicle.has_pitch else None
    dt = check_positive("dt_s", dt_s)
    noise = _noise_levels(
        noise_percent, acc_noise_mps2, gyro_noise_radps, gps_rate_hz, gps_noise_mps
    )
    seq, recorded = seed_sequence(seed)
    travel, n_steps = _drive_steps(vehicle, profile, speed_profile, duration_s, dt)
    v_max = float(np.max(speed_profile.speed_mps))
    N = auto_substeps(profile, v_max, dt) if substeps is None else _check_substeps(substeps)
    kinds = _PITCH_CHANNELS if vehicle.has_pitch else _HEAVE_CHANNELS
    sys = plant(vehicle, ",".join(kinds), location_m=location_m)
    ahead = _ahead_m(vehicle)
    offsets = np.array([ahead[label] for label in sys.input_labels])  # plant's input order
    tyres = [sys.find_input(label) for label in vehicle.road_inputs]
    input_fn = _road_inputs(profile, speed_profile, travel, offsets, dt / N)
    A, B, C, D = (np.asarray(M, dtype=float) for M in (sys.A, sys.B, sys.C, sys.D))
    x0 = _initial_state(initial_state, vehicle, sys, input_fn(0, 1)[0, tyres])
    states, outputs, u_outer, used = _integrate(
        A, B, C, D, input_fn, n_steps, dt=dt, substeps=N, x0=x0, recursion="auto"
    )
    time = np.arange(n_steps) * dt
    speed = speed_profile.speed_at(time)
    channels = {kind: outputs[:, i].copy() for i, kind in enumerate(kinds)}
    measured, std, rows, gps = _phone(channels, speed, dt, noise, seq)
    speed_column = np.full(n_steps, np.nan)
    speed_column[rows] = gps
    meta = _metadata(
        vehicle, location, dt, speed_profile, speed, profile, noise, std, recorded, N, used
    )
    meta.update({str(k): str(v) for k, v in dict(metadata or {}).items()})
    recording = Recording(
        t_s=time,
        acc_mps2=measured["acc"],
        gyro_radps=measured["gyro"],
        speed_mps=speed_column,
        metadata=meta,
    )
    last = np.minimum(speed_profile.distance_at(time), travel) + float(profile.distance_m[0])
    tyre_distance = last[:, None] + np.array([ahead[label] for label in vehicle.road_inputs])
    tyre_profile, gps_time = u_outer[:, tyres], time[rows]
    _read_only(states, speed, tyre_distance, tyre_profile, gps_time, gps, *channels.values())
    return DriveSimulation(
        recording=recording,
        time_s=recording.t_s,
        speed_mps=speed,
        road_inputs=tuple(vehicle.road_inputs),
        tyre_distance_m=tyre_distance,
        tyre_profile_m=tyre_profile,
        state_labels=tuple(sys.state_labels),
        states=states,
        channels=MappingProxyType(channels),
        noise_std=MappingProxyType(std),
        gps_time_s=gps_time,
        gps_speed_mps=gps,
        vehicle=vehicle,
        location_m=location,
        dt_s=dt,
        substeps=N,
        recursion=used,
        seed=recorded,
    )
