"""Renderers of the sensitivity report: text, Markdown, JSON and HTML, and its figures.

Formatting only: the numbers come from :func:`hcobs.report.sensitivity.sensitivity_report`.
The report is first laid out as a list of blocks (headings, paragraphs, tables,
figures), then written in each format, so the four forms say the same thing. The
HTML page embeds its figures as base64 PNG and needs no network or other file.
Figures are drawn with matplotlib's object API (``Figure`` + Agg canvas), never
through ``pyplot``'s global state.
"""

from __future__ import annotations

import json

from hcobs.report.html import blocks_to_html, figure_png
from hcobs.report.tables import format_table

__all__ = [
    "render_sensitivity_html",
    "render_sensitivity_json",
    "render_sensitivity_text",
    "sensitivity_figures",
    "sensitivity_json_data",
]

#: Parameter groups of the figure panels: the paper's (a) and (b) of Figs. 8–11, then the rest.
PANEL_GROUPS = (
    ("(a) stiffnesses kr, ktr, kf, ktf", ("kr", "ktr", "kf", "ktf")),
    ("(b) masses and dampings mf, mr, cf, cr", ("mf", "mr", "cf", "cr")),
    ("(c) body and geometry mH, Iz, Lf", ("mH", "Iz", "Lf")),
)
_STYLE = {
    "kf": ("C0", "-"),
    "kr": ("C0", "--"),
    "ktf": ("C1", "-"),
    "ktr": ("C1", "--"),
    "mf": ("C2", "-"),
    "mr": ("C2", "--"),
    "cf": ("C3", "-"),
    "cr": ("C3", "--"),
    "mH": ("C4", "-"),
    "Iz": ("C5", "-"),
    "Lf": ("C6", "-"),
}
_UNITS = {"acc": "m/s²", "gyro": "rad/s"}


# ------------------------------------------------------------------------ layout


def _loc(d: float) -> str:
    return f"{d:.2f}"


def _label(channel: str, location_m: float | None) -> str:
    if channel == "gyro":
        return "gyro"
    assert location_m is not None, "an acc channel has a location"
    return f"acc@{_loc(location_m)}"


def _fig_name(kind: str, location_m=None, speed_kmh=None) -> str:
    parts = [kind]
    if location_m is not None:
        parts.append(_loc(location_m).replace(".", "p").replace("-", "m"))
    if speed_kmh is not None:
        parts.append(f"{speed_kmh:g}kmh".replace(".", "p"))
    return "_".join(parts)


def _figure_list(report) -> list[dict]:
    """Every figure, in order: ``{"name", "caption", "kind", "label", "speed_kmh"}``."""
    paper = {
        2.87: " (the paper's Fig. 9)",
        1.8: " (the paper's Fig. 10)",
        1.4: " (the paper's Fig. 11)",
    }
    out = []
    for kmh in report["speeds_kmh"]:
        out.append(
            {
                "name": _fig_name("gyro", None, kmh),
                "kind": "time",
                "label": "gyro",
                "speed_kmh": kmh,
                "caption": f"Sensitivity of the pitch rate to the parameters at {kmh:g} km/h, "
                "p ∂gyro/∂p (common to all phone locations; the paper's Fig. 8)",
            }
        )
        for d in report["locations_m"]:
            out.append(
                {
                    "name": _fig_name("acc", d, kmh),
                    "kind": "time",
                    "label": f"acc@{_loc(d)}",
                    "speed_kmh": kmh,
                    "caption": f"Sensitivity of the vertical acceleration at {_loc(d)} m "
                    f"behind the front axle at {kmh:g} km/h, p ∂acc/∂p"
                    f"{paper.get(round(d, 2), '')}",
                }
            )
    out.append(
        {
            "name": "frequency",
            "kind": "frequency",
            "label": None,
            "speed_kmh": None,
            "caption": "Frequency-domain relative sensitivities |p ∂H/∂p| from the front "
            "(yf) and rear (yr) profile, per metre of profile",
        }
    )
    if len(report["speeds_kmh"]) > 1:
        out.append(
            {
                "name": "speed",
                "kind": "speed",
                "label": None,
                "speed_kmh": None,
                "caption": "Peak relative sensitivity max |p ∂y/∂p| against drive speed",
            }
        )
    out.append(
        {
            "name": "identifiability",
            "kind": "identifiability",
            "label": None,
            "speed_kmh": None,
            "caption": "Cramér–Rao bound of each parameter from one hump drive "
            "(% of its value), per phone location and speed",
        }
    )
    return out


