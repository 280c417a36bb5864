"""Reproduce every table and figure of the paper that simulation can: one command.

Run from a source checkout after the README's install::

    python -m analysis.reproduce -o DIR [--quick]

Writes into DIR:

* ``table2.md`` (observability, Table 2 extended to every channel subset),
* ``table3_frequencies``, ``table7`` (in ``summary.md``),
* ``table6/`` (hump calibration: Table 6 errors, Fig. 4, GA convergence),
* ``cases/`` (Case 1 and Case 2: Figs. 5–7 as PSD and profile figures, cases.json),
* ``sensitivity/`` (Figs. 8–11 and the frequency-domain sensitivities),
* ``summary.md``: the paper's value, hcobs's value and the difference, row by row.

``--quick`` runs the GA with 40 generations x 60 individuals x 1 run (instead of
the paper's 150 x 200 x 3) and Case 2 at 30 and 100 km/h only, for a fast check;
the summary says which configuration produced it.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from hcobs.cli import main as hcobs_main
from hcobs.report.design import observability_table, spatial_band
from hcobs.report.render import render_observability_table
from hcobs.report.sensitivity import sensitivity_report
from hcobs.vehicles import modal_analysis, preset

#: Paper, section 3.1: natural frequencies of the Table 3 vehicle, Hz.
PAPER_FREQUENCIES_HZ = (1.11, 1.46, 8.43, 10.02)
#: Paper, Table 2 (12-state model): sensor set -> observable.
PAPER_TABLE2 = {
    ("acc", "gyro"): False,
    ("gyro", "vel"): False,
    ("disp", "angle"): True,
    ("disp",): False,
    ("angle",): False,
}
#: Paper, Table 7: speed (km/h) -> (upper, lower) cycle/m, as printed.
PAPER_TABLE7 = {
    10: (18, 0.05),
    30: (6, 0.017),
    50: (3.6, 0.01),
    70: (2.5, 0.007),
    100: (1.8, 0.005),
    130: (1.4, 0.004),
}


def _leading_number(value):
    """The number a table cell starts with ("6.1 (finite differences)" -> 6.1), else None."""
    import re

    if isinstance(value, (int, float)):
        return float(value)
    match = re.match(r"\s*[<>]?\s*([-+]?\d+(?:\.\d+)?)", str(value))
    return float(match.group(1)) if match else None


def _row(item, paper, ours, note=""):
    a, b = _leading_number(paper), _leading_number(ours)
    if a is not None and b is not None and "–" not in str(paper):  # a range: see the note
        diff = f"{b - a:+.3g}"
    else:
        diff = "same" if str(paper) == str(ours) else "see note"
    return [item, str(paper), str(ours), diff, note]


def reproduce(out: Path, *, quick: bool) -> list[list[str]]:
    rows: list[list[str]] = []
    car = preset("table3")

    # Table 3's natural frequencies
    freqs = modal_analysis(car).natural_frequencies_hz
    for label, paper, ours in zip(
        ("bounce", "pitch", "rear axle hop", "front axle hop"), PAPER_FREQUENCIES_HZ, freqs
    ):
        note = (
            "the paper calls 8.43 Hz the front hop; its mode shape is the rear axle"
            if label == "rear axle hop"
            else ""
        )
        rows.append(_row(f"Table 3 vehicle, {label} (Hz)", paper, round(float(ours), 2), note))

    # Table 2
    table = observability_table(car, "acc,gyro,vel,disp,angle")
    (out / "table2.md").write_text(render_observability_table(table, markdown=True))
    by_set = {tuple(r["sensors"]): r for r in table["rows"]}
    for sensors, paper in PAPER_TABLE2.items():
        key = tuple(sorted(sensors, key=["acc", "gyro", "vel", "disp", "angle"].index))
        ours = by_set[key]
        rows.append(
            _row(
                f"Table 2, {' & '.join(sensors)} observable",
                "Yes" if paper else "No",
                "Yes" if ours["observable"] else "No",
                f"rank {ours['rank']}/{ours['n_states']}",
            )
        )

    # Table 7
    for band in spatial_band(sorted(PAPER_TABLE7)):
        upper, lower = PAPER_TABLE7[int(band["speed_kmh"])]
        rows.append(
            _row(
                f"Table 7, {band['speed_kmh']:g} km/h upper (cycle/m)",
                upper,
                round(band["upper_cycles_per_m"], 3),
                "50 Hz / V",
            )
        )
        rows.append(
            _row(
                f"Table 7, {band['speed_kmh']:g} km/h lower (cycle/m)",
                lower,
                round(band["lower_cycles_per_m"], 4),
                "0.15 Hz / V; the paper's value is truncated",
            )
        )

    # Table 6 and Fig. 4
    from analysis import calibration_table6

    cal_args = ["-o", str(out / "table6"), "--cases", "noise-free"]
    if quick:
        cal_args += ["--generations", "40", "--population", "60", "--runs", "1"]
    else:
        cal_args += ["--drives", "5"]  # the paper's protocol: 5 drives x 3 GA runs
    calibration_table6.main(cal_args)
    cal = json.loads((out / "table6" / "table6.json").read_text())
    case = cal["cases"][0]
    for name, paper in cal["paper_errors_percent"].items():
        rows.append(
            _row(
                f"Table 6, {name} error (%), GA alone",
                paper,
                round(case["errors_global"][name], 2),
                f"refined: {case['errors_refined'][name]:.3f} %",
            )
        )

    # Figs. 5-7: Case 1 and Case 2
    from analysis import estimation_cases

    speeds = "30,100" if quick else "30,50,70,100,130"
    estimation_cases.main(["-o", str(out / "cases"), "--speeds-kmh", speeds])
    cases = json.loads((out / "cases" / "cases.json").read_text())
    for r in cases:
        if r["case"] == "case1_hcobs" and r["tyre"] == "rear":
            paper = "2 (KF)" if r["estimator"] == "KF" else "7 (KF+RTS)"
            ours = r["psd_band_cycles_per_m"]
            rows.append(
                _row(
                    f"Fig. 5, Case 1 PSD agreement upper (cycle/m), {r['estimator']}",
                    paper,
                    "none" if ours is None else round(ours[1], 2),
                    "±3 dB, rear tyre; 0.15 Hz high-pass, spectral integration",
                )
            )
        if r["case"] == "case2_30kmh" and r["estimator"] == "KF+RTS":
            rows.append(
                _row(
                    f"Case 2, 30 km/h, {r['tyre']} IRI error (%)",
                    "6.9–8.4 (field, Table 8)",
                    r["iri_error_percent"],
                    "Table 6 model error (cf, cr, kr as read in hcobs.vehicles.halfcar.preset; "
                    "python -m analysis.table6_readings for the other readings); "
                    "paper gives no simulated value"
                    + (
                        "; track = both tyres combined, not in the paper"
                        if r["tyre"] == "track"
                        else ""
                    ),
                )
            )
            rows.append(
                _row(
                    f"Case 2, 30 km/h, {r['tyre']} RMS error per 200 m (%)",
                    "mostly < 10 (field, Table 10)",
                    max(r["rms_error_percent"]),
                    "largest segment; truth through the preparation's high-pass",
                )
            )

    # Figs. 8-11: sensitivity
    sens_dir = out / "sensitivity"
    hcobs_main(
        [
            "report",
            "sensitivity",
            "--location",
            "2.87,1.8,1.4",
            "--speed-kmh",
            "10,20,50",
            "--format",
            "md",
            "-o",
            str(sens_dir),
        ]
    )
    report = sensitivity_report(
        car, locations_m=[2.87, 1.8, 1.4], speeds_kmh=[10.0], include_series=False
    )
    reference_ratio = {2.87: 6.1, 1.8: 3.3, 1.4: 1.3}  # finite differences, docs/method.md §8
    for ratio in report["ratios"]:
        if ratio["channel"] == "acc" and ratio["rear"] == "ktr":
            rows.append(
                _row(
                    f"Figs. 8-10, acc ktr/ktf peak ratio at {ratio['location_m']:g} m",
                    f"{reference_ratio[ratio['location_m']]} (finite differences)",
                    round(ratio["ratio"], 2),
                    "paper: 'much larger' above the rear axle, 'similar' near mid-body",
                )
            )
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--output", default="analysis/out/reproduce")
    parser.add_argument(
        "--quick", action="store_true", help="smaller GA (40 x 60 x 1) and two Case 2 speeds"
    )
    args = parser.parse_args(argv)
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    rows = reproduce(out, quick=args.quick)
    seconds = time.perf_counter() - t0
    head = ["item", "paper", "hcobs", "difference", "note"]
    lines = [
        f"# hcobs reproduction of Zhao, Nagayama & Xue (2019) "
        f"({'quick' if args.quick else 'full'} configuration, {seconds:.0f} s)",
        "",
        "| " + " | ".join(head) + " |",
        "|" + "---|" * len(head),
    ]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    text = "\n".join(lines) + "\n"
    (out / "summary.md").write_text(text)
    print(text)
    print(f"tables and figures in {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
