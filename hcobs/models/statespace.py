"""python-control ``StateSpace`` builders for the half-car and its augmented forms.

=============  ======  ==================================================  ==========
builder        states  state vector                                        inputs
=============  ======  ==================================================  ==========
``plant``      8       ``x theta xf xr x_dot theta_dot xf_dot xr_dot``     ``yf yr``
``augmented``  10      the 8 plant states, then ``yf yr`` (Eq. 15–18)      ``eta_f eta_r``
``augmented``  12      the 8, then ``yf yf_dot yr yr_dot`` (Eq. 40–44)     ``eta_f eta_r``
=============  ======  ==================================================  ==========

Outputs are the channels of a :class:`~hcobs.models.sensors.SensorSet`, named like
``acc@1p80`` (python-control rejects ``.`` in names). The augmented models carry
the road profile in the state. Their inputs are the white noises ``eta_f, eta_r``
that drive the profiles: in the 10-state model each profile is a random walk
(``y' = eta``); in the 12-state model a double integrator (``y' = y_dot``,
``y_dot' = eta``). The Kalman filter uses ``A`` and ``C`` only: its process noise
enters additively in discrete time with covariance ``blkdiag(Q, S)`` (Eq. 22),
see :mod:`hcobs.estimation.noise`. Front and rear profiles are
independent (the wheelbase delay is not imposed).

Discretisation (Eq. 25) is :func:`discretize`: ``Aa = expm(Aca dt)``, ``Ca = Cca``.
"""

from __future__ import annotations

import numpy as np

from hcobs._validation import InputError, check_choice, check_positive
from hcobs.models.sensors import DEFAULT_LOCATION_M, PAPER_SENSORS, parse_sensors
from hcobs.vehicles.halfcar import HalfCar

__all__ = [
    "DEFAULT_DT_S",
    "PLANT_STATES",
    "augmented",
    "augmented_state_names",
    "discretize",
    "first_order",
    "plant",
]

#: The paper's sampling interval, s (phones record at 100 Hz).
DEFAULT_DT_S = 0.01

#: Names of the 8 plant states.
PLANT_STATES = ("x", "theta", "xf", "xr", "x_dot", "theta_dot", "xf_dot", "xr_dot")
_PROFILE_STATES = {10: ("yf", "yr"), 12: ("yf", "yf_dot", "yr", "yr_dot")}


def augmented_state_names(n_states: int = 12) -> tuple[str, ...]:
    """State names of the 10- or 12-state augmented model."""
    check_choice("n_states", n_states, (10, 12))
    return PLANT_STATES + _PROFILE_STATES[n_states]


def first_order(vehicle: HalfCar) -> tuple[np.ndarray, np.ndarray]:
    """First-order form of Eq. 1 (Eq. 10–14): ``Xc' = Ac Xc + Bc y``.

    Returns
    -------
    Ac : ndarray of shape (8, 8)
        ``[[0, I], [-M^-1 K, -M^-1 C]]``.
    Bc : ndarray of shape (8, 2)
        ``[[0], [M^-1 P]]``; columns: front and rear profile (m).

    Examples
    --------
    >>> from hcobs.vehicles.halfcar import preset
    >>> Ac, Bc = first_order(preset("table3"))
    >>> Ac.shape, Bc.shape
    ((8, 8), (8, 2))
    >>> float(Bc[6, 0])  # ktf / mf
    3773.58...
    """
    M, C, K, P = vehicle.matrices()
    minv = 1.0 / np.diag(M)
    Ac = np.zeros((8, 8))
    Ac[:4, 4:] = np.eye(4)
    Ac[4:, :4] = -minv[:, None] * K
    Ac[4:, 4:] = -minv[:, None] * C
    Bc = np.zeros((8, 2))
    Bc[4:, :] = minv[:, None] * P
    return Ac, Bc


def _outputs(vehicle, sensors, location_m, Ac, Bc):
    sensor_set = parse_sensors(sensors, location_m=location_m)
    C = sensor_set.output_matrix(Ac, vehicle.Lf)
    # Direct feedthrough of the profile: only acc could have one (rows of Bc);
    # it is zero for a body-mounted phone because P has no body rows.
    D = np.vstack(
        [
            (Bc[4] + (c.location_m - vehicle.Lf) * Bc[5]) if c.kind == "acc" else np.zeros(2)
            for c in sensor_set
        ]
    )
    return sensor_set, C, D


