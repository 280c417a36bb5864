"""``hcobs estimate``: phone recording + vehicle model -> road profile + IRI.

Reported for each axle where the model has axles and for the *track*, the wheel
path's estimate (both tyres combined by inverse variance,
:func:`hcobs.pipeline.tyres.combine_tyres`; a one-tyre model's tyre). The report is
built by :mod:`hcobs.report.estimate`; this module parses, calls and writes.

The recording may be an hcobs recording CSV (read as it is) or any phone export
that ``hcobs import`` reads (imported on the fly, :func:`load_input`; its warnings
join the estimate's quality block). ``--geojson FILE`` writes the IRI windows as
GeoJSON LineStrings (RFC 7946) where the recording has GPS positions.
"""

from __future__ import annotations

import sys
from pathlib import Path


def _options(args):
    """The :class:`hcobs.pipeline.options.EstimateOptions` of the command line."""
    from hcobs.pipeline.options import EstimateOptions

    return EstimateOptions(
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
        posterior_samples=args.iri_intervals,
        seed=args.seed,
    )


def _run_estimate(args, recording, vehicle, stages, options):
    """``(estimate, RoadNoise or None)``: with ``--noise als`` the drive's noise is estimated
    first (:func:`hcobs.pipeline.road_noise.tune_noise`) and filtered with; the signal
    repairs (SignalWarning) are printed as warnings."""
    import warnings

    from hcobs.pipeline.estimate import estimate_profile
    from hcobs.signals.resample import SignalWarning

    tuned = None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", SignalWarning)
        if args.noise == "als":
            from hcobs.pipeline.road_noise import tune_noise

            stages.start("noise (ALS)")
            tuned = tune_noise(recording, vehicle, options, lags=args.lags)
            options = options.replace(**tuned.estimate_options())
        stages.start(stages.names[2 if args.noise == "als" else 1])
        estimate = estimate_profile(recording, vehicle, options)
    for warning in caught:
        if issubclass(warning.category, SignalWarning):
            print(f"hcobs estimate: warning: {warning.message}", file=sys.stderr)
        else:  # pragma: no cover - anything else is passed on unchanged
            warnings.showwarning(
                warning.message, warning.category, warning.filename, warning.lineno
            )
    return estimate, tuned


def _noise_block(args, tuned) -> dict:
    """The estimate JSON's ``noise``: which noise filtered, and the ALS's result."""
    return {"source": args.noise, "als": None if tuned is None else tuned.to_dict()}


def _noise_line(tuned) -> str:
    """The text report's line of the ALS noise used."""
    found = tuned.estimate_options()
    units = {"acc_noise_mps2": "m/s²", "gyro_noise_radps": "rad/s", "road_gd_n0_m3": "m³"}
    used = ", ".join(f"{name} {value:.3g} {units[name]}" for name, value in found.items())
    return f"noise from the drive (ALS, hcobs tune-noise): {used or 'none identifiable'}\n"


def load_input(path: str, args, *, allow_missing: bool = False):
    """``(Recording, Conversion or None)`` of an hcobs recording CSV or any importable export.

    An hcobs recording CSV (``--app auto``) is read as it is
    (:func:`hcobs.recordings.recording.read_recording`); anything else goes through
    :func:`hcobs.phone.convert.load_recording` with ``--app``, ``--mount`` and
    ``--speed-kmh``, which are refused for an hcobs recording (it is already in the
    car's frame, with its speed).
    """
    from hcobs._validation import InputError
    from hcobs.phone.convert import is_recording_csv

    # A missing path gets read_recording's own error (the file named), as before exports.
    if args.app == "auto" and (not Path(path).exists() or is_recording_csv(path)):
        options = ("mount", "speed_kmh", "columns")
        given = [f"--{o.replace('_', '-')}" for o in options if getattr(args, o) is not None]
        if given:
            raise InputError(
                f"{' and '.join(given)} apply to a phone export; {path!r} is an hcobs "
                "recording (already in the car's frame, with its speed)"
            )
        from hcobs.recordings.recording import read_recording

        return read_recording(path, allow_missing=allow_missing), None
    return _import_export(path, args)


def _import_export(path: str, args):
    """A phone export through :func:`hcobs.phone.convert.load_recording`."""
    from hcobs.phone.convert import load_recording
    from hcobs.phone.mount import parse_mount

    mount = parse_mount(args.mount) if args.mount is not None else None
    return load_recording(
        path, app=args.app, columns=args.columns, mount=mount, speed_kmh=args.speed_kmh
    )


