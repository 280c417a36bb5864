"""Builders of the design report and the observability table (plain, JSON-ready data).

They work for any vehicle model (:class:`hcobs.vehicles.VehicleModel`), through the
channels it has (:func:`hcobs.models.sensors.available_channels`) and the labels of
its augmented model.
"""

from __future__ import annotations

import itertools

import numpy as np

from hcobs._validation import InputError, check_positive
from hcobs.constants import (
    DEFAULT_DT_S,
    DEFAULT_LOCATION_M,
    DEFAULT_SPEEDS_KMH,
    HIGHPASS_CUTOFF_HZ,
)
from hcobs.lti.observability import ObservabilityResult, observability
from hcobs.models.sensors import Channel, SensorSet, available_channels, parse_sensors
from hcobs.models.statespace import augmented, augmented_state_names, direction_words
from hcobs.vehicles.base import VehicleModel
from hcobs.vehicles.modal import ModalAnalysis, modal_analysis

__all__ = [
    "LOCATION_STUDY_SETS",
    "design_report",
    "estimation_accuracy",
    "observability_table",
    "observability_vs_location",
    "spatial_band",
]


def spatial_band(
    speed_kmh, *, dt_s: float = DEFAULT_DT_S, highpass_hz: float = HIGHPASS_CUTOFF_HZ
) -> list[dict]:
    """Table 7 rows for the design report: :func:`hcobs.roads.profile.estimable_band` at each speed.

    ``lower = highpass_hz / V`` (the high-pass removes slower content) and
    ``upper = (1 / (2 dt)) / V`` (the Nyquist frequency of the phone), in cycle/m,
    with ``V`` in m/s.

    Examples
    --------
    >>> row = spatial_band([30.0])[0]
    >>> round(row["lower_cycles_per_m"], 4), round(row["upper_cycles_per_m"], 2)
    (0.018, 6.0)
    """
    from hcobs.roads.profile import estimable_band

    nyquist_hz = 0.5 / check_positive("dt (s)", dt_s)
    rows = []
    for speed in speed_kmh:
        band = estimable_band(
            check_positive("speed (km/h)", speed) / 3.6,
            nyquist_hz=nyquist_hz,
            highpass_hz=highpass_hz,
        )
        rows.append(
            {
                "speed_kmh": float(speed),
                "lower_cycles_per_m": band.lower_cycle_per_m,
                "upper_cycles_per_m": band.upper_cycle_per_m,
            }
        )
    return rows


def _contains(basis: np.ndarray, vector: np.ndarray, tol: float = 1e-6) -> bool:
    """Whether ``vector`` lies in the column span of ``basis`` (relative residual <= tol)."""
    if basis.shape[1] == 0:
        return False
    coef = np.linalg.lstsq(basis, vector, rcond=None)[0]
    return np.linalg.norm(basis @ coef - vector) <= tol * np.linalg.norm(vector)


def _default_location(vehicle: VehicleModel, location_m: float) -> float | None:
    """Where channels given without a location sit on this vehicle (None: anywhere on the body)."""
    return parse_sensors("disp", location_m=location_m, vehicle=vehicle).channels[0].location_m


def _candidates(vehicle: VehicleModel, sensor_set: SensorSet, location_m: float) -> list[Channel]:
    """The channels the vehicle has (at ``location_m`` where it applies) not in the set yet."""
    have = {(c.kind, c.location_m) for c in sensor_set}
    every = parse_sensors(available_channels(vehicle), location_m=location_m, vehicle=vehicle)
    return [c for c in every if (c.kind, c.location_m) not in have]


def _analyse(vehicle: VehicleModel, channels, n_states, rtol) -> ObservabilityResult:
    sys = augmented(vehicle, SensorSet(tuple(channels)), n_states=n_states)
    return observability(sys, rtol=rtol, words=direction_words(vehicle))


