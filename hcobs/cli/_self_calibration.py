"""Self-calibration on the command line: ``hcobs estimate --self-calibrate`` and
``hcobs calibrate --road-drive``.

Both run :func:`hcobs.pipeline.self_calibration.self_calibrate` (the car's parameters
adapted so that the front and rear tyres' estimates of the one wheel path agree,
docs/method.md) and report it with :mod:`hcobs.report.self_calibration`; this module
holds their options, their checks and the road-drive mode of ``hcobs calibrate``, so
that the estimate's and the hump calibration's own modules keep small hooks only.
The library is imported inside the functions (the parser's start-up stays light).
"""

from __future__ import annotations

import sys

from hcobs._validation import InputError

__all__ = [
    "SearchProgress",
    "add_adapt_option",
    "add_estimate_self_calibration",
    "add_road_drive_options",
    "calibrate_road_drives",
    "check_estimate_self_calibration",
    "check_modes",
    "parse_adapt",
    "self_calibrate_estimate",
]

#: The hump calibration's own options (dest -> option) that ``--road-drive`` does not take.
HUMP_ONLY_OPTIONS = {
    "total_mass_kg": "--total-mass-kg",
    "generations": "--generations",
    "population": "--population",
    "runs": "--runs",
    "optimizer": "--optimizer",
    "no_refine": "--no-refine",
    "seed": "--seed",
    "hump_shape": "--hump-shape",
    "hump_length_m": "--hump-length-m",
    "hump_height_m": "--hump-height-m",
    "ramp_length_m": "--ramp-length-m",
    "speed_range_kmh": "--speed-range-kmh",
    "band_hz": "--band-hz",
    "estimator": "--estimator",
    "alias_terms": "--alias-terms",
    "objective_norm": "--objective-norm",
    "low_max_hz": "--low-max-hz",
    "high_range_hz": "--high-range-hz",
    "truth_speed_kmh": "--truth-speed-kmh",
}

#: The road-drive mode's own options (dest -> option) that the hump calibration does not take.
ROAD_ONLY_OPTIONS = {
    "adapt": "--adapt",
    "max_evaluations": "--max-evaluations",
    "road_class": "--road-class",
}


def add_adapt_option(parser) -> None:
    """``--adapt NAMES`` (the vehicle parameters to adapt, default the library's set) and
    ``--max-evaluations N`` (the search's budget, default the library's)."""
    parser.add_argument(
        "--adapt",
        default=None,
        metavar="NAMES",
        help="comma-separated vehicle parameters to adapt, e.g. cf,cr,Iz,Lf (default: the "
        "half-car's dampers, springs, tyres, Iz and Lf, DEFAULT_ADAPT of "
        "hcobs.pipeline.self_calibration; the masses stay at the nominal's: add mf,mr "
        "with drives at two speeds, prior 10 %%)",
    )
    parser.add_argument(
        "--max-evaluations",
        type=int,
        default=None,
        metavar="N",
        help="cap of the self-calibration's criterion evaluations (one per drive and "
        "parameter vector; default: 60 optimizer steps per pass)",
    )


def add_estimate_self_calibration(parser) -> None:
    """``--self-calibrate`` and ``--adapt`` of ``hcobs estimate``."""
    parser.add_argument(
        "--self-calibrate",
        action="store_true",
        help="adapt the vehicle to this drive first (front/rear agreement of the two tyres' "
        "estimates, with the nominal as prior), then estimate with the adapted car",
    )
    add_adapt_option(parser)


def add_road_drive_options(parser, defaults) -> None:
    """``--road-drive``, ``--adapt``, ``--max-evaluations``, ``--road-class`` of ``hcobs calibrate``
    (``defaults``: an :class:`hcobs.pipeline.options.EstimateOptions`).

    Added after the hump calibration's options: the defaults of both modes' own options
    are recorded (``calibrate_defaults``), so that :func:`check_modes` can tell which
    were given.
    """
    parser.add_argument(
        "--road-drive",
        dest="road_drives",
        nargs="+",
        default=None,
        metavar="DRIVE",
        help="ordinary drives (any recording or export hcobs estimate reads): self-calibrate "
        "the nominal from their front/rear agreement instead of fitting hump drives",
    )
    add_adapt_option(parser)
    parser.add_argument(
        "--road-class",
        default=None,
        help=f"with --road-drive: ISO 8608 class of the road prior ({defaults.road_class})",
    )
    own = (*HUMP_ONLY_OPTIONS, *ROAD_ONLY_OPTIONS)
    parser.set_defaults(calibrate_defaults={dest: parser.get_default(dest) for dest in own})


