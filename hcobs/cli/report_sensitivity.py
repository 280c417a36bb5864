"""``hcobs report sensitivity``: Figs. 8–11, frequency-domain sensitivities, identifiability.

Added to the ``report`` group that :mod:`hcobs.cli.design` defines (it is registered
after it). Output: stdout, or with ``-o DIR`` the file ``DIR/sensitivity.<ext>``
(``txt``, ``json``, ``md``, ``html``), written atomically; Markdown in a folder also
writes its figures beside it as ``sensitivity_<figure>.png``. The HTML page embeds
its figures and opens offline.
"""

from __future__ import annotations

from hcobs.cli._common import parse_float_list

_EXTENSIONS = {"text": "txt", "json": "json", "md": "md", "html": "html"}


def _report_group(subparsers):
    """The sub-parsers action of the existing ``report`` command (from hcobs.cli.design)."""
    report = subparsers.choices.get("report")
    if report is None:  # pragma: no cover - design.py always defines it
        raise RuntimeError("hcobs.cli.report_sensitivity needs the 'report' command group")
    return report.kinds


def _output_folder(value):
    from pathlib import Path

    from hcobs._validation import InputError

    if value in (None, "-"):
        return None
    path = Path(value)
    if path.exists() and not path.is_dir():
        raise InputError(f"-o/--output must be a folder, got the file {value!r}")
    if not path.parent.is_dir():
        raise InputError(f"-o/--output: the folder {str(path.parent)!r} does not exist")
    return path


def _noise(text: str) -> dict:
    from hcobs._validation import InputError

    values = parse_float_list("--noise-std", text)
    if len(values) != 2 or min(values) <= 0:
        raise InputError(
            f"--noise-std must be two positive numbers ACC,GYRO (m/s^2, rad/s), got {text!r}"
        )
    return {"acc": values[0], "gyro": values[1]}


def _run(args) -> int:
    import sys

    from hcobs._files import atomic_write, write_text_atomic
    from hcobs._validation import InputError
    from hcobs.report.render_sensitivity import (
        render_sensitivity_html,
        render_sensitivity_json,
        render_sensitivity_text,
        sensitivity_figures,
    )
    from hcobs.report.sensitivity import sensitivity_report
    from hcobs.vehicles import HalfCar, load_vehicle

    folder = _output_folder(args.output)  # fail before any work
    vehicle = load_vehicle(args.vehicle)
    if not isinstance(vehicle, HalfCar):
        raise InputError(
            "--vehicle must be a half-car for the sensitivity report (Eq. 58 is written for "
            f"its parameters), got a {vehicle.model_kind}"
        )
    locations = parse_float_list("--location", args.location)
    speeds = parse_float_list("--speed-kmh", args.speed_kmh)
    noise = None if args.noise_std is None else _noise(args.noise_std)
    figures_needed = args.format == "html" or (args.format == "md" and folder is not None)
    report = sensitivity_report(
        vehicle,
        locations_m=locations,
        speeds_kmh=speeds,
        parameters=args.parameters,
        noise_std=noise,
        include_series=figures_needed,
    )
    figure_files = None
    if args.format == "json":
        text = render_sensitivity_json(report)
    elif args.format == "html":
        text = render_sensitivity_html(report, figures=sensitivity_figures(report))
    elif args.format == "md" and folder is not None:
        figures = sensitivity_figures(report)
        figure_files = {name: f"sensitivity_{name}.png" for name in figures}
        text = render_sensitivity_text(report, markdown=True, figure_files=figure_files)
    else:
        text = render_sensitivity_text(report, markdown=args.format == "md")
    if not text.endswith("\n"):
        text += "\n"
    if folder is None:
        sys.stdout.write(text)
        return 0
    folder.mkdir(exist_ok=True)
    if figure_files:
        for name, filename in figure_files.items():
            with atomic_write(folder / filename, "wb") as handle:
                handle.write(figures[name])
    write_text_atomic(folder / f"sensitivity.{_EXTENSIONS[args.format]}", text)
    return 0


def register(subparsers) -> None:
    kinds = _report_group(subparsers)
    sens = kinds.add_parser(
        "sensitivity",
        help="sensitivity of acc and gyro to the vehicle parameters (Figs. 8-11)",
        description="Relative sensitivities p dy/dp of the phone's acc (at each location) and "
        "gyro to the half-car parameters over the calibration hump drive (half-sine "
        "0.30 m x 0.05 m), from the Eq. 58 sensitivity systems: the paper's Figs. "
        "8-11, the frequency-domain sensitivities, and the identifiability table "
        "(Cramer-Rao bounds from the Fisher information, total mass known).",
    )
    sens.add_argument(
        "--vehicle", default="table3", help="table3, table6 or a vehicle TOML file (default table3)"
    )
    sens.add_argument(
        "--location",
        default="2.87,1.8,1.4",
        metavar="M[,M...]",
        help="phone locations, m behind the front axle (default 2.87,1.8,1.4)",
    )
    sens.add_argument(
        "--speed-kmh", default="10", metavar="KMH[,KMH...]", help="drive speeds, km/h (default 10)"
    )
    sens.add_argument(
        "--parameters",
        default="mH,mf,mr,cf,cr,kf,kr,ktf,ktr,Iz,Lf",
        help="parameters (default all eleven; the identifiability table needs mH, mf and mr)",
    )
    sens.add_argument(
        "--noise-std",
        default=None,
        metavar="ACC,GYRO",
        help="measurement noise per sample for the identifiability table, m/s^2 "
        "and rad/s (default 0.0125,0.00086)",
    )
    sens.add_argument("--format", choices=tuple(_EXTENSIONS), default="text")
    sens.add_argument(
        "-o",
        "--output",
        default=None,
        metavar="DIR",
        help="write DIR/sensitivity.<txt|json|md|html> (and the Markdown "
        "figures) instead of stdout",
    )
    sens.set_defaults(func=_run)