class _Analyses:
    """The observability of channel sets of one vehicle and model, each set analysed once.

    The design report asks for the same sets twice: the set with one channel added
    answers which channels remove each unobservable direction, and again as the
    smallest additions of size 1. Calling it with a tuple of channels returns the
    :class:`~hcobs.lti.observability.ObservabilityResult` of that set.
    """

    __slots__ = ("_done", "_n_states", "_rtol", "_vehicle")

    def __init__(self, vehicle: VehicleModel, n_states: int | None, rtol: float):
        self._vehicle, self._n_states, self._rtol = vehicle, n_states, rtol
        self._done: dict[tuple[Channel, ...], ObservabilityResult] = {}

    def __call__(self, channels: tuple[Channel, ...]) -> ObservabilityResult:
        if channels not in self._done:
            self._done[channels] = _analyse(self._vehicle, channels, self._n_states, self._rtol)
        return self._done[channels]


def _directions(analyse: _Analyses, sensor_set, candidates, result) -> list[dict]:
    """Each unobservable direction in words, with the single added channels that remove it."""
    if result.observable:
        return []
    extended = {c: analyse((*sensor_set.channels, c)) for c in candidates}
    return [
        {
            "description": direction.description,
            "components": direction.components,
            "removed_by": [
                c.label
                for c, res in extended.items()
                if not _contains(res.unobservable_basis, direction.vector)
            ],
        }
        for direction in result.directions
    ]


def _smallest_additions(analyse: _Analyses, sensor_set, candidates, result) -> list[list]:
    """The smallest sets of added channels that make the whole state observable."""
    smallest: list[list[str]] = []
    if result.observable:
        return smallest
    for size in range(1, len(candidates) + 1):
        for combo in itertools.combinations(candidates, size):
            if analyse(sensor_set.channels + combo).observable:
                smallest.append([c.label for c in combo])
        if smallest:
            break
    return smallest


def _modes_data(modal: ModalAnalysis) -> list[dict]:
    return [
        {
            "label": m.label,
            "frequency_hz": m.frequency_hz,
            "damped_frequency_hz": m.damped_frequency_hz,
            "damping_ratio": m.damping_ratio,
        }
        for m in modal.modes
    ]


def _observability_data(result: ObservabilityResult, directions, smallest) -> dict:
    return {
        "rank": result.rank,
        "n_states": result.n_states,
        "observable": result.observable,
        "unobservable_directions": directions,
        "smallest_additions": smallest,
        "modes": [
            {
                "eigenvalue": [m.eigenvalue.real, m.eigenvalue.imag],
                "multiplicity": m.multiplicity,
                "unobservable_dimension": m.unobservable_dimension,
                "degree": m.degree,
                "dominant_states": list(m.dominant_states),
            }
            for m in result.modes
            if m.eigenvalue.imag >= 0  # one of each conjugate pair
        ],
        "rtol": result.rtol,
        "method": result.method,
    }


def design_report(
    vehicle: VehicleModel,
    sensors,
    *,
    location_m: float = DEFAULT_LOCATION_M,
    n_states: int | None = None,
    speeds_kmh=DEFAULT_SPEEDS_KMH,
    dt_s: float = DEFAULT_DT_S,
    highpass_hz: float = HIGHPASS_CUTOFF_HZ,
    rtol: float = 1e-8,
) -> dict:
    """The design report of a sensor set: vehicle, modes, observability, spatial band.

    For each unobservable direction it lists the single added channels (among
    those the vehicle has, at ``location_m`` where a location applies) that would
    make it observable, and the smallest sets of added channels that make the
    whole state observable. ``n_states`` is the augmented model's size (None: with
    the road-rate states, see :func:`hcobs.models.statespace.augmented`).

    Returns
    -------
    dict
        JSON-ready: ``vehicle`` (:meth:`hcobs.vehicles.VehicleModel.to_dict`),
        ``sensors``, ``model``, ``natural_frequencies_hz`` (one per coordinate,
        ascending), ``modes`` (``label``, ``frequency_hz``, ``damped_frequency_hz``,
        ``damping_ratio``), ``observability`` (``rank``, ``n_states``, ``observable``,
        ``unobservable_directions`` with ``description``, ``components`` and
        ``removed_by``, ``smallest_additions``, ``modes``, ``rtol``, ``method``),
        ``spatial_band`` (``speed_kmh``, ``lower_cycles_per_m``, ``upper_cycles_per_m``)
        and ``band_convention``.

    Examples
    --------
    >>> from hcobs.vehicles import preset
    >>> report = design_report(preset("table3"), "acc,gyro")
    >>> report["observability"]["rank"], report["observability"]["smallest_additions"]
    (9, [['disp@1.80', 'angle']])
    >>> report = design_report(preset("golden-car"), "acc")
    >>> report["observability"]["rank"], report["observability"]["smallest_additions"]
    (4, [['disp']])
    """
    sensor_set = parse_sensors(sensors, location_m=location_m, vehicle=vehicle)
    modal = modal_analysis(vehicle)
    analyse = _Analyses(vehicle, n_states, rtol)
    result = analyse(sensor_set.channels)
    candidates = _candidates(vehicle, sensor_set, location_m)
    found = (analyse, sensor_set, candidates, result)
    return {
        "vehicle": vehicle.to_dict(),
        "sensors": list(sensor_set.labels),
        "model": {"n_states": result.n_states, "states": list(result.state_names), "dt_s": dt_s},
        "natural_frequencies_hz": [float(f) for f in modal.natural_frequencies_hz],
        "modes": _modes_data(modal),
        "observability": _observability_data(
            result, _directions(*found), _smallest_additions(*found)
        ),
        "spatial_band": spatial_band(speeds_kmh, dt_s=dt_s, highpass_hz=highpass_hz),
        "band_convention": {
            "lower": "high-pass cut-off / speed",
            "upper": "Nyquist frequency of the phone / speed",
            "highpass_hz": highpass_hz,
            "sample_rate_hz": 1.0 / dt_s,
        },
    }


