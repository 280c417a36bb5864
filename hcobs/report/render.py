"""Renderers: turn report data (from the builders) into text or Markdown. Formatting only."""

from __future__ import annotations

import numpy as np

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

_PARAM_UNITS = (
    ("mH", "kg"),
    ("mf", "kg"),
    ("mr", "kg"),
    ("Iz", "kg m^2"),
    ("cf", "N s/m"),
    ("cr", "N s/m"),
    ("kf", "N/m"),
    ("kr", "N/m"),
    ("ktf", "N/m"),
    ("ktr", "N/m"),
    ("Lf", "m"),
    ("L", "m"),
)


def _table(headers, rows, markdown: bool) -> list[str]:
    cells = [[str(h) for h in headers]] + [[str(c) for c in row] for row in rows]
    if markdown:
        out = ["| " + " | ".join(cells[0]) + " |", "|" + "|".join("---" for _ in headers) + "|"]
        out += ["| " + " | ".join(row) + " |" for row in cells[1:]]
        return out
    widths = [max(len(row[i]) for row in cells) for i in range(len(headers))]
    fmt = "  ".join(f"{{:>{w}}}" if i else f"{{:<{w}}}" for i, w in enumerate(widths))
    return ["  " + fmt.format(*row) for row in cells]


def _complex(pair) -> str:
    re, im = pair
    return f"{re:.3g}" if im == 0 else f"{re:.3g} ± {abs(im):.3g}j"


def render_design(report: dict, *, markdown: bool = False) -> str:
    """The design report as plain text (default) or Markdown."""
    h1 = "# " if markdown else ""
    h2 = "## " if markdown else ""
    obs = report["observability"]
    vehicle = report["vehicle"]
    lines = [
        f"{h1}hcobs design: {', '.join(report['sensors'])} on {vehicle['name']} "
        f"({report['model']['n_states']}-state model)",
        "",
    ]
    lines.append(f"{h2}Vehicle {vehicle['name']}")
    params = ", ".join(f"{k} {vehicle[k]:g} {u}" for k, u in _PARAM_UNITS)
    lines += [("" if markdown else "  ") + params, ""]
    lines.append(f"{h2}Modes")
    lines += _table(
        ["mode", "f_n (Hz)", "f_d (Hz)", "damping ratio"],
        [
            [
                m["label"],
                f"{m['frequency_hz']:.2f}",
                f"{m['damped_frequency_hz']:.2f}",
                f"{m['damping_ratio']:.3f}",
            ]
            for m in report["modes"]
        ],
        markdown,
    )
    lines.append("")
    verdict = "observable" if obs["observable"] else "NOT observable"
    lines.append(f"{h2}Observability: rank {obs['rank']} / {obs['n_states']}, {verdict}")
    lines.append(f"{'' if markdown else '  '}method: {obs['method']}; rtol {obs['rtol']:g}")
    lines.append("")
    lines += _table(
        ["eigenvalue (1/s)", "mode (dominant states)", "unobservable", "degree"],
        [
            [
                _complex(m["eigenvalue"]),
                ", ".join(m["dominant_states"]),
                f"{m['unobservable_dimension']} of {m['multiplicity']}",
                f"{m['degree']:.2e}",
            ]
            for m in obs["modes"]
        ],
        markdown,
    )
    lines.append(
        f"{'' if markdown else '  '}(degree: unit-independent distance to "
        "unobservability of the least-observed direction of the mode, 0 = unobservable)"
    )
    if obs["unobservable_directions"]:
        lines.append("")
        lines.append(
            f"{'' if markdown else '  '}Unobservable directions "
            f"({len(obs['unobservable_directions'])}):"
        )
        for i, d in enumerate(obs["unobservable_directions"], 1):
            fix = ", ".join(d["removed_by"]) if d["removed_by"] else "no single channel"
            bullet = "-" if markdown else f"  {i}."
            lines.append(f"{bullet} {d['description']}; made observable by adding: {fix}")
        adds = [" + ".join(combo) for combo in obs["smallest_additions"]]
        lines.append("")
        lines.append(
            f"{'' if markdown else '  '}Smallest additions that make the profile "
            f"observable: {' or '.join(adds) if adds else 'none among the five channels'}"
        )
    lines.append("")
    conv = report["band_convention"]
    lines.append(f"{h2}Spatial band of the estimate (Table 7)")
    lines.append(
        f"{'' if markdown else '  '}lower = {conv['highpass_hz']:g} Hz high-pass / speed, "
        f"upper = {conv['sample_rate_hz'] / 2:g} Hz Nyquist / speed"
    )
    lines += _table(
        ["speed (km/h)", "lower (cycle/m)", "upper (cycle/m)", "wavelengths (m)"],
        [
            [
                f"{b['speed_kmh']:g}",
                f"{b['lower_cycles_per_m']:.4f}",
                f"{b['upper_cycles_per_m']:.2f}",
                f"{1 / b['upper_cycles_per_m']:.2f}–{1 / b['lower_cycles_per_m']:.0f}",
            ]
            for b in report["spatial_band"]
        ],
        markdown,
    )
    return "\n".join(lines) + "\n"