def parse_adapt(text: str | None) -> tuple[str, ...] | None:
    """The parameter names of an ``--adapt`` value (None: not given, the library's default).

    Examples
    --------
    >>> parse_adapt("cf, cr,Iz")
    ('cf', 'cr', 'Iz')
    >>> parse_adapt("cf,,cr")
    Traceback (most recent call last):
    ...
    hcobs._validation.InputError: --adapt must be comma-separated parameter names, got 'cf,,cr'
    """
    if text is None:
        return None
    names = tuple(item.strip() for item in text.split(","))
    if not all(names):
        raise InputError(f"--adapt must be comma-separated parameter names, got {text!r}")
    return names


def check_estimate_self_calibration(args) -> None:
    """Before any work: ``--adapt`` and ``--max-evaluations`` need ``--self-calibrate``;
    the names are well formed, the budget a count."""
    if not args.self_calibrate:
        for option, value in (("--adapt", args.adapt), ("--max-evaluations", args.max_evaluations)):
            if value is not None:
                raise InputError(
                    f"{option} needs --self-calibrate (it is an option of the "
                    f"self-calibration), got {option} {value} alone"
                )
    _check_search(args)


def _check_search(args) -> None:
    """The ``--adapt`` names well formed, ``--max-evaluations`` at least 1."""
    from hcobs._validation import check_int

    parse_adapt(args.adapt)
    if args.max_evaluations is not None:
        check_int("--max-evaluations", args.max_evaluations, minimum=1)


class SearchProgress:
    """The library's ``progress`` callback on stderr, ``prefix: message``.

    The search reports after every criterion call (its evaluations so far, the
    criterion), tens of messages a second: on a terminal each rewrites one line; in a
    log or a pipe the first is printed, then one every ``plain_interval_s``, and
    :meth:`close` prints the last if it was held back.
    """

    def __init__(self, prefix: str, *, plain_interval_s: float = 10.0):
        self.prefix, self.plain_interval_s = prefix, plain_interval_s
        self._printed_s: float | None = None
        self._held: str | None = None
        self._width = 0

    def __call__(self, text: str) -> None:
        import time

        line = f"{self.prefix}: {text}"
        if sys.stderr.isatty():
            sys.stderr.write(f"\r{line}{' ' * max(self._width - len(line), 0)}")
            sys.stderr.flush()
            self._width = len(line)
            return
        now = time.monotonic()
        if self._printed_s is not None and now - self._printed_s < self.plain_interval_s:
            self._held = line
            return
        print(line, file=sys.stderr, flush=True)
        self._printed_s, self._held = now, None

    def close(self, *, last: bool = True) -> None:
        """End the line on a terminal; elsewhere print the last message if held back
        (``last``; not when the search failed: its error is the last line)."""
        if self._width:
            sys.stderr.write("\n")
            self._width = 0
        elif self._held is not None and last:
            print(self._held, file=sys.stderr)
        self._held = None
        sys.stderr.flush()


def _run(command: str, recordings, nominal, args, options, names):
    """:func:`~hcobs.pipeline.self_calibration.self_calibrate` with the command's options."""
    from hcobs.pipeline.self_calibration import self_calibrate

    progress = None if args.quiet else SearchProgress(f"hcobs {command}")
    try:
        result = self_calibrate(
            recordings,
            nominal,
            location_m=args.location,
            adapt=parse_adapt(args.adapt),
            options=options,
            names=names,
            progress=progress,
            max_evaluations=args.max_evaluations,
        )
    except BaseException:
        if progress is not None:
            progress.close(last=False)
        raise
    if progress is not None:
        progress.close()
    return result


