"""The report of ``hcobs estimate``: IRI of each profile, errors against a truth, the CSV.

:func:`estimate_report` builds the JSON-ready data (the contract of docs/json.md),
:func:`estimate_text` the text output, :func:`profile_csv` the profile CSV and
:func:`iri_geojson` the IRI windows on the map. The profiles reported are each axle
(``front``, ``rear``) where the model has axles, and the wheel path's ``track`` for
every model (:attr:`ProfileEstimate.profile_names`).

A profile with holes (a drive split into moving segments) gets its IRI on each
unbroken stretch on its own: the windows of every stretch, and as the whole
profile's IRI the stretches' IRIs weighted by their lengths (the IRI is an average
slope per length). A window never spans a hole.

With posterior draws (``EstimateOptions(posterior_samples=M)``, ``hcobs estimate
--iri-intervals``) every IRI gets a 95 % interval (``iri_low_m_per_km``,
``iri_high_m_per_km``): the IRI of each draw of the profile from the smoother's joint
posterior, summarised as mean ± 1.96 standard deviations of the draws' IRIs (a window's
IRI is an average over thousands of slopes, close to normal; a few tens of draws
then fix both ends to a few percent of the width, where the 2.5 and 97.5 percentiles
would need hundreds). It is an interval for the *true* profile's IRI under the model
(its road class, its noise, its car), not for the reported IRI: the reported value,
the IRI of the posterior mean profile, is smoother than any draw and lies low in the
interval or below it where the estimate is uncertain (docs/method.md §15).
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import TYPE_CHECKING

import numpy as np

from hcobs._validation import InputError

if TYPE_CHECKING:
    from hcobs.pipeline.estimate import ProfileEstimate
    from hcobs.recordings.recording import Recording
    from hcobs.roads.profile import Profile

__all__ = [
    "IRI_INTERVAL_Z",
    "estimate_report",
    "estimate_text",
    "iri_geojson",
    "profile_csv",
    "profile_label",
    "quality_block",
    "write_profile_csv",
]


#: Half-width of the 95 % IRI interval in standard deviations of the draws' IRIs.
IRI_INTERVAL_Z = 1.959963984540054


def profile_label(name: str, n_axles: int) -> str:
    """How the text output names a profile: ``track (both tyres combined)`` for two axles."""
    return "track (both tyres combined)" if name == "track" and n_axles > 1 else name


def _profile_csv_chunks(estimate: ProfileEstimate) -> Iterator[str]:
    """The profile CSV in pieces: the header line, then blocks of rows."""
    from hcobs._files import number_rows

    cols = estimate.columns()
    yield ",".join(cols) + "\n"
    yield from number_rows(list(cols.values()), digits=9)


def profile_csv(estimate: ProfileEstimate) -> str:
    """The profile CSV (:meth:`ProfileEstimate.columns`); empty cells where a tyre did not pass.

    Numbers with 9 significant digits (``%.9g``); a non-finite value as an empty
    cell. :func:`write_profile_csv` streams the same text to a file.
    """
    return "".join(_profile_csv_chunks(estimate))


def write_profile_csv(path, estimate: ProfileEstimate) -> None:
    """Write :func:`profile_csv` to ``path`` atomically, a block of rows at a time."""
    from hcobs._files import write_chunks_atomic

    write_chunks_atomic(path, _profile_csv_chunks(estimate))


def _finite_or_none(values: np.ndarray) -> list:
    """``values`` as a list of floats, None where not finite (one scan, not one per value)."""
    listed = values.tolist()
    for i in np.flatnonzero(~np.isfinite(values)).tolist():
        listed[i] = None
    return listed


def _window_entries(estimate: ProfileEstimate, table: np.ndarray) -> list[dict]:
    """The windows of ``segment_table`` rows, with their start and end positions (None
    where unknown)."""
    n = table.shape[0]
    if estimate.has_positions:
        lat, lon = estimate.position_at(np.concatenate([table[:, 0], table[:, 1]]))
        lat_list, lon_list = _finite_or_none(lat), _finite_or_none(lon)
    else:  # every position unknown (position_at's NaN): no arrays to scan
        lat_list = lon_list = [None] * (2 * n)
    return [
        {
            "start_m": start,
            "end_m": end,
            "iri_m_per_km": value,
            "start_latitude_deg": start_lat,
            "start_longitude_deg": start_lon,
            "end_latitude_deg": end_lat,
            "end_longitude_deg": end_lon,
        }
        for (start, end, value), start_lat, start_lon, end_lat, end_lon in zip(
            table.tolist(), lat_list[:n], lon_list[:n], lat_list[n:], lon_list[n:]
        )
    ]


def _iri_entries(estimate: ProfileEstimate, segment_m: float, step_m: float) -> dict:
    """:func:`_iri_entry` of every profile: the stretches of all of them (one grid) through
    one filter pass (:func:`hcobs.roads.roughness.iri_many`)."""
    from hcobs.roads.roughness import iri_many

    pieces = {name: estimate.profile_pieces(name) for name in estimate.profile_names}
    every = [piece for name in pieces for piece in pieces[name]]
    results = iter(iri_many(every, segment_m=segment_m, step_m=step_m))
    return {
        name: _iri_entry(estimate, name, [(piece, next(results)) for piece in name_pieces])
        for name, name_pieces in pieces.items()
    }


def _iri_entry(estimate: ProfileEstimate, name: str, outcomes: list) -> dict:
    """IRI of one profile from its stretches' ``(piece, IRIResult or InputError)``: each
    unbroken stretch on its own, combined by length."""
    stretches, tables, results = [], [], []
    for piece, result in outcomes:
        span = {"start_m": float(piece.distance_m[0]), "end_m": float(piece.distance_m[-1])}
        if isinstance(result, InputError):  # a stretch too short for an IRI: say so
            stretches.append({**span, "error": str(result)})
            continue
        stretches.append({**span, "iri_m_per_km": result.iri_m_per_km})
        results.append((span["end_m"] - span["start_m"], result))
        tables.append(result.segment_table)
    if not results:
        errors = [s["error"] for s in stretches if "error" in s]
        return {"error": errors[0] if errors else f"{name} has no estimated stretch"}
    windows = _window_entries(estimate, np.concatenate(tables))
    lengths = np.array([length for length, _ in results])
    values = np.array([result.iri_m_per_km for _, result in results])
    longest = results[int(np.argmax(lengths))][1]
    whole = float(values[0]) if len(results) == 1 else float(lengths @ values / lengths.sum())
    return {
        "iri_m_per_km": whole,
        "segments": windows,
        "convention": longest.convention(),
        "stretches": stretches,
    }


def _whole_and_windows(outcomes: list) -> np.ndarray:
    """``[whole IRI, window IRIs...]`` from a profile's stretches' ``(piece, result)``, as
    :func:`_iri_entry` combines them (a stretch without an IRI left out)."""
    results = [(p, r) for p, r in outcomes if not isinstance(r, InputError)]
    lengths = np.array([p.distance_m[-1] - p.distance_m[0] for p, _ in results])
    values = np.array([r.iri_m_per_km for _, r in results])
    whole = values[0] if len(results) == 1 else lengths @ values / lengths.sum()
    windows = [r.segment_table[:, 2] for _, r in results]
    return np.concatenate([[whole], *windows])


def _draw_iris(estimate: ProfileEstimate, names, segment_m, step_m) -> dict[str, np.ndarray]:
    """Per profile, the IRIs of every posterior draw: shape (n_draws, 1 + n_windows), the
    whole profile's first; the draws one at a time (a draw of a long drive is large)."""
    from hcobs.pipeline.estimate import stretches
    from hcobs.roads.roughness import iri_many

    out: dict[str, list] = {name: [] for name in names}
    for j in range(estimate.n_draws):
        draw = estimate.draw(j)
        pieces = {name: stretches(estimate.distance_m, draw[name]) for name in names}
        every = [piece for name in names for piece in pieces[name]]
        results = iter(iri_many(every, segment_m=segment_m, step_m=step_m))
        for name in names:
            out[name].append(_whole_and_windows([(p, next(results)) for p in pieces[name]]))
    return {name: np.array(rows) for name, rows in out.items()}


