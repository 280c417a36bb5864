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
            required=True,
            help="channels, e.g. acc,gyro,disp,angle or acc@0.43,acc@2.47,gyro (acc,disp for a "
            "quarter-car)",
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
        "frequencies the estimate can hold at each speed (Table 7).",
    )
    _add_model_options(design, sensors_required=True)
    design.add_argument(
        "--speeds-kmh",
        default=_SPEEDS_TEXT,
        help=f"speeds for the spatial band, km/h (default {_SPEEDS_TEXT})",
    )
    design.add_argument("--format", choices=("text", "json", "md", "html"), default="text")
    design.add_argument(
        "--accuracy",
        action="store_true",
        help="add the steady-state estimation accuracy and recovered band (always in html)",
    )
    design.add_argument(
        "--road-class", default="C", help="ISO 8608 class for the accuracy (default C)"
    )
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