def _blocks(report, figure_names) -> list[tuple]:
    """The report as blocks: ("h1"|"h2"|"p", text), ("table", headers, rows), ("fig", name, cap)."""
    return [
        *_intro_blocks(report),
        *_peak_blocks(report),
        *_ratio_blocks(report),
        *_figure_blocks(figure_names, ("time",)),
        *_frequency_blocks(report),
        *_figure_blocks(figure_names, ("frequency", "speed")),
        *_identifiability_blocks(report),
        *_figure_blocks(figure_names, ("identifiability",)),
    ]


def _channels(report) -> list[tuple[str, float | None]]:
    """The table columns: acc at each location, then the gyro (no location)."""
    return [("acc", d) for d in report["locations_m"]] + [("gyro", None)]


def _figure_blocks(figure_names, kinds) -> list[tuple]:
    return [("fig", f["name"], f["caption"]) for f in figure_names if f["kind"] in kinds]


def _intro_blocks(report) -> list[tuple]:
    vehicle = report["vehicle"]
    drive = report["drive"]
    locs = report["locations_m"]
    speeds = report["speeds_kmh"]
    return [
        ("h1", f"hcobs report sensitivity: {vehicle['name']}"),
        (
            "p",
            f"Drive: {drive['description']}; speeds {', '.join(f'{s:g}' for s in speeds)}"
            f" km/h; phone at {', '.join(_loc(d) for d in locs)} m behind the front "
            f"axle (wheelbase {vehicle['L']:g} m, CG at {vehicle['Lf']:g} m).",
        ),
        (
            "p",
            "Relative sensitivity p ∂y/∂p: the change of the channel y (m/s² for acc, "
            "rad/s for gyro) per unit relative change of the parameter p, from the "
            "Eq. 58 sensitivity systems (the model cascaded with its differentiated "
            "copies).",
        ),
    ]


def _peak_blocks(report) -> list[tuple]:
    """One table of peak relative sensitivities per speed."""
    locs = report["locations_m"]
    channels = _channels(report)
    peaks = {
        (r["parameter"], r["channel"], r["location_m"], r["speed_kmh"]): r["peak_relative"]
        for r in report["rows"]
    }
    blocks: list[tuple] = []
    for kmh in report["speeds_kmh"]:
        blocks.append(("h2", f"Peak relative sensitivity max_t |p ∂y/∂p| at {kmh:g} km/h"))
        headers = ["parameter"] + [f"{_label(c, d)} ({_UNITS[c]})" for c, d in channels]
        rows = [
            [p]
            + [f"{peaks[(p, c, d if d is not None else locs[0], kmh)]:.4g}" for c, d in channels]
            for p in report["parameters"]
        ]
        blocks.append(("table", headers, rows))
    return blocks


def _ratio_blocks(report) -> list[tuple]:
    """The rear/front ratios of the acc peaks, per location and speed (none if no pair)."""
    if not report["ratios"]:
        return []
    pairs: list[tuple[str, str]] = []
    for r in report["ratios"]:
        if (r["rear"], r["front"]) not in pairs:
            pairs.append((r["rear"], r["front"]))
    ratio = {(r["location_m"], r["speed_kmh"], r["rear"]): r["ratio"] for r in report["ratios"]}
    headers = ["location (m)", "speed (km/h)"] + [f"{a}/{b}" for a, b in pairs]
    rows = [
        [_loc(d), f"{kmh:g}"] + [f"{ratio[(d, kmh, a)]:.2f}" for a, _ in pairs]
        for kmh in report["speeds_kmh"]
        for d in report["locations_m"]
    ]
    return [
        ("h2", "Rear/front ratio of the acc peaks"),
        (
            "p",
            "Large above the rear axle, falling as the phone moves forward to "
            "near 1 at the centre of gravity (paper section 3.3).",
        ),
        ("table", headers, rows),
    ]


