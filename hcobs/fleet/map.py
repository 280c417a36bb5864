"""``map.html``: the fused track coloured by IRI class, one self-contained offline page.

The page is one HTML file with an inline SVG drawing, a few lines of script and
no other file or network access (no tiles, fonts or libraries), so it opens
anywhere, offline, and can be mailed or archived as it is.

- **Projection**: a local equirectangular projection about the centre of the track,
  ``x = R cos(φ0) (λ − λ0)``, ``y = R (φ − φ0)`` with ``R = 6 371 008.8 m`` (the
  IUGG mean Earth radius), north up, one scale in x and y. Over the few kilometres
  of a surveyed road its distortion is far below the GPS error (the relative
  scale error grows as ``tan(φ0) Δφ``: 1e-4 for 5 km at 48° N).
- **Colours**: the IRI classes of the U.S. federal pavement condition measure for
  paved roads, 23 CFR 490.313(b)(1): *good* below 95 in/mi (1.50 m/km), *fair* from
  95 to 170 in/mi (1.50–2.68 m/km), *poor* above 170 in/mi (2.68 m/km)
  (:data:`IRI_CLASSES`); a segment without drives (no IRI) is grey.
- **Hover**: each segment carries its interval, IRI, 95 % interval, number of drives
  and class, as an SVG ``<title>`` (the browser's tooltip) and, through a small
  script, in the panel under the map.
- A legend, a scale bar (a round length near a fifth of the width) and a north arrow.
- **Tiles** (only if asked, ``tiles=`` a URL template ``…/{z}/{x}/{y}.png``): web
  Mercator tiles drawn under the track, each placed by its corners in the page's
  projection (the same to well under a pixel over a road's extent); the page then
  needs the network and shows the tiles' attribution if one is given.
"""

from __future__ import annotations

import html
import math

import numpy as np

__all__ = [
    "EARTH_RADIUS_M",
    "IRI_CLASSES",
    "IRI_CLASS_COLOURS",
    "M_PER_KM_PER_IN_PER_MI",
    "iri_class",
    "local_projection",
    "map_html",
    "scale_bar_m",
]

#: Mean Earth radius (IUGG), m.
EARTH_RADIUS_M = 6_371_008.8
#: One inch per mile in m/km (0.0254 m / 1.609344 km).
M_PER_KM_PER_IN_PER_MI = 0.0254 / 1.609344
#: IRI classes of 23 CFR 490.313(b)(1), (name, lower, upper) in m/km: good below
#: 95 in/mi, fair 95 to 170 in/mi (both included), poor above.
IRI_CLASSES = (
    ("good", 0.0, 95 * M_PER_KM_PER_IN_PER_MI),
    ("fair", 95 * M_PER_KM_PER_IN_PER_MI, 170 * M_PER_KM_PER_IN_PER_MI),
    ("poor", 170 * M_PER_KM_PER_IN_PER_MI, math.inf),
)
#: The map's colour of each class (and of ``unknown``: no drive, no IRI).
IRI_CLASS_COLOURS = {"good": "#1a9850", "fair": "#f39c12", "poor": "#d73027", "unknown": "#9e9e9e"}

_WIDTH_PX = 900
_MARGIN_PX = 40
_TILE_PX = 256
_MAX_TILES = 64

_CSS = """
body { font-family: system-ui, sans-serif; max-width: 960px; margin: 1.5em auto; color: #222;
       padding: 0 1em; }
h1 { font-size: 1.5em; border-bottom: 2px solid #444; }
svg { border: 1px solid #bbb; background: #fbfbf8; display: block; }
.seg { fill: none; stroke-width: 7; stroke-linecap: round; cursor: pointer; }
.seg:hover, .seg.active { stroke-width: 12; }
.tick { fill: #fff; stroke: #333; stroke-width: 1; pointer-events: none; }
#info { min-height: 1.5em; margin: 0.5em 0; padding: 0.4em 0.6em; background: #f3f3f3;
        border-left: 4px solid #888; font-size: 0.95em; }
.legend span { display: inline-block; margin-right: 1.2em; font-size: 0.9em; }
.legend i { display: inline-block; width: 2em; height: 0.6em; margin-right: 0.4em;
            vertical-align: middle; }
table { border-collapse: collapse; font-size: 0.85em; margin-top: 1em; }
th, td { border: 1px solid #ccc; padding: 0.2em 0.5em; text-align: right; }
th { background: #f0f0f0; }
"""