def observability_table(
    vehicle: VehicleModel,
    channels=None,
    *,
    location_m: float = DEFAULT_LOCATION_M,
    n_states: int | None = None,
    rtol: float = 1e-8,
) -> dict:
    """Table 2 of the paper, extended to every non-empty subset of ``channels``.

    ``channels`` defaults to every channel the vehicle has
    (:func:`hcobs.models.sensors.available_channels`: ``acc,gyro,vel,disp,angle``
    for the half-car, ``acc,vel,disp`` for the quarter-car).

    Returns
    -------
    dict
        ``{"vehicle", "n_states", "location_m", "rtol", "rows": [{"sensors",
        "location_m", "rank", "n_states", "observable"}]}``, rows ordered by subset
        size, then by the order of ``channels``; ``location_m`` is None where the
        vehicle's channels carry no location.

    Examples
    --------
    >>> from hcobs.vehicles import preset
    >>> rows = observability_table(preset("table3"), "disp,angle")["rows"]
    >>> [(r["sensors"], r["rank"]) for r in rows]
    [(['disp'], 10), (['angle'], 10), (['disp', 'angle'], 12)]
    """
    if channels is None:
        channels = available_channels(vehicle)
    sensor_set = parse_sensors(channels, location_m=location_m, vehicle=vehicle)
    if len(sensor_set) > 12:
        raise InputError(f"channels must hold at most 12 channels, got {len(sensor_set)}")
    phone = _default_location(vehicle, location_m)
    rows = []
    for size in range(1, len(sensor_set) + 1):
        for combo in itertools.combinations(sensor_set.channels, size):
            result = _analyse(vehicle, combo, n_states, rtol)
            locations = {c.location_m for c in combo if c.location_m is not None}
            rows.append(
                {
                    "sensors": [
                        c.kind if c.location_m in (None, phone) else c.label for c in combo
                    ],
                    "location_m": phone
                    if not locations or locations == {phone}
                    else sorted(locations),
                    "rank": result.rank,
                    "n_states": result.n_states,
                    "observable": result.observable,
                }
            )
    return {
        "vehicle": vehicle.name,
        "n_states": rows[0]["n_states"],
        "location_m": phone,
        "rtol": rtol,
        "rows": rows,
    }


def _accuracy_model(vehicle, sensor_set, *, acc_noise_mps2, gyro_noise_radps, dt_s, highpass_hz):
    """The discrete augmented model of :func:`estimation_accuracy`: (model, A, C, R).

    ``R`` is diagonal, each channel's white sensor noise carried through its
    preparation chain; one home for that model, shared with the sensor placement
    (:mod:`hcobs.report.placement`), whose objective must be the same numbers.
    """
    from hcobs.estimation.noise import noise_variances
    from hcobs.models.statespace import discretize

    R = np.diag(
        noise_variances(
            sensor_set.kinds,
            acc_noise_mps2=acc_noise_mps2,
            gyro_noise_radps=gyro_noise_radps,
            sample_rate_hz=1.0 / dt_s,
            highpass_hz=highpass_hz,
        )
    )
    model = discretize(augmented(vehicle, sensor_set), dt_s)
    return model, np.asarray(model.A), np.asarray(model.C), R