def _add_intervals(estimate: ProfileEstimate, iri: dict, segment_m, step_m) -> None:
    """``iri_low_m_per_km`` and ``iri_high_m_per_km`` on each profile and window of ``iri``."""
    names = [name for name, entry in iri.items() if "error" not in entry]
    for name, values in _draw_iris(estimate, names, segment_m, step_m).items():
        centre, spread = values.mean(axis=0), values.std(axis=0, ddof=1)
        low = np.maximum(centre - IRI_INTERVAL_Z * spread, 0.0).tolist()
        high = (centre + IRI_INTERVAL_Z * spread).tolist()
        entry = iri[name]
        entry["iri_low_m_per_km"], entry["iri_high_m_per_km"] = low[0], high[0]
        for window, lo, hi in zip(entry["segments"], low[1:], high[1:], strict=True):
            window["iri_low_m_per_km"], window["iri_high_m_per_km"] = lo, hi
        entry["posterior_draws"] = estimate.n_draws


def _truth_entries(estimate, recording, truth, band) -> dict:
    from hcobs.roads.accuracy import compare_profiles

    speed = float(np.mean(recording.speed_at_samples()))
    out = {}
    for name in estimate.profile_names:
        comparison = compare_profiles(
            estimate.profile(name),
            truth,
            speed_mps=speed,
            band="preparation" if band is None else tuple(band),
            highpass_hz=estimate.highpass_hz,
            sample_rate_hz=1.0 / estimate.dt_s,
        )
        out[name] = comparison.to_dict()
    return out