def self_calibrate_estimate(args, recording, nominal, options):
    """The :class:`~hcobs.pipeline.self_calibration.SelfCalibrationResult` of ``hcobs
    estimate --self-calibrate`` on its one drive, with the estimate's own ``options``
    (its sensors, its assumed noise and road class; ``--noise als`` tunes the noise
    afterwards, on the adapted car)."""
    return _run("estimate", recording, nominal, args, options, [args.recording])


def _given(args, options: dict) -> list[str]:
    """The options of ``options`` (dest -> option) given a value other than the default."""
    defaults = args.calibrate_defaults
    return [option for dest, option in options.items() if getattr(args, dest) != defaults[dest]]


def _apply(options: list[str]) -> str:
    """``"--a applies"`` or ``"--a, --b apply"``."""
    return f"{', '.join(options)} {'applies' if len(options) == 1 else 'apply'}"


def check_modes(args) -> None:
    """One mode of ``hcobs calibrate``: hump drives or ``--road-drive``, each its options."""
    if args.road_drives is None:
        if not args.records:
            raise InputError("needs hump drives (RECORD...) or --road-drive DRIVE..., got neither")
        if args.total_mass_kg is None:
            raise InputError(
                "the hump calibration needs --total-mass-kg (its parameters are normalised by "
                "the total mass), got none"
            )
        road_only = _given(args, ROAD_ONLY_OPTIONS)
        if road_only:
            raise InputError(f"{_apply(road_only)} to --road-drive, not to hump drives")
        return
    if args.records:
        raise InputError(
            "--road-drive and hump drives (RECORD...) are exclusive modes, got both: "
            f"{' '.join(args.records)} and --road-drive {' '.join(args.road_drives)}"
        )
    hump_only = _given(args, HUMP_ONLY_OPTIONS)
    if hump_only:
        raise InputError(f"{_apply(hump_only)} to the hump calibration, not to --road-drive")
    _check_search(args)


def _road_options(args):
    """The estimate's options the self-calibration evaluates its criterion with."""
    from hcobs.pipeline.options import EstimateOptions

    changes = {} if args.road_class is None else {"road_class": args.road_class}
    return EstimateOptions(location_m=args.location, **changes)


def _road_report(args, report: dict, warnings, seconds: float) -> str:
    """The report of ``hcobs calibrate --road-drive``: JSON or text."""
    from hcobs.cli._common import to_json
    from hcobs.report.self_calibration import self_calibration_text

    if args.format == "json":
        data = {
            **report,
            "inputs": list(args.road_drives),
            "total_seconds": seconds,
            "quality": {"warnings": list(warnings)},
        }
        return to_json(data) + "\n"
    return "hcobs calibrate: " + self_calibration_text(report, indent="")


def calibrate_road_drives(args) -> int:
    """``hcobs calibrate --road-drive DRIVE... --nominal V``: the nominal self-calibrated on
    the drives, written as a vehicle file (``-o``) and reported (text or JSON)."""
    import time

    from hcobs.cli._common import check_output_path
    from hcobs.cli.calibrate import _load_drives, _write_vehicle
    from hcobs.report.self_calibration import self_calibration_report
    from hcobs.vehicles import load_vehicle

    started_s = time.perf_counter()
    check_output_path("-o/--output", args.output)
    nominal = load_vehicle(args.nominal)
    truth = load_vehicle(args.truth) if args.truth is not None else None
    options = _road_options(args)
    recordings, warnings = _load_drives(args, args.road_drives)
    result = _run("calibrate", recordings, nominal, args, options, list(args.road_drives))
    vehicle = result.vehicle if args.name is None else result.vehicle.replace(name=args.name)
    report = self_calibration_report(result, truth=truth)
    report["vehicle"] = vehicle.name
    text = _road_report(args, report, warnings, time.perf_counter() - started_s)
    _write_vehicle(args, vehicle)
    sys.stdout.write(text)
    if not args.quiet and args.output not in (None, "-"):
        print(f"hcobs calibrate: vehicle -> {args.output}", file=sys.stderr)
    return 0