def quality_checks(estimate, recording, vehicle) -> tuple[tuple, dict]:
    """The checks beyond the estimate's own: ``(warnings, measured numbers)``.

    The front/rear agreement of the two axles' estimates
    (:func:`hcobs.pipeline.quality.front_rear_agreement`) and the mount-motion check
    (:func:`hcobs.phone.motion.mount_motion`); each gives its numbers (NaN as None)
    and a warning past its threshold; neither applies to a one-tyre model.
    """
    from hcobs.phone.motion import mount_motion
    from hcobs.pipeline.quality import front_rear_agreement

    results: list = [front_rear_agreement(estimate)]
    if estimate.location_m is not None:
        results.append(mount_motion(recording, vehicle, estimate.location_m))
    warnings, numbers = [], {}
    for result in results:
        if result is None:
            continue
        numbers.update(result.as_dict())
        if result.warning is not None:
            warnings.append(result.warning)
    return tuple(warnings), numbers


def _check_outputs(args) -> None:
    from hcobs._validation import InputError
    from hcobs.cli._common import band_option, check_output_path, window_options
    from hcobs.cli._self_calibration import check_estimate_self_calibration

    window_options(args.segment_m, args.step_m)
    check_estimate_self_calibration(args)
    if args.iri_intervals:
        if args.iri_intervals < 2:
            raise InputError(f"--iri-intervals needs at least 2 draws, got {args.iri_intervals}")
        if args.no_smoother:
            raise InputError("--iri-intervals needs the smoother's posterior; got --no-smoother")
    band_option("--band", args.band, "cycle/m")
    check_output_path("-o/--output", args.output)
    check_output_path("--geojson", args.geojson)
    if args.output is not None and not args.output.endswith(".csv"):
        raise InputError(f"-o/--output must be a .csv file, got {args.output!r}")


def _write_outputs(args, estimate, report) -> None:
    """The profile CSV and the GeoJSON, each atomically."""
    from hcobs._files import write_text_atomic
    from hcobs.cli._common import to_json
    from hcobs.report.estimate import iri_geojson, write_profile_csv

    if args.output is not None:
        write_profile_csv(args.output, estimate)
    if args.geojson is not None:
        write_text_atomic(args.geojson, to_json(iri_geojson(estimate, report)) + "\n")


def _stages(args, recording, started_s: float):
    """The stages of a long estimate (after the reading, which is done)."""
    from hcobs.cli._common import stage_progress

    names = ["read", f"filter and smoother ({recording.n_samples} samples)", "IRI and report"]
    if args.noise == "als":
        names.insert(1, "noise (ALS)")
    if args.output is not None or args.geojson is not None:
        names.append("write")
    return stage_progress(
        "estimate", names, samples=recording.n_samples, quiet=args.quiet, started_s=started_s
    )


def _estimate(args) -> int:
    import time

    from hcobs._validation import InputError
    from hcobs.cli._common import emit, to_json
    from hcobs.report.estimate import estimate_report, estimate_text
    from hcobs.roads.files import read_profile
    from hcobs.vehicles import load_vehicle

    started_s = time.monotonic()
    _check_outputs(args)
    vehicle = load_vehicle(args.vehicle)
    recording, conversion = load_input(args.recording, args, allow_missing=True)
    stages = _stages(args, recording, started_s)
    if args.geojson is not None and not recording.has_positions:
        raise InputError(
            f"--geojson needs GPS positions; {args.recording!r} has none (no latitude_deg, "
            "longitude_deg)"
        )
    truth = None
    if args.truth is not None:
        truth = read_profile(
            args.truth, distance_unit=args.distance_unit, elevation_unit=args.elevation_unit
        )
    options, calibration = _options(args), None
    if args.self_calibrate:
        from hcobs.cli._self_calibration import self_calibrate_estimate

        calibration = self_calibrate_estimate(args, recording, vehicle, options)
        vehicle = calibration.vehicle
    estimate, tuned = _run_estimate(args, recording, vehicle, stages, options)
    stages.start("IRI and report")
    check_warnings, checks = quality_checks(estimate, recording, vehicle)
    report = estimate_report(
        estimate,
        recording,
        recording_name=args.recording,
        segment_m=args.segment_m,
        step_m=args.step_m,
        truth=truth,
        truth_name=args.truth,
        band=args.band,
        extra_warnings=(*(() if conversion is None else conversion.quality), *check_warnings),
        checks=checks,
    )
    report["noise"] = _noise_block(args, tuned)
    if calibration is not None:
        from hcobs.report.self_calibration import self_calibration_report

        report["self_calibration"] = self_calibration_report(calibration)
    if "write" in stages.names:
        stages.start("write")
    _write_outputs(args, estimate, report)
    stages.close()
    text = estimate_text(report) if tuned is None else estimate_text(report) + _noise_line(tuned)
    if calibration is not None:
        from hcobs.report.self_calibration import self_calibration_text

        text += self_calibration_text(report["self_calibration"])
    emit(to_json(report) if args.format == "json" else text, None)
    if args.format == "text" and not args.quiet:
        for written in (args.output, args.geojson):
            if written is not None:
                print(f"hcobs estimate: wrote {written}", file=sys.stderr)
    return 0


