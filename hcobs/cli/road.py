"""``hcobs road generate|hump|psd``: ISO 8608 roads, humps and profile spectra."""

from __future__ import annotations

import sys

from hcobs.constants import HUMP_HEIGHT_M, HUMP_LENGTH_M

_PLOT_TYPES = ("png", "pdf", "svg", "jpg", "jpeg", "tif", "tiff", "webp", "eps")


def add_input_options(parser) -> None:
    """Options shared by commands that read a profile file."""
    parser.add_argument("file", metavar="FILE", help="profile file (.csv, .txt, .erd)")
    parser.add_argument(
        "--input-format",
        choices=("csv", "text", "erd"),
        default=None,
        help="profile file format (default: from the extension)",
    )
    parser.add_argument(
        "--distance-unit",
        default=None,
        help="distance unit if the file does not state it (m, ft, ...)",
    )
    parser.add_argument(
        "--elevation-unit",
        default=None,
        help="elevation unit if the file does not state it (m, mm, in, ...)",
    )


def read_input(args):
    """Read the profile named by :func:`add_input_options`."""
    from hcobs.roads.files import read_profile

    return read_profile(
        args.file,
        format=args.input_format,
        distance_unit=args.distance_unit,
        elevation_unit=args.elevation_unit,
    )


def _write_or_print(profile, args, title: str) -> str:
    from hcobs.roads.files import format_profile, write_profile

    if args.output in (None, "-"):
        fmt = args.format or "csv"
        sys.stdout.write(format_profile(profile, format=fmt, title=title))
        return "stdout"
    write_profile(args.output, profile, format=args.format, title=title)
    return args.output


def _generate(args) -> int:
    from hcobs._validation import InputError
    from hcobs.roads.iso8608 import generate_iso8608

    if args.road_class is not None and args.gd_n0_m3 is not None:
        raise InputError("give --class or --gd-n0-m3, not both")
    if args.output not in (None, "-"):
        from hcobs.roads.files import profile_format

        profile_format(args.output, args.format)  # fail before generating
    lo = (
        None
        if args.longest_wavelength_m is None
        else 1.0 / _positive("--longest-wavelength-m", args.longest_wavelength_m)
    )
    hi = (
        None
        if args.shortest_wavelength_m is None
        else 1.0 / _positive("--shortest-wavelength-m", args.shortest_wavelength_m)
    )
    road = generate_iso8608(
        length_m=args.length_m,
        dx_m=args.dx_m,
        road_class=args.road_class,
        gd_n0_m3=args.gd_n0_m3,
        waviness=args.waviness,
        min_wavenumber_cycle_per_m=lo,
        max_wavenumber_cycle_per_m=hi,
        seed=args.seed,
        start_m=args.start_m,
    )
    where = _write_or_print(road.profile, args, road.describe())
    print(f"hcobs road generate: {road.describe()} -> {where}", file=sys.stderr)
    return 0


def _positive(name, value):
    from hcobs._validation import check_positive

    return check_positive(name, value)


def _hump(args) -> int:
    from hcobs.roads.humps import add_hump, hump

    if args.output not in (None, "-"):
        from hcobs.roads.files import profile_format

        profile_format(args.output, args.format)
    if args.on is not None:
        from hcobs.roads.files import read_profile

        base = read_profile(
            args.on, distance_unit=args.distance_unit, elevation_unit=args.elevation_unit
        )
        profile = add_hump(
            base,
            start_m=args.start_m,
            shape=args.shape,
            length_m=args.length_m,
            height_m=args.height_m,
            ramp_length_m=args.ramp_length_m,
        )
        road = f"on {args.on}"
    else:
        profile = hump(
            shape=args.shape,
            length_m=args.length_m,
            height_m=args.height_m,
            start_m=args.start_m,
            road_length_m=args.road_length_m,
            dx_m=args.dx_m,
            ramp_length_m=args.ramp_length_m,
        )
        road = f"flat road of {profile.length_m:g} m every {args.dx_m:g} m"
    title = (
        f"{args.shape} hump {args.length_m:g} m long, {args.height_m:g} m high at "
        f"{args.start_m:g} m, {road}"
    )
    where = _write_or_print(profile, args, title)
    print(f"hcobs road hump: {title} -> {where}", file=sys.stderr)
    return 0


