"""The report of ``hcobs estimate``: IRI of each profile, errors against a truth, the CSV.

:func:`estimate_report` builds the JSON-ready data (the contract of docs/json.md),
:func:`estimate_text` the text output, :func:`profile_csv` the profile CSV. The
profiles reported are each axle (``front``, ``rear``) where the model has axles, and
the wheel path's ``track`` for every model (:attr:`ProfileEstimate.profile_names`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from hcobs._validation import InputError

if TYPE_CHECKING:
    from hcobs.pipeline.estimate import ProfileEstimate
    from hcobs.recordings.recording import Recording
    from hcobs.roads.profile import Profile

__all__ = ["estimate_report", "estimate_text", "profile_csv", "profile_label"]


def profile_label(name: str, n_axles: int) -> str:
    """How the text output names a profile: ``track (both tyres combined)`` for two axles."""
    return "track (both tyres combined)" if name == "track" and n_axles > 1 else name


def profile_csv(estimate: ProfileEstimate) -> str:
    """The profile CSV (:meth:`ProfileEstimate.columns`); empty cells where a tyre did not pass."""
    cols = estimate.columns()
    names = list(cols)
    data = np.column_stack([cols[n] for n in names])
    lines = [",".join(names)]
    for row in data:
        lines.append(",".join("" if not np.isfinite(v) else f"{v:.9g}" for v in row))
    return "\n".join(lines) + "\n"


def _iri_entry(profile: Profile, segment_m: float, step_m: float) -> dict:
    from hcobs.roads.roughness import iri

    try:
        result = iri(profile, segment_m=segment_m, step_m=step_m)
    except InputError as exc:  # a profile too short for an IRI: say so, keep the estimate
        return {"error": str(exc)}
    return {
        "iri_m_per_km": result.iri_m_per_km,
        "segments": [
            {"start_m": s.start_m, "end_m": s.end_m, "iri_m_per_km": s.iri_m_per_km}
            for s in result.segments
        ],
        "convention": result.convention(),
    }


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
) -> dict:
    """The report of one estimate (docs/json.md, ``hcobs estimate --format json``).

    ``iri`` and ``truth`` hold one entry per profile of
    :attr:`ProfileEstimate.profile_names` (``front, rear, track`` for the half-car,
    ``track`` for a one-tyre model); ``band`` is the RMS error band (cycle/m, default
    the preparation's own).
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
        "iri": {
            name: _iri_entry(estimate.profile(name), segment_m, step_m)
            for name in estimate.profile_names
        },
    }
    if truth is not None:
        out["truth"] = {"file": truth_name, **_truth_entries(estimate, recording, truth, band)}
    return out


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
        if segs:
            values = [s["iri_m_per_km"] for s in segs]
            text += f"; {len(segs)} windows, {min(values):.3f}-{max(values):.3f} m/km"
        lines.append(text)
    if "truth" in report:
        lines += _truth_lines(report, names)
    return "\n".join(lines) + "\n"
