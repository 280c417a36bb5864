"""``hcobs design`` and ``hcobs report observability``."""

from __future__ import annotations

from ._common import emit, parse_float_list, to_json

ORDER = 10


def _add_model_options(parser, *, sensors_default: str | None):
    if sensors_default is None:
        parser.add_argument("--sensors", required=True,
                            help="channels, e.g. acc,gyro,disp,angle or acc@0.43,acc@2.47,gyro")
    else:
        parser.add_argument("--sensors", default=sensors_default,
                            help="channels whose subsets are tabulated "
                                 f"(default {sensors_default})")
    parser.add_argument("--location", type=str, default="1.8", metavar="M",
                        help="default phone location, m behind the front axle (default 1.8)")
    parser.add_argument("--vehicle", default="table3",
                        help="table3, table6 or a vehicle TOML file (default table3)")
    parser.add_argument("--model", choices=("12", "10"), default="12",
                        help="augmented model: 12 states (default) or 10")
    parser.add_argument("-o", "--output", default=None, help="write to this file (default stdout)")


def _location(text: str) -> float:
    from .._validation import check_finite

    return check_finite("--location (m)", text)


def _design(args) -> int:
    from ..report.design import design_report
    from ..report.render import render_design
    from ..vehicle import load_vehicle

    vehicle = load_vehicle(args.vehicle)
    speeds = parse_float_list("--speeds-kmh", args.speeds_kmh)
    report = design_report(vehicle, args.sensors, location_m=_location(args.location),
                           n_states=int(args.model), speeds_kmh=speeds)
    if args.format == "json":
        text = to_json(report)
    else:
        text = render_design(report, markdown=args.format == "md")
    emit(text, args.output)
    return 0


def _report_observability(args) -> int:
    from ..report.design import observability_table
    from ..report.render import render_observability_table
    from ..vehicle import load_vehicle

    vehicle = load_vehicle(args.vehicle)
    table = observability_table(vehicle, args.sensors, location_m=_location(args.location),
                                n_states=int(args.model))
    if args.format == "json":
        text = to_json(table)
    else:
        text = render_observability_table(table, markdown=args.format == "md")
    emit(text, args.output)
    return 0


def register(subparsers) -> None:
    design = subparsers.add_parser(
        "design", help="design report of a phone sensor set",
        description="Design report of a sensor set: the vehicle and its modes, whether the road "
                    "profile is observable (and what to add if not), and the band of spatial "
                    "frequencies the estimate can hold at each speed (Table 7).")
    _add_model_options(design, sensors_default=None)
    design.add_argument("--speeds-kmh", default="10,30,50,70,100,130",
                        help="speeds for the spatial band, km/h (default 10,30,50,70,100,130)")
    design.add_argument("--format", choices=("text", "json", "md"), default="text")
    design.set_defaults(func=_design)

    report = subparsers.add_parser("report", help="analysis reports (observability, ...)")
    kinds = report.add_subparsers(dest="report", metavar="REPORT", parser_class=type(report))
    kinds.required = True
    report.kinds = kinds  # other command modules add their reports here (report_sensitivity)
    obs = kinds.add_parser(
        "observability", help="Table 2 of the paper for every subset of the channels",
        description="Rank of the augmented model for every non-empty subset of the channels.")
    _add_model_options(obs, sensors_default="acc,gyro,vel,disp,angle")
    obs.add_argument("--format", choices=("text", "json", "md"), default="text")
    obs.set_defaults(func=_report_observability)