def render_observability_table(table: dict, *, markdown: bool = False) -> str:
    """The observability table (Table 2 extended) as plain text or Markdown."""
    title = (
        f"Observability of the {table['n_states']}-state model of {table['vehicle']}, "
        f"phone at {table['location_m']:g} m behind the front axle"
    )
    lines = [("# " if markdown else "") + title, ""]
    lines += _table(
        ["sensors", "rank", "observable"],
        [
            [
                ", ".join(r["sensors"]),
                f"{r['rank']}/{r['n_states']}",
                "yes" if r["observable"] else "no",
            ]
            for r in table["rows"]
        ],
        markdown,
    )
    return "\n".join(lines) + "\n"


# -- HTML (and Markdown with figures) ------------------------------------------------------------


def design_blocks(report: dict, accuracy: dict | None = None) -> list[tuple]:
    """The design report as page blocks (see :mod:`hcobs.report.html`)."""
    obs = report["observability"]
    vehicle = report["vehicle"]
    blocks = [
        (
            "h1",
            f"hcobs design: {', '.join(report['sensors'])} on {vehicle['name']} "
            f"({report['model']['n_states']}-state model)",
        ),
        ("h2", "Vehicle"),
        ("table", [k for k, _ in _PARAM_UNITS], [[f"{vehicle[k]:g}" for k, _ in _PARAM_UNITS]]),
        ("p", "Units: " + ", ".join(f"{k} {u}" for k, u in _PARAM_UNITS)),
        ("h2", "Modes"),
        (
            "table",
            ["mode", "f_n (Hz)", "f_d (Hz)", "damping ratio"],
            [
                [
                    m["label"],
                    f"{m['frequency_hz']:.2f}",
                    f"{m['damped_frequency_hz']:.2f}",
                    f"{m['damping_ratio']:.3f}",
                ]
                for m in report["modes"]
            ],
        ),
    ]
    verdict = "observable" if obs["observable"] else "NOT observable"
    blocks += [
        ("h2", f"Observability: rank {obs['rank']} / {obs['n_states']}, {verdict}"),
        ("p", f"Method: {obs['method']}; rtol {obs['rtol']:g}."),
        (
            "table",
            ["eigenvalue (1/s)", "dominant states", "unobservable", "degree"],
            [
                [
                    _complex(m["eigenvalue"]),
                    ", ".join(m["dominant_states"]),
                    f"{m['unobservable_dimension']} of {m['multiplicity']}",
                    f"{m['degree']:.2e}",
                ]
                for m in obs["modes"]
            ],
        ),
    ]
    if obs["unobservable_directions"]:
        blocks.append(
            (
                "table",
                ["unobservable direction", "made observable by adding"],
                [
                    [d["description"], ", ".join(d["removed_by"]) or "no single channel"]
                    for d in obs["unobservable_directions"]
                ],
            )
        )
        adds = [" + ".join(c) for c in obs["smallest_additions"]]
        blocks.append(
            (
                "p",
                "Smallest additions that make the profile observable: "
                + (" or ".join(adds) if adds else "none among the five channels"),
            )
        )
    conv = report["band_convention"]
    blocks.append(("h2", "Spatial band of the estimate (Table 7)"))
    blocks.append(
        (
            "p",
            f"lower = {conv['highpass_hz']:g} Hz high-pass / speed, upper = "
            f"{conv['sample_rate_hz'] / 2:g} Hz Nyquist / speed.",
        )
    )
    if accuracy is None:
        blocks.append(
            (
                "table",
                ["speed (km/h)", "lower (cycle/m)", "upper (cycle/m)"],
                [
                    [
                        f"{b['speed_kmh']:g}",
                        f"{b['lower_cycles_per_m']:.4f}",
                        f"{b['upper_cycles_per_m']:.2f}",
                    ]
                    for b in report["spatial_band"]
                ],
            )
        )
        return blocks

    def band(value):
        return "none" if value is None else f"{value[0]:.3g}–{value[1]:.3g}"

    noise = accuracy["noise_std"]
    blocks.append(
        (
            "p",
            "Steady-state estimation (stationary Riccati solution, no simulation): "
            f"ISO 8608 class {accuracy['road_class']} road, sensor noise acc "
            f"{noise['acc']:g} m/s², gyro {noise['gyro']:g} rad/s per sample. "
            f"Recovered band: where the gain from the true profile to its estimate "
            f"is within ±{accuracy['tolerance_db']:g} dB of 1.",
        )
    )
    blocks.append(
        (
            "table",
            [
                "speed (km/h)",
                "Table 7 band (cycle/m)",
                "filter band front / rear",
                "smoother band front / rear",
                "filter std front / rear (mm)",
                "smoother std front / rear (mm)",
            ],
            [
                [
                    f"{r['speed_kmh']:g}",
                    f"{r['table7_lower_cycles_per_m']:.3g}–{r['table7_upper_cycles_per_m']:.3g}",
                    f"{band(r['filter_front_band_cycles_per_m'])} / "
                    f"{band(r['filter_rear_band_cycles_per_m'])}",
                    f"{band(r['smoother_front_band_cycles_per_m'])} / "
                    f"{band(r['smoother_rear_band_cycles_per_m'])}",
                    f"{1e3 * r['filter_front_std_m']:.2f} / {1e3 * r['filter_rear_std_m']:.2f}",
                    f"{1e3 * r['smoother_front_std_m']:.2f} / {1e3 * r['smoother_rear_std_m']:.2f}",
                ]
                for r in accuracy["rows"]
            ],
        )
    )
    blocks.append(
        (
            "fig",
            "recovery",
            "Gain from the true profile to the estimate (smoother, "
            "rear tyre) at each speed; dotted: Table 7 band edges",
        )
    )
    return blocks


