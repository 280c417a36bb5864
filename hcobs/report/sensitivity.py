"""Builder of the sensitivity report (plain, JSON-ready data): Figs. 8–11 and identifiability.

:func:`sensitivity_report` runs :mod:`hcobs.sensitivity.systems` over the hump drive at
each speed, with the phone's acc at each location and the gyro, and returns the
peaks of the relative sensitivities, the rear/front ratios, the frequency-domain
peaks, the identifiability table, and (under ``"series"``) the curves the figures
are drawn from. The renderers are in :mod:`hcobs.report.render_sensitivity`.
"""

from __future__ import annotations

import numpy as np

from hcobs._validation import InputError, check_finite, check_positive
from hcobs.sensitivity.systems import (
    DEFAULT_NOISE_STD,
    PAPER_LOCATIONS_M,
    SENSITIVITY_PARAMETERS,
    frequency_sensitivity,
    hump_sensitivity,
    identifiability,
)
from hcobs.vehicles.halfcar import HalfCar

__all__ = ["DEFAULT_SPEEDS_KMH", "REAR_FRONT_PAIRS", "sensitivity_report"]

#: The paper's sensitivity speed, km/h.
DEFAULT_SPEEDS_KMH = (10.0,)

#: Rear/front parameter pairs whose acc sensitivity ratio the report gives.
REAR_FRONT_PAIRS = (("ktr", "ktf"), ("kr", "kf"), ("cr", "cf"), ("mr", "mf"))

_DRIVE_DEFAULTS = {
    "shape": "half-sine",
    "hump_length_m": 0.30,
    "hump_height_m": 0.05,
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
        Default all of :data:`hcobs.sensitivity.systems.SENSITIVITY_PARAMETERS`. The
        identifiability table needs mH, mf and mr (the total mass is fixed).
    noise_std : mapping, optional
        Measurement noise per 100 Hz sample, ``{"acc": m/s², "gyro": rad/s}``;
        default :data:`hcobs.sensitivity.systems.DEFAULT_NOISE_STD`.
    frequencies_hz : array_like, optional
        Frequencies of the frequency-domain sensitivities (default 0.1–30 Hz, log).
    include_series : bool
        Include the time histories and frequency curves (``"series"``) for figures.
    **drive
        Hump drive options of :func:`hcobs.sensitivity.systems.hump_sensitivity`.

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
    unknown = set(drive) - set(_DRIVE_DEFAULTS) - {"substeps"}
    if unknown:
        raise InputError(
            f"unknown drive option {sorted(unknown)[0]!r}; expected one of "
            f"{', '.join(_DRIVE_DEFAULTS)}, substeps"
        )
    drive_opts = {**_DRIVE_DEFAULTS, **drive}
    noise = dict(DEFAULT_NOISE_STD if noise_std is None else noise_std)
    sensors = ",".join(f"acc@{d!r}" for d in locations) + ",gyro"
    labels_acc = [f"acc@{d:.2f}" for d in locations]
    if len(set(labels_acc)) != len(labels_acc):
        raise InputError(f"locations must differ by at least 0.01 m, got {locations}")
    labels = [*labels_acc, "gyro"]

    rows, ratios, ident_rows = [], [], []
    series_time = []
    params = None
    for kmh in speeds:
        v = kmh / 3.6
        hs = hump_sensitivity(
            vehicle, parameters=parameters, sensors=sensors, speed_mps=v, **drive_opts
        )
        params = hs.parameters
        peak = hs.peak_relative()  # (n_par, n_loc + 1)
        for i, p in enumerate(params):
            for j, d in enumerate(locations):
                for channel, col in (("acc", j), ("gyro", len(locations))):
                    rows.append(
                        {
                            "parameter": p,
                            "channel": channel,
                            "location_m": d,
                            "speed_kmh": kmh,
                            "peak_relative": float(peak[i, col]),
                        }
                    )
        for j, d in enumerate(locations):
            for rear, front in REAR_FRONT_PAIRS:
                if rear in params and front in params:
                    ratios.append(
                        {
                            "location_m": d,
                            "speed_kmh": kmh,
                            "channel": "acc",
                            "rear": rear,
                            "front": front,
                            "ratio": float(
                                peak[params.index(rear), j] / peak[params.index(front), j]
                            ),
                        }
                    )
        for j, d in enumerate(locations):
            idx = [j, len(locations)]
            sub = _select(hs, idx)
            ident = identifiability(
                vehicle,
                location_m=d,
                speed_mps=v,
                noise_std=noise,
                parameters=params,
                sensitivity=sub,
                sensors=f"acc@{d!r},gyro",
            )
            ident_rows.append(_ident_row(ident, kmh))
        if include_series:
            series_time.append(
                {
                    "speed_kmh": kmh,
                    "time_s": [_rounded(t, 6) for t in hs.time_s],
                    "relative": {
                        label: {
                            p: [_rounded(x, 6) for x in hs.relative[:, i, j]]
                            for i, p in enumerate(params)
                        }
                        for j, label in enumerate(labels)
                    },
                }
            )

    fs = frequency_sensitivity(
        vehicle, parameters=params, sensors=sensors, frequencies_hz=frequencies_hz
    )
    peak_mag, peak_f = fs.peak()
    frequency_rows = []
    for i, p in enumerate(params):
        for j, label in enumerate(labels):
            channel = "gyro" if label == "gyro" else "acc"
            for k, inp in enumerate(fs.inputs):
                for d in locations if channel == "gyro" else [locations[j]]:
                    frequency_rows.append(
                        {
                            "parameter": p,
                            "channel": channel,
                            "location_m": d,
                            "input": inp,
                            "peak_relative": float(peak_mag[i, j, k]),
                            "peak_frequency_hz": float(peak_f[i, j, k]),
                        }
                    )
    report = {
        "report": "sensitivity",
        "vehicle": vehicle.to_dict(),
        "drive": {
            **drive_opts,
            "substeps": drive_opts.get("substeps"),
            "description": (
                f"{drive_opts['shape']} hump {drive_opts['hump_length_m']:g} m "
                f"long x {drive_opts['hump_height_m']:g} m high on a flat "
                f"road, from rest, sampled every {drive_opts['dt_s']:g} s"
            ),
        },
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
        "frequency": frequency_rows,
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
        report["series"] = {
            "time": series_time,
            "frequency": {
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
            },
        }
    return report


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