_SCRIPT = """
(function () {
  var info = document.getElementById('info');
  var active = null;
  function show(event) {
    if (active) { active.classList.remove('active'); }
    active = event.target;
    active.classList.add('active');
    info.textContent = active.getAttribute('data-info');
  }
  document.querySelectorAll('.seg').forEach(function (seg) {
    seg.addEventListener('mouseover', show);
    seg.addEventListener('focus', show);
    seg.addEventListener('click', show);
  });
})();
"""


def iri_class(iri_m_per_km: float) -> str:
    """The class of an IRI value (:data:`IRI_CLASSES`), ``"unknown"`` for NaN.

    Examples
    --------
    >>> [iri_class(v) for v in (1.2, 1.5, 2.6, 2.7, float("nan"))]
    ['good', 'fair', 'fair', 'poor', 'unknown']
    """
    if not math.isfinite(iri_m_per_km):
        return "unknown"
    good, fair, _ = IRI_CLASSES
    if iri_m_per_km < good[2]:
        return "good"
    return "fair" if iri_m_per_km <= fair[2] else "poor"


def local_projection(lon_deg, lat_deg, lon0_deg: float, lat0_deg: float):
    """``(x_m, y_m)`` east and north of ``(lon0, lat0)``, local equirectangular projection."""
    lon, lat = np.asarray(lon_deg, dtype=float), np.asarray(lat_deg, dtype=float)
    x = EARTH_RADIUS_M * math.cos(math.radians(lat0_deg)) * np.radians(lon - lon0_deg)
    return x, EARTH_RADIUS_M * np.radians(lat - lat0_deg)


def scale_bar_m(span_m: float) -> float:
    """The longest round length (1, 2 or 5 times a power of ten, m) up to a fifth of ``span_m``.

    Examples
    --------
    >>> scale_bar_m(4300.0), scale_bar_m(600.0), scale_bar_m(90.0)
    (500.0, 100.0, 10.0)
    """
    target = max(span_m, 1e-9) / 5
    power = 10 ** math.floor(math.log10(target))
    return float(max(m * power for m in (1, 2, 5) if m * power <= target))


class _Frame:
    """Pixels of the drawing: the projected track fitted into the width, north up."""

    def __init__(self, tracks: list[np.ndarray]):
        points = np.concatenate([t for t in tracks if len(t)])
        self.lon0 = float(np.mean([points[:, 0].min(), points[:, 0].max()]))
        self.lat0 = float(np.mean([points[:, 1].min(), points[:, 1].max()]))
        x, y = local_projection(points[:, 0], points[:, 1], self.lon0, self.lat0)
        span_x, span_y = max(float(np.ptp(x)), 1.0), max(float(np.ptp(y)), 1.0)
        inner = _WIDTH_PX - 2 * _MARGIN_PX
        # A road that runs north-south is not drawn taller than 1.6 times the width's
        # height budget, and an east-west one still gets a readable height.
        self.px_per_m = inner / max(span_x, span_y * 1.6)
        self.width = _WIDTH_PX
        drawn_px = max(span_y * self.px_per_m, inner * 0.35)
        self.height = int(drawn_px + 2 * _MARGIN_PX + 30)
        # The track centred in the drawing (projection centre at the middle).
        self.centre_px = (_WIDTH_PX / 2, _MARGIN_PX + drawn_px / 2)
        self.span_m = inner / self.px_per_m  # the drawing's width in metres

    def pixels(self, lon, lat) -> tuple[np.ndarray, np.ndarray]:
        x, y = local_projection(lon, lat, self.lon0, self.lat0)
        return self.centre_px[0] + x * self.px_per_m, self.centre_px[1] - y * self.px_per_m

    def lonlat(self, px: float, py: float) -> tuple[float, float]:
        """The inverse of :meth:`pixels` (for the tiles' extent)."""
        x_m = (px - self.centre_px[0]) / self.px_per_m
        y_m = (self.centre_px[1] - py) / self.px_per_m
        scale = EARTH_RADIUS_M * math.cos(math.radians(self.lat0))
        return (
            self.lon0 + math.degrees(x_m / scale),
            self.lat0 + math.degrees(y_m / EARTH_RADIUS_M),
        )


