"""Renderers: turn report data (from the builders) into text, Markdown or page blocks.

Formatting only, for any vehicle model: the parameters and their units, the modes,
the channels and the tyres all come from the report data.
"""

from __future__ import annotations

import re

import numpy as np

from hcobs.report.tables import format_table

__all__ = [
    "design_blocks",
    "design_figures",
    "observability_blocks",
    "observability_figures",
    "render_accuracy",
    "render_blocks_markdown",
    "render_design",
    "render_design_html",
    "render_observability_html",
    "render_observability_table",
]

_MODE_HEADERS = ["mode", "f_n (Hz)", "f_d (Hz)", "damping ratio"]
_DEGREE_NOTE = (
    "(degree: unit-independent distance to unobservability of the least-observed "
    "direction of the mode, 0 = unobservable)"
)


# -- pieces shared by the text, Markdown and page renderers ------------------------------------


def _title(report: dict) -> str:
    return (
        f"hcobs design: {', '.join(report['sensors'])} on {report['vehicle']['name']} "
        f"({report['model']['n_states']}-state model)"
    )


def _parameters(vehicle: dict) -> list[tuple[str, object, str]]:
    """(name, value, unit) of each vehicle parameter, in the vehicle's order."""
    return [(key, vehicle[key], unit) for key, unit in vehicle["units"].items()]


def _mode_rows(report: dict) -> list[list[str]]:
    return [
        [
            m["label"],
            f"{m['frequency_hz']:.2f}",
            f"{m['damped_frequency_hz']:.2f}",
            f"{m['damping_ratio']:.3f}",
        ]
        for m in report["modes"]
    ]


def _complex(pair) -> str:
    re_, im = pair
    return f"{re_:.3g}" if im == 0 else f"{re_:.3g} ± {abs(im):.3g}j"


def _verdict(obs: dict) -> str:
    verdict = "observable" if obs["observable"] else "NOT observable"
    return f"Observability: rank {obs['rank']} / {obs['n_states']}, {verdict}"


def _pbh_rows(obs: dict) -> list[list[str]]:
    return [
        [
            _complex(m["eigenvalue"]),
            ", ".join(m["dominant_states"]),
            f"{m['unobservable_dimension']} of {m['multiplicity']}",
            f"{m['degree']:.2e}",
        ]
        for m in obs["modes"]
    ]


def _fixes(direction: dict) -> str:
    return ", ".join(direction["removed_by"]) or "no single channel"


def _additions(obs: dict) -> str:
    adds = [" + ".join(combo) for combo in obs["smallest_additions"]]
    return "Smallest additions that make the profile observable: " + (
        " or ".join(adds) if adds else "none among the available channels"
    )


def _band_convention(report: dict) -> str:
    conv = report["band_convention"]
    return (
        f"lower = {conv['highpass_hz']:g} Hz high-pass / speed, "
        f"upper = {conv['sample_rate_hz'] / 2:g} Hz Nyquist / speed"
    )


def _band_rows(report: dict, *, wavelengths: bool) -> list[list[str]]:
    rows = []
    for b in report["spatial_band"]:
        row = [
            f"{b['speed_kmh']:g}",
            f"{b['lower_cycles_per_m']:.4f}",
            f"{b['upper_cycles_per_m']:.2f}",
        ]
        if wavelengths:
            row.append(f"{1 / b['upper_cycles_per_m']:.2f}–{1 / b['lower_cycles_per_m']:.0f}")
        rows.append(row)
    return rows


_BAND_HEADERS = ["speed (km/h)", "lower (cycle/m)", "upper (cycle/m)"]


# -- text and Markdown -----------------------------------------------------------------------


