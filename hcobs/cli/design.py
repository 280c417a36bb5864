"""``hcobs design`` and ``hcobs report observability``."""

from __future__ import annotations

from hcobs.cli._common import location_option, model_option, parse_float_list, to_json
from hcobs.constants import DEFAULT_SPEEDS_KMH

#: The default speeds as the option writes them (10,30,...).
_SPEEDS_TEXT = ",".join(f"{v:g}" for v in DEFAULT_SPEEDS_KMH)


def _add_model_options(parser, *, sensors_required: bool):
    if sensors_required:
        parser.add_argument(
            "--sensors",
            default=None,
            help="channels, e.g. acc,gyro,disp,angle or acc@0.43,acc@2.47,gyro (acc,disp for a "
            "quarter-car); required unless --place or --place-phones",
        )
    else:
        parser.add_argument(
            "--sensors",
            default=None,
            help="channels whose subsets are tabulated (default every channel the vehicle "
            "has: acc,gyro,vel,disp,angle for a half-car, acc,vel,disp for a quarter-car)",
        )
    parser.add_argument(
        "--location",
        type=str,
        default=None,
        metavar="M",
        help="default phone location, m behind the front axle (default 1.8; not for a body "
        "that does not pitch, such as the quarter-car's)",
    )
    parser.add_argument(
        "--vehicle",
        default="table3",
        help="table3, table6, golden-car or a vehicle TOML file (default table3)",
    )
    parser.add_argument(
        "--model",
        default=None,
        metavar="N",
        help="augmented model size: with the road-rate states (default; 12 for a half-car, "
        "6 for a quarter-car) or without them (10, 5)",
    )
    parser.add_argument(
        "-o",
        "--output",
        default=None,
        help="a file, or a folder to write the report (and its figures) into (default stdout)",
    )


def _destination(output: str | None, stem: str, extension: str):
    """(file, folder) for -o: a path with a suffix is a file; otherwise a folder to write into."""
    from pathlib import Path

    from hcobs._validation import InputError
    from hcobs.cli._common import check_output_path

    if output in (None, "-"):
        return None, None
    path = Path(output)
    if path.is_dir() or not path.suffix:
        if path.exists() and not path.is_dir():
            raise InputError(
                f"-o/--output must be a folder or a file with a suffix, got {output!r}"
            )
        if not (path.parent if str(path.parent) else Path(".")).is_dir():
            raise InputError(f"-o/--output: the folder {str(path.parent)!r} does not exist")
        return path / f"{stem}.{extension}", path
    check_output_path("-o/--output", output)
    return path, None


def _write(text: str, figures: dict, file, folder, stem: str) -> None:
    from hcobs._files import atomic_write, write_text_atomic
    from hcobs.cli._common import emit

    if file is None:
        emit(text, None)
        return
    if folder is not None:
        folder.mkdir(exist_ok=True)
        for name, png in figures.items():
            with atomic_write(folder / f"{stem}_{name}.png", "wb") as handle:
                handle.write(png)
    write_text_atomic(file, text)


_EXTENSION = {"text": "txt", "json": "json", "md": "md", "html": "html"}


