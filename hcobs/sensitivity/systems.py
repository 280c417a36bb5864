"""Sensitivity of the phone channels to the half-car parameters (Eq. 58, section 3.3).

Differentiating Eq. 1, ``M q'' + C q' + K q = P y``, by a parameter ``a`` gives a
system of the same form for ``s = ∂q/∂a``, driven by an equivalent force::

    M s'' + C s' + K s = f_a,    f_a = −(∂M/∂a) q'' − (∂C/∂a) q' − (∂K/∂a) q + (∂P/∂a) y

(the paper prints only the stiffness term; for the tyre stiffnesses ``ktf, ktr``
the ``∂P/∂a`` term matters). The output sensitivities follow from the output rows
(:mod:`hcobs.models.sensors`): ``∂acc/∂a = s_x'' + (d − Lf) s_θ''`` and so on, and for
``a = Lf`` (the wheelbase ``L`` fixed, so ``Lr = L − Lf``) the output map itself
changes: ``acc``, ``vel`` and ``disp`` at ``d`` contain ``(d − Lf)``, which adds
``−θ''``, ``−θ'`` and ``−θ`` to their sensitivities.

:func:`sensitivity_system` builds this as a ``control.StateSpace`` from the
profiles ``[yf, yr]`` to the sensitivities, by connecting python-control
primitives (:func:`control.interconnect`): the model, with outputs
``[q, q', q'', y]``; a static gain per parameter forming ``f_a``; one
differentiated copy of the model per parameter (same ``A``, input ``f_a``);
the output-map term for ``Lf``; summing junctions. The cascade is block
triangular with the model's eigenvalues repeated (Jordan blocks), so it is
simulated with the lifted first-order-hold recursion in its loop form.

Relative sensitivities ``p ∂y/∂p`` (the channel's unit per unit relative change
of ``p``) compare parameters of different units. :func:`hump_sensitivity` gives
them over the calibration hump drive (half-sine 0.30 m x 0.05 m at 10 km/h by
default, the road layout of :func:`hcobs.simulation.drive.simulate_hump_drive`),
:func:`frequency_sensitivity` the magnitudes ``|p ∂H/∂p|`` of the transfer
functions from each profile, and :func:`identifiability` the Fisher information
of a hump drive, the Cramér–Rao bounds and the parameter correlations.

Accuracy, measured against central finite differences of the responses of
:func:`hcobs.simulation.drive.simulate_hump_drive` (an independent path through
:func:`hcobs.models.statespace.plant`; Table 3 vehicle, 10 km/h, acc at 2.87 m and gyro):
the largest difference over the drive, as a fraction of the largest sensitivity,
is 6e-6 with a relative step of 1e-3 and 6e-8 with 1e-4 (the O(step²) error of
the difference quotient), for every one of the eleven parameters; the nominal
channels of the cascade equal the simulator's to 5e-13. Tests assert 1e-6 at a
relative step of 1e-4.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from hcobs._validation import (
    InputError,
    as_finite_array,
    check_choice,
    check_finite,
    check_positive,
)
from hcobs.models.sensors import DEFAULT_LOCATION_M, TYPICAL_NOISE_STD, parse_sensors
from hcobs.vehicles.halfcar import HalfCar

__all__ = [
    "DEFAULT_NOISE_STD",
    "PAPER_LOCATIONS_M",
    "PAPER_PARAMETERS",
    "SENSITIVITY_PARAMETERS",
    "FrequencySensitivity",
    "HumpSensitivity",
    "Identifiability",
    "MatrixDerivatives",
    "frequency_sensitivity",
    "hump_inputs",
    "hump_sensitivity",
    "identifiability",
    "matrix_derivatives",
    "sensitivity_name",
    "sensitivity_system",
]

#: Parameters with a sensitivity system, in Table 1's order (L is known, never a parameter).
SENSITIVITY_PARAMETERS = ("mH", "mf", "mr", "cf", "cr", "kf", "kr", "ktf", "ktr", "Iz", "Lf")

#: The parameters of the paper's Figs. 8–11.
PAPER_PARAMETERS = ("kf", "ktf", "cf", "mf", "kr", "ktr", "cr", "mr")

#: The paper's phone locations, m behind the front axle: above the rear axle, 1.8 m, the CG.
PAPER_LOCATIONS_M = (2.87, 1.8, 1.4)

#: Default white measurement noise per 100 Hz sample (for :func:`identifiability`):
#: :data:`hcobs.models.sensors.TYPICAL_NOISE_STD`.
DEFAULT_NOISE_STD = TYPICAL_NOISE_STD

_DEFAULT_SPEED_MPS = 10 / 3.6


# ----------------------------------------------------------------- matrix derivatives


@dataclass(frozen=True)
class MatrixDerivatives:
    """Exact derivatives of the matrices of Eq. 1 with respect to one parameter.

    Attributes
    ----------
    parameter : str
    dM, dC, dK : ndarray of shape (4, 4)
        ``∂M/∂a``, ``∂C/∂a``, ``∂K/∂a`` (per unit of the parameter).
    dP : ndarray of shape (4, 2)
        ``∂P/∂a``.
    d_arm : float
        ``∂(d − Lf)/∂a``: −1 for ``Lf``, else 0 (the change of the output map).
    """

    parameter: str
    dM: np.ndarray
    dC: np.ndarray
    dK: np.ndarray
    dP: np.ndarray
    d_arm: float


def _coupling(Lf, Lr, front, rear, tyre_front, tyre_rear):
    """The K (or C) pattern of Eq. 1; linear in the four coefficients."""
    return np.array(
        [
            [front + rear, Lr * rear - Lf * front, -front, -rear],
            [Lr * rear - Lf * front, Lf**2 * front + Lr**2 * rear, Lf * front, -Lr * rear],
            [-front, Lf * front, front + tyre_front, 0.0],
            [-rear, -Lr * rear, 0.0, rear + tyre_rear],
        ]
    )


def _coupling_dLf(Lf, Lr, front, rear):
    """d/dLf of :func:`_coupling` with Lr = L − Lf (dLr/dLf = −1)."""
    a = -(front + rear)
    b = 2.0 * Lf * front - 2.0 * Lr * rear
    return np.array(
        [
            [0.0, a, 0.0, 0.0],
            [a, b, front, rear],
            [0.0, front, 0.0, 0.0],
            [0.0, rear, 0.0, 0.0],
        ]
    )


def _check_parameter(parameter) -> str:
    return check_choice("parameter", parameter, SENSITIVITY_PARAMETERS)


def _check_parameters(parameters) -> tuple[str, ...]:
    if isinstance(parameters, str):
        parameters = [p.strip() for p in parameters.split(",")]
    out = tuple(_check_parameter(p) for p in parameters)
    if not out:
        raise InputError("parameters must name at least one parameter, got none")
    if len(set(out)) != len(out):
        raise InputError(f"parameters must be distinct, got {', '.join(out)}")
    return out


def matrix_derivatives(vehicle: HalfCar, parameter: str) -> MatrixDerivatives:
    """Exact ``∂M/∂a, ∂C/∂a, ∂K/∂a, ∂P/∂a`` of Eq. 1 for one parameter ``a``.

    ``K`` and ``C`` are linear in the stiffnesses and dampings and quadratic in
    ``Lf`` (with ``Lr = L − Lf``, the wheelbase fixed); ``M`` is linear in the
    masses and ``Iz``; ``P`` in ``ktf`` and ``ktr``.

    Parameters
    ----------
    vehicle : HalfCar
    parameter : str
        One of :data:`SENSITIVITY_PARAMETERS`.

    Returns
    -------
    MatrixDerivatives

    Examples
    --------
    >>> from hcobs.vehicles.halfcar import preset
    >>> d = matrix_derivatives(preset("table3"), "ktr")
    >>> float(d.dK[3, 3]), float(d.dP[3, 1]), float(abs(d.dM).sum())
    (1.0, 1.0, 0.0)
    """
    if not isinstance(vehicle, HalfCar):
        raise InputError(f"vehicle must be a HalfCar, got {type(vehicle).__name__}")
    p = _check_parameter(parameter)
    Lf, Lr = vehicle.Lf, vehicle.Lr
    dM = np.zeros((4, 4))
    dC = np.zeros((4, 4))
    dK = np.zeros((4, 4))
    dP = np.zeros((4, 2))
    d_arm = 0.0
    masses = {"mH": 0, "Iz": 1, "mf": 2, "mr": 3}
    if p in masses:
        dM[masses[p], masses[p]] = 1.0
    elif p == "cf":
        dC = _coupling(Lf, Lr, 1.0, 0.0, 0.0, 0.0)
    elif p == "cr":
        dC = _coupling(Lf, Lr, 0.0, 1.0, 0.0, 0.0)
    elif p == "kf":
        dK = _coupling(Lf, Lr, 1.0, 0.0, 0.0, 0.0)
    elif p == "kr":
        dK = _coupling(Lf, Lr, 0.0, 1.0, 0.0, 0.0)
    elif p == "ktf":
        dK[2, 2] = 1.0
        dP[2, 0] = 1.0
    elif p == "ktr":
        dK[3, 3] = 1.0
        dP[3, 1] = 1.0
    else:  # Lf
        dK = _coupling_dLf(Lf, Lr, vehicle.kf, vehicle.kr)
        dC = _coupling_dLf(Lf, Lr, vehicle.cf, vehicle.cr)
        d_arm = -1.0
    return MatrixDerivatives(parameter=p, dM=dM, dC=dC, dK=dK, dP=dP, d_arm=d_arm)


# ----------------------------------------------------------------- the cascade


def _z_names():
    from hcobs.models.statespace import PLANT_STATES

    q = PLANT_STATES[:4]
    return [f"z_{n}" for n in PLANT_STATES] + [f"z_{n}_ddot" for n in q] + ["z_yf", "z_yr"]


def sensitivity_name(signal: str, parameter: str, *, relative: bool = False) -> str:
    """Signal name of a sensitivity output, e.g. ``d(acc@1p80)/d(kf)`` or ``kf*d(gyro)/d(kf)``.

    Examples
    --------
    >>> sensitivity_name("acc@1p80", "ktr", relative=True)
    'ktr*d(acc@1p80)/d(ktr)'
    """
    name = f"d({signal})/d({parameter})"
    return f"{parameter}*{name}" if relative else name


def sensitivity_system(
    vehicle: HalfCar,
    parameters=SENSITIVITY_PARAMETERS,
    sensors="acc,gyro",
    *,
    location_m: float = DEFAULT_LOCATION_M,
    relative: bool = False,
    include_nominal: bool = False,
):
    """The model cascaded with its differentiated copies: profiles -> output sensitivities.

    For each parameter ``a`` a copy of the model, ``M s'' + C s' + K s = f_a``
    (Eq. 58 with all of its terms, see the module docstring), is driven by the
    equivalent force formed from the model's ``q, q', q''`` and the profile ``y``;
    its outputs, plus the change of the output map for ``Lf``, are ``∂y/∂a``.
    Built with :func:`control.interconnect` from the model, static gains, the
    copies and summing junctions.

    Parameters
    ----------
    vehicle : HalfCar
    parameters : str or sequence of str, default all of :data:`SENSITIVITY_PARAMETERS`
        Parameters (``"kf,ktr"`` or a sequence); one copy of the model each.
    sensors : str or SensorSet, default ``"acc,gyro"``
        Channels, see :func:`hcobs.models.sensors.parse_sensors` (several locations allowed:
        ``"acc@2.87,acc@1.4,gyro"``).
    location_m : float, keyword-only
        Location of channels given without one, m behind the front axle (default 1.8).
    relative : bool, keyword-only
        Outputs ``p ∂y/∂p`` (named ``p*d(y)/d(p)``) instead of ``∂y/∂p``.
    include_nominal : bool, keyword-only
        Also output the channels themselves, first.

    Returns
    -------
    control.StateSpace
        Continuous time, ``8 (1 + n_parameters)`` states (the model's, then
        ``d(x)/d(a)``, ... per parameter), inputs ``yf, yr`` (m), outputs
        ``d(<channel>)/d(<parameter>)``, parameter-major (all channels of the first
        parameter, then the next). Units: the channel's unit per unit of the parameter
        (per unit relative change if ``relative``).

    Examples
    --------
    >>> from hcobs.vehicles.halfcar import preset
    >>> sys = sensitivity_system(preset("table3"), "ktr", "acc@2.87,gyro")
    >>> sys.nstates, sys.input_labels, sys.output_labels
    (16, ['yf', 'yr'], ['d(acc@2p87)/d(ktr)', 'd(gyro)/d(ktr)'])
    """
    import control

    from hcobs.models.statespace import PLANT_STATES, first_order

    if not isinstance(vehicle, HalfCar):
        raise InputError(f"vehicle must be a HalfCar, got {type(vehicle).__name__}")
    params = _check_parameters(parameters)
    sensor_set = parse_sensors(sensors, location_m=location_m)
    Ac, Bc = first_order(vehicle)
    minv = 1.0 / np.diag(vehicle.mass_matrix())
    channels = list(sensor_set)
    signals = list(sensor_set.signal_names)
    z = _z_names()

    # The model with outputs z = [q, q', q'', y].
    Cz = np.vstack([np.eye(8), Ac[4:], np.zeros((2, 8))])
    Dz = np.vstack([np.zeros((8, 2)), Bc[4:], np.eye(2)])
    systems = [
        control.ss(
            Ac, Bc, Cz, Dz, inputs=["yf", "yr"], outputs=z, states=list(PLANT_STATES), name="model"
        )
    ]
    # Rows of the channels over the copy's states, and feedthrough of its force.
    C_out = sensor_set.output_matrix(Ac, vehicle.Lf)
    D_force = np.zeros((len(channels), 4))
    # Rows over z of the quantity multiplied by (d - Lf) in each channel (for Lf).
    arm_rows = np.zeros((len(channels), len(z)))
    for i, ch in enumerate(channels):
        arm = 0.0 if ch.location_m is None else ch.location_m - vehicle.Lf
        if ch.kind == "acc":
            D_force[i, 0] = minv[0]
            D_force[i, 1] = arm * minv[1]
            arm_rows[i, z.index("z_theta_ddot")] = 1.0
        elif ch.kind == "vel":
            arm_rows[i, z.index("z_theta_dot")] = 1.0
        elif ch.kind == "disp":
            arm_rows[i, z.index("z_theta")] = 1.0
    B_force = np.vstack([np.zeros((4, 4)), np.diag(minv)])
    outputs = []
    for p in params:
        der = matrix_derivatives(vehicle, p)
        scale = getattr(vehicle, p) if relative else 1.0
        force_names = [f"f_{n}/{p}" for n in PLANT_STATES[:4]]
        F = np.hstack([-der.dK, -der.dC, -der.dM, der.dP])  # f_a = F z
        systems.append(
            control.ss(
                np.zeros((0, 0)),
                np.zeros((0, len(z))),
                np.zeros((4, 0)),
                F,
                inputs=z,
                outputs=force_names,
                name=f"force_{p}",
            )
        )
        copy_out = [f"copy_{s}/{p}" for s in signals]
        systems.append(
            control.ss(
                Ac,
                B_force,
                scale * C_out,
                scale * D_force,
                inputs=force_names,
                outputs=copy_out,
                states=[f"d({n})/d({p})" for n in PLANT_STATES],
                name=f"copy_{p}",
            )
        )
        names = [sensitivity_name(s, p, relative=relative) for s in signals]
        if der.d_arm != 0.0 and np.any(arm_rows):
            map_out = [f"map_{s}/{p}" for s in signals]
            systems.append(
                control.ss(
                    np.zeros((0, 0)),
                    np.zeros((0, len(z))),
                    np.zeros((len(signals), 0)),
                    scale * der.d_arm * arm_rows,
                    inputs=z,
                    outputs=map_out,
                    name=f"map_{p}",
                )
            )
            for s, a, b in zip(names, copy_out, map_out):
                systems.append(control.summing_junction([a, b], s, name=f"sum_{s}"))
        else:
            for s, a in zip(names, copy_out):
                systems.append(control.summing_junction([a], s, name=f"sum_{s}"))
        outputs += names
    nominal = []
    if include_nominal:
        # The channels over z: their rows over [q, q'] (acc from the rows of Ac); the
        # profile feedthrough is zero for a body-mounted phone (P has no body rows).
        nominal = signals
        gain = np.hstack([C_out, np.zeros((len(signals), len(z) - 8))])
        systems.append(
            control.ss(
                np.zeros((0, 0)),
                np.zeros((0, len(z))),
                np.zeros((len(signals), 0)),
                gain,
                inputs=z,
                outputs=signals,
                name="channels",
            )
        )
    cascade = control.interconnect(
        systems,
        inputs=["yf", "yr"],
        outputs=nominal + outputs,
        name=f"{vehicle.name}_sensitivity",
        check_unused=False,
    )
    states = list(PLANT_STATES) + [f"d({n})/d({p})" for p in params for n in PLANT_STATES]
    return control.ss(
        cascade.A,
        cascade.B,
        cascade.C,
        cascade.D,
        inputs=["yf", "yr"],
        outputs=nominal + outputs,
        states=states,
        name=f"{vehicle.name}_sensitivity",
    )


@functools.lru_cache(maxsize=32)
def _cached_system(vehicle, params, sensor_set, relative, include_nominal):
    """:func:`sensitivity_system` memoised for the internal simulations (never handed out)."""
    return sensitivity_system(
        vehicle, params, sensor_set, relative=relative, include_nominal=include_nominal
    )


# ----------------------------------------------------------------- time domain


def hump_inputs(
    vehicle: HalfCar,
    *,
    speed_mps: float = _DEFAULT_SPEED_MPS,
    shape: str = "half-sine",
    hump_length_m: float = 0.30,
    hump_height_m: float = 0.05,
    approach_m: float = 1.0,
    after_s: float = 3.0,
    dx_m: float = 0.01,
    dt_s: float = 0.01,
    substeps: int | None = None,
):
    """Profile inputs ``[yf, yr]`` of a hump drive on the internal grid of the FOH integrator.

    The road layout is that of :func:`hcobs.simulation.drive.simulate_hump_drive` on a flat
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
        The hump, see :func:`hcobs.roads.profile.hump_elevation` (default half-sine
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
    >>> from hcobs.vehicles.halfcar import preset
    >>> u, n_sub, n = hump_inputs(preset("table3"))
    >>> u.shape == ((n - 1) * n_sub + 1, 2), n_sub, round(float(u.max()), 3)
    (True, 20, 0.05)
    """
    from hcobs.roads.profile import hump
    from hcobs.lti.foh import auto_substeps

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
        if (
            isinstance(substeps, bool)
            or not isinstance(substeps, (int, np.integer))
            or substeps < 1
        ):
            raise InputError(f"substeps must be a positive integer, got {substeps!r}")
        N = int(substeps)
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
    speed_mps: float = _DEFAULT_SPEED_MPS,
    shape: str = "half-sine",
    hump_length_m: float = 0.30,
    hump_height_m: float = 0.05,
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
    >>> from hcobs.vehicles.halfcar import preset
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


# ----------------------------------------------------------------- frequency domain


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
    >>> from hcobs.vehicles.halfcar import preset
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
    inputs = ("yf", "yr")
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


# ----------------------------------------------------------------- identifiability


@dataclass(frozen=True, eq=False)
class Identifiability:
    """Fisher information of a hump drive and the Cramér–Rao bounds (:func:`identifiability`).

    Attributes
    ----------
    parameters : tuple of str
        All parameters reported (``mr`` included when it follows from the total mass).
    estimated : tuple of str
        The free parameters of the Fisher information (without ``mr`` if the total
        mass is known).
    fisher : ndarray of shape (n_estimated, n_estimated)
        Fisher information in relative coordinates ``θ_i = Δp_i / p_i`` (dimensionless).
    crb_relative : ndarray of shape (n_parameters,)
        Cramér–Rao bound of the standard deviation of each parameter, as a fraction
        of its value (``inf`` if the information is singular).
    correlation : ndarray of shape (n_parameters, n_parameters)
        Correlations of the parameter estimates at the bound.
    channels : tuple of str
    noise_std : tuple of float
        White noise standard deviation per sample of each channel (its unit).
    location_m : float
    speed_mps : float
    total_mass_known : bool
    condition_number : float
        Of the Fisher information after scaling to unit diagonal.
    n_samples : int
    """

    parameters: tuple
    estimated: tuple
    fisher: np.ndarray
    crb_relative: np.ndarray
    correlation: np.ndarray
    channels: tuple
    noise_std: tuple
    location_m: float
    speed_mps: float
    total_mass_known: bool
    condition_number: float
    n_samples: int

    def strongest_correlations(self, count: int = 3) -> list[tuple[str, str, float]]:
        """The ``count`` largest ``|correlation|`` pairs, as (p_i, p_j, value)."""
        n = len(self.parameters)
        pairs = [
            (self.parameters[i], self.parameters[j], float(self.correlation[i, j]))
            for i in range(n)
            for j in range(i + 1, n)
        ]
        pairs.sort(key=lambda t: -abs(t[2]))
        return pairs[:count]


def _noise_for(channels, noise_std):
    if noise_std is None:
        noise_std = DEFAULT_NOISE_STD
    out = []
    for ch in channels:
        if ch.label in noise_std:
            value = noise_std[ch.label]
        elif ch.kind in noise_std:
            value = noise_std[ch.kind]
        else:
            raise InputError(
                f"noise_std must give a level for channel {ch.label} "
                f"(keys: channel kinds or labels), got keys {sorted(noise_std)}"
            )
        out.append(check_positive(f"noise_std of {ch.label}", value))
    return np.array(out)


def identifiability(
    vehicle: HalfCar,
    *,
    location_m: float = DEFAULT_LOCATION_M,
    speed_mps: float = _DEFAULT_SPEED_MPS,
    sensors=None,
    noise_std=None,
    total_mass_known: bool = True,
    parameters=SENSITIVITY_PARAMETERS,
    sensitivity: HumpSensitivity | None = None,
    max_condition: float = 1e14,
    **drive,
) -> Identifiability:
    """Fisher information of a hump drive, Cramér–Rao bounds and parameter correlations.

    With white Gaussian noise of standard deviation ``σ_c`` on channel ``c`` at every
    sample ``k``, the Fisher information of the relative parameter changes
    ``θ_i = Δp_i / p_i`` is::

        F_ij = Σ_k Σ_c (p_i ∂y_c(k)/∂p_i) (p_j ∂y_c(k)/∂p_j) / σ_c²

    and ``sqrt((F⁻¹)_ii)`` bounds the standard deviation of an unbiased estimate of
    ``p_i`` as a fraction of ``p_i``. The response from the profile does not change
    when every mass, inertia, damping and stiffness is scaled by the same factor, so
    without further knowledge ``F`` is singular; the paper's calibration (Eq. 8)
    fixes the total mass, ``mr = m_total − mH − mf``, which is the default here: the
    free parameters then exclude ``mr``, whose bound and correlations follow from
    ``Δmr = −ΔmH − Δmf``.

    Parameters
    ----------
    vehicle : HalfCar
    location_m : float
        Phone location, m behind the front axle (the channels: acc there and gyro).
    speed_mps : float
        Drive speed, m/s (default 10 km/h).
    sensors : str or SensorSet, optional
        Measured channels; default ``acc`` at ``location_m`` and ``gyro``.
    noise_std : mapping, optional
        Noise standard deviation per sample by channel kind or label, in the channel's
        unit; default :data:`DEFAULT_NOISE_STD`.
    total_mass_known : bool
        Fix the total mass (default True). If False, the information of all parameters.
    parameters : sequence of str
        Default all of :data:`SENSITIVITY_PARAMETERS` (must contain mH, mf, mr when the
        total mass is known).
    sensitivity : HumpSensitivity, optional
        Precomputed sensitivities for these parameters and channels (else simulated).
    max_condition : float
        The information counts as singular (bounds ``inf``, correlations NaN) when its
        condition number after scaling to unit diagonal exceeds this (default 1e14;
        reported as ``condition_number``).
    **drive
        Further options of :func:`hump_sensitivity` (hump shape and size, dt, ...).

    Returns
    -------
    Identifiability

    Examples
    --------
    >>> from hcobs.vehicles.halfcar import preset
    >>> ident = identifiability(preset("table3"), location_m=2.87)
    >>> bool(ident.crb_relative[ident.parameters.index("ktr")]
    ...      < ident.crb_relative[ident.parameters.index("ktf")])
    True
    """
    params = _check_parameters(parameters)
    loc = check_finite("location_m", location_m)
    sensor_set = parse_sensors("acc,gyro" if sensors is None else sensors, location_m=loc)
    if total_mass_known and not {"mH", "mf", "mr"} <= set(params):
        raise InputError("parameters must include mH, mf and mr when the total mass is known")
    sigma = _noise_for(list(sensor_set), noise_std)
    if sensitivity is None:
        sensitivity = hump_sensitivity(
            vehicle, parameters=params, sensors=sensor_set, speed_mps=speed_mps, **drive
        )
    elif sensitivity.parameters != params or sensitivity.channels != sensor_set.labels:
        raise InputError("sensitivity must be computed for the same parameters and channels")
    S = sensitivity.relative / sigma[None, None, :]  # (n_steps, n_par, n_ch)
    n = len(params)
    if total_mass_known:
        # Relative coordinates: Δmr/mr = −(mH/mr) ΔmH/mH − (mf/mr) Δmf/mf.
        G = np.eye(n)
        imr = params.index("mr")
        for name in ("mH", "mf"):
            G[imr, params.index(name)] = -getattr(vehicle, name) / vehicle.mr
        free = [i for i in range(n) if i != imr]
        G = G[:, free]  # (n_par, n_free)
    else:
        free = list(range(n))
        G = np.eye(n)
    J = np.einsum("kpc,pf->kcf", S, G).reshape(-1, len(free))
    fisher = J.T @ J
    d = np.sqrt(np.diag(fisher))
    scaled = fisher / np.outer(d, d)
    sv = np.linalg.svd(scaled, compute_uv=False)
    cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else math.inf
    if cond <= check_positive("max_condition", max_condition):
        inv = np.linalg.solve(scaled, np.eye(len(free))) / np.outer(d, d)
        cov = G @ inv @ G.T
        crb = np.sqrt(np.maximum(np.diag(cov), 0.0))
        corr = cov / np.outer(crb, crb)
    else:
        crb = np.full(n, math.inf)
        corr = np.full((n, n), np.nan)
    for array in (fisher, crb, corr):
        array.flags.writeable = False
    return Identifiability(
        parameters=params,
        estimated=tuple(params[i] for i in free),
        fisher=fisher,
        crb_relative=crb,
        correlation=corr,
        channels=sensor_set.labels,
        noise_std=tuple(float(s) for s in sigma),
        location_m=loc,
        speed_mps=float(sensitivity.speed_mps),
        total_mass_known=bool(total_mass_known),
        condition_number=cond,
        n_samples=int(sensitivity.time_s.size),
    )