def render_design(report: dict, *, markdown: bool = False) -> str:
    """The design report as plain text (default) or Markdown."""
    h1, h2, pad = ("# ", "## ", "") if markdown else ("", "", "  ")
    obs = report["observability"]
    vehicle = report["vehicle"]
    params = ", ".join(f"{k} {v:g} {u}" for k, v, u in _parameters(vehicle))
    lines = [f"{h1}{_title(report)}", "", f"{h2}Vehicle {vehicle['name']}", pad + params, ""]
    lines += [f"{h2}Modes", *format_table(_MODE_HEADERS, _mode_rows(report), markdown=markdown)]
    lines += ["", f"{h2}{_verdict(obs)}", f"{pad}method: {obs['method']}; rtol {obs['rtol']:g}", ""]
    lines += format_table(
        ["eigenvalue (1/s)", "mode (dominant states)", "unobservable", "degree"],
        _pbh_rows(obs),
        markdown=markdown,
    )
    lines.append(pad + _DEGREE_NOTE)
    if obs["unobservable_directions"]:
        lines += ["", f"{pad}Unobservable directions ({len(obs['unobservable_directions'])}):"]
        for i, d in enumerate(obs["unobservable_directions"], 1):
            bullet = "-" if markdown else f"  {i}."
            lines.append(f"{bullet} {d['description']}; made observable by adding: {_fixes(d)}")
        lines += ["", pad + _additions(obs)]
    lines += ["", f"{h2}Spatial band of the estimate (Table 7)", pad + _band_convention(report)]
    lines += format_table(
        [*_BAND_HEADERS, "wavelengths (m)"],
        _band_rows(report, wavelengths=True),
        markdown=markdown,
    )
    return "\n".join(lines) + "\n"


def render_observability_table(table: dict, *, markdown: bool = False) -> str:
    """The observability table (Table 2 extended) as plain text or Markdown."""
    title = f"Observability of the {table['n_states']}-state model of {table['vehicle']}, "
    title += _phone_place(table)
    lines = [("# " if markdown else "") + title, ""]
    lines += format_table(["sensors", "rank", "observable"], _table_rows(table), markdown=markdown)
    return "\n".join(lines) + "\n"


def _phone_place(table: dict) -> str:
    location = table["location_m"]
    return (
        "phone on the body"
        if location is None
        else f"phone at {location:g} m behind the front axle"
    )


def _table_rows(table: dict) -> list[list[str]]:
    return [
        [
            ", ".join(r["sensors"]),
            f"{r['rank']}/{r['n_states']}",
            "yes" if r["observable"] else "no",
        ]
        for r in table["rows"]
    ]


def _tyres(accuracy: dict) -> list[str]:
    """The tyres of the accuracy rows, in their order (``front``, ``rear`` for the half-car)."""
    pattern = re.compile(r"filter_(.+)_std_m")
    return [m.group(1) for key in accuracy["rows"][0] if (m := pattern.fullmatch(key))]


def _per_tyre(row: dict, tyres, key: str, fmt) -> str:
    return " / ".join(fmt(row[key.format(tyre=tyre)]) for tyre in tyres)


def _band_text(value) -> str:
    return "none" if value is None else f"{value[0]:.3g}–{value[1]:.3g}"


def _std_mm(value) -> str:
    return f"{1e3 * value:.2f}"


def _accuracy_note(accuracy: dict) -> str:
    noise = accuracy["noise_std"]
    levels = f"acc {noise['acc']:g} m/s²"
    if any(label.split("@")[0] in ("gyro", "angle") for label in accuracy["sensors"]):
        levels += f", gyro {noise['gyro']:g} rad/s"
    return (
        f"class {accuracy['road_class']} road; sensor noise {levels} per sample; recovered "
        f"band: where the gain from the true profile to its estimate is within "
        f"±{accuracy['tolerance_db']:g} dB of 1"
    )


