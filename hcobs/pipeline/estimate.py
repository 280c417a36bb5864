"""Recording + vehicle -> road profile under each tyre -> IRI (the paper's section 4).

Steps of :func:`estimate_profile` (options: :class:`hcobs.pipeline.options.EstimateOptions`):

1. **Preparation** (:mod:`hcobs.signals`): jittered time stamps are resampled by time
   stamp and short gaps filled (:func:`hcobs.signals.resample.uniform_recording`, with a
   warning); acc and gyro are high-passed at 0.15 Hz (zero-phase Butterworth) and
   integrated to the displacement at the phone (twice) and the pitch angle (once),
   each integration followed by the same high-pass
   (:func:`hcobs.signals.channels.prepare_channels`). ``integration="exact"`` uses a
   simulation's exact displacement and angle instead (the noise-free reference of
   ``docs/method.md``).
2. **Model**: the augmented model (Eq. 40–44; 12 states for the half-car) of the
   given vehicle, the chosen channels at the phone, discretised at the recording's
   rate (Eq. 25). The sensor set must make the profile observable.
3. **Noise** (:mod:`hcobs.estimation.noise`): ``R`` from the sensor noise of acc and
   gyro (physical, or ``noise_percent`` of their standard deviation, Eq. 55),
   carried through each channel's preparation chain; ``S`` from the ISO 8608 class
   and the mean speed, one block per tyre; ``Q`` on the vehicle velocities as an
   unmodelled force of ``model_error_percent`` of each coordinate's acceleration
   (0 by default: the model is trusted; a calibrated car's error is a bias of its
   parameters, not white force noise).
4. **Filter and smoother** (:mod:`hcobs.estimation.kalman`): time-varying (default,
   with its converged fast path) or steady-state; RTS smoothing unless turned off.
5. **Distance and track** (:mod:`hcobs.pipeline.tyres`): each tyre's estimate (the
   state named by its road input, e.g. ``yf``) at its road distance on a grid every
   ``dx_m``, and the wheel path's *track* estimate (both axles combined by inverse
   variance; a one-tyre model's tyre).

Known limitation, record ends: the 0.15 Hz high-pass and the integrations of step 1
settle over about ``1 / highpass_hz`` (≈ 7 s) at each end of the record, and the
posterior standard deviations do not include that error (``R`` assumes stationary
channels). The error lies mostly near the cut-off, below most of the IRI's band,
so it shows in the profile more than in the IRI of the end windows. Drive a few
seconds beyond both ends of a stretch whose profile (not only IRI) is assessed.

Conventions: SI units; arrays time first; sample ``k`` at ``t_s[k]``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from hcobs._validation import InputError
from hcobs.models.sensors import SensorSet, default_sensors, parse_sensors
from hcobs.pipeline.options import EstimateOptions
from hcobs.pipeline.tyres import TyreEstimate, track_estimate, tyre_names, tyres_on_grid
from hcobs.recordings.recording import Recording
from hcobs.vehicles.base import VehicleModel

if TYPE_CHECKING:
    from hcobs.roads.profile import Profile

__all__ = ["ProfileEstimate", "estimate_profile", "phone_sensors"]


@dataclass(frozen=True)
class ProfileEstimate:
    """Estimated road profile of the wheel path and under each tyre, in time and distance.

    Attributes
    ----------
    distance_m : ndarray of shape (n_grid,)
        Road distance of the grid, m, every ``dx_m`` from 0 (the last tyre at the
        first sample) to the front tyre's last position.
    track_m, track_std_m : ndarray of shape (n_grid,)
        The wheel path's profile and its standard deviation, m: a one-tyre model's
        tyre, or both axles combined (:func:`hcobs.pipeline.tyres.combine_tyres`; the
        one axle's estimate where only one has passed, the first and last wheelbase).
    tyres : tuple of TyreEstimate
        Each tyre's estimate (on the grid and in time), in ``vehicle.road_inputs``
        order, named ``front``/``rear`` (two axles) or ``track`` (one tyre).
    time_s : ndarray of shape (n_steps,)
    travel_m : ndarray of shape (n_steps,)
        Road distance of the last tyre at each sample (a tyre ``ahead_m`` ahead of it
        is at ``travel_m + ahead_m``).
    measurements : ndarray of shape (n_steps, n_channels)
        The prepared channels fed to the filter.
    channels : tuple of str
    location_m : float or None
        The phone location used, m behind the front axle (None on a body that does
        not pitch: every point of it moves alike).
    options : EstimateOptions
        The options used.
    dt_s : float
    log_likelihood : float
    R, Q, S : ndarray
        The noise covariances used (discrete): ``Q`` on the vehicle states, ``S`` the
        profile block of all tyres.
    vehicle_name : str
    wheelbase_m : float
    """

    distance_m: np.ndarray
    track_m: np.ndarray
    track_std_m: np.ndarray
    tyres: tuple[TyreEstimate, ...]
    time_s: np.ndarray
    travel_m: np.ndarray
    measurements: np.ndarray = field(repr=False)
    channels: tuple[str, ...]
    location_m: float | None
    options: EstimateOptions
    dt_s: float
    log_likelihood: float
    R: np.ndarray = field(repr=False)
    Q: np.ndarray = field(repr=False)
    S: np.ndarray = field(repr=False)
    vehicle_name: str
    wheelbase_m: float

    @property
    def dx_m(self) -> float:
        """Spacing of the distance grid, m."""
        return self.options.dx_m

    @property
    def highpass_hz(self) -> float:
        """The high-pass cut-off used, Hz (NaN: none)."""
        cutoff = self.options.highpass_hz
        return float("nan") if cutoff is None else cutoff

    @property
    def axles(self) -> tuple[TyreEstimate, ...]:
        """The tyres reported one by one: both axles, or none for a one-tyre model."""
        return self.tyres if len(self.tyres) > 1 else ()

    @property
    def profile_names(self) -> tuple[str, ...]:
        """The profiles a report shows: each axle, then ``track``."""
        return (*(t.name for t in self.axles), "track")

    def tyre(self, name: str) -> TyreEstimate:
        """The estimate of the tyre called ``name`` (``front``, ``rear`` or ``track``)."""
        for tyre in self.tyres:
            if tyre.name == name:
                return tyre
        raise InputError(
            f"tyre must be one of {', '.join(t.name for t in self.tyres)}; got {name!r}"
        )

    def profile(self, name: str = "track") -> Profile:
        """One of :attr:`profile_names` as a :class:`hcobs.roads.profile.Profile` (where known)."""
        from hcobs.roads.profile import Profile

        values = self.track_m if name == "track" else self.tyre(name).profile_m
        ok = np.isfinite(values)
        return Profile(self.distance_m[ok], values[ok])

    def columns(self) -> dict[str, np.ndarray]:
        """The CSV columns: ``distance_m``, each axle's ``<name>_m`` then ``<name>_std_m``,
        ``track_m, track_std_m``."""
        out = {"distance_m": self.distance_m}
        out.update({f"{t.name}_m": t.profile_m for t in self.axles})
        out.update({f"{t.name}_std_m": t.std_m for t in self.axles})
        out.update({"track_m": self.track_m, "track_std_m": self.track_std_m})
        return out


def phone_sensors(vehicle: VehicleModel, sensors, location_m: float) -> SensorSet:
    """The sensor set of a phone at ``location_m`` on ``vehicle``'s body, checked for it.

    ``sensors=None`` means the paper's channels that the vehicle has
    (:func:`hcobs.models.sensors.default_sensors`).
    """
    if sensors is None:
        sensors = default_sensors(vehicle)
    sensor_set = parse_sensors(sensors, location_m=location_m, vehicle=vehicle)
    for channel in sensor_set:
        if channel.location_m not in (None, location_m):
            raise InputError(
                f"sensors must all be at the phone location {location_m} m; got {channel.label}"
            )
    return sensor_set


def _observable_model(vehicle: VehicleModel, sensor_set: SensorSet, dt_s: float):
    """The augmented model discretised at ``dt_s``; an error if the profile is not observable."""
    from hcobs.lti.observability import observability
    from hcobs.models.statespace import augmented, discretize

    continuous = augmented(vehicle, sensor_set)
    obs = observability(continuous)
    if not obs.observable:
        raise InputError(
            f"sensors {sensor_set.to_text()} do not make the profile observable (rank "
            f"{obs.rank}/{obs.n_states}); `hcobs design --sensors {sensor_set.to_text()}` "
            "says what to add"
        )
    return discretize(continuous, dt_s)


def _mean_speed_mps(recording: Recording) -> float:
    gps = recording.gps_speed_mps
    speed = float(np.mean(gps[gps > 0])) if np.any(gps > 0) else float(np.mean(gps))
    if speed <= 0:
        raise InputError(
            "recording speed_mps must have a positive GPS speed to map time to distance"
        )
    return speed


def _covariances(recording, vehicle, state_labels, kinds, Y, dt, options: EstimateOptions):
    """``(R, Q on the vehicle states, profile noise, full process covariance)``."""
    from hcobs.estimation.noise import (
        augmented_process_covariance,
        default_process_noise,
        measurement_noise,
        profile_noise,
    )

    R = measurement_noise(
        recording,
        kinds,
        noise_percent=options.noise_percent,
        acc_noise_mps2=options.acc_noise_mps2,
        gyro_noise_radps=options.gyro_noise_radps,
        highpass_hz=options.highpass_hz,
        prepared=Y,
    )
    speed = _mean_speed_mps(recording)
    profile = profile_noise(
        speed,
        dt,
        road_class=options.road_class,
        model=options.profile_model,
        n_tyres=len(vehicle.road_inputs),
    )
    Qv = default_process_noise(
        vehicle,
        speed_mps=speed,
        dt_s=dt,
        road_class=options.road_class,
        model_error_percent=options.model_error_percent,
    )
    Q = augmented_process_covariance(state_labels, vehicle, profile=profile, vehicle_covariance=Qv)
    return R, Qv, profile, Q


def _filter_and_smooth(A, C, Q, R, Y, options: EstimateOptions):
    """``(mean, std, log-likelihood)`` of the filter, smoothed unless turned off."""
    from hcobs.estimation.kalman import (
        kalman_filter,
        rts_smoother,
        steady_state,
        steady_state_filter,
    )

    if options.filter == "time-varying":
        P0 = 100.0 * steady_state(A, C, Q, R).predicted_covariance
        result = kalman_filter(A, C, Q, R, Y, P0=P0)
    else:
        result = steady_state_filter(A, C, Q, R, Y)
    final = rts_smoother(result) if options.smoother else result
    return final.mean, final.covariance.std(), result.log_likelihood


def estimate_profile(
    recording: Recording,
    vehicle: VehicleModel,
    options: EstimateOptions | None = None,
    /,
    **changes,
) -> ProfileEstimate:
    """Estimate the road profile under each tyre and of the wheel path from a recording.

    Parameters
    ----------
    recording : hcobs.recordings.recording.Recording
        Acc, gyro and GPS speed. Jittered time stamps and short gaps (NaN rows, up
        to 0.1 s) are handled by :func:`hcobs.signals.resample.uniform_recording`,
        with a warning.
    vehicle : VehicleModel
        The model of the car (e.g. a calibrated half-car, or the golden-car).
    options : EstimateOptions, optional
        Default ``EstimateOptions()``.
    **changes
        Options to change from ``options`` by name (e.g. ``sensors="acc,disp"``,
        ``smoother=False``); see :class:`hcobs.pipeline.options.EstimateOptions`.

    Returns
    -------
    ProfileEstimate

    Raises
    ------
    InputError
        A gap longer than 0.1 s, a sensor set that does not make the profile
        observable, a recording too short for the high-pass, bad options.

    Warns
    -----
    hcobs.signals.resample.SignalWarning
        When time stamps were resampled or gaps interpolated.
    """
    from hcobs.signals.channels import prepare_channels
    from hcobs.signals.resample import uniform_recording

    options = (options or EstimateOptions()).replace(**changes)
    names = tyre_names(vehicle)
    recording = uniform_recording(recording)
    dt = float(np.median(np.diff(recording.t_s)))
    sensor_set = phone_sensors(vehicle, options.sensors, options.location_m)
    model = _observable_model(vehicle, sensor_set, dt)
    A, C = np.asarray(model.A), np.asarray(model.C)
    Y = prepare_channels(
        recording,
        sensor_set.kinds,
        highpass_hz=options.highpass_hz,
        integration=options.integration,
    )
    R, Qv, profile, Q = _covariances(
        recording, vehicle, model.state_labels, sensor_set.kinds, Y, dt, options
    )
    mean, std, log_likelihood = _filter_and_smooth(A, C, Q, R, Y, options)
    rows = [model.find_state(y) for y in vehicle.road_inputs]
    travel = recording.distance_m()
    ahead = [vehicle.wheelbase_m - p for p in vehicle.tyre_positions_m]
    grid, tyres = tyres_on_grid(
        names, vehicle.road_inputs, ahead, travel, mean[:, rows], std[:, rows], options.dx_m
    )
    track_m, track_std_m = track_estimate(tyres)
    return ProfileEstimate(
        distance_m=grid,
        track_m=track_m,
        track_std_m=track_std_m,
        tyres=tyres,
        time_s=recording.t_s,
        travel_m=travel,
        measurements=Y,
        channels=tuple(sensor_set.labels),
        location_m=options.location_m if vehicle.has_pitch else None,
        options=options,
        dt_s=dt,
        log_likelihood=log_likelihood,
        R=R,
        Q=Qv,
        S=profile.covariance,
        vehicle_name=vehicle.name,
        wheelbase_m=vehicle.wheelbase_m,
    )