def _frequency_blocks(report) -> list[tuple]:
    """The frequency-domain peaks ``value @ Hz`` per parameter, channel and input profile."""
    locs = report["locations_m"]
    channels = _channels(report)
    freq = {
        (r["parameter"], r["channel"], r["location_m"], r["input"]): (
            r["peak_relative"],
            r["peak_frequency_hz"],
        )
        for r in report["frequency"]
    }
    inputs = [i for i in ("yf", "yr") if any(k[3] == i for k in freq)]
    headers = ["parameter"] + [f"{_label(c, d)} {i}" for c, d in channels for i in inputs]
    rows = []
    for p in report["parameters"]:
        row = [p]
        for c, d in channels:
            for i in inputs:
                value, f = freq[(p, c, d if d is not None else locs[0], i)]
                row.append(f"{value:.3g} @ {f:.2f}")
        rows.append(row)
    return [
        ("h2", "Frequency-domain sensitivity: peak |p ∂H/∂p| and its frequency"),
        (
            "p",
            "Per input profile (yf front, yr rear), the channel's unit per metre of "
            "profile; 'value @ Hz'.",
        ),
        ("table", headers, rows),
    ]


def _identifiability_blocks(report) -> list[tuple]:
    """The Cramér–Rao bounds (% of value) and the strongest correlations per drive."""
    ident = report["identifiability"]
    noise = ident["noise_std"]
    irows = ident["rows"]
    headers = ["parameter"] + [f"{_loc(r['location_m'])} m, {r['speed_kmh']:g} km/h" for r in irows]
    rows = [
        [p] + [f"{100 * r['crb_relative'][p]:.3g}" for r in irows] for p in report["parameters"]
    ]
    corr_rows = [
        [
            f"{_loc(r['location_m'])} m, {r['speed_kmh']:g} km/h",
            f"{r['condition_number']:.3g}",
            "; ".join(
                f"{c['a']}–{c['b']} {c['correlation']:+.3f}" for c in r["strongest_correlations"]
            ),
        ]
        for r in irows
    ]
    return [
        ("h2", "Identifiability from one hump drive: Cramér–Rao bound (% of value)"),
        (
            "p",
            f"{ident['note']}. Noise: acc {noise['acc']:g} m/s², gyro "
            f"{noise['gyro']:g} rad/s per sample. The bound scales with the noise "
            "and inversely with the hump height; the correlations do not.",
        ),
        ("table", headers, rows),
        ("table", ["drive", "condition number", "strongest correlations"], corr_rows),
    ]


# ------------------------------------------------------------------------ figures


def _png(fig) -> bytes:
    return figure_png(fig)


def _time_figure(report, label, kmh, title):
    from matplotlib.figure import Figure

    series = next(s for s in report["series"]["time"] if s["speed_kmh"] == kmh)
    data = series["relative"][label]
    t = series["time_s"]
    groups = [(name, [p for p in ps if p in data]) for name, ps in PANEL_GROUPS]
    groups = [g for g in groups if g[1]]
    fig = Figure(figsize=(9, 2.6 * len(groups) + 0.5))
    fig.subplots_adjust(
        left=0.1,
        right=0.98,
        top=1 - 0.5 / (2.6 * len(groups) + 0.5),
        bottom=0.6 / (2.6 * len(groups) + 0.5),
        hspace=0.3,
    )
    axes = fig.subplots(len(groups), 1, sharex=True, squeeze=False)[:, 0]
    unit = _UNITS["gyro" if label == "gyro" else "acc"]
    for ax, (name, ps) in zip(axes, groups):
        for p in ps:
            color, style = _STYLE.get(p, ("k", "-"))
            ax.plot(t, data[p], color=color, linestyle=style, linewidth=1.2, label=p)
        ax.set_title(name, fontsize=10, loc="left")
        ax.set_ylabel(f"p ∂y/∂p ({unit})")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, ncol=4, loc="upper right")
    axes[-1].set_xlabel("time (s)")
    fig.suptitle(title, fontsize=11, y=1 - 0.12 / fig.get_figheight())
    return fig


