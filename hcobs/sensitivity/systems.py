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
of ``p``) compare parameters of different units. :mod:`hcobs.sensitivity.hump`
simulates them over the calibration hump drive and gives the magnitudes
``|p ∂H/∂p|`` of the transfer functions from each profile;
:mod:`hcobs.sensitivity.identifiability` turns them into the Fisher information
of a hump drive, the Cramér–Rao bounds and the parameter correlations.

Accuracy, measured against central finite differences of the responses of
:func:`hcobs.simulation.hump.simulate_hump_drive` (an independent path through
:func:`hcobs.models.statespace.plant`; Table 3 vehicle, 10 km/h, acc at 2.87 m and gyro):
the largest difference over the drive, as a fraction of the largest sensitivity,
is 6e-6 with a relative step of 1e-3 and 6e-8 with 1e-4 (the O(step²) error of
the difference quotient), for every one of the eleven parameters; the nominal
channels of the cascade equal the simulator's to 5e-13. Tests assert 1e-6 at a
relative step of 1e-4.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from hcobs._validation import InputError, check_choice
from hcobs.constants import DEFAULT_LOCATION_M
from hcobs.models.sensors import parse_sensors
from hcobs.vehicles.halfcar import HalfCar, coupling_matrix

__all__ = [
    "PAPER_LOCATIONS_M",
    "PAPER_PARAMETERS",
    "SENSITIVITY_PARAMETERS",
    "MatrixDerivatives",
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


def _coupling_dLf(Lf, Lr, front, rear):
    """d/dLf of :func:`hcobs.vehicles.halfcar.coupling_matrix` with Lr = L − Lf (dLr/dLf = −1)."""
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
    >>> from hcobs.vehicles import preset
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
        dC = coupling_matrix(Lf, Lr, 1.0, 0.0, 0.0, 0.0)
    elif p == "cr":
        dC = coupling_matrix(Lf, Lr, 0.0, 1.0, 0.0, 0.0)
    elif p == "kf":
        dK = coupling_matrix(Lf, Lr, 1.0, 0.0, 0.0, 0.0)
    elif p == "kr":
        dK = coupling_matrix(Lf, Lr, 0.0, 1.0, 0.0, 0.0)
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


def _z_names():
    from hcobs.vehicles.halfcar import PLANT_STATES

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
    >>> from hcobs.vehicles import preset
    >>> sys = sensitivity_system(preset("table3"), "ktr", "acc@2.87,gyro")
    >>> sys.nstates, sys.input_labels, sys.output_labels
    (16, ['yf', 'yr'], ['d(acc@2p87)/d(ktr)', 'd(gyro)/d(ktr)'])
    """
    import control

    from hcobs.models.statespace import first_order
    from hcobs.vehicles.halfcar import PLANT_STATES

    if not isinstance(vehicle, HalfCar):
        raise InputError(f"vehicle must be a HalfCar, got {type(vehicle).__name__}")
    params = _check_parameters(parameters)
    sensor_set = parse_sensors(sensors, location_m=location_m)
    Ac, Bc = first_order(vehicle)
    rows = _channel_rows(vehicle, sensor_set, Ac)
    signals = list(sensor_set.signal_names)
    z = _z_names()
    # The model with outputs z = [q, q', q'', y].
    Cz = np.vstack([np.eye(8), Ac[4:], np.zeros((2, 8))])
    Dz = np.vstack([np.zeros((8, 2)), Bc[4:], np.eye(2)])
    model = control.ss(
        Ac, Bc, Cz, Dz, inputs=["yf", "yr"], outputs=z, states=list(PLANT_STATES), name="model"
    )
    systems = [model]
    outputs: list[str] = []
    for p in params:
        blocks, names = _parameter_blocks(vehicle, p, Ac, rows, signals, relative=relative)
        systems += blocks
        outputs += names
    nominal: list[str] = []
    if include_nominal:
        # The channels over z: their rows over [q, q'] (acc from the rows of Ac); the
        # profile feedthrough is zero for a body-mounted phone (P has no body rows).
        nominal = signals
        gain = np.hstack([rows.over_states, np.zeros((len(signals), len(z) - 8))])
        systems.append(_gain_block(gain, z, signals, "channels"))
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


class _ChannelRows(NamedTuple):
    """The channels' rows used by every differentiated copy of the model."""

    #: Rows of the channels over a copy's states ``[s, s']``.
    over_states: np.ndarray
    #: Feedthrough of a copy's force ``f_a`` into the channels (acc only: ``M⁻¹ f_a``).
    over_force: np.ndarray
    #: Rows over z of the quantity multiplied by ``(d − Lf)`` in each channel (for ``Lf``).
    arm: np.ndarray
    #: Input matrix of a copy: the force enters as ``s'' = M⁻¹ f_a``.
    force_input: np.ndarray


def _channel_rows(vehicle: HalfCar, sensor_set, Ac: np.ndarray) -> _ChannelRows:
    """The output rows of the channels for the copies, and their ``(d − Lf)`` terms."""
    minv = 1.0 / np.diag(vehicle.mass_matrix())
    channels = list(sensor_set)
    z = _z_names()
    over_force = np.zeros((len(channels), 4))
    arm_rows = np.zeros((len(channels), len(z)))
    for i, ch in enumerate(channels):
        arm = 0.0 if ch.location_m is None else ch.location_m - vehicle.Lf
        if ch.kind == "acc":
            over_force[i, 0] = minv[0]
            over_force[i, 1] = arm * minv[1]
            arm_rows[i, z.index("z_theta_ddot")] = 1.0
        elif ch.kind == "vel":
            arm_rows[i, z.index("z_theta_dot")] = 1.0
        elif ch.kind == "disp":
            arm_rows[i, z.index("z_theta")] = 1.0
    return _ChannelRows(
        over_states=sensor_set.output_matrix(vehicle, Ac),
        over_force=over_force,
        arm=arm_rows,
        force_input=np.vstack([np.zeros((4, 4)), np.diag(minv)]),
    )


def _gain_block(gain: np.ndarray, inputs: list[str], outputs: list[str], name: str):
    """A static gain ``outputs = gain @ inputs`` as a state-less ``control.StateSpace``."""
    import control

    return control.ss(
        np.zeros((0, 0)),
        np.zeros((0, len(inputs))),
        np.zeros((len(outputs), 0)),
        gain,
        inputs=inputs,
        outputs=outputs,
        name=name,
    )


def _parameter_blocks(
    vehicle: HalfCar,
    parameter: str,
    Ac: np.ndarray,
    rows: _ChannelRows,
    signals: list[str],
    *,
    relative: bool,
) -> tuple[list, list[str]]:
    """The blocks of one parameter: its force gain, its copy of the model, the output-map
    term (for ``Lf``) and the summing junctions; and the names of its sensitivity outputs.
    """
    import control

    from hcobs.vehicles.halfcar import PLANT_STATES

    der = matrix_derivatives(vehicle, parameter)
    scale = getattr(vehicle, parameter) if relative else 1.0
    z = _z_names()
    force_names = [f"f_{n}/{parameter}" for n in PLANT_STATES[:4]]
    F = np.hstack([-der.dK, -der.dC, -der.dM, der.dP])  # f_a = F z
    copy_out = [f"copy_{s}/{parameter}" for s in signals]
    copy = control.ss(
        Ac,
        rows.force_input,
        scale * rows.over_states,
        scale * rows.over_force,
        inputs=force_names,
        outputs=copy_out,
        states=[f"d({n})/d({parameter})" for n in PLANT_STATES],
        name=f"copy_{parameter}",
    )
    blocks = [_gain_block(F, z, force_names, f"force_{parameter}"), copy]
    names = [sensitivity_name(s, parameter, relative=relative) for s in signals]
    terms = [[a] for a in copy_out]
    if der.d_arm != 0.0 and np.any(rows.arm):
        map_out = [f"map_{s}/{parameter}" for s in signals]
        blocks.append(_gain_block(scale * der.d_arm * rows.arm, z, map_out, f"map_{parameter}"))
        terms = [[a, b] for a, b in zip(copy_out, map_out)]
    blocks += [control.summing_junction(t, s, name=f"sum_{s}") for s, t in zip(names, terms)]
    return blocks, names


@functools.lru_cache(maxsize=32)
def _cached_system(vehicle, params, sensor_set, relative, include_nominal):
    """:func:`sensitivity_system` memoised for the internal simulations (never handed out)."""
    return sensitivity_system(
        vehicle, params, sensor_set, relative=relative, include_nominal=include_nominal
    )
