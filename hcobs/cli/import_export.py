"""``hcobs import``: a phone app's export -> an hcobs recording CSV of the car body.

The module is ``import_export`` because ``import`` is a Python keyword. The export is
read by content (:func:`hcobs.phone.detect.read_export`), converted
(:func:`hcobs.phone.convert.to_recording`: clocks merged, mount aligned, segments,
quality warnings) and written atomically; the report (text or the JSON of
``docs/json.md``) goes to stdout, the stages of a long export to stderr (unless
``--quiet``). Warnings never fail the import; bad input is exit 2
with one line.
"""

from __future__ import annotations

import sys

#: The ``--app`` choices: detection by content, then each app's id.
APP_CHOICES = (
    "auto",
    "sensor-logger",
    "phyphox",
    "sensorlog",
    "androsensor",
    "physics-toolbox",
    "csv",
)


def _angle(piece: dict, name: str) -> str:
    """``"roll 1.20 ± 0.29°"``: the angle with its uncertainty where the mount has one."""
    spread = piece.get("uncertainty_deg")
    text = f"{name} {piece[name + '_deg']:.2f}"
    return text + (f" ± {spread[name]:.3g}°" if spread else "°")


def _mount_text(mount: dict) -> list[str]:
    lines = []
    for piece in mount["pieces"]:
        span = ""
        if len(mount["pieces"]) > 1:
            span = f" ({piece['start_s']:.1f}-{piece['end_s']:.1f} s)"
        angles = ", ".join(_angle(piece, name) for name in ("roll", "pitch", "yaw"))
        lines.append(f"  mount ({piece['source']}){span}: {angles}")
    return lines


def import_text(report: dict) -> str:
    """The text report of ``hcobs import`` from :meth:`Conversion.as_dict`'s data."""
    speed = report["quality"]["speed"]
    lines = [
        f"hcobs import: {report['source']} ({report['app']}, {report['platform']})",
        f"  {report['n_samples']} samples at {report['sample_rate_hz']:g} Hz, "
        f"{report['duration_s']:.1f} s; speed ({speed['source']}) {speed['min_kmh']:.1f}-"
        f"{speed['max_kmh']:.1f} km/h, mean {speed['mean_kmh']:.1f}",
        *_mount_text(report["mount"]),
        f"  {len(report['segments'])} moving segment(s):",
    ]
    for segment in report["segments"]:
        lines.append(
            f"    {segment['start_s']:.1f}-{segment['end_s']:.1f} s at "
            f"{segment['mean_speed_kmh']:.1f} km/h, ends: {segment['split_after']}"
            + ("" if segment["usable"] else f"; not estimated ({segment['problem']})")
        )
    warnings = report["quality"]["warnings"]
    lines.append(f"  {len(warnings)} warning(s)" + (":" if warnings else ""))
    lines += [f"    {w['code']}: {w['message']}" for w in warnings]
    return "\n".join(lines) + "\n"


def _import(args) -> int:
    import time

    from hcobs._validation import InputError
    from hcobs.cli._common import check_output_path, emit, stage_progress, to_json
    from hcobs.phone.convert import to_recording
    from hcobs.phone.detect import read_export
    from hcobs.recordings.recording import write_recording

    if args.output == "-":
        raise InputError("-o/--output must be a file path (the report goes to stdout), got '-'")
    check_output_path("-o/--output", args.output)
    started_s = time.monotonic()
    mount = None
    if args.mount is not None:
        from hcobs.phone.mount import parse_mount

        mount = parse_mount(args.mount)
    export = read_export(args.export, app=args.app, columns=args.columns)
    samples = export.acc.n_samples
    names = ("read", f"convert ({samples} samples)", "write")
    stages = stage_progress("import", names, samples=samples, quiet=args.quiet, started_s=started_s)
    stages.start(names[1])
    conversion = to_recording(export, mount=mount, speed_kmh=args.speed_kmh)
    stages.start("write")
    write_recording(args.output, conversion.recording)
    stages.close()
    report = conversion.as_dict()
    emit(to_json(report) if args.format == "json" else import_text(report), None)
    if args.format == "text" and not args.quiet:
        print(f"hcobs import: wrote {args.output}", file=sys.stderr)
    return 0


def add_drive_input(p) -> None:
    """The positional ``recording`` (an hcobs recording or any export), the export options
    (:func:`add_export_options`) and ``--vehicle``: the input of the commands that
    estimate from one drive (``hcobs estimate``, ``hcobs tune-noise``)."""
    p.add_argument(
        "recording",
        help="recording CSV (t_s,acc_mps2,gyro_radps,speed_mps) or a phone export (zip, "
        "folder or file)",
    )
    add_export_options(p)
    p.add_argument(
        "--vehicle", default="table3", help="preset (table3, table6, ...) or a vehicle TOML file"
    )


def add_export_options(p) -> None:
    """``--app``, ``--columns``, ``--mount``, ``--speed-kmh``: how a phone export is read.

    The one home of these options: ``hcobs import``, ``hcobs estimate`` and ``hcobs
    calibrate`` (which take an export directly) all add them from here.
    """
    p.add_argument(
        "--app",
        choices=APP_CHOICES,
        default="auto",
        help="the app that wrote the export (auto: detected by content)",
    )
    p.add_argument(
        "--columns",
        default=None,
        metavar="MAPPING",
        help="a generic CSV's column mapping (implies --app csv), e.g. "
        "time=t,acc=ax,ay,az,gyro=gx,gy,gz",
    )
    p.add_argument(
        "--mount",
        default=None,
        metavar="ROLL,PITCH,YAW",
        help="the phone's mount in degrees, phone to vehicle (default: estimated); a negative "
        "first angle needs the = form: --mount=-90,0,-90",
    )
    p.add_argument(
        "--speed-kmh",
        type=float,
        default=None,
        help="a constant speed, km/h, for an export without GPS (overrides the GPS)",
    )


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "import",
        help="convert a phone app's export to a recording CSV",
        description="Read a phone export (Sensor Logger, phyphox, SensorLog, AndroSensor, "
        "Physics Toolbox, or a CSV with --columns), detected by content; merge the sensor "
        "clocks onto one grid, align the phone to the car (ISO 8855: x forward, y left, z up), "
        "and write the car body's vertical acceleration, pitch rate and GPS as a recording CSV. "
        "Quality warnings are reported, never fatal.",
    )
    p.add_argument("export", help="the export: a zip, a folder or a file")
    p.add_argument("-o", "--output", required=True, metavar="CSV", help="recording CSV to write")
    add_export_options(p)
    p.add_argument("--format", choices=("text", "json"), default="text")
    p.add_argument(
        "--quiet",
        action="store_true",
        help="no progress on stderr (the stages of 100 000 samples or more; the wrote line)",
    )
    p.set_defaults(func=_import)
