"""Renderers: turn report data (from the builders) into text or Markdown. Formatting only."""

from __future__ import annotations

__all__ = ["render_design", "render_observability_table"]

_PARAM_UNITS = (("mH", "kg"), ("mf", "kg"), ("mr", "kg"), ("Iz", "kg m^2"), ("cf", "N s/m"),
                ("cr", "N s/m"), ("kf", "N/m"), ("kr", "N/m"), ("ktf", "N/m"), ("ktr", "N/m"),
                ("Lf", "m"), ("L", "m"))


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
    lines = [f"{h1}hcobs design: {', '.join(report['sensors'])} on {vehicle['name']} "
             f"({report['model']['n_states']}-state model)", ""]
    lines.append(f"{h2}Vehicle {vehicle['name']}")
    params = ", ".join(f"{k} {vehicle[k]:g} {u}" for k, u in _PARAM_UNITS)
    lines += [("" if markdown else "  ") + params, ""]
    lines.append(f"{h2}Modes")
    lines += _table(["mode", "f_n (Hz)", "f_d (Hz)", "damping ratio"],
                    [[m["label"], f"{m['frequency_hz']:.2f}", f"{m['damped_frequency_hz']:.2f}",
                      f"{m['damping_ratio']:.3f}"] for m in report["modes"]], markdown)
    lines.append("")
    verdict = "observable" if obs["observable"] else "NOT observable"
    lines.append(f"{h2}Observability: rank {obs['rank']} / {obs['n_states']}, {verdict}")
    lines.append(f"{'' if markdown else '  '}method: {obs['method']}; rtol {obs['rtol']:g}")
    lines.append("")
    lines += _table(
        ["eigenvalue (1/s)", "mode (dominant states)", "unobservable", "degree"],
        [[_complex(m["eigenvalue"]), ", ".join(m["dominant_states"]),
          f"{m['unobservable_dimension']} of {m['multiplicity']}", f"{m['degree']:.2e}"]
         for m in obs["modes"]], markdown)
    lines.append(f"{'' if markdown else '  '}(degree: unit-independent distance to "
                 "unobservability of the least-observed direction of the mode, 0 = unobservable)")
    if obs["unobservable_directions"]:
        lines.append("")
        lines.append(f"{'' if markdown else '  '}Unobservable directions "
                     f"({len(obs['unobservable_directions'])}):")
        for i, d in enumerate(obs["unobservable_directions"], 1):
            fix = ", ".join(d["removed_by"]) if d["removed_by"] else "no single channel"
            bullet = "-" if markdown else f"  {i}."
            lines.append(f"{bullet} {d['description']}; made observable by adding: {fix}")
        adds = [" + ".join(combo) for combo in obs["smallest_additions"]]
        lines.append("")
        lines.append(f"{'' if markdown else '  '}Smallest additions that make the profile "
                     f"observable: {' or '.join(adds) if adds else 'none among the five channels'}")
    lines.append("")
    conv = report["band_convention"]
    lines.append(f"{h2}Spatial band of the estimate (Table 7)")
    lines.append(f"{'' if markdown else '  '}lower = {conv['highpass_hz']:g} Hz high-pass / speed, "
                 f"upper = {conv['sample_rate_hz'] / 2:g} Hz Nyquist / speed")
    lines += _table(["speed (km/h)", "lower (cycle/m)", "upper (cycle/m)", "wavelengths (m)"],
                    [[f"{b['speed_kmh']:g}", f"{b['lower_cycles_per_m']:.4f}",
                      f"{b['upper_cycles_per_m']:.2f}",
                      f"{1 / b['upper_cycles_per_m']:.2f}–{1 / b['lower_cycles_per_m']:.0f}"]
                     for b in report["spatial_band"]], markdown)
    return "\n".join(lines) + "\n"


def render_observability_table(table: dict, *, markdown: bool = False) -> str:
    """The observability table (Table 2 extended) as plain text or Markdown."""
    title = (f"Observability of the {table['n_states']}-state model of {table['vehicle']}, "
             f"phone at {table['location_m']:g} m behind the front axle")
    lines = [("# " if markdown else "") + title, ""]
    lines += _table(["sensors", "rank", "observable"],
                    [[", ".join(r["sensors"]), f"{r['rank']}/{r['n_states']}",
                      "yes" if r["observable"] else "no"] for r in table["rows"]], markdown)
    return "\n".join(lines) + "\n"
