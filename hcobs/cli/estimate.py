"""``hcobs estimate``: phone recording + vehicle model -> road profile under both tyres + IRI.

Reported for each tyre and for the *track*, both tyres' estimates of the one wheel
path combined by inverse variance (:func:`hcobs.pipeline.estimate.combine_tyres`).
"""

from __future__ import annotations

import sys


def _profile_csv(estimate) -> str:
    import numpy as np

    cols = estimate.columns()
    names = list(cols)
    data = np.column_stack([cols[n] for n in names])
    lines = [",".join(names)]
    for row in data:
        lines.append(",".join("" if not np.isfinite(v) else f"{v:.9g}" for v in row))
    return "\n".join(lines) + "\n"


#: The estimates reported (each tyre, and both combined: the wheel path), as the text
#: output names them.
_LABELS = {"front": "front", "rear": "rear", "track": "track (both tyres combined)"}


def _profiles(estimate):
    """``(name, Profile)`` for each of :data:`_LABELS`."""
    return [(name, getattr(estimate, f"{name}_profile")()) for name in _LABELS]


def _report(args, estimate, recording, truth) -> dict:
    import numpy as np

    from hcobs.roads.roughness import iri

    out = {
        "recording": args.recording,
        "vehicle": estimate.vehicle_name,
        "sensors": list(estimate.channels),
        "location_m": estimate.location_m,
        "filter": estimate.filter,
        "smoother": estimate.smoothed,
        "highpass_hz": estimate.highpass_hz,
        "integration": estimate.integration,
        "n_samples": int(estimate.time_s.size),
        "length_m": float(estimate.rear_distance_m[-1]),
        "mean_speed_kmh": float(np.mean(recording.speed_at_samples()) * 3.6),
        "log_likelihood": estimate.log_likelihood,
        "iri": {},
    }
    for name, profile in _profiles(estimate):
        try:
            result = iri(profile, segment_m=args.segment_m, step_m=args.step_m)
        except Exception as exc:  # a profile too short for an IRI: say so, keep the estimate
            from hcobs._validation import InputError

            if not isinstance(exc, InputError):
                raise
            out["iri"][name] = {"error": str(exc)}
            continue
        out["iri"][name] = {
            "iri_m_per_km": result.iri_m_per_km,
            "segments": [
                {"start_m": s.start_m, "end_m": s.end_m, "iri_m_per_km": s.iri_m_per_km}
                for s in result.segments
            ],
            "convention": result.convention(),
        }
    if truth is not None:
        from hcobs.roads.accuracy import compare_profiles

        speed = float(np.mean(recording.speed_at_samples()))
        band = "preparation" if args.band is None else tuple(args.band)
        out["truth"] = {"file": args.truth}
        for name, profile in _profiles(estimate):
            comparison = compare_profiles(
                profile,
                truth,
                speed_mps=speed,
                band=band,
                highpass_hz=estimate.highpass_hz,
                sample_rate_hz=1.0 / estimate.dt_s,
            )
            out["truth"][name] = comparison.to_dict()
    return out


def _text(report: dict) -> str:
    lines = [
        f"hcobs estimate: {report['recording']} with {report['vehicle']}, sensors "
        f"{','.join(report['sensors'])}, {report['filter']} filter"
        f"{' + RTS smoother' if report['smoother'] else ''}",
        f"  {report['n_samples']} samples, {report['length_m']:.1f} m at "
        f"{report['mean_speed_kmh']:.1f} km/h mean; high-pass {report['highpass_hz']:g} Hz, "
        f"integration {report['integration']}",
    ]
    for name, label in _LABELS.items():
        entry = report["iri"][name]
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
        lines.append(f"  against the truth {report['truth']['file']}:")
        for name, label in _LABELS.items():
            t = report["truth"][name]
            errs = [e["error"] for e in t["relative_rms_error_per_segment"]]
            band = t["psd_agreement_band_cycles_per_m"]
            lines.append(
                f"    {label}: IRI error (Eq. 60) {t['iri_relative_error_percent']:.2f} % over "
                f"{t['iri_windows']} windows; relative RMS error (Eq. 61) per segment "
                f"{', '.join(f'{100 * e:.1f} %' for e in errs)}; PSD within 3 dB "
                + ("nowhere" if band is None else f"{band[0]:.3g}-{band[1]:.3g} cycle/m")
            )
        lines.append(f"    RMS band limiting: {report['truth']['front']['band_convention']}")
    return "\n".join(lines) + "\n"