def _accuracy_table(accuracy: dict) -> tuple[list[str], list[list[str]]]:
    tyres = _tyres(accuracy)
    which = " / ".join(tyres)
    headers = ["speed (km/h)", "Table 7 band (cycle/m)"]
    headers += [f"{e} band {which} (cycle/m)" for e in ("filter", "smoother")]
    headers += [f"{e} std {which} (mm)" for e in ("filter", "smoother")]
    rows = []
    for r in accuracy["rows"]:
        row = [
            f"{r['speed_kmh']:g}",
            f"{r['table7_lower_cycles_per_m']:.3g}–{r['table7_upper_cycles_per_m']:.3g}",
        ]
        for e in ("filter", "smoother"):
            row.append(_per_tyre(r, tyres, e + "_{tyre}_band_cycles_per_m", _band_text))
        for e in ("filter", "smoother"):
            row.append(_per_tyre(r, tyres, e + "_{tyre}_std_m", _std_mm))
        rows.append(row)
    return headers, rows


def render_accuracy(accuracy: dict, *, markdown: bool = False) -> str:
    """The steady-state accuracy table (see :func:`hcobs.report.design.estimation_accuracy`)."""
    head = ("## " if markdown else "") + "Steady-state estimation accuracy"
    lines = [head, ("" if markdown else "  ") + _accuracy_note(accuracy)]
    lines += format_table(*_accuracy_table(accuracy), markdown=markdown)
    return "\n".join(lines) + "\n"


def render_blocks_markdown(blocks, figure_files: dict[str, str]) -> str:
    """Markdown from page blocks; figures link to the given file names."""
    lines = []
    for block in blocks:
        kind = block[0]
        if kind == "h1":
            lines += [f"# {block[1]}", ""]
        elif kind == "h2":
            lines += [f"## {block[1]}", ""]
        elif kind == "p":
            lines += [block[1], ""]
        elif kind == "table":
            lines += [*format_table(block[1], block[2], markdown=True), ""]
        elif kind == "fig" and block[1] in figure_files:
            lines += [f"![{block[2]}]({figure_files[block[1]]})", ""]
    return "\n".join(lines)


# -- HTML (and Markdown with figures) ------------------------------------------------------------


def _observability_blocks_of(report: dict) -> list[tuple]:
    obs = report["observability"]
    blocks: list[tuple] = [
        ("h2", _verdict(obs)),
        ("p", f"Method: {obs['method']}; rtol {obs['rtol']:g}."),
        (
            "table",
            ["eigenvalue (1/s)", "dominant states", "unobservable", "degree"],
            _pbh_rows(obs),
        ),
    ]
    if obs["unobservable_directions"]:
        rows = [[d["description"], _fixes(d)] for d in obs["unobservable_directions"]]
        blocks.append(("table", ["unobservable direction", "made observable by adding"], rows))
        blocks.append(("p", _additions(obs)))
    return blocks


def _accuracy_blocks(accuracy: dict) -> list[tuple]:
    last = _tyres(accuracy)[-1]
    return [
        (
            "p",
            "Steady-state estimation (stationary Riccati solution, no simulation): "
            + _accuracy_note(accuracy)
            + ".",
        ),
        ("table", *_accuracy_table(accuracy)),
        (
            "fig",
            "recovery",
            f"Gain from the true profile to the estimate (smoother, {last} tyre) at each "
            "speed; dotted: Table 7 band edges",
        ),
    ]


def design_blocks(report: dict, accuracy: dict | None = None) -> list[tuple]:
    """The design report as page blocks (see :mod:`hcobs.report.html`)."""
    params = _parameters(report["vehicle"])
    blocks: list[tuple] = [
        ("h1", _title(report)),
        ("h2", "Vehicle"),
        ("table", [k for k, _, _ in params], [[f"{v:g}" for _, v, _ in params]]),
        ("p", "Units: " + ", ".join(f"{k} {u}" for k, _, u in params)),
        ("h2", "Modes"),
        ("table", _MODE_HEADERS, _mode_rows(report)),
        *_observability_blocks_of(report),
        ("h2", "Spatial band of the estimate (Table 7)"),
        ("p", _band_convention(report) + "."),
    ]
    if accuracy is None:
        blocks.append(("table", _BAND_HEADERS, _band_rows(report, wavelengths=False)))
        return blocks
    return blocks + _accuracy_blocks(accuracy)