def _frequency_figure(report):
    from matplotlib.figure import Figure

    freq = report["series"]["frequency"]
    f = freq["frequency_hz"]
    labels = list(freq["magnitude"])
    fig = Figure(figsize=(10, 2.6 * len(labels)))
    fig.subplots_adjust(
        left=0.09,
        right=0.98,
        top=1 - 0.3 / (2.6 * len(labels)),
        bottom=0.65 / (2.6 * len(labels)),
        hspace=0.35,
        wspace=0.22,
    )
    axes = fig.subplots(len(labels), 2, sharex=True, squeeze=False)
    for row, label in enumerate(labels):
        for col, inp in enumerate(("yf", "yr")):
            ax = axes[row, col]
            top = max(max(c[inp]) for c in freq["magnitude"][label].values())
            floor = 1e-5 * top  # five decades: the curves that matter
            for p, curves in freq["magnitude"][label].items():
                color, style = _STYLE.get(p, ("k", "-"))
                ax.loglog(
                    f,
                    [max(x, floor) for x in curves[inp]],
                    color=color,
                    linestyle=style,
                    linewidth=1.1,
                    label=p,
                )
            ax.set_ylim(floor, 3 * top)
            unit = _UNITS["gyro" if label == "gyro" else "acc"]
            ax.set_title(f"{label} from {inp}", fontsize=10, loc="left")
            ax.set_ylabel(f"|p ∂H/∂p| ({unit}/m)")
            ax.minorticks_off()
            ax.grid(True, alpha=0.25)
            if row == 0 and col == 1:
                ax.legend(fontsize=7, ncol=3)
    for ax in axes[-1]:
        ax.set_xlabel("frequency (Hz)")
    return fig