def _design(args) -> int:
    from hcobs._validation import InputError
    from hcobs.report.design import design_report, estimation_accuracy
    from hcobs.report.render import (
        design_blocks,
        design_figures,
        render_accuracy,
        render_blocks_markdown,
        render_design,
        render_design_html,
    )
    from hcobs.vehicles import load_vehicle

    if args.place is not None or args.place_phones is not None:
        return _placement(args)
    for option, value in (("--candidates", args.candidates), ("--locations", args.locations)):
        if value is not None:
            raise InputError(f"{option} goes with --place or --place-phones, which were not given")
    if args.sensors is None:
        raise InputError("--sensors is required (or --place K / --place-phones N)")
    file, folder = _destination(args.output, "design", _EXTENSION[args.format])
    vehicle = load_vehicle(args.vehicle)
    speeds = parse_float_list("--speeds-kmh", args.speeds_kmh)
    location = location_option(vehicle, args.location)
    n_states = model_option(vehicle, args.model)
    report = design_report(
        vehicle, args.sensors, location_m=location, n_states=n_states, speeds_kmh=speeds
    )
    accuracy = None
    if (args.accuracy or args.format == "html") and report["observability"]["observable"]:
        accuracy = estimation_accuracy(
            vehicle,
            args.sensors,
            location_m=location,
            speeds_kmh=speeds,
            road_class=args.road_class,
        )
    figures = {}
    if args.format == "json":
        if accuracy is not None:
            report["estimation_accuracy"] = {k: v for k, v in accuracy.items() if k != "curves"}
        text = to_json(report)
    elif args.format == "html":
        text = render_design_html(report, accuracy)
    elif args.format == "md" and folder is not None:
        figures = design_figures(report, accuracy)
        text = render_blocks_markdown(
            design_blocks(report, accuracy), {name: f"design_{name}.png" for name in figures}
        )
    else:
        text = render_design(report, markdown=args.format == "md")
        if accuracy is not None:
            text += "\n" + render_accuracy(accuracy, markdown=args.format == "md")
    _write(text, figures, file, folder, "design")
    return 0


def _count(option: str, text: str) -> int:
    """A whole number >= 1 of an option, or one line naming it."""
    from hcobs._validation import InputError

    try:
        count = int(text)
    except ValueError:
        count = 0
    if count < 1:
        raise InputError(f"{option} must be a whole number >= 1, got {text!r}")
    return count


def _placement_request(args):
    """(what, count, candidates) of --place K --candidates LIST or --place-phones N --locations."""
    from hcobs._validation import InputError

    if args.place is not None and args.place_phones is not None:
        raise InputError("--place and --place-phones are alternatives: give one of them")
    if args.sensors is not None:
        raise InputError("--sensors does not go with --place or --place-phones (they choose it)")
    if args.model is not None:
        raise InputError("--model does not go with --place: placement uses the default model")
    if args.format not in ("text", "json"):
        raise InputError(f"--format must be text or json with placement, got {args.format!r}")
    if args.place is not None:
        if args.candidates is None or args.locations is not None:
            raise InputError("--place K needs --candidates LIST (and no --locations)")
        return "channels", _count("--place", args.place), args.candidates
    if args.locations is None or args.candidates is not None:
        raise InputError("--place-phones N needs --locations A:B:STEP (and no --candidates)")
    return "phones", _count("--place-phones", args.place_phones), args.locations


def _placement(args) -> int:
    from hcobs._validation import InputError
    from hcobs.report.placement import (
        parse_locations,
        place_phones,
        place_sensors,
        render_placement,
    )
    from hcobs.vehicles import load_vehicle

    what, count, candidates = _placement_request(args)
    file, folder = _destination(args.output, "placement", _EXTENSION[args.format])
    vehicle = load_vehicle(args.vehicle)
    options = {
        "speeds_kmh": parse_float_list("--speeds-kmh", args.speeds_kmh),
        "road_class": args.road_class,
        "method": args.place_method,
    }
    if what == "channels":
        location = location_option(vehicle, args.location)
        result = place_sensors(vehicle, count, candidates, location_m=location, **options)
    else:
        if args.location is not None:
            raise InputError("--location does not go with --place-phones (--locations does)")
        locations = parse_locations(candidates)
        result = place_phones(vehicle, count, locations, **options)
    text = to_json({"placement": result}) if args.format == "json" else render_placement(result)
    _write(text, {}, file, folder, "placement")
    return 0