def _segment_text(columns: dict, i: int) -> str:
    def value(name):
        v = float(columns[name][i])
        return f"{v:.2f}" if math.isfinite(v) else "–"

    iri = float(columns["iri_m_per_km"][i])
    return (
        f"{columns['start_m'][i]:.0f}–{columns['end_m'][i]:.0f} m: IRI {value('iri_m_per_km')} "
        f"m/km (95 % interval {value('iri_low_m_per_km')}–{value('iri_high_m_per_km')}), "
        f"{int(columns['n_drives'][i])} drive(s), {iri_class(iri)}"
    )


def _segment_lines(frame: _Frame, tracks, columns) -> list[str]:
    out, ticks = [], []
    for i, track in enumerate(tracks):
        if not len(track):
            continue
        px, py = frame.pixels(track[:, 0], track[:, 1])
        points = " ".join(f"{x:.1f},{y:.1f}" for x, y in zip(px, py))
        text = html.escape(_segment_text(columns, i))
        colour = IRI_CLASS_COLOURS[iri_class(float(columns["iri_m_per_km"][i]))]
        out.append(
            f'<polyline class="seg" tabindex="0" points="{points}" stroke="{colour}" '
            f'data-info="{text}"><title>{text}</title></polyline>'
        )
        # A tick at the segment's start, so that segments of one class stay apart.
        ticks.append(f'<circle class="tick" cx="{px[0]:.1f}" cy="{py[0]:.1f}" r="2.5"/>')
    return out + ticks


def _scale_and_north(frame: _Frame) -> list[str]:
    length_m = scale_bar_m(frame.span_m)
    bar_px = length_m * frame.px_per_m
    x0, y0 = _MARGIN_PX, frame.height - 18
    label = f"{length_m / 1000:g} km" if length_m >= 1000 else f"{length_m:g} m"
    xn = frame.width - 30
    return [
        f'<g id="scale-bar"><rect x="{x0}" y="{y0 - 6}" width="{bar_px:.1f}" height="6" '
        f'fill="#333"/><text x="{x0 + bar_px + 8:.1f}" y="{y0}" font-size="13">{label}</text></g>',
        f'<g id="north"><path d="M{xn},14 l-7,20 l7,-5 l7,5 z" fill="#333"/>'
        f'<text x="{xn}" y="50" font-size="13" text-anchor="middle">N</text></g>',
    ]


def _tile_index(lon: float, lat: float, zoom: int) -> tuple[float, float]:
    n = 2**zoom
    phi = math.radians(lat)
    return (lon + 180) / 360 * n, (1 - math.asinh(math.tan(phi)) / math.pi) / 2 * n


def _tile_corner(x: float, y: float, zoom: int) -> tuple[float, float]:
    n = 2**zoom
    return x / n * 360 - 180, math.degrees(math.atan(math.sinh(math.pi * (1 - 2 * y / n))))


def _tiles(frame: _Frame, template: str) -> list[str]:
    """``<image>`` elements of the web Mercator tiles under the drawing (at most 64)."""
    m_per_px = 1 / frame.px_per_m
    zoom = int(np.clip(round(math.log2(156543.03 * math.cos(math.radians(frame.lat0)) / m_per_px)),
                       0, 19))  # fmt: skip
    lonlat = [frame.lonlat(0, 0), frame.lonlat(frame.width, frame.height)]
    (x0, y0), (x1, y1) = (_tile_index(lon, lat, zoom) for lon, lat in lonlat)
    xs, ys = range(math.floor(x0), math.floor(x1) + 1), range(math.floor(y0), math.floor(y1) + 1)
    out: list[str] = []
    for tx in xs:
        for ty in ys:
            if len(out) >= _MAX_TILES:
                return out
            (lon_a, lat_a), (lon_b, lat_b) = (
                _tile_corner(tx, ty, zoom),
                _tile_corner(tx + 1, ty + 1, zoom),
            )
            (xa, xb), (ya, yb) = frame.pixels([lon_a, lon_b], [lat_a, lat_b])
            url = html.escape(template.format(z=zoom, x=tx, y=ty))
            out.append(
                f'<image href="{url}" x="{xa:.1f}" y="{ya:.1f}" width="{xb - xa:.1f}" '
                f'height="{yb - ya:.1f}" preserveAspectRatio="none"/>'
            )
    return out


