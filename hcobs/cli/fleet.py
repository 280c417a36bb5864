"""``hcobs fleet``: many drives of one road -> one roughness map, on ``dask.distributed``.

Each input (an hcobs recording CSV or any phone export ``hcobs import`` reads) is a
task on a local cluster of worker processes (``--workers N``, default the usable
cores) or on a running scheduler (``--scheduler tcp://…``); then the drives are
aligned and fused (:func:`hcobs.fleet.run.run_fleet`) and OUTDIR (created if absent)
gets ``segments.csv``, ``profile.csv``, ``drives.csv``, ``segments.geojson`` and
``map.html`` (:mod:`hcobs.fleet.outputs`), plus the cache of the drives in
``OUTDIR/.cache`` that a rerun reuses. A drive that fails is reported and the rest
go on. Exit status 0 when at least one drive was fused, 2 when none was (one line on
stderr; nothing in OUTDIR is replaced).
"""

from __future__ import annotations

import sys


def _check(args) -> None:
    from hcobs._validation import InputError
    from hcobs.cli._common import positive_length

    positive_length("--segment-m", args.segment_m)
    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers must be a positive integer, got {args.workers}")
    if args.samples < 0:
        raise InputError(f"--samples must be a non-negative integer, got {args.samples}")
    if args.mount is not None:
        from hcobs.phone.mount import parse_mount

        parse_mount(args.mount)  # a bad mount is one error, not one per drive


def summary(run, args) -> dict:
    """The JSON summary of a FleetRun (``docs/json.md`` style: plain data, no NaN)."""
    import math

    from hcobs.fleet.outputs import drive_rows

    rows = drive_rows(run)
    for row in rows:
        for name, value in row.items():
            if isinstance(value, float) and not math.isfinite(value):
                row[name] = None
    statuses = [row["status"] for row in rows]
    n_segments = 0 if run.result is None else run.result.n_segments
    return {
        "outdir": args.output,
        "engine": run.engine,
        "n_inputs": len(rows),
        "n_fused": run.n_fused,
        "n_rejected": statuses.count("rejected"),
        "n_failed": statuses.count("failed"),
        "segment_m": args.segment_m,
        "n_segments": n_segments,
        "cache": {"hits": run.cache_hits, "misses": run.cache_misses},
        "timing": {name: round(value, 4) for name, value in run.timing.items()},
        "drives": rows,
        "outputs": list(run.outputs),
    }


def fleet_text(report: dict) -> str:
    """The text report of ``hcobs fleet`` from :func:`summary`'s data."""
    timing = report["timing"]
    cache = report["cache"]
    lines = [
        f"hcobs fleet: {report['n_fused']} of {report['n_inputs']} drive(s) fused into "
        f"{report['n_segments']} segment(s) of {report['segment_m']:g} m ({report['engine']}; "
        f"cache {cache['hits']} hit(s), {cache['misses']} computed)",
        f"  timing: setup {timing['setup_s']:.2f} s, drives {timing['drives_s']:.2f} s, "
        f"fusion {timing['fusion_s']:.2f} s",
    ]
    for row in report["drives"]:
        if row["status"] != "ok":
            lines.append(f"  {row['status']}: {row['file']}: {row['reason']}")
    return "\n".join(lines) + "\n"


def _none_fused(report: dict) -> str:
    """The one line of a run that fused nothing."""
    first = next((r for r in report["drives"] if r["status"] != "ok"), None)
    why = f"; {first['file']}: {first['reason']}" if first is not None else ""
    return (
        f"hcobs fleet: error: no drive fused ({report['n_failed']} failed, "
        f"{report['n_rejected']} rejected of {report['n_inputs']}){why}"
    )


def _fleet(args) -> int:
    from hcobs.cli._common import emit, location_option, to_json
    from hcobs.fleet.run import run_fleet
    from hcobs.vehicles import load_vehicle

    _check(args)
    vehicle = load_vehicle(args.vehicle)
    location = location_option(vehicle, args.location)
    run = run_fleet(
        args.inputs,
        vehicle,
        location,
        args.output,
        segment_m=args.segment_m,
        workers=args.workers,
        scheduler=args.scheduler,
        route=args.route,
        app=args.app,
        columns=args.columns,
        mount=args.mount,
        speed_kmh=args.speed_kmh,
        posterior_samples=args.samples,
        cache=not args.no_cache,
        progress=not args.quiet,
        dashboard_address=":0" if args.dashboard else None,
        map_tiles=args.map_tiles,
    )
    report = summary(run, args)
    emit(to_json(report) if args.format == "json" else fleet_text(report), None)
    if run.n_fused == 0:
        print(_none_fused(report), file=sys.stderr)
        return 2
    if args.format == "text" and not args.quiet:
        for written in run.outputs:
            print(f"hcobs fleet: wrote {written}", file=sys.stderr)
    return 0


def _add_engine_options(p) -> None:
    engine = p.add_mutually_exclusive_group()
    engine.add_argument(
        "--workers",
        type=int,
        default=None,
        help="worker processes of the local cluster (default: the usable cores, at most one "
        "per drive)",
    )
    engine.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="run on a running dask scheduler (tcp://host:port) instead of a local cluster",
    )
    p.add_argument(
        "--dashboard",
        action="store_true",
        help="start the local cluster's dashboard on a free port (needs bokeh; default off)",
    )


def register(subparsers) -> None:
    from hcobs.cli.import_export import add_export_options

    # the pipeline's options module, not hcobs.fleet: building the parser must not import
    # the fleet's modules (the fleet's default number of draws is this one)
    from hcobs.pipeline.options import INTERVAL_DRAWS as DEFAULT_POSTERIOR_SAMPLES

    p = subparsers.add_parser(
        "fleet",
        help="fuse many drives of one road into one roughness map (dask.distributed)",
        description="Estimate each drive as a task on dask.distributed (a local cluster of "
        "worker processes, or a scheduler), align the drives (GPS, then cross-correlation of "
        "the profiles), fuse them, and write the segments' IRI with 95 % intervals, the "
        "fused profile, the drives' table, GeoJSON and an offline HTML map to OUTDIR.",
    )
    p.add_argument(
        "inputs",
        nargs="+",
        metavar="EXPORT_OR_RECORDING",
        help="the drives: recording CSVs or phone exports (zip, folder or file)",
    )
    p.add_argument("-o", "--output", required=True, metavar="OUTDIR", help="output folder")
    p.add_argument(
        "--vehicle", required=True, help="preset (table3, table6, ...) or a vehicle TOML file"
    )
    p.add_argument("--location", default=None, help="phone location, m behind the front axle (1.8)")
    add_export_options(p)
    p.add_argument("--segment-m", type=float, default=100.0, help="IRI segment length (100)")
    p.add_argument(
        "--route", default=None, metavar="FILE", help="reference route: GeoJSON or CSV positions"
    )
    p.add_argument(
        "--samples",
        type=int,
        default=DEFAULT_POSTERIOR_SAMPLES,
        help=f"posterior sample profiles per drive ({DEFAULT_POSTERIOR_SAMPLES})",
    )
    _add_engine_options(p)
    p.add_argument("--no-cache", action="store_true", help="neither read nor fill OUTDIR/.cache")
    p.add_argument(
        "--map-tiles",
        default=None,
        metavar="URL",
        help="tile URL template ({z}/{x}/{y}) drawn under map.html's track (default none: "
        "the page works offline)",
    )
    p.add_argument("--format", choices=("text", "json"), default="text")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr, no wrote lines")
    p.set_defaults(func=_fleet)