def _accuracy_process_covariance(model, vehicle, speed_mps, *, dt_s, road_class) -> np.ndarray:
    """The process covariance of :func:`estimation_accuracy` at one speed (ISO 8608 class)."""
    from hcobs.estimation.noise import augmented_process_covariance, profile_noise

    S = profile_noise(speed_mps, dt_s, road_class=road_class, n_tyres=len(vehicle.road_inputs))
    return augmented_process_covariance(model.state_labels, vehicle, profile=S)


def estimation_accuracy(
    vehicle: VehicleModel,
    sensors,
    *,
    location_m: float = DEFAULT_LOCATION_M,
    speeds_kmh=DEFAULT_SPEEDS_KMH,
    road_class: str = "C",
    acc_noise_mps2: float | None = None,
    gyro_noise_radps: float | None = None,
    dt_s: float = DEFAULT_DT_S,
    highpass_hz: float = HIGHPASS_CUTOFF_HZ,
    tolerance_db: float = 3.0,
    n_frequencies: int = 400,
) -> dict:
    """Steady-state accuracy of the profile estimate and the band it recovers, per speed.

    No simulation: for each speed the augmented model is discretised, the profile
    noise ``S`` set from the ISO 8608 class (:func:`hcobs.estimation.noise.profile_noise`),
    the measurement noise ``R`` carried from the sensor noise through each channel's
    preparation (:func:`hcobs.estimation.noise.noise_variances`), and the stationary
    Riccati solution gives the standard deviation of the filtered and smoothed
    profile under each tyre (the state named by its road input). The recovery gain is
    the transfer function from the true profile under a tyre to its estimate: the
    plant's frequency response to that tyre's profile, times each channel's
    preparation gain, times the stationary filter's or smoother's response
    (:func:`hcobs.estimation.kalman.steady_state_response`). The recovered band is the
    widest run of frequencies where that gain is within ``tolerance_db`` of 1, mapped
    to space with ``n = f / V`` (Eq. 56).

    Returns
    -------
    dict
        ``{"sensors", "noise_std": {"acc", "gyro"}, "road_class", "tolerance_db",
        "rows": [{"speed_kmh", "table7_lower_cycles_per_m", "table7_upper_cycles_per_m",
        "<estimator>_<tyre>_std_m", "<estimator>_<tyre>_band_cycles_per_m"}],
        "curves": [...]}`` with estimator ``filter``/``smoother`` and tyre
        ``front``/``rear`` (``track`` for a one-tyre model,
        :func:`hcobs.pipeline.tyres.tyre_names`); ``curves`` holds the recovery gains
        for plotting.
    """
    from hcobs.estimation.kalman import steady_state, steady_state_response
    from hcobs.estimation.noise import preparation_gain
    from hcobs.models.sensors import TYPICAL_NOISE_STD
    from hcobs.models.statespace import plant
    from hcobs.pipeline.tyres import tyre_names
    from hcobs.roads.accuracy import widest_band

    sensor_set = parse_sensors(sensors, location_m=location_m, vehicle=vehicle)
    acc = TYPICAL_NOISE_STD["acc"] if acc_noise_mps2 is None else acc_noise_mps2
    gyro = TYPICAL_NOISE_STD["gyro"] if gyro_noise_radps is None else gyro_noise_radps
    fs = 1.0 / check_positive("dt (s)", dt_s)
    model, A, C, R = _accuracy_model(
        vehicle,
        sensor_set,
        acc_noise_mps2=acc,
        gyro_noise_radps=gyro,
        dt_s=dt_s,
        highpass_hz=highpass_hz,
    )
    tyres = list(zip(tyre_names(vehicle), vehicle.road_inputs))
    profile_rows = [model.find_state(y) for _, y in tyres]
    frequency = np.geomspace(0.01, 0.5 * fs * 0.999, n_frequencies)
    # plant: true profile under each tyre -> true channels; then each channel's preparation gain
    car = plant(vehicle, sensor_set)
    inputs = [car.find_input(y) for _, y in tyres]
    response = np.moveaxis(car(2j * np.pi * frequency), -1, 0)[:, :, inputs]
    gains = [
        preparation_gain(k, frequency, sample_rate_hz=fs, highpass_hz=highpass_hz)
        for k in sensor_set.kinds
    ]
    measured = np.column_stack(gains)[:, :, None] * response  # (n_f, n_channels, n_tyres)
    rows, curves = [], []
    for speed_kmh in speeds_kmh:
        v = check_positive("speed (km/h)", speed_kmh) / 3.6
        Q = _accuracy_process_covariance(model, vehicle, v, dt_s=dt_s, road_class=road_class)
        solution = steady_state(A, C, Q, R)
        row: dict[str, float | list[float] | None] = {
            "speed_kmh": float(speed_kmh),
            "table7_lower_cycles_per_m": highpass_hz / v,
            "table7_upper_cycles_per_m": 0.5 * fs / v,
        }
        for estimator, smoothed, cov in (
            ("filter", False, solution.covariance),
            ("smoother", True, solution.smoothed_covariance),
        ):
            H = steady_state_response(solution, A, C, frequency, dt_s=dt_s, smoothed=smoothed)
            recovery = np.einsum("fsm,fmt->fst", H[:, profile_rows, :], measured)
            for index, (tyre, _) in enumerate(tyres):
                gain, n = recovery[:, index, index], frequency / v
                band = widest_band(n, n, np.abs(20 * np.log10(np.abs(gain))) <= tolerance_db)
                state = profile_rows[index]
                row[f"{estimator}_{tyre}_std_m"] = float(np.sqrt(cov[state, state]))
                row[f"{estimator}_{tyre}_band_cycles_per_m"] = None if band is None else list(band)
                curves.append(
                    {
                        "speed_kmh": float(speed_kmh),
                        "estimator": estimator,
                        "tyre": tyre,
                        "cycles_per_m": n.tolist(),
                        "gain": np.abs(gain).tolist(),
                    }
                )
        rows.append(row)
    return {
        "sensors": list(sensor_set.labels),
        "noise_std": {"acc": acc, "gyro": gyro},
        "road_class": road_class,
        "tolerance_db": tolerance_db,
        "rows": rows,
        "curves": curves,
    }