def _add_estimate_options(p, defaults) -> None:
    """The options of :class:`hcobs.pipeline.options.EstimateOptions`, defaults from it."""
    from hcobs.cli.tune_noise import add_lags_option
    from hcobs.pipeline.options import FILTERS
    from hcobs.signals.channels import INTEGRATIONS

    p.add_argument("--filter", choices=FILTERS, default=defaults.filter)
    p.add_argument("--no-smoother", action="store_true", help="filter only, no RTS smoothing")
    p.add_argument(
        "--highpass-hz",
        type=float,
        default=defaults.highpass_hz,
        help=f"high-pass cut-off ({defaults.highpass_hz:g})",
    )
    p.add_argument(
        "--integration",
        choices=INTEGRATIONS,
        default=defaults.integration,
        help="acc->disp and gyro->angle: spectral (exact), trapezoid, or a "
        "simulation's exact columns",
    )
    p.add_argument(
        "--noise-percent",
        type=float,
        default=defaults.noise_percent,
        help=f"sensor noise of acc and gyro, percent of their std (Eq. 55; "
        f"{defaults.noise_percent:g})",
    )
    p.add_argument(
        "--acc-noise-mps2",
        type=float,
        default=defaults.acc_noise_mps2,
        help="acc sensor noise std in m/s^2 (instead of --noise-percent)",
    )
    p.add_argument(
        "--gyro-noise-radps",
        type=float,
        default=defaults.gyro_noise_radps,
        help="gyro sensor noise std in rad/s (instead of --noise-percent)",
    )
    p.add_argument(
        "--road-class",
        default=defaults.road_class,
        help=f"ISO 8608 class for the profile noise ({defaults.road_class})",
    )
    p.add_argument(
        "--noise",
        choices=("assumed", "als"),
        default="assumed",
        help="assumed: the noise options above; als: acc, gyro noise and the road's Gd(n0) "
        "estimated from the drive first (hcobs tune-noise), each where identifiable",
    )
    add_lags_option(p)
    p.add_argument(
        "--model-error-percent",
        type=float,
        default=defaults.model_error_percent,
        help=f"Q on the vehicle states, percent of each acceleration "
        f"({defaults.model_error_percent:g})",
    )


def _add_interval_options(p) -> None:
    from hcobs.pipeline.options import INTERVAL_DRAWS

    p.add_argument(
        "--iri-intervals",
        nargs="?",
        type=int,
        const=INTERVAL_DRAWS,
        default=0,
        metavar="DRAWS",
        help="a 95 %% interval for every IRI from DRAWS posterior draws of the profile "
        f"(default {INTERVAL_DRAWS}; each draw costs about one more IRI of every window)",
    )
    p.add_argument(
        "--seed",
        type=int,
        default=None,
        help="seed of the posterior draws (default: fresh entropy, reported in the JSON)",
    )


def register(subparsers) -> None:
    from hcobs.cli._self_calibration import add_estimate_self_calibration
    from hcobs.cli.import_export import add_drive_input
    from hcobs.pipeline.options import EstimateOptions

    defaults = EstimateOptions()
    p = subparsers.add_parser(
        "estimate",
        help="estimate the road profile and IRI from a phone recording",
        description="Kalman filter (time-varying by default, with its converged fast path) and "
        "RTS smoother on the augmented model of the vehicle: the profile under each tyre "
        f"and of the wheel path every {defaults.dx_m:g} m, with standard deviations, and its IRI.",
    )
    add_drive_input(p)
    p.add_argument(
        "--location",
        type=float,
        default=defaults.location_m,
        help=f"phone location, m behind the front axle ({defaults.location_m:g}; where the "
        "body pitches)",
    )
    p.add_argument(
        "--sensors",
        default=defaults.sensors,
        help="channels fed to the filter (default: the paper's acc,gyro,disp,angle that the "
        "vehicle has; acc,disp for a quarter-car)",
    )
    _add_estimate_options(p, defaults)
    add_estimate_self_calibration(p)
    p.add_argument("--segment-m", type=float, default=200.0, help="IRI window (200)")
    p.add_argument("--step-m", type=float, default=10.0, help="IRI window step (10)")
    _add_interval_options(p)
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
        help="profile CSV: distance_m,front_m,rear_m,front_std_m,rear_std_m,track_m,track_std_m "
        "(the axles' columns where the model has axles; latitude_deg,longitude_deg with GPS "
        "positions)",
    )
    p.add_argument(
        "--geojson",
        default=None,
        metavar="FILE",
        help="the IRI windows as GeoJSON LineStrings (needs GPS positions)",
    )
    p.add_argument(
        "--quiet",
        action="store_true",
        help="no progress on stderr (the stages of 100 000 samples or more; the wrote line)",
    )
    p.set_defaults(func=_estimate)