def design_figures(report: dict, accuracy: dict | None) -> dict[str, bytes]:
    """PNG figures of the design report (the recovery gain of the last tyre, with accuracy)."""
    if accuracy is None:
        return {}
    from matplotlib.figure import Figure

    from hcobs.report.html import figure_png

    fig = Figure(figsize=(9, 4.2))
    ax = fig.add_subplot()
    rows = {r["speed_kmh"]: r for r in accuracy["rows"]}
    last = _tyres(accuracy)[-1]
    for i, curve in enumerate(
        c for c in accuracy["curves"] if c["estimator"] == "smoother" and c["tyre"] == last
    ):
        color = f"C{i}"
        ax.semilogx(
            curve["cycles_per_m"],
            20 * np.log10(np.maximum(curve["gain"], 1e-6)),
            color=color,
            label=f"{curve['speed_kmh']:g} km/h",
        )
        row = rows[curve["speed_kmh"]]
        for edge in (row["table7_lower_cycles_per_m"], row["table7_upper_cycles_per_m"]):
            ax.axvline(edge, color=color, ls=":", lw=0.8)
    ax.axhspan(-3, 3, color="0.9")
    ax.set_ylim(-30, 6)
    ax.set_xlabel("spatial frequency (cycle/m)")
    ax.set_ylabel("recovery gain (dB)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return {"recovery": figure_png(fig)}


def render_design_html(report: dict, accuracy: dict | None = None) -> str:
    """The design report as one self-contained HTML page."""
    from hcobs.report.html import blocks_to_html

    title = f"hcobs design: {', '.join(report['sensors'])}"
    return blocks_to_html(title, design_blocks(report, accuracy), design_figures(report, accuracy))


def observability_blocks(table: dict, study: dict | None = None) -> list[tuple]:
    """The observability table (and the location study) as page blocks."""
    blocks = [
        ("h1", f"Observability of the {table['n_states']}-state model of {table['vehicle']}"),
        (
            "p",
            f"{_phone_place(table).capitalize()}; rank = dimension of the observable "
            f"subspace (exact for this model; rtol {table['rtol']:g}).",
        ),
        ("table", ["sensors", "rank", "observable"], _table_rows(table)),
    ]
    if study is not None:
        blocks.append(("h2", "Along the body"))
        blocks.append(
            (
                "fig",
                "location",
                "Rank and weakest degree of observability against "
                "the phone location (0 = front axle)",
            )
        )
    return blocks


def observability_figures(study: dict | None) -> dict[str, bytes]:
    """PNG of the location study: rank and weakest degree against the phone location."""
    if study is None:
        return {}
    from matplotlib.figure import Figure

    from hcobs.report.html import figure_png

    fig = Figure(figsize=(9, 5.5))
    top, bottom = fig.subplots(2, 1, sharex=True)
    x = study["locations_m"]
    for i, entry in enumerate(study["sets"]):
        top.plot(x, entry["rank"], "o-", ms=3, color=f"C{i}", label=entry["sensors"])
        degree = np.maximum(np.array(entry["min_degree"]), 1e-12)
        bottom.semilogy(x, degree, "o-", ms=3, color=f"C{i}")
    top.set_ylabel("rank")
    top.legend(fontsize=8)
    bottom.set_ylabel("weakest degree")
    bottom.set_xlabel("phone location behind the front axle (m)")
    for ax in (top, bottom):
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    return {"location": figure_png(fig)}


def render_observability_html(table: dict, study: dict | None = None) -> str:
    """The observability report as one self-contained HTML page."""
    from hcobs.report.html import blocks_to_html

    return blocks_to_html(
        f"hcobs report observability: {table['vehicle']}",
        observability_blocks(table, study),
        observability_figures(study),
    )