#: Sensor sets compared in the observability-versus-location figure.
LOCATION_STUDY_SETS = (
    "acc,gyro,disp,angle",
    "disp,angle",
    "acc,disp,angle",
    "gyro,disp,angle",
    "acc,gyro,vel,disp",
)


def observability_vs_location(
    vehicle: VehicleModel,
    sensor_sets=LOCATION_STUDY_SETS,
    *,
    locations_m=None,
    n_states: int | None = None,
    rtol: float = 1e-8,
) -> dict:
    """Rank and weakest degree of observability of several sensor sets along the body.

    For a body that pitches (the channels' location matters); by default from 0.5 m
    ahead of the front tyre to 0.5 m behind the last.

    Returns
    -------
    dict
        ``{"locations_m": [...], "sets": [{"sensors", "rank": [...], "n_states",
        "min_degree": [...]}]}``; ``min_degree`` is the smallest per-mode degree
        (:class:`hcobs.lti.observability.ModeObservability`) over the observable modes.
    """
    locations = (
        np.linspace(-0.5, vehicle.wheelbase_m + 0.5, 25)
        if locations_m is None
        else np.asarray(locations_m, dtype=float)
    )
    out = []
    for spec in sensor_sets:
        ranks, degrees = [], []
        for d in locations:
            sensor_set = parse_sensors(spec, location_m=float(d), vehicle=vehicle)
            result = _analyse(vehicle, sensor_set.channels, n_states, rtol)
            ranks.append(result.rank)
            observed = [m.degree for m in result.modes if m.degree > 0]
            degrees.append(min(observed) if observed else 0.0)
        n = len(augmented_state_names(vehicle, n_states))
        out.append({"sensors": spec, "rank": ranks, "n_states": n, "min_degree": degrees})
    return {"vehicle": vehicle.name, "locations_m": locations.tolist(), "sets": out}
