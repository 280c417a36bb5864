"""``hcobs estimate``: phone recording + vehicle model -> road profile + IRI.

Reported for each axle where the model has axles and for the *track*, the wheel
path's estimate (both tyres combined by inverse variance,
:func:`hcobs.pipeline.tyres.combine_tyres`; a one-tyre model's tyre). The report is
built by :mod:`hcobs.report.estimate`; this module parses, calls and writes.
"""

from __future__ import annotations

import sys


def _run_estimate(args, recording, vehicle):
    """The estimate, with the signal repairs (SignalWarning) printed as warnings."""
    import warnings

    from hcobs.pipeline.estimate import estimate_profile
    from hcobs.pipeline.options import EstimateOptions
    from hcobs.signals.resample import SignalWarning

    options = EstimateOptions(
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
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", SignalWarning)
        estimate = estimate_profile(recording, vehicle, options)
    for warning in caught:
        if issubclass(warning.category, SignalWarning):
            print(f"hcobs estimate: warning: {warning.message}", file=sys.stderr)
        else:  # pragma: no cover - anything else is passed on unchanged
            warnings.showwarning(
                warning.message, warning.category, warning.filename, warning.lineno
            )
    return estimate


def _estimate(args) -> int:
    from hcobs._files import write_text_atomic
    from hcobs._validation import InputError
    from hcobs.cli._common import check_output_path, emit, to_json
    from hcobs.recordings.recording import read_recording
    from hcobs.report.estimate import estimate_report, estimate_text, profile_csv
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
    estimate = _run_estimate(args, recording, vehicle)
    report = estimate_report(
        estimate,
        recording,
        recording_name=args.recording,
        segment_m=args.segment_m,
        step_m=args.step_m,
        truth=truth,
        truth_name=args.truth,
        band=args.band,
    )
    if args.output is not None:
        write_text_atomic(args.output, profile_csv(estimate))
    emit(to_json(report) if args.format == "json" else estimate_text(report), None)
    if args.output is not None and args.format == "text":
        print(f"hcobs estimate: wrote {args.output}", file=sys.stderr)
    return 0


def _add_estimate_options(p, defaults) -> None:
    """The options of :class:`hcobs.pipeline.options.EstimateOptions`, defaults from it."""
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
        "--model-error-percent",
        type=float,
        default=defaults.model_error_percent,
        help=f"Q on the vehicle states, percent of each acceleration "
        f"({defaults.model_error_percent:g})",
    )


def register(subparsers) -> None:
    from hcobs.pipeline.options import EstimateOptions

    defaults = EstimateOptions()
    p = subparsers.add_parser(
        "estimate",
        help="estimate the road profile and IRI from a phone recording",
        description="Kalman filter (time-varying by default, with its converged fast path) and "
        "RTS smoother on the augmented model of the vehicle: the profile under each tyre "
        f"and of the wheel path every {defaults.dx_m:g} m, with standard deviations, and its IRI.",
    )
    p.add_argument("recording", help="recording CSV: t_s,acc_mps2,gyro_radps,speed_mps")
    p.add_argument(
        "--vehicle", default="table3", help="preset (table3, table6, ...) or a vehicle TOML file"
    )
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
        help="profile CSV: distance_m,front_m,rear_m,front_std_m,rear_std_m,track_m,track_std_m "
        "(the axles' columns where the model has axles)",
    )
    p.set_defaults(func=_estimate)