def estimate_report(
    estimate: ProfileEstimate,
    recording: Recording,
    *,
    recording_name: str,
    segment_m: float,
    step_m: float,
    truth: Profile | None = None,
    truth_name: str | None = None,
    band=None,
    extra_warnings=(),
    checks=None,
) -> dict:
    """The report of one estimate (docs/json.md, ``hcobs estimate --format json``).

    ``iri`` and ``truth`` hold one entry per profile of
    :attr:`ProfileEstimate.profile_names` (``front, rear, track`` for the half-car,
    ``track`` for a one-tyre model); ``band`` is the RMS error band (cycle/m, default
    the preparation's own). ``segments`` lists the moving segments, ``quality`` the
    warnings (:func:`quality_block`; ``extra_warnings`` e.g. those of the import,
    ``checks`` measured numbers of other checks, by key).
    """
    options = estimate.options
    out: dict = {
        "recording": recording_name,
        "vehicle": estimate.vehicle_name,
        "sensors": list(estimate.channels),
        "location_m": estimate.location_m,
        "filter": options.filter,
        "smoother": options.smoother,
        "highpass_hz": estimate.highpass_hz,
        "integration": options.integration,
        "n_samples": int(estimate.time_s.size),
        "length_m": float(estimate.travel_m[-1]),
        "mean_speed_kmh": float(np.mean(recording.speed_at_samples()) * 3.6),
        "log_likelihood": estimate.log_likelihood,
        "iri": _iri_entries(estimate, segment_m, step_m),
        "segments": [segment.as_dict() for segment in estimate.segments],
        "quality": quality_block(estimate, extra_warnings, checks),
    }
    if estimate.n_draws:
        _add_intervals(estimate, out["iri"], segment_m, step_m)
        out["posterior_seed"] = estimate.posterior_seed
    if truth is not None:
        out["truth"] = {"file": truth_name, **_truth_entries(estimate, recording, truth, band)}
    return out


def quality_block(estimate: ProfileEstimate, extra_warnings=(), checks=None) -> dict:
    """``{"warnings": [{code, message}], ...}``: the import's warnings (``extra_warnings``),
    then the estimate's own, then the measured numbers of ``checks`` (a mapping, e.g.
    ``front_rear_correlation``) merged in.

    Where the estimate raised a code the import raised too, the estimate's warning
    replaces the import's: both split the same recording into moving segments, and the
    estimate judges the sample rate against this vehicle's modes where the import could
    only use a generic rate (``low-sample-rate``).
    """
    own = {w.code for w in estimate.warnings}
    kept = [w for w in extra_warnings if w.code not in own]
    unique = {(w.code, w.message): w for w in (*kept, *estimate.warnings)}
    return {"warnings": [w.as_dict() for w in unique.values()], **dict(checks or {})}


#: A window's line keeps a point where its direction changes by more than this, degrees per
#: metre (10 µm per metre): the positions are linear between GPS fixes, so the kept points
#: are the window's ends and the bends at the fixes, and the line is exact.
_BEND_DEG_PER_M = 1e-10


def _window_line(estimate: ProfileEstimate, start_m: float, end_m: float) -> list[list[float]]:
    """``[longitude, latitude]`` pairs along a window (RFC 7946 order): its two ends and the
    grid rows where the path bends; empty where a position is unknown."""
    inside = (estimate.distance_m > start_m) & (estimate.distance_m < end_m)
    distances = np.unique(np.concatenate(([start_m], estimate.distance_m[inside], [end_m])))
    lat, lon = estimate.position_at(distances)
    if not (np.all(np.isfinite(lat)) and np.all(np.isfinite(lon))):
        return []
    steps = np.diff(distances)
    bends = (np.abs(np.diff(np.diff(lat) / steps)) > _BEND_DEG_PER_M) | (
        np.abs(np.diff(np.diff(lon) / steps)) > _BEND_DEG_PER_M
    )
    keep = np.concatenate(([True], bends, [True]))
    return np.column_stack([lon[keep], lat[keep]]).tolist()