def design_figures(report: dict, accuracy: dict | None) -> dict[str, bytes]:
    """PNG figures of the design report (the recovery gain, when accuracy is given)."""
    if accuracy is None:
        return {}
    from matplotlib.figure import Figure

    from hcobs.report.html import figure_png

    fig = Figure(figsize=(9, 4.2))
    ax = fig.add_subplot()
    rows = {r["speed_kmh"]: r for r in accuracy["rows"]}
    for i, curve in enumerate(
        c for c in accuracy["curves"] if c["estimator"] == "smoother" and c["tyre"] == "rear"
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
            f"Phone at {table['location_m']:g} m behind the front axle; rank = dimension "
            f"of the observable subspace (exact for this model; rtol {table['rtol']:g}).",
        ),
        (
            "table",
            ["sensors", "rank", "observable"],
            [
                [
                    ", ".join(r["sensors"]),
                    f"{r['rank']}/{r['n_states']}",
                    "yes" if r["observable"] else "no",
                ]
                for r in table["rows"]
            ],
        ),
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
            lines += [*_table(block[1], block[2], True), ""]
        elif kind == "fig" and block[1] in figure_files:
            lines += [f"![{block[2]}]({figure_files[block[1]]})", ""]
    return "\n".join(lines)


def render_accuracy(accuracy: dict, *, markdown: bool = False) -> str:
    """The steady-state accuracy table (see :func:`hcobs.report.design.estimation_accuracy`)."""
    noise = accuracy["noise_std"]

    def band(value):
        return "none" if value is None else f"{value[0]:.3g}-{value[1]:.3g}"

    head = ("## " if markdown else "") + "Steady-state estimation accuracy"
    lines = [
        head,
        ("" if markdown else "  ")
        + f"class {accuracy['road_class']} road; sensor noise acc {noise['acc']:g} m/s^2, "
        f"gyro {noise['gyro']:g} rad/s; band: recovery gain within "
        f"±{accuracy['tolerance_db']:g} dB",
    ]
    lines += _table(
        [
            "speed (km/h)",
            "Table 7 (cycle/m)",
            "smoother band F / R (cycle/m)",
            "smoother std F / R (mm)",
            "filter std F / R (mm)",
        ],
        [
            [
                f"{r['speed_kmh']:g}",
                f"{r['table7_lower_cycles_per_m']:.3g}-{r['table7_upper_cycles_per_m']:.3g}",
                f"{band(r['smoother_front_band_cycles_per_m'])} / "
                f"{band(r['smoother_rear_band_cycles_per_m'])}",
                f"{1e3 * r['smoother_front_std_m']:.2f} / {1e3 * r['smoother_rear_std_m']:.2f}",
                f"{1e3 * r['filter_front_std_m']:.2f} / {1e3 * r['filter_rear_std_m']:.2f}",
            ]
            for r in accuracy["rows"]
        ],
        markdown,
    )
    return "\n".join(lines) + "\n"