def _add_placement_options(design) -> None:
    group = design.add_argument_group(
        "sensor placement",
        "choose the channels (or phone locations) that minimise the stationary smoothed "
        "variance of the profile, sigma^2(front) + sigma^2(rear), mean over --speeds-kmh",
    )
    group.add_argument("--place", default=None, metavar="K", help="choose K of --candidates")
    group.add_argument(
        "--candidates",
        default=None,
        metavar="LIST",
        help="candidate channels, e.g. acc@0.4,acc@1.8,gyro,disp@2.6,angle",
    )
    group.add_argument(
        "--place-phones",
        default=None,
        metavar="N",
        help="choose the locations of N phones (each acc, gyro, disp, angle) among --locations",
    )
    group.add_argument(
        "--locations",
        default=None,
        metavar="A:B:STEP",
        help="candidate phone locations, m behind the front axle, e.g. 0:2.8:0.2",
    )
    group.add_argument(
        "--place-method",
        choices=("auto", "exhaustive", "relaxation"),
        default="auto",
        help="auto (default): every set of K when there are at most 2000, else a convex "
        "relaxation with rounding and swap search",
    )


def _report_observability(args) -> int:
    from hcobs.report.design import observability_table, observability_vs_location
    from hcobs.report.render import (
        observability_blocks,
        observability_figures,
        render_blocks_markdown,
        render_observability_html,
        render_observability_table,
    )
    from hcobs.vehicles import load_vehicle

    file, folder = _destination(args.output, "observability", _EXTENSION[args.format])
    vehicle = load_vehicle(args.vehicle)
    location = location_option(vehicle, args.location)
    n_states = model_option(vehicle, args.model)
    table = observability_table(vehicle, args.sensors, location_m=location, n_states=n_states)
    # The study along the body applies where the location matters: a body that pitches.
    wants_study = args.format == "html" or (args.format == "md" and folder is not None)
    study = (
        observability_vs_location(vehicle, n_states=n_states)
        if wants_study and vehicle.has_pitch
        else None
    )
    figures = {}
    if args.format == "json":
        text = to_json(table)
    elif args.format == "html":
        text = render_observability_html(table, study)
    elif args.format == "md" and folder is not None:
        figures = observability_figures(study)
        text = render_blocks_markdown(
            observability_blocks(table, study),
            {name: f"observability_{name}.png" for name in figures},
        )
    else:
        text = render_observability_table(table, markdown=args.format == "md")
    _write(text, figures, file, folder, "observability")
    return 0


def register(subparsers) -> None:
    design = subparsers.add_parser(
        "design",
        help="design report of a phone sensor set",
        description="Design report of a sensor set: the vehicle and its modes, whether the road "
        "profile is observable (and what to add if not), and the band of spatial "
        "frequencies the estimate can hold at each speed (Table 7). With --place or --place-phones "
        "it chooses the sensor set instead.",
    )
    _add_model_options(design, sensors_required=True)
    design.add_argument(
        "--speeds-kmh",
        default=_SPEEDS_TEXT,
        help=f"speeds for the spatial band, km/h (default {_SPEEDS_TEXT}); with --place or "
        "--place-phones, the placement objective is the mean over them",
    )
    design.add_argument("--format", choices=("text", "json", "md", "html"), default="text")
    design.add_argument(
        "--accuracy",
        action="store_true",
        help="add the steady-state estimation accuracy and recovered band (always in html)",
    )
    design.add_argument(
        "--road-class",
        default="C",
        help="ISO 8608 class for the accuracy and the placement (default C)",
    )
    _add_placement_options(design)
    design.set_defaults(func=_design)

    report = subparsers.add_parser("report", help="analysis reports (observability, ...)")
    kinds = report.add_subparsers(dest="report", metavar="REPORT", parser_class=type(report))
    kinds.required = True
    report.kinds = kinds  # other command modules add their reports here (report_sensitivity)
    obs = kinds.add_parser(
        "observability",
        help="Table 2 of the paper for every subset of the channels",
        description="Rank of the augmented model for every non-empty subset of the channels.",
    )
    _add_model_options(obs, sensors_required=False)
    obs.add_argument("--format", choices=("text", "json", "md", "html"), default="text")
    obs.set_defaults(func=_report_observability)