def _estimate(args) -> int:
    from hcobs._files import write_text_atomic
    from hcobs._validation import InputError
    from hcobs.cli._common import check_output_path, emit, to_json
    from hcobs.pipeline.estimate import estimate_profile
    from hcobs.recordings.recording import read_recording
    from hcobs.roads.files import read_profile
    from hcobs.vehicles import load_vehicle

    check_output_path("-o/--output", args.output)
    if args.output is not None and not args.output.endswith(".csv"):
        raise InputError(f"-o/--output must be a .csv file, got {args.output!r}")
    vehicle = load_vehicle(args.vehicle)
    recording = read_recording(args.recording, allow_missing=True)
    truth = None
    if args.truth is not None:
        truth = read_profile(
            args.truth, distance_unit=args.distance_unit, elevation_unit=args.elevation_unit
        )
    import warnings

    from hcobs.signals.preparation import SignalWarning

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", SignalWarning)
        estimate = estimate_profile(
            recording,
            vehicle,
            location_m=args.location,
            sensors=args.sensors,
            filter=args.filter,
            smoother=not args.no_smoother,
            highpass_hz=args.highpass_hz,
            integration=args.integration,
            noise_percent=args.noise_percent,
            acc_noise_mps2=args.acc_noise_mps2,
            gyro_noise_radps=args.gyro_noise_radps,
            road_class=args.road_class,
            model_error_percent=args.model_error_percent,
        )
    for warning in caught:
        if issubclass(warning.category, SignalWarning):
            print(f"hcobs estimate: warning: {warning.message}", file=sys.stderr)
        else:  # pragma: no cover - anything else is passed on unchanged
            warnings.showwarning(
                warning.message, warning.category, warning.filename, warning.lineno
            )
    report = _report(args, estimate, recording, truth)
    if args.output is not None:
        write_text_atomic(args.output, _profile_csv(estimate))
    emit(to_json(report) if args.format == "json" else _text(report), None)
    if args.output is not None and args.format == "text":
        print(f"hcobs estimate: wrote {args.output}", file=sys.stderr)
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "estimate",
        help="estimate the road profile and IRI from a phone recording",
        description="Kalman filter (time-varying by default, with its converged fast path) and "
        "RTS smoother on the augmented half-car model: the profile under both tyres "
        "every 0.05 m, with standard deviations, and its IRI.",
    )
    p.add_argument("recording", help="recording CSV: t_s,acc_mps2,gyro_radps,speed_mps")
    p.add_argument("--vehicle", default="table3", help="table3, table6 or a vehicle TOML file")
    p.add_argument(
        "--location", type=float, default=1.8, help="phone location, m behind the front axle (1.8)"
    )
    p.add_argument(
        "--sensors",
        default="acc,gyro,disp,angle",
        help="channels fed to the filter (default acc,gyro,disp,angle)",
    )
    p.add_argument("--filter", choices=("time-varying", "steady-state"), default="time-varying")
    p.add_argument("--no-smoother", action="store_true", help="filter only, no RTS smoothing")
    p.add_argument("--highpass-hz", type=float, default=0.15, help="high-pass cut-off (0.15)")
    p.add_argument(
        "--integration",
        choices=("spectral", "trapezoid", "exact"),
        default="spectral",
        help="acc->disp and gyro->angle: spectral (exact), trapezoid, or a "
        "simulation's exact columns",
    )
    p.add_argument(
        "--noise-percent",
        type=float,
        default=10.0,
        help="sensor noise of acc and gyro, percent of their std (Eq. 55; 10)",
    )
    p.add_argument(
        "--acc-noise-mps2",
        type=float,
        default=None,
        help="acc sensor noise std in m/s^2 (instead of --noise-percent)",
    )
    p.add_argument(
        "--gyro-noise-radps",
        type=float,
        default=None,
        help="gyro sensor noise std in rad/s (instead of --noise-percent)",
    )
    p.add_argument("--road-class", default="C", help="ISO 8608 class for the profile noise (C)")
    p.add_argument(
        "--model-error-percent",
        type=float,
        default=0.0,
        help="Q on the vehicle states, percent of each acceleration (0)",
    )
    p.add_argument("--segment-m", type=float, default=200.0, help="IRI window (200)")
    p.add_argument("--step-m", type=float, default=10.0, help="IRI window step (10)")
    p.add_argument(
        "--truth",
        default=None,
        metavar="FILE",
        help="true road profile: report Eq. 60/61 errors and the PSD agreement band",
    )
    p.add_argument(
        "--band",
        type=float,
        nargs=2,
        default=None,
        metavar=("LOW", "HIGH"),
        help="band for the RMS error, cycle/m (default: the preparation's own)",
    )
    p.add_argument("--distance-unit", default=None, help="truth distance unit if not stated")
    p.add_argument("--elevation-unit", default=None, help="truth elevation unit if not stated")
    p.add_argument("--format", choices=("text", "json"), default="text")
    p.add_argument(
        "-o",
        "--output",
        default=None,
        metavar="CSV",
        help="profile CSV: distance_m,front_m,rear_m,front_std_m,rear_std_m,track_m,track_std_m",
    )
    p.set_defaults(func=_estimate)