def _speed_figure(report):
    from matplotlib.figure import Figure

    locs = report["locations_m"]
    panels = [("acc", d) for d in locs] + [("gyro", locs[0])]
    n_rows = (len(panels) + 1) // 2
    fig = Figure(figsize=(10, 2.8 * n_rows))
    fig.subplots_adjust(
        left=0.09,
        right=0.98,
        top=1 - 0.3 / (2.8 * n_rows),
        bottom=0.5 / (2.8 * n_rows),
        hspace=0.5,
        wspace=0.25,
    )
    axes = fig.subplots((len(panels) + 1) // 2, 2, squeeze=False).ravel()
    for ax, (channel, d) in zip(axes, panels):
        for p in report["parameters"]:
            pts = sorted(
                (r["speed_kmh"], r["peak_relative"])
                for r in report["rows"]
                if r["parameter"] == p and r["channel"] == channel and r["location_m"] == d
            )
            color, style = _STYLE.get(p, ("k", "-"))
            ax.semilogy(
                [a for a, _ in pts],
                [b for _, b in pts],
                color=color,
                linestyle=style,
                marker="o",
                markersize=3,
                label=p,
            )
        ax.set_title(_label(channel, d if channel == "acc" else None), fontsize=10, loc="left")
        ax.set_xlabel("speed (km/h)")
        ax.set_ylabel(f"max |p ∂y/∂p| ({_UNITS[channel]})")
        ax.minorticks_off()
        ax.grid(True, alpha=0.25)
    axes[0].legend(fontsize=7, ncol=3)
    for ax in axes[len(panels) :]:
        ax.set_visible(False)
    return fig


def _identifiability_figure(report):
    from matplotlib.figure import Figure

    rows = report["identifiability"]["rows"]
    params = report["parameters"]
    fig = Figure(figsize=(10, 3.6))
    fig.subplots_adjust(left=0.08, right=0.98, top=0.95, bottom=0.12)
    ax = fig.subplots()
    width = 0.8 / len(rows)
    for k, r in enumerate(rows):
        xs = [i + (k - (len(rows) - 1) / 2) * width for i in range(len(params))]
        ax.bar(
            xs,
            [100 * r["crb_relative"][p] for p in params],
            width=width,
            label=f"{_loc(r['location_m'])} m, {r['speed_kmh']:g} km/h",
        )
    ax.set_xticks(range(len(params)), params)
    ax.set_ylabel("Cramér–Rao bound (% of value)")
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(fontsize=8, ncol=3)
    return fig


def sensitivity_figures(report: dict) -> dict[str, bytes]:
    """The report's figures as PNG bytes, by name (``gyro_10kmh``, ``acc_2p87_10kmh``, ...).

    Parameters
    ----------
    report : dict
        From :func:`hcobs.report.sensitivity.sensitivity_report` with ``include_series``.

    Returns
    -------
    dict of str to bytes
        In report order.

    Raises
    ------
    ValueError
        If the report has no ``series``.
    """
    if "series" not in report:
        raise ValueError("the report has no series: build it with include_series=True")
    out = {}
    for spec in _figure_list(report):
        if spec["kind"] == "time":
            fig = _time_figure(
                report, spec["label"], spec["speed_kmh"], spec["caption"].split(", p ∂")[0]
            )
        elif spec["kind"] == "frequency":
            fig = _frequency_figure(report)
        elif spec["kind"] == "speed":
            fig = _speed_figure(report)
        else:
            fig = _identifiability_figure(report)
        out[spec["name"]] = _png(fig)
    return out


# ------------------------------------------------------------------------ writers


def render_sensitivity_text(
    report: dict, *, markdown: bool = False, figure_files: dict | None = None
) -> str:
    """The report as plain text (default) or Markdown.

    Parameters
    ----------
    report : dict
        From :func:`hcobs.report.sensitivity.sensitivity_report`.
    markdown : bool
        Markdown instead of plain text.
    figure_files : mapping of str to str, optional
        Markdown only: figure name -> relative file name of its PNG, linked in place.
        Figures without a file are left out (plain text never shows figures).

    Examples
    --------
    >>> from hcobs.report.sensitivity import sensitivity_report
    >>> from hcobs.vehicles import preset
    >>> rep = sensitivity_report(preset("table3"), locations_m=[2.87],
    ...                          parameters="mH,mf,mr,ktf,ktr", include_series=False)
    >>> text = render_sensitivity_text(rep)
    >>> print(text.splitlines()[0])
    hcobs report sensitivity: table3
    >>> print(next(ln for ln in text.splitlines() if ln.startswith("  2.87 ")))
      2.87                    10     6.13  6.38
    """
    lines = []
    figure_names = _figure_list(report) if "series" in report else []
    for block in _blocks(report, figure_names):
        kind = block[0]
        if kind == "h1":
            lines += [("# " if markdown else "") + block[1], ""]
        elif kind == "h2":
            lines += [("## " if markdown else "") + block[1], ""]
        elif kind == "p":
            lines += [block[1] if markdown else "  " + block[1], ""]
        elif kind == "table":
            lines += [*format_table(block[1], block[2], markdown=markdown), ""]
        elif kind == "fig" and markdown and figure_files and block[1] in figure_files:
            lines += [f"![{block[2]}]({figure_files[block[1]]})", "", f"*{block[2]}*", ""]
    return "\n".join(lines).rstrip() + "\n"


def sensitivity_json_data(report: dict) -> dict:
    """The JSON contract: the report without its ``series`` (the figures' curves)."""
    return {k: v for k, v in report.items() if k != "series"}


def render_sensitivity_json(report: dict) -> str:
    """The report as JSON (stable key order, no NaN), without the ``series``.

    Examples
    --------
    >>> from hcobs.report.sensitivity import sensitivity_report
    >>> from hcobs.vehicles import preset
    >>> rep = sensitivity_report(preset("table3"), locations_m=[1.4],
    ...                          parameters="mH,mf,mr,kf")
    >>> data = json.loads(render_sensitivity_json(rep))
    >>> "series" in rep, "series" in data, data["rows"][0]["parameter"]
    (True, False, 'mH')
    """
    return json.dumps(sensitivity_json_data(report), indent=2, allow_nan=False)


def render_sensitivity_html(report: dict, *, figures: dict | None = None) -> str:
    """A self-contained HTML page: tables, and the figures embedded as base64 PNG.

    Parameters
    ----------
    report : dict
        From :func:`hcobs.report.sensitivity.sensitivity_report` (with ``series`` for
        figures).
    figures : mapping of str to bytes, optional
        PNG bytes by figure name; default :func:`sensitivity_figures` of the report.

    Examples
    --------
    >>> from hcobs.report.sensitivity import sensitivity_report
    >>> from hcobs.vehicles import preset
    >>> rep = sensitivity_report(preset("table3"), locations_m=[1.4], parameters="mH,mf,mr,kf")
    >>> page = render_sensitivity_html(rep)
    >>> page.count('<img alt='), page.count('src="data:image/png;base64,')
    (4, 4)
    """
    if figures is None:
        figures = sensitivity_figures(report) if "series" in report else {}
    figure_names = _figure_list(report) if "series" in report else []
    title = f"hcobs report sensitivity: {report['vehicle']['name']}"
    return blocks_to_html(title, _blocks(report, figure_names), figures)
