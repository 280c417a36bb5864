"""``hcobs tune-noise``: the sensor noise and the road's roughness estimated from a drive.

Runs :func:`hcobs.pipeline.road_noise.tune_noise` (autocovariance least squares on
the innovations of a predictor, ``docs/method.md`` §14) on an hcobs recording or any
phone export that ``hcobs import`` reads (:func:`hcobs.cli.estimate.load_input`), and
reports the acc and gyro noise (standard deviations per sample), the ISO 8608
``Gd(n0)`` and class, which of them the record determines, and the whiteness of the
innovations before and after. ``hcobs estimate --noise als`` runs the same first.
"""

from __future__ import annotations


def _level(value, unit: str, error, digits: int = 3) -> str:
    if value is None:
        return "not identifiable"
    spread = f" ± {error:.2g}" if error is not None else ""
    return f"{value:.{digits}g}{spread} {unit}"


def _sensitive(solver: dict) -> str:
    flagged = [key for key, bad in solver["model_sensitive"].items() if bad]
    if not flagged:
        return "none model-sensitive"
    return "model-sensitive: " + ", ".join(flagged)


def _verdict(test: dict) -> str:
    return "pass" if test["passed"] else "fail"


def _whiteness_line(name: str, tests: dict) -> str:
    nis, port = tests["nis"], tests["portmanteau"]
    low, high = nis["band"]
    each = ", ".join(
        f"{kind} {t['nis']['statistic']:.3g} {_verdict(t['nis'])}/{_verdict(t['portmanteau'])}"
        for kind, t in tests["channels"].items()
    )
    return (
        f"  {name:<7} NIS {nis['statistic']:.3g} (95 % band {low:.3g}-{high:.3g}: "
        f"{_verdict(nis)}), portmanteau p = {port['p_value']:.2g} ({_verdict(port)}); "
        f"per channel NIS, NIS/portmanteau: {each}"
    )


def tune_text(report: dict, name: str) -> str:
    """The short text report of :meth:`hcobs.pipeline.road_noise.RoadNoise.to_dict`."""
    solver, errors = report["solver"], report["solver"]["std_errors"]
    segment = solver["segment"]
    road = _level(report["road_gd_n0_m3"], "m³", errors["road_gd_n0_m3"])
    if report["road_class"] is not None:
        road += f" (ISO 8608 class {report['road_class']})"
    lines = [
        f"hcobs tune-noise: {name}",
        f"segment {segment['start_s']:.4g}-{segment['end_s']:.4g} s "
        f"({segment['duration_s']:.4g} s at {solver['speed_kmh']:.4g} km/h), "
        f"{solver['n_samples']} innovations, {solver['lags']} lags, {solver['passes']} passes, "
        f"{solver['name']} ({solver['status']})",
        f"acc noise    {_level(report['acc_noise_mps2'], 'm/s²', errors['acc_noise_mps2'])}",
        f"gyro noise   {_level(report['gyro_noise_radps'], 'rad/s', errors['gyro_noise_radps'])}",
        f"road Gd(n0)  {road}",
        f"(± 1σ: sampling and model, {_sensitive(solver)})",
        f"whiteness of the innovations of the predictor on "
        f"{', '.join(solver['whiteness_filter']['channels'])} "
        f"(portmanteau over {solver['whiteness_filter']['portmanteau_lags']} lags):",
        _whiteness_line("before", report["whiteness"]["before"]),
        _whiteness_line("after", report["whiteness"]["after"]),
    ]
    return "\n".join(lines) + "\n"


def run_tune(args, recording, vehicle):
    """The :class:`~hcobs.pipeline.road_noise.RoadNoise` of ``args`` (estimate's options)."""
    from hcobs.pipeline.options import EstimateOptions
    from hcobs.pipeline.road_noise import tune_noise

    options = EstimateOptions(location_m=args.location, sensors=args.sensors)
    road = {} if args.road_window_m is None else {"road_window_m": args.road_window_m}
    return tune_noise(recording, vehicle, options, lags=args.lags, rear=args.rear, **road)


def _tune(args) -> int:
    import time

    from hcobs.cli._common import emit, stage_progress, to_json
    from hcobs.cli.estimate import load_input
    from hcobs.vehicles import load_vehicle

    started_s = time.monotonic()
    vehicle = load_vehicle(args.vehicle)
    recording, _ = load_input(args.recording, args, allow_missing=True)
    names = ["read", f"ALS ({recording.n_samples} samples)", "report"]
    stages = stage_progress(
        "tune-noise", names, samples=recording.n_samples, quiet=args.quiet, started_s=started_s
    )
    stages.start(names[1])
    result = run_tune(args, recording, vehicle)
    stages.start("report")
    report = result.to_dict()
    stages.close()
    emit(to_json(report) if args.format == "json" else tune_text(report, args.recording), None)
    return 0


def add_lags_option(p) -> None:
    """``--lags``: the one home of the option (``tune-noise`` and ``estimate --noise als``).

    The default's numbers live in :mod:`hcobs.pipeline.road_noise` (``MIN_LAGS``,
    ``LAGS_PAST_DELAY``), which the parser does not import (start-up time).
    """
    p.add_argument(
        "--lags",
        type=int,
        default=None,
        help="lags of the innovation autocovariances fitted by the ALS (default: enough to "
        "reach past the rear tyre's delay, hcobs.pipeline.road_noise.MIN_LAGS)",
    )


def register(subparsers) -> None:
    from hcobs.cli.import_export import add_drive_input
    from hcobs.constants import DEFAULT_LOCATION_M

    p = subparsers.add_parser(
        "tune-noise",
        help="estimate the acc and gyro noise and the road's ISO 8608 level from a drive",
        description="Autocovariance least squares on the innovations of the road model (the "
        "rear tyre on the front tyre's road, a wheelbase later): the white noise of the acc "
        "and gyro sensors per sample, and the road's Gd(n0) and ISO 8608 class, each "
        "flagged where the record does not determine it.",
    )
    add_drive_input(p)
    p.add_argument(
        "--location",
        type=float,
        default=DEFAULT_LOCATION_M,
        help=f"phone location, m behind the front axle ({DEFAULT_LOCATION_M:g})",
    )
    p.add_argument(
        "--sensors",
        default=None,
        help="channels (default: the paper's acc,gyro,disp,angle that the vehicle has)",
    )
    add_lags_option(p)
    p.add_argument(
        "--road-window-m",
        type=float,
        default=None,
        help="the ALS road model's window b, m: the length below which the tyre does not "
        "follow the road (default: 0.0707, the simulated roads')",
    )
    p.add_argument(
        "--rear",
        choices=("exact", "white"),
        default="exact",
        help="the windowed road at the rear tyre: the front's delayed (exact, default) or "
        "linear between delayed samples plus white noise",
    )
    p.add_argument("--format", choices=("text", "json"), default="text")
    p.add_argument(
        "--quiet", action="store_true", help="no progress on stderr (100 000 samples or more)"
    )
    p.set_defaults(func=_tune)