def plant(vehicle: HalfCar, sensors=PAPER_SENSORS, *, location_m: float = DEFAULT_LOCATION_M):
    """The 8-state half-car from the profiles ``[yf, yr]`` (m) to the phone channels.

    Parameters
    ----------
    vehicle : HalfCar
    sensors : str or SensorSet, default ``"acc,gyro,disp,angle"``
        Channels, see :func:`hcobs.models.sensors.parse_sensors`.
    location_m : float, keyword-only
        Location of channels given without one, m behind the front axle (default 1.8).

    Returns
    -------
    control.StateSpace
        Continuous time; states :data:`PLANT_STATES`, inputs ``yf, yr``, outputs the
        channels' signal names.

    Examples
    --------
    >>> from hcobs.vehicles.halfcar import preset
    >>> sys = plant(preset("table3"), "acc,gyro")
    >>> sys.nstates, sys.ninputs, sys.output_labels
    (8, 2, ['acc@1p80', 'gyro'])
    """
    import control

    Ac, Bc = first_order(vehicle)
    sensor_set, C, D = _outputs(vehicle, sensors, location_m, Ac, Bc)
    return control.ss(
        Ac,
        Bc,
        C,
        D,
        states=list(PLANT_STATES),
        inputs=["yf", "yr"],
        outputs=list(sensor_set.signal_names),
        name=f"{vehicle.name}_plant",
    )


def augmented(
    vehicle: HalfCar,
    sensors=PAPER_SENSORS,
    *,
    n_states: int = 12,
    location_m: float = DEFAULT_LOCATION_M,
):
    """The augmented model with the road profile in the state (Eq. 15–18 or 40–44).

    ``Aca = [[Ac, Bc'], [0, T]]``: for ``n_states=12`` the profile block is
    ``[yf, yf_dot, yr, yr_dot]`` with ``T = [[0,1,0,0],[0,0,0,0],[0,0,0,1],[0,0,0,0]]``;
    for ``n_states=10`` it is ``[yf, yr]`` with ``T = 0``. ``Cca = [C1, 0]``: the
    channels see the profile only through the vehicle.

    Parameters
    ----------
    vehicle : HalfCar
    sensors : str or SensorSet, default ``"acc,gyro,disp,angle"``
    n_states : {12, 10}, keyword-only
        12 (default, the paper's final form) or 10.
    location_m : float, keyword-only
        Location of channels given without one, m (default 1.8).

    Returns
    -------
    control.StateSpace
        Continuous time, ``n_states`` named states, inputs ``eta_f, eta_r`` (the
        white noise driving the front and rear profile), one output per channel.

    Examples
    --------
    >>> from hcobs.vehicles.halfcar import preset
    >>> sys = augmented(preset("table3"))
    >>> sys.state_labels[8:]
    ['yf', 'yf_dot', 'yr', 'yr_dot']
    """
    import control

    check_choice("n_states", n_states, (10, 12))
    Ac, Bc = first_order(vehicle)
    sensor_set, C1, _ = _outputs(vehicle, sensors, location_m, Ac, Bc)
    n = n_states
    A = np.zeros((n, n))
    A[:8, :8] = Ac
    if n == 12:
        A[:8, 8] = Bc[:, 0]  # yf drives the front axle
        A[:8, 10] = Bc[:, 1]  # yr drives the rear axle
        A[8, 9] = 1.0  # yf' = yf_dot
        A[10, 11] = 1.0  # yr' = yr_dot
    else:
        A[:8, 8:10] = Bc
    B = np.zeros((n, 2))
    B[n - 3 if n == 12 else 8, 0] = 1.0  # eta_f drives yf_dot (12) or yf (10)
    B[n - 1 if n == 12 else 9, 1] = 1.0  # eta_r drives yr_dot (12) or yr (10)
    C = np.zeros((len(sensor_set), n))
    C[:, :8] = C1
    return control.ss(
        A,
        B,
        C,
        np.zeros((len(sensor_set), 2)),
        states=list(augmented_state_names(n)),
        inputs=["eta_f", "eta_r"],
        outputs=list(sensor_set.signal_names),
        name=f"{vehicle.name}_augmented{n}",
    )


def discretize(sys, dt: float = DEFAULT_DT_S):
    """Discretise a continuous model with a zero-order hold (Eq. 25: ``A = expm(Ac dt)``).

    ``A`` and ``C`` are exactly Eq. 25; ``B`` holds each input constant over an
    interval (for the augmented models the Kalman filter ignores ``B``: its
    process noise is discrete, Eq. 22). Signal names are kept.

    Parameters
    ----------
    sys : control.StateSpace
        Continuous-time model.
    dt : float, default 0.01
        Sampling interval, s.

    Examples
    --------
    >>> from hcobs.vehicles.halfcar import preset
    >>> d = discretize(augmented(preset("table3")), 0.01)
    >>> d.dt, d.nstates
    (0.01, 12)
    """
    import control

    dt = check_positive("dt (s)", dt)
    if not control.isctime(sys, strict=True):
        raise InputError(f"sys must be a continuous-time StateSpace, got one with dt={sys.dt!r}")
    return control.sample_system(sys, dt, method="zoh", name=f"{sys.name}_d")
