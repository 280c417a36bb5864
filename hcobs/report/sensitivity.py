"""Builder of the sensitivity report (plain, JSON-ready data): Figs. 8–11 and identifiability.

:func:`sensitivity_report` runs :mod:`hcobs.sensitivity` over the hump drive at
each speed, with the phone's acc at each location and the gyro, and returns the
peaks of the relative sensitivities, the rear/front ratios, the frequency-domain
peaks, the identifiability table, and (under ``"series"``) the curves the figures
are drawn from. The renderers are in :mod:`hcobs.report.render_sensitivity`.
"""

from __future__ import annotations

import numpy as np

from hcobs._validation import InputError, check_finite, check_positive
from hcobs.constants import HUMP_HEIGHT_M, HUMP_LENGTH_M
from hcobs.sensitivity.hump import frequency_sensitivity, hump_sensitivity
from hcobs.sensitivity.identifiability import DEFAULT_NOISE_STD, identifiability
from hcobs.sensitivity.systems import PAPER_LOCATIONS_M, SENSITIVITY_PARAMETERS
from hcobs.vehicles.halfcar import HalfCar

__all__ = ["DEFAULT_SPEEDS_KMH", "REAR_FRONT_PAIRS", "sensitivity_report"]

#: The paper's sensitivity speed, km/h.
DEFAULT_SPEEDS_KMH = (10.0,)

#: Rear/front parameter pairs whose acc sensitivity ratio the report gives.
REAR_FRONT_PAIRS = (("ktr", "ktf"), ("kr", "kf"), ("cr", "cf"), ("mr", "mf"))

_DRIVE_DEFAULTS = {
    "shape": "half-sine",
    "hump_length_m": HUMP_LENGTH_M,
    "hump_height_m": HUMP_HEIGHT_M,
    "approach_m": 1.0,
    "after_s": 3.0,
    "dx_m": 0.01,
    "dt_s": 0.01,
}


def _floats(name, values, *, positive=False):
    out = []
    for v in values:
        out.append(check_positive(name, v) if positive else check_finite(name, v))
    if not out:
        raise InputError(f"{name} must list at least one value, got none")
    if len(set(out)) != len(out):
        raise InputError(f"{name} must not repeat a value, got {out}")
    return out


def _rounded(x: float, digits: int = 12) -> float:
    return float(f"{float(x):.{digits}g}")