def _legend() -> str:
    items = []
    for name, low, high in IRI_CLASSES:
        span = f"< {high:.2f}" if low == 0 else (f"> {low:.2f}" if math.isinf(high) else
                                                 f"{low:.2f}–{high:.2f}")  # fmt: skip
        items.append(
            f'<span><i style="background:{IRI_CLASS_COLOURS[name]}"></i>{name} {span} m/km</span>'
        )
    items.append(f'<span><i style="background:{IRI_CLASS_COLOURS["unknown"]}"></i>no drive</span>')
    return (
        '<div class="legend" id="legend">'
        + "".join(items)
        + " <small>(IRI classes of 23 CFR 490.313(b)(1), paved roads)</small></div>"
    )


def _table(columns: dict) -> list[str]:
    rows = [
        "<table><tr><th>start m</th><th>end m</th><th>drives</th><th>IRI m/km</th>"
        "<th>95 % low</th><th>95 % high</th><th>class</th></tr>"
    ]
    for i in range(len(columns["start_m"])):
        cells = [f"{columns['start_m'][i]:.0f}", f"{columns['end_m'][i]:.0f}"]
        cells.append(str(int(columns["n_drives"][i])))
        for name in ("iri_m_per_km", "iri_low_m_per_km", "iri_high_m_per_km"):
            value = float(columns[name][i])
            cells.append(f"{value:.2f}" if math.isfinite(value) else "")
        cells.append(iri_class(float(columns["iri_m_per_km"][i])))
        rows.append("<tr>" + "".join(f"<td>{c}</td>" for c in cells) + "</tr>")
    rows.append("</table>")
    return rows


def _svg(tracks, columns, tiles: str | None) -> list[str]:
    if not any(len(t) for t in tracks):
        return ["<p>No segment has GPS positions: there is no track to draw.</p>"]
    frame = _Frame(tracks)
    out = [
        f'<svg id="map" width="{frame.width}" '
        f'height="{frame.height}" viewBox="0 0 {frame.width} {frame.height}" role="img" '
        'aria-label="fused track coloured by IRI class">'
    ]
    if tiles is not None:
        out += ['<g id="tiles">', *_tiles(frame, tiles), "</g>"]
    out += ['<g id="segments">', *_segment_lines(frame, tracks, columns), "</g>"]
    out += [*_scale_and_north(frame), "</svg>"]
    return out


def _summary(run, columns) -> str:
    n_inputs = len(run.outcomes)
    drawn = np.isfinite(columns["iri_m_per_km"])
    length_km = float(np.sum(columns["end_m"] - columns["start_m"])) / 1000
    return (
        f"{run.n_fused} of {n_inputs} drive(s) fused; {len(columns['start_m'])} segment(s) "
        f"over {length_km:.2f} km, {int(np.count_nonzero(drawn))} with an IRI. Hover over or "
        "select a segment for its IRI and 95 % interval."
    )


def map_html(run, *, tiles: str | None = None, attribution: str | None = None) -> str:
    """The map page of a fused :class:`hcobs.fleet.run.FleetRun` (see the module docstring).

    Parameters
    ----------
    run : FleetRun
    tiles : str, optional
        A tile URL template with ``{z}``, ``{x}``, ``{y}`` (default none: no network).
    attribution : str, optional
        The tiles' attribution text, shown under the map.
    """
    from hcobs.fleet.outputs import segment_tracks

    columns = run.result.segment_columns()
    tracks = segment_tracks(run.result)
    esc = html.escape
    out = [
        "<!DOCTYPE html>",
        '<html lang="en">',
        '<head><meta charset="utf-8"><title>hcobs fleet: roughness map</title>',
        f"<style>{_CSS}</style></head>",
        "<body>",
        "<h1>Road roughness from a fleet of drives</h1>",
        f"<p id='summary'>{esc(_summary(run, columns))}</p>",
        _legend(),
        *_svg(tracks, columns, tiles),
        '<div id="info">Hover over a segment.</div>',
    ]
    if tiles is not None and attribution:
        out.append(f"<p><small>Map tiles: {esc(attribution)}</small></p>")
    out += [*_table(columns), f"<script>{_SCRIPT}</script>", "</body>", "</html>"]
    return "\n".join(out) + "\n"