def _psd(args) -> int:
    from hcobs._validation import InputError
    from hcobs.cli._common import emit, parse_float_list, to_json

    if args.plot is not None:
        suffix = args.plot.rsplit(".", 1)[-1].lower() if "." in args.plot else ""
        if suffix not in _PLOT_TYPES:
            raise InputError(
                f"--plot must end in one of .{', .'.join(_PLOT_TYPES)}, got {args.plot!r}"
            )
    band = parse_float_list("--fit-band", args.fit_band)
    if len(band) != 2:
        raise InputError(f"--fit-band must be two numbers LOW,HIGH, got {args.fit_band!r}")
    from hcobs.roads.psd import plot_psd, profile_psd

    profile = read_input(args)
    if not profile.is_uniform:
        if args.resample_dx_m is None:
            raise InputError(
                f"{args.file} is irregularly spaced: pass --resample-dx-m to interpolate it "
                "linearly onto a uniform grid"
            )
        profile = profile.resample(args.resample_dx_m, method="linear")
    elif args.resample_dx_m is not None:
        profile = profile.resample(args.resample_dx_m, method="linear")
    result = profile_psd(profile, segment_length_m=args.segment_length_m, fit_band_cycle_per_m=band)
    if args.format == "json":
        text = to_json(
            {
                "gd_n0_m3": result.gd_n0_m3,
                "n0_cycle_per_m": result.n0_cycle_per_m,
                "waviness": result.waviness,
                "fitted_waviness": result.fitted_waviness,
                "road_class": result.road_class,
                "fit_band_cycle_per_m": list(result.fit_band_cycle_per_m),
                "n_fit_bins": result.n_fit_bins,
                "welch": {
                    "segment_length_m": result.segment_length_m,
                    "n_segments": result.n_segments,
                    "overlap": result.overlap,
                    "window": result.window,
                    "detrend": "linear",
                    "scaling": "one-sided density, m^3",
                },
                "wavenumber_cycle_per_m": result.wavenumber_cycle_per_m.tolist(),
                "psd_m3": result.psd_m3.tolist(),
            }
        )
    else:
        text = f"{args.file}: {result.describe()}"
    if args.plot is not None:
        from hcobs._files import atomic_write

        ax = plot_psd(result, title=f"PSD of {args.file}")
        with atomic_write(args.plot, "wb") as handle:
            ax.figure.savefig(handle, format=args.plot.rsplit(".", 1)[-1].lower(), dpi=120)
    emit(text, args.output)
    return 0


def register(subparsers) -> None:
    road = subparsers.add_parser(
        "road", help="ISO 8608 roads, humps, profile PSD", description=__doc__
    )
    sub = road.add_subparsers(dest="road_command", metavar="SUBCOMMAND", parser_class=type(road))
    sub.required = True

    gen = sub.add_parser(
        "generate",
        help="random ISO 8608 road profile (Eq. 53-54)",
        description="Generate a random ISO 8608 road profile; the class used is printed on stderr.",
    )
    gen.add_argument("--class", dest="road_class", default=None, help="ISO class A-H (default C)")
    gen.add_argument("--gd-n0-m3", type=float, default=None, help="custom Gd(n0), m^3")
    gen.add_argument("--waviness", type=float, default=2.0, help="exponent w (default 2)")
    gen.add_argument("--length-m", type=float, default=500.0, help="road length, m (default 500)")
    gen.add_argument("--dx-m", type=float, default=0.05, help="spacing, m (default 0.05)")
    gen.add_argument("--start-m", type=float, default=0.0, help="first distance, m")
    gen.add_argument("--seed", type=int, default=None, help="seed (default: fresh, printed)")
    gen.add_argument(
        "--longest-wavelength-m", type=float, default=None, help="band limit: longest wavelength"
    )
    gen.add_argument(
        "--shortest-wavelength-m", type=float, default=None, help="band limit: shortest wavelength"
    )
    gen.add_argument("--format", choices=("csv", "text", "erd"), default=None)
    gen.add_argument("-o", "--output", default=None, help="output file (.csv, .txt, .erd)")
    gen.set_defaults(func=_generate)

    hmp = sub.add_parser(
        "hump",
        help="a hump on a flat or rough road",
        description="A hump (half-sine, trapezoid or circular segment) on a flat or given road.",
    )
    hmp.add_argument("--shape", choices=("half-sine", "trapezoid", "circular"), default="half-sine")
    hmp.add_argument(
        "--length-m", type=float, default=HUMP_LENGTH_M, help=f"hump length, m ({HUMP_LENGTH_M})"
    )
    hmp.add_argument(
        "--height-m", type=float, default=HUMP_HEIGHT_M, help=f"hump height, m ({HUMP_HEIGHT_M})"
    )
    hmp.add_argument("--start-m", type=float, default=5.0, help="hump start, m (5)")
    hmp.add_argument("--ramp-length-m", type=float, default=None, help="trapezoid ramp, m")
    hmp.add_argument("--road-length-m", type=float, default=None, help="flat road length, m")
    hmp.add_argument("--dx-m", type=float, default=0.01, help="flat road spacing, m (0.01)")
    hmp.add_argument("--on", default=None, metavar="FILE", help="place the hump on this profile")
    hmp.add_argument("--distance-unit", default=None, help="units of --on if not stated")
    hmp.add_argument("--elevation-unit", default=None, help="units of --on if not stated")
    hmp.add_argument("--format", choices=("csv", "text", "erd"), default=None)
    hmp.add_argument("-o", "--output", default=None, help="output file (.csv, .txt, .erd)")
    hmp.set_defaults(func=_hump)

    psd = sub.add_parser(
        "psd",
        help="profile PSD, fitted Gd(n0) and ISO class",
        description="One-sided displacement PSD (Welch), fitted Gd(n0) (w = 2) and ISO class.",
    )
    add_input_options(psd)
    psd.add_argument("--segment-length-m", type=float, default=None, help="Welch segment, m")
    psd.add_argument(
        "--fit-band", default="0.011,2.83", help="fit band LOW,HIGH in cycle/m (0.011,2.83)"
    )
    psd.add_argument("--resample-dx-m", type=float, default=None, help="resample linearly, m")
    psd.add_argument("--plot", default=None, help="also draw the PSD and ISO bands (.png, ...)")
    psd.add_argument("--format", choices=("text", "json"), default="text")
    psd.add_argument("-o", "--output", default=None, help="report file (default stdout)")
    psd.set_defaults(func=_psd)