def sensitivity_report(
    vehicle: HalfCar,
    *,
    locations_m=PAPER_LOCATIONS_M,
    speeds_kmh=DEFAULT_SPEEDS_KMH,
    parameters=SENSITIVITY_PARAMETERS,
    noise_std=None,
    frequencies_hz=None,
    include_series: bool = True,
    **drive,
) -> dict:
    """The sensitivity report of a vehicle over the calibration hump drive.

    Parameters
    ----------
    vehicle : HalfCar
    locations_m : sequence of float
        Phone locations, m behind the front axle (default the paper's 2.87, 1.8, 1.4).
    speeds_kmh : sequence of float
        Drive speeds, km/h (default 10).
    parameters : sequence of str
        Default all of :data:`hcobs.sensitivity.SENSITIVITY_PARAMETERS`. The
        identifiability table needs mH, mf and mr (the total mass is fixed).
    noise_std : mapping, optional
        Measurement noise per 100 Hz sample, ``{"acc": m/s², "gyro": rad/s}``;
        default :data:`hcobs.sensitivity.DEFAULT_NOISE_STD`.
    frequencies_hz : array_like, optional
        Frequencies of the frequency-domain sensitivities (default 0.1–30 Hz, log).
    include_series : bool
        Include the time histories and frequency curves (``"series"``) for figures.
    **drive
        Hump drive options of :func:`hcobs.sensitivity.hump_sensitivity`.

    Returns
    -------
    dict
        ``report``, ``vehicle``, ``drive``, ``parameters``, ``channels``,
        ``locations_m``, ``speeds_kmh``, ``rows`` (one per parameter, channel,
        location and speed: ``{"parameter", "channel", "location_m", "speed_kmh",
        "peak_relative"}``, peak_relative = ``max_t |p ∂y/∂p|`` in the channel's
        unit; gyro rows repeat per location, the gyro does not depend on it),
        ``ratios`` (rear/front acc ratios), ``frequency`` (peaks of ``|p ∂H/∂p|``),
        ``identifiability``, and ``series`` if asked.

    Examples
    --------
    >>> from hcobs.vehicles import preset
    >>> rep = sensitivity_report(preset("table3"), locations_m=[2.87], include_series=False)
    >>> row = next(r for r in rep["rows"] if r["parameter"] == "ktr" and r["channel"] == "acc")
    >>> sorted(row), round(row["peak_relative"], 1)
    (['channel', 'location_m', 'parameter', 'peak_relative', 'speed_kmh'], 33.0)
    """
    if not isinstance(vehicle, HalfCar):
        raise InputError(f"vehicle must be a HalfCar, got {type(vehicle).__name__}")
    locations = _floats("location (m)", locations_m)
    speeds = _floats("speed (km/h)", speeds_kmh, positive=True)
    drive_opts = _drive_options(drive)
    noise = dict(DEFAULT_NOISE_STD if noise_std is None else noise_std)
    sensors = ",".join(f"acc@{d!r}" for d in locations) + ",gyro"
    labels_acc = [f"acc@{d:.2f}" for d in locations]
    if len(set(labels_acc)) != len(labels_acc):
        raise InputError(f"locations must differ by at least 0.01 m, got {locations}")
    labels = [*labels_acc, "gyro"]

    rows: list[dict] = []
    ratios: list[dict] = []
    ident_rows: list[dict] = []
    series_time: list[dict] = []
    params: tuple[str, ...] = ()
    for kmh in speeds:
        hs = hump_sensitivity(
            vehicle, parameters=parameters, sensors=sensors, speed_mps=kmh / 3.6, **drive_opts
        )
        params = hs.parameters
        peak = hs.peak_relative()  # (n_par, n_loc + 1)
        rows += _peak_rows(params, peak, locations, kmh)
        ratios += _ratio_rows(params, peak, locations, kmh)
        ident_rows += _identifiability_rows(vehicle, hs, locations, kmh, noise)
        if include_series:
            series_time.append(_time_series(hs, labels, kmh))
    fs = frequency_sensitivity(
        vehicle, parameters=params, sensors=sensors, frequencies_hz=frequencies_hz
    )
    report = {
        "report": "sensitivity",
        "vehicle": vehicle.to_dict(),
        "drive": _drive_section(drive_opts),
        "parameters": list(params),
        "channels": ["acc", "gyro"],
        "locations_m": locations,
        "speeds_kmh": speeds,
        "units": {
            "acc": "m/s^2",
            "gyro": "rad/s",
            "peak_relative": "channel unit per unit relative change of the parameter",
            "frequency": "channel unit per metre of profile per unit relative change",
        },
        "rows": rows,
        "ratios": ratios,
        "frequency": _frequency_rows(fs, params, labels, locations),
        "identifiability": {
            "noise_std": {"acc": float(noise["acc"]), "gyro": float(noise["gyro"])},
            "total_mass_known": True,
            "note": (
                "Cramér–Rao bound of the standard deviation of an unbiased estimate from "
                "one hump drive, as a fraction of the value; acc at the location and gyro, "
                "white noise per sample; the total mass is known (mr = m_total − mH − mf), "
                "without it the information is singular"
            ),
            "rows": ident_rows,
        },
    }
    if include_series:
        report["series"] = {"time": series_time, "frequency": _frequency_series(fs, params, labels)}
    return report


def _drive_options(drive: dict) -> dict:
    """The hump drive options: the defaults updated by ``drive`` (unknown keys refused)."""
    unknown = set(drive) - set(_DRIVE_DEFAULTS) - {"substeps"}
    if unknown:
        raise InputError(
            f"unknown drive option {sorted(unknown)[0]!r}; expected one of "
            f"{', '.join(_DRIVE_DEFAULTS)}, substeps"
        )
    return {**_DRIVE_DEFAULTS, **drive}


def _drive_section(drive_opts: dict) -> dict:
    """The report's ``drive``: the options, the substeps (None: automatic) and a description."""
    return {
        **drive_opts,
        "substeps": drive_opts.get("substeps"),
        "description": (
            f"{drive_opts['shape']} hump {drive_opts['hump_length_m']:g} m "
            f"long x {drive_opts['hump_height_m']:g} m high on a flat "
            f"road, from rest, sampled every {drive_opts['dt_s']:g} s"
        ),
    }


