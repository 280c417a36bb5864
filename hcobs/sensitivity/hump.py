"""Sensitivities over the calibration hump drive, and in the frequency domain.

:func:`hump_inputs` lays out the hump drive (the road of
:func:`hcobs.simulation.hump.simulate_hump_drive`: half-sine 0.30 m x 0.05 m at
10 km/h by default); :func:`hump_sensitivity` simulates the sensitivity systems of
:mod:`hcobs.sensitivity.systems` over it, and :func:`frequency_sensitivity` gives
the magnitudes ``|p ∂H/∂p|`` of their transfer functions from each profile.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hcobs._validation import InputError, as_finite_array, check_int, check_positive
from hcobs.constants import DEFAULT_LOCATION_M, HUMP_HEIGHT_M, HUMP_LENGTH_M
from hcobs.models.sensors import parse_sensors
from hcobs.sensitivity.systems import SENSITIVITY_PARAMETERS, _cached_system, _check_parameters
from hcobs.vehicles.halfcar import HalfCar

__all__ = [
    "DEFAULT_HUMP_SPEED_MPS",
    "FrequencySensitivity",
    "HumpSensitivity",
    "frequency_sensitivity",
    "hump_inputs",
    "hump_sensitivity",
]

#: Speed of the calibration hump drive, m/s (10 km/h, the paper's).
DEFAULT_HUMP_SPEED_MPS = 10 / 3.6


def hump_inputs(
    vehicle: HalfCar,
    *,
    speed_mps: float = DEFAULT_HUMP_SPEED_MPS,
    shape: str = "half-sine",
    hump_length_m: float = HUMP_LENGTH_M,
    hump_height_m: float = HUMP_HEIGHT_M,
    approach_m: float = 1.0,
    after_s: float = 3.0,
    dx_m: float = 0.01,
    dt_s: float = 0.01,
    substeps: int | None = None,
):
    """Profile inputs ``[yf, yr]`` of a hump drive on the internal grid of the FOH integrator.

    The road layout is that of :func:`hcobs.simulation.hump.simulate_hump_drive` on a flat
    road with ``after_m = after_s · V``: the wheelbase of flat road under the car at
    rest, ``approach_m`` to the hump, the hump, then the wheelbase plus ``after_m``; the
    profile is sampled every ``dx_m`` and read as piecewise linear; the rear tyre is at
    ``V t``, the front tyre ``L`` ahead. The drive ends when the front tyre reaches the
    end of the road, so ``simulate_hump_drive(vehicle, speed_mps=V, approach_m=...,
    after_m=after_s * V, substeps=N)`` records the same samples.

    Parameters
    ----------
    vehicle : HalfCar
    speed_mps : float
        Constant speed, m/s (default 10 km/h).
    shape, hump_length_m, hump_height_m
        The hump, see :func:`hcobs.roads.hump_elevation` (default half-sine
        0.30 m x 0.05 m).
    approach_m : float
        Front-tyre run-up to the hump, m (default 1; the car rests on flat road before).
    after_s : float
        Free vibration after the rear tyre leaves the hump, s (default 3).
    dx_m : float
        Profile spacing, m (default 0.01, the paper's).
    dt_s : float
        Phone sampling interval, s (default 0.01).
    substeps : int, optional
        Internal steps per sample; default :func:`hcobs.lti.foh.auto_substeps`.

    Returns
    -------
    inputs : ndarray of shape ((n_steps - 1) * substeps + 1, 2)
        ``[yf, yr]`` on the internal grid, m.
    substeps : int
    n_steps : int
        Phone samples, at ``t = k dt``.

    Examples
    --------
    >>> from hcobs.vehicles import preset
    >>> u, n_sub, n = hump_inputs(preset("table3"))
    >>> u.shape == ((n - 1) * n_sub + 1, 2), n_sub, round(float(u.max()), 3)
    (True, 20, 0.05)
    """
    from hcobs.lti.foh import auto_substeps
    from hcobs.roads.humps import hump

    if not isinstance(vehicle, HalfCar):
        raise InputError(f"vehicle must be a HalfCar, got {type(vehicle).__name__}")
    v = check_positive("speed_mps", speed_mps)
    ell = check_positive("hump_length_m", hump_length_m)
    approach = check_positive("approach_m", approach_m, allow_zero=True)
    after = check_positive("after_s", after_s, allow_zero=True) * v
    dx = check_positive("dx_m", dx_m)
    dt = check_positive("dt_s", dt_s)
    L = vehicle.L
    total = math.ceil((2 * L + approach + ell + after) / dx - 1e-9) * dx
    profile = hump(
        shape=shape,
        length_m=ell,
        height_m=hump_height_m,
        start_m=L + approach,
        road_length_m=total,
        dx_m=dx,
    )
    travel = float(profile.distance_m[-1] - profile.distance_m[0]) - L
    t_end = travel / v
    n_steps = math.floor(t_end / dt * (1 + 1e-12) + 1e-9) + 1
    if substeps is None:
        N = auto_substeps(profile, v, dt)
    else:
        N = check_int("substeps", substeps, minimum=1)
    h = dt / N
    s = np.minimum(v * (np.arange((n_steps - 1) * N + 1) * h), travel)
    xp, yp = profile.distance_m, profile.elevation_m
    return np.column_stack((np.interp(s + L, xp, yp), np.interp(s, xp, yp))), N, n_steps


@dataclass(frozen=True, eq=False)
class HumpSensitivity:
    """Output sensitivities over a hump drive (:func:`hump_sensitivity`).

    Attributes
    ----------
    time_s : ndarray of shape (n_steps,)
        Sample times, s (``k dt``).
    parameters : tuple of str
    parameter_values : ndarray of shape (n_parameters,)
        The vehicle's values of the parameters (SI units).
    channels : tuple of str
        Channel labels, e.g. ``acc@2.87``, ``gyro``.
    nominal : ndarray of shape (n_steps, n_channels)
        The channels themselves (m/s², rad/s, ...).
    sensitivity : ndarray of shape (n_steps, n_parameters, n_channels)
        ``∂y/∂p``: the channel's unit per unit of the parameter.
    speed_mps : float
    dt_s : float
    substeps : int
    """

    time_s: np.ndarray
    parameters: tuple
    parameter_values: np.ndarray
    channels: tuple
    nominal: np.ndarray
    sensitivity: np.ndarray
    speed_mps: float
    dt_s: float
    substeps: int

    @property
    def relative(self) -> np.ndarray:
        """``p ∂y/∂p``, ndarray of shape (n_steps, n_parameters, n_channels), channel units."""
        return self.sensitivity * self.parameter_values[None, :, None]

    def peak_relative(self) -> np.ndarray:
        """``max_t |p ∂y/∂p|``, ndarray of shape (n_parameters, n_channels)."""
        return np.max(np.abs(self.relative), axis=0)

    def series(self, parameter: str, channel: str, *, relative: bool = True) -> np.ndarray:
        """One time history, ndarray of shape (n_steps,)."""
        i = self._index(self.parameters, parameter, "parameter")
        j = self._index(self.channels, channel, "channel")
        data = self.relative if relative else self.sensitivity
        return data[:, i, j]

    @staticmethod
    def _index(names, name, what):
        if name not in names:
            raise InputError(f"{what} must be one of {', '.join(names)}; got {name!r}")
        return names.index(name)


def hump_sensitivity(
    vehicle: HalfCar,
    *,
    parameters=SENSITIVITY_PARAMETERS,
    sensors="acc,gyro",
    location_m: float = DEFAULT_LOCATION_M,
    speed_mps: float = DEFAULT_HUMP_SPEED_MPS,
    shape: str = "half-sine",
    hump_length_m: float = HUMP_LENGTH_M,
    hump_height_m: float = HUMP_HEIGHT_M,
    approach_m: float = 1.0,
    after_s: float = 3.0,
    dx_m: float = 0.01,
    dt_s: float = 0.01,
    substeps: int | None = None,
) -> HumpSensitivity:
    """Time-domain sensitivities of the channels over the calibration hump drive.

    Simulates :func:`sensitivity_system` (with the nominal channels) over the inputs
    of :func:`hump_inputs` with the exact first-order-hold integrator
    (:func:`hcobs.lti.foh.simulate_foh`), from rest.

    Parameters
    ----------
    vehicle : HalfCar
    parameters : str or sequence of str
        Default: all of :data:`SENSITIVITY_PARAMETERS`.
    sensors : str or SensorSet
        Default ``"acc,gyro"``; e.g. ``"acc@2.87,acc@1.8,acc@1.4,gyro"``.
    location_m : float
        Location of channels given without one, m (default 1.8).
    speed_mps, shape, hump_length_m, hump_height_m, approach_m, after_s, dx_m, dt_s, substeps
        The drive, see :func:`hump_inputs`.

    Returns
    -------
    HumpSensitivity

    Examples
    --------
    >>> from hcobs.vehicles import preset
    >>> hs = hump_sensitivity(preset("table3"), parameters="ktf,ktr", sensors="acc@2.87")
    >>> peak = hs.peak_relative()
    >>> bool(peak[1, 0] > 3 * peak[0, 0])      # above the rear axle: ktr >> ktf
    True
    """
    from hcobs.lti.foh import simulate_foh

    params = _check_parameters(parameters)
    sensor_set = parse_sensors(sensors, location_m=location_m)
    u, N, n_steps = hump_inputs(
        vehicle,
        speed_mps=speed_mps,
        shape=shape,
        hump_length_m=hump_length_m,
        hump_height_m=hump_height_m,
        approach_m=approach_m,
        after_s=after_s,
        dx_m=dx_m,
        dt_s=dt_s,
        substeps=substeps,
    )
    sys = _cached_system(vehicle, params, sensor_set, False, True)
    res = simulate_foh(sys, u, dt_s=dt_s, substeps=N, recursion="loop")
    n_ch = len(sensor_set)
    out = res.outputs
    nominal = out[:, :n_ch].copy()
    sens = out[:, n_ch:].reshape(n_steps, len(params), n_ch).copy()
    time = np.arange(n_steps) * float(dt_s)
    for array in (time, nominal, sens):
        array.flags.writeable = False
    values = np.array([getattr(vehicle, p) for p in params])
    values.flags.writeable = False
    return HumpSensitivity(
        time_s=time,
        parameters=params,
        parameter_values=values,
        channels=sensor_set.labels,
        nominal=nominal,
        sensitivity=sens,
        speed_mps=float(speed_mps),
        dt_s=float(dt_s),
        substeps=N,
    )


@dataclass(frozen=True, eq=False)
class FrequencySensitivity:
    """Magnitudes of the relative sensitivity transfer functions (:func:`frequency_sensitivity`).

    Attributes
    ----------
    frequency_hz : ndarray of shape (n_frequencies,)
    parameters : tuple of str
    channels : tuple of str
    inputs : tuple of str
        ``("yf", "yr")``, plus ``"road"`` when a speed was given: one profile seen by
        the front tyre and, ``L / V`` later, by the rear tyre.
    magnitude : ndarray of shape (n_frequencies, n_parameters, n_channels, n_inputs)
        ``|p ∂H/∂p|``: the channel's unit per metre of profile, per unit relative change.
    nominal_magnitude : ndarray of shape (n_frequencies, n_channels, n_inputs)
        ``|H|`` of the channels themselves.
    speed_mps : float or None
    """

    frequency_hz: np.ndarray
    parameters: tuple
    channels: tuple
    inputs: tuple
    magnitude: np.ndarray
    nominal_magnitude: np.ndarray
    speed_mps: float | None

    def peak(self) -> tuple[np.ndarray, np.ndarray]:
        """Peak magnitude over frequency and its frequency (Hz), each (n_par, n_ch, n_in)."""
        i = np.argmax(self.magnitude, axis=0)
        return np.max(self.magnitude, axis=0), self.frequency_hz[i]


def frequency_sensitivity(
    vehicle: HalfCar,
    *,
    parameters=SENSITIVITY_PARAMETERS,
    sensors="acc,gyro",
    location_m: float = DEFAULT_LOCATION_M,
    frequencies_hz=None,
    speed_mps: float | None = None,
) -> FrequencySensitivity:
    """Frequency-domain relative sensitivities ``|p ∂H/∂p|`` from each profile input.

    ``∂H/∂p (jω)`` is the frequency response of :func:`sensitivity_system`
    (:func:`control.frequency_response`), equal to the derivative of the model's
    transfer function ``H(jω) = C (jωI − A)⁻¹ B + D`` by ``p``.

    Parameters
    ----------
    vehicle : HalfCar
    parameters, sensors, location_m
        As :func:`sensitivity_system`.
    frequencies_hz : array_like of shape (n_frequencies,), optional
        Positive frequencies, Hz; default 300 points log-spaced over 0.1–30 Hz.
    speed_mps : float, optional
        Also the response to one road profile at this speed (front tyre, and the
        rear tyre ``L / V`` later): ``H_f + H_r exp(−jωL/V)``.

    Returns
    -------
    FrequencySensitivity

    Examples
    --------
    >>> from hcobs.vehicles import preset
    >>> fs = frequency_sensitivity(preset("table3"), parameters="ktr", sensors="acc@2.87",
    ...                            frequencies_hz=[1.0, 8.4])
    >>> fs.magnitude.shape
    (2, 1, 1, 2)
    """
    import control

    if not isinstance(vehicle, HalfCar):
        raise InputError(f"vehicle must be a HalfCar, got {type(vehicle).__name__}")
    params = _check_parameters(parameters)
    sensor_set = parse_sensors(sensors, location_m=location_m)
    if frequencies_hz is None:
        f = np.logspace(-1, math.log10(30.0), 300)
    else:
        f = as_finite_array("frequencies_hz", frequencies_hz, ndim=1)
        if f.size == 0 or np.any(f <= 0):
            raise InputError("frequencies_hz must be a non-empty list of positive frequencies")
    sys = _cached_system(vehicle, params, sensor_set, True, True)
    resp = control.frequency_response(sys, 2 * np.pi * f)
    H = np.asarray(resp.complex)  # (n_outputs, n_inputs, n_freq)
    H = np.moveaxis(H, -1, 0)  # (n_freq, n_outputs, 2)
    inputs: tuple[str, ...] = ("yf", "yr")
    if speed_mps is not None:
        v = check_positive("speed_mps", speed_mps)
        delay = np.exp(-2j * np.pi * f * vehicle.L / v)
        road = H[:, :, 0] + H[:, :, 1] * delay[:, None]
        H = np.concatenate([H, road[:, :, None]], axis=2)
        inputs = ("yf", "yr", "road")
    n_ch = len(sensor_set)
    mag = np.abs(H)
    nominal = mag[:, :n_ch, :]
    sens = mag[:, n_ch:, :].reshape(f.size, len(params), n_ch, len(inputs))
    return FrequencySensitivity(
        frequency_hz=f,
        parameters=params,
        channels=sensor_set.labels,
        inputs=inputs,
        magnitude=sens,
        nominal_magnitude=nominal,
        speed_mps=None if speed_mps is None else float(speed_mps),
    )
