"""The fleet's files in OUTDIR: segments, fused profile, drives, GeoJSON and the map.

:func:`write_outputs` writes, all or none:

- ``segments.csv``: one row per fused segment, the columns of
  :data:`hcobs.fleet.fuse.SEGMENT_COLUMNS` (positions of both ends on every row);
- ``profile.csv``: the fused profile,
  ``distance_m,elevation_m,std_m,n_drives,latitude_deg,longitude_deg``
  (:meth:`hcobs.fleet.fuse.FleetResult.profile_columns`; empty fields where unknown);
- ``drives.csv``: one row per input, :data:`DRIVE_COLUMNS`: ``status`` is ``ok``
  (fused), ``rejected`` (estimated, but the alignment refused it: ``reason``) or
  ``failed`` (not estimated: ``reason``, one line);
- ``segments.geojson``: a FeatureCollection (RFC 7946: WGS 84 longitude, latitude)
  of one LineString per segment along the fused track, with the IRI, its interval,
  the number of drives and the IRI class (:func:`hcobs.fleet.map.iri_class`) as
  properties (a segment without positions has a null geometry);
- ``map.html``: :func:`hcobs.fleet.map.map_html`.

Every file goes to a temporary file first; the renames happen together at the end,
so a failure while making any of them leaves every file already in OUTDIR as it was.
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import math
from pathlib import Path

import numpy as np

from hcobs.fleet.fuse import SEGMENT_COLUMNS

__all__ = [
    "DRIVE_COLUMNS",
    "OUTPUT_FILES",
    "drive_rows",
    "segment_tracks",
    "segments_geojson",
    "write_outputs",
]

#: The columns of ``drives.csv``, in order.
DRIVE_COLUMNS = (
    "file",
    "status",
    "reason",
    "offset_m",
    "scale",
    "correlation",
    "iri_m_per_km",
    "cached",
    "warnings",
)
#: The files :func:`write_outputs` writes, in order.
OUTPUT_FILES = ("segments.csv", "profile.csv", "drives.csv", "segments.geojson", "map.html")
#: Significant digits of the numbers in the CSV files.
_DIGITS = 10
#: Spacing of the points of a segment's LineString along the fused track, m.
_TRACK_STEP_M = 5.0


def segment_tracks(result) -> list[np.ndarray]:
    """Each segment's track, ``(k, 2)`` longitude, latitude in degrees (``k = 0``: unknown).

    The fused profile's positions every :data:`_TRACK_STEP_M` within the segment and at
    both ends (interpolated linearly in distance), so a LineString follows the road's
    curves; the segment's end positions alone where the profile has none.
    """
    columns = result.segment_columns()
    profile = result.profile_columns()
    distance = profile["distance_m"]
    nan = np.full(distance.shape, np.nan)
    lat, lon = profile.get("latitude_deg", nan), profile.get("longitude_deg", nan)
    known = np.isfinite(lat) & np.isfinite(lon)
    tracks = []
    for i, (start, end) in enumerate(zip(columns["start_m"], columns["end_m"])):
        if np.count_nonzero(known) >= 2:
            at = np.unique(np.r_[start, np.arange(start, end, _TRACK_STEP_M), end])
            inside = (at >= distance[known][0]) & (at <= distance[known][-1])
            points = np.column_stack(
                [
                    np.interp(at[inside], distance[known], lon[known]),
                    np.interp(at[inside], distance[known], lat[known]),
                ]
            )
        else:
            points = np.array(
                [
                    [columns["start_longitude_deg"][i], columns["start_latitude_deg"][i]],
                    [columns["end_longitude_deg"][i], columns["end_latitude_deg"][i]],
                ]
            )
            points = points[np.all(np.isfinite(points), axis=1)]
        tracks.append(points if len(points) >= 2 else np.empty((0, 2)))
    return tracks


def _number(value: float, digits: int = _DIGITS):
    """A float for JSON: ``None`` where not finite, else rounded to ``digits`` significant."""
    if not math.isfinite(value):
        return None
    return float(f"{value:.{digits}g}")


def segments_geojson(result) -> dict:
    """The segments as a GeoJSON FeatureCollection (RFC 7946), one LineString each."""
    from hcobs.fleet.map import iri_class

    columns = result.segment_columns()
    features = []
    for i, track in enumerate(segment_tracks(result)):
        properties = {name: _number(float(columns[name][i])) for name in SEGMENT_COLUMNS}
        properties["n_drives"] = int(columns["n_drives"][i])
        properties["iri_class"] = iri_class(float(columns["iri_m_per_km"][i]))
        geometry = None
        if len(track):
            coordinates = [[round(x, 7), round(y, 7)] for x, y in track.tolist()]
            geometry = {"type": "LineString", "coordinates": coordinates}
        features.append({"type": "Feature", "geometry": geometry, "properties": properties})
    return {"type": "FeatureCollection", "features": features}


def _alignment_by_name(run) -> dict:
    return {a.name: a for a in run.alignments}


def drive_rows(run) -> list[dict]:
    """One row per input of a FleetRun, the :data:`DRIVE_COLUMNS` (None: no value)."""
    from hcobs.fleet.run import DriveOutcome

    alignments = _alignment_by_name(run)
    fused = run.result is not None
    rows = []
    for outcome in run.outcomes:
        row = dict.fromkeys(DRIVE_COLUMNS)
        row["file"] = outcome.path
        if not isinstance(outcome, DriveOutcome):
            row.update(status="failed", reason=outcome.reason)
            rows.append(row)
            continue
        row.update(iri_m_per_km=outcome.iri_m_per_km, cached="yes" if outcome.cached else "no")
        row["warnings"] = " ".join(outcome.warnings) or None
        alignment = alignments.get(outcome.profile.name)
        if alignment is not None:
            row.update(
                offset_m=alignment.offset_m,
                scale=alignment.scale,
                correlation=alignment.correlation,
            )
        if alignment is not None and alignment.accepted and fused:
            row["status"] = "ok"
            row["reason"] = None if alignment.reason == "ok" else alignment.reason  # "reference"
        else:
            row["status"] = "rejected"
            row["reason"] = alignment.reason if alignment is not None else "not aligned"
        rows.append(row)
    return rows


def _csv_cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return "" if not math.isfinite(value) else f"{value:.{_DIGITS}g}"
    return str(value)


def _drives_csv(run) -> str:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(DRIVE_COLUMNS)
    for row in drive_rows(run):
        writer.writerow([_csv_cell(row[name]) for name in DRIVE_COLUMNS])
    return buffer.getvalue()


def _table_chunks(columns: dict[str, np.ndarray]):
    from hcobs._files import number_rows

    yield ",".join(columns) + "\n"
    yield from number_rows(list(columns.values()), digits=_DIGITS)


def write_outputs(outdir, run, *, map_tiles: str | None = None) -> list[str]:
    """Write :data:`OUTPUT_FILES` of a fused FleetRun into ``outdir``; their paths.

    Each file is written to a temporary file beside it; all are renamed into place
    only once every one is complete (if making one fails, none is replaced).
    """
    from hcobs._files import atomic_write
    from hcobs.fleet.map import map_html

    folder = Path(outdir)
    result = run.result
    contents = {
        "segments.csv": _table_chunks(result.segment_columns()),
        "profile.csv": _table_chunks(result.profile_columns()),
        "drives.csv": [_drives_csv(run)],
        "segments.geojson": [json.dumps(segments_geojson(result), allow_nan=False) + "\n"],
        "map.html": [map_html(run, tiles=map_tiles)],
    }
    with contextlib.ExitStack() as stack:
        for name in OUTPUT_FILES:
            handle = stack.enter_context(atomic_write(folder / name))
            for chunk in contents[name]:
                handle.write(chunk)
    return [str(folder / name) for name in OUTPUT_FILES]