def iri_geojson(estimate: ProfileEstimate, report: dict) -> dict:
    """The IRI windows of :func:`estimate_report` as a GeoJSON FeatureCollection (RFC 7946).

    One LineString feature per window of each profile, along the wheel path
    (coordinates ``[longitude, latitude]`` in degrees, WGS 84: the window's ends and
    the path's bends between them), with the properties
    ``profile``, ``iri_m_per_km``, ``start_m`` and ``end_m``. A window whose
    positions are not all known is left out.
    """
    features = []
    for name, entry in report["iri"].items():
        for window in entry.get("segments", []):
            line = _window_line(estimate, window["start_m"], window["end_m"])
            if len(line) < 2:
                continue
            features.append(
                {
                    "type": "Feature",
                    "geometry": {"type": "LineString", "coordinates": line},
                    "properties": {
                        "profile": name,
                        "iri_m_per_km": window["iri_m_per_km"],
                        "start_m": window["start_m"],
                        "end_m": window["end_m"],
                    },
                }
            )
    return {"type": "FeatureCollection", "features": features}


def _truth_lines(report: dict, names: list[str]) -> list[str]:
    lines = [f"  against the truth {report['truth']['file']}:"]
    for name in names:
        t = report["truth"][name]
        errs = [e["error"] for e in t["relative_rms_error_per_segment"]]
        band = t["psd_agreement_band_cycles_per_m"]
        lines.append(
            f"    {profile_label(name, len(names) - 1)}: IRI error (Eq. 60) "
            f"{t['iri_relative_error_percent']:.2f} % over {t['iri_windows']} windows; relative "
            f"RMS error (Eq. 61) per segment {', '.join(f'{100 * e:.1f} %' for e in errs)}; "
            "PSD within 3 dB "
            + ("nowhere" if band is None else f"{band[0]:.3g}-{band[1]:.3g} cycle/m")
        )
    lines.append(f"    RMS band limiting: {report['truth'][names[0]]['band_convention']}")
    return lines


def estimate_text(report: dict) -> str:
    """The text output of ``hcobs estimate`` from :func:`estimate_report`'s data."""
    names = list(report["iri"])
    lines = [
        f"hcobs estimate: {report['recording']} with {report['vehicle']}, sensors "
        f"{','.join(report['sensors'])}, {report['filter']} filter"
        f"{' + RTS smoother' if report['smoother'] else ''}",
        f"  {report['n_samples']} samples, {report['length_m']:.1f} m at "
        f"{report['mean_speed_kmh']:.1f} km/h mean; high-pass {report['highpass_hz']:g} Hz, "
        f"integration {report['integration']}",
    ]
    for name in names:
        entry, label = report["iri"][name], profile_label(name, len(names) - 1)
        if "error" in entry:
            lines.append(f"  {label}: no IRI ({entry['error']})")
            continue
        segs = entry["segments"]
        text = f"  {label}: IRI {entry['iri_m_per_km']:.3f} m/km"
        if "iri_low_m_per_km" in entry:
            text += (
                f" (95 % interval {entry['iri_low_m_per_km']:.3f}-"
                f"{entry['iri_high_m_per_km']:.3f} from {entry['posterior_draws']} posterior draws)"
            )
        if segs:
            values = [s["iri_m_per_km"] for s in segs]
            text += f"; {len(segs)} windows, {min(values):.3f}-{max(values):.3f} m/km"
        lines.append(text)
    lines += _segment_lines(report)
    if "truth" in report:
        lines += _truth_lines(report, names)
    return "\n".join(lines) + "\n"


def _segment_lines(report: dict) -> list[str]:
    """The moving segments (when the drive was split) and every quality warning."""
    lines = []
    segments = report.get("segments", [])
    if len(segments) > 1:
        used = sum(1 for s in segments if s["usable"])
        lines.append(f"  {len(segments)} moving segments, {used} estimated:")
        lines += [
            f"    {s['start_s']:.6g}-{s['end_s']:.6g} s, {s['mean_speed_kmh']:.1f} km/h"
            + (f" ({s['problem']})" if s["problem"] else "")
            for s in segments
        ]
    quality = report.get("quality", {})
    measured = []
    if quality.get("front_rear_correlation") is not None:
        measured.append(f"front/rear correlation {quality['front_rear_correlation']:.3g}")
    if quality.get("mount_motion_ratio") is not None:
        low, high = quality["mount_motion_band_hz"]
        measured.append(
            f"pitch rate {quality['mount_motion_ratio']:.3g}x the model's at {low:g}-{high:.3g} Hz"
        )
    if measured:
        lines.append(f"  quality: {'; '.join(measured)}")
    for warning in quality.get("warnings", []):
        lines.append(f"  warning [{warning['code']}]: {warning['message']}")
    return lines