def _peak_rows(params, peak: np.ndarray, locations: list[float], kmh: float) -> list[dict]:
    """One row per parameter, channel and location (the gyro's repeated per location)."""
    return [
        {
            "parameter": p,
            "channel": channel,
            "location_m": d,
            "speed_kmh": kmh,
            "peak_relative": float(peak[i, col]),
        }
        for i, p in enumerate(params)
        for j, d in enumerate(locations)
        for channel, col in (("acc", j), ("gyro", len(locations)))
    ]


def _ratio_rows(params, peak: np.ndarray, locations: list[float], kmh: float) -> list[dict]:
    """Rear/front ratios of the acc peaks, for the pairs of :data:`REAR_FRONT_PAIRS` present."""
    return [
        {
            "location_m": d,
            "speed_kmh": kmh,
            "channel": "acc",
            "rear": rear,
            "front": front,
            "ratio": float(peak[params.index(rear), j] / peak[params.index(front), j]),
        }
        for j, d in enumerate(locations)
        for rear, front in REAR_FRONT_PAIRS
        if rear in params and front in params
    ]


def _identifiability_rows(vehicle, hs, locations: list[float], kmh: float, noise) -> list[dict]:
    """The identifiability of one drive per location, from acc there and the gyro."""
    out = []
    for j, d in enumerate(locations):
        ident = identifiability(
            vehicle,
            location_m=d,
            speed_mps=kmh / 3.6,
            noise_std=noise,
            parameters=hs.parameters,
            sensitivity=_select(hs, [j, len(locations)]),
            sensors=f"acc@{d!r},gyro",
        )
        out.append(_ident_row(ident, kmh))
    return out


def _time_series(hs, labels: list[str], kmh: float) -> dict:
    """The relative sensitivities over the drive, by channel label and parameter."""
    return {
        "speed_kmh": kmh,
        "time_s": [_rounded(t, 6) for t in hs.time_s],
        "relative": {
            label: {
                p: [_rounded(x, 6) for x in hs.relative[:, i, j]]
                for i, p in enumerate(hs.parameters)
            }
            for j, label in enumerate(labels)
        },
    }


def _frequency_rows(fs, params, labels: list[str], locations: list[float]) -> list[dict]:
    """Peaks of ``|p ∂H/∂p|`` per parameter, channel, input and location."""
    peak_mag, peak_f = fs.peak()
    rows = []
    for i, p in enumerate(params):
        for j, label in enumerate(labels):
            channel = "gyro" if label == "gyro" else "acc"
            for k, inp in enumerate(fs.inputs):
                for d in locations if channel == "gyro" else [locations[j]]:
                    rows.append(
                        {
                            "parameter": p,
                            "channel": channel,
                            "location_m": d,
                            "input": inp,
                            "peak_relative": float(peak_mag[i, j, k]),
                            "peak_frequency_hz": float(peak_f[i, j, k]),
                        }
                    )
    return rows


def _frequency_series(fs, params, labels: list[str]) -> dict:
    """The frequency curves ``|p ∂H/∂p|`` by channel label, parameter and input."""
    return {
        "frequency_hz": [_rounded(f, 8) for f in fs.frequency_hz],
        "inputs": list(fs.inputs),
        "magnitude": {
            label: {
                p: {
                    inp: [_rounded(x, 6) for x in fs.magnitude[:, i, j, k]]
                    for k, inp in enumerate(fs.inputs)
                }
                for i, p in enumerate(params)
            }
            for j, label in enumerate(labels)
        },
    }


def _select(hs, columns):
    """A HumpSensitivity restricted to some channels."""
    from dataclasses import replace

    return replace(
        hs,
        channels=tuple(hs.channels[c] for c in columns),
        nominal=hs.nominal[:, columns],
        sensitivity=hs.sensitivity[:, :, columns],
    )


def _ident_row(ident, kmh) -> dict:
    crb = {p: float(c) for p, c in zip(ident.parameters, ident.crb_relative)}
    corr = np.where(np.isfinite(ident.correlation), ident.correlation, 0.0)
    return {
        "location_m": ident.location_m,
        "speed_kmh": kmh,
        "crb_relative": crb,
        "condition_number": float(ident.condition_number),
        "strongest_correlations": [
            {"a": a, "b": b, "correlation": c} for a, b, c in ident.strongest_correlations(3)
        ],
        "correlation": [[_rounded(x, 6) for x in row] for row in corr],
        "n_samples": ident.n_samples,
    }
