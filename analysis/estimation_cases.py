"""Reproduce the paper's experiments of section 3.2: Case 1 (Fig. 5) and Case 2 (Figs. 6-7).

Run from a source checkout after installing hcobs::

    python -m analysis.estimation_cases -o analysis/out/cases

Case 1: 20 km/h, no noise, no model error (Table 3 vehicle, phone at 1.8 m).
Two variants, since the paper's "error-free integration" has no exact
counterpart: (a) the reference variant, the simulation's exact displacement and
angle fed without any high-pass; (b) hcobs's own preparation (0.15 Hz zero-phase
high-pass, exact spectral integration).

Case 2: 10 % noise on acc and gyro (Eq. 55), the Table 6 vehicle as the model
(model error), the 0.15 Hz high-pass, at 30, 50, 70, 100 and 130 km/h.

Road: ISO 8608 class C (the paper does not say which class it used), 1000 m at
0.05 m, seed 1. For each case, filter and filter + RTS smoother, front and rear:
the band where the estimated PSD is within 3 dB of the truth's, the relative RMS
error per 200 m (Eq. 61; truth band-limited by the preparation's own high-pass —
for the exact variant, which has none, both cut to the Table 7 band — and, for
transparency, both cut to the Table 7 band, which also counts the preparation's
attenuation near 0.15 Hz as error), and the IRI error (Eq. 60, windows of 200 m
every 10 m). Besides each tyre, the *track*: both tyres' estimates of the one
wheel path combined by inverse variance (``hcobs.pipeline.estimate.combine_tyres``, not
in the paper). Figures: PSD of the truth and the estimates
(Fig. 5, Fig. 6) and a stretch of the profile in distance (Fig. 7).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from hcobs.pipeline.estimate import estimate_profile
from hcobs.roads.accuracy import compare_profiles
from hcobs.roads.iso8608 import generate_iso8608
from hcobs.roads.psd import profile_psd
from hcobs.simulation.drive import simulate_drive
from hcobs.vehicles import preset


def run_case(name, road, *, speed_kmh, noise_percent, model, variant, out):
    speed = speed_kmh / 3.6
    drive = simulate_drive(
        preset("table3"), road, speed_mps=speed, noise_percent=noise_percent, seed=2
    )
    if variant == "exact":
        recording, kwargs = (
            drive.recording_with_exact(),
            {"highpass_hz": None, "integration": "exact", "noise_percent": 0.1},
        )
    else:
        recording = drive.recording
        kwargs = {"noise_percent": 10.0 if noise_percent else 1.0}
    rows = []
    estimates = {}
    for smoother in (False, True):
        t0 = time.perf_counter()
        est = estimate_profile(recording, preset(model), smoother=smoother, **kwargs)
        seconds = time.perf_counter() - t0
        label = "KF+RTS" if smoother else "KF"
        estimates[label] = est
        for side, profile in (
            ("front", est.front_profile()),
            ("rear", est.rear_profile()),
            ("track", est.track_profile()),
        ):
            table7 = (0.15 / speed, 50.0 / speed)
            c7 = compare_profiles(profile, road, speed_mps=speed, band=table7)
            # With no high-pass (the exact variant) nothing was removed but what lies outside
            # the Table 7 band: compare in that band; otherwise through the preparation's gain.
            c = c7 if variant == "exact" else compare_profiles(profile, road, speed_mps=speed)
            band = c.psd_band_cycle_per_m
            rows.append(
                {
                    "case": name,
                    "speed_kmh": speed_kmh,
                    "estimator": label,
                    "tyre": side,
                    "psd_band_cycles_per_m": None
                    if band is None
                    else [round(float(b), 4) for b in band],
                    "rms_error_percent": [round(100 * float(e), 2) for e in c.relative_rms_errors],
                    "rms_band": c.band_convention,
                    "rms_error_table7_band_percent": [
                        round(100 * float(e), 1) for e in c7.relative_rms_errors
                    ],
                    "iri_error_percent": round(float(c.iri_error_percent), 2),
                    "seconds": round(seconds, 2),
                }
            )
    _figures(name, road, estimates, speed, out)
    return rows


def _figures(name, road, estimates, speed, out):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    for ax, side in zip(axes, ("front", "rear")):
        truth = profile_psd(road)
        ax.loglog(truth.wavenumber_cycle_per_m, truth.psd_m3, "k", lw=1.5, label="truth")
        for label, est in estimates.items():
            p = est.front_profile() if side == "front" else est.rear_profile()
            psd = profile_psd(p)
            ax.loglog(psd.wavenumber_cycle_per_m, psd.psd_m3, lw=1, label=label)
        ax.axvline(0.15 / speed, color="grey", ls=":", lw=1)
        ax.axvline(50 / speed, color="grey", ls=":", lw=1)
        ax.set_title(f"{name}: {side} tyre")
        ax.set_xlabel("spatial frequency (cycle/m)")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("displacement PSD (m³)")
    axes[0].legend()
    fig.tight_layout()
    fig.savefig(out / f"{name}_psd.png", dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(11, 3.5))
    est = estimates["KF+RTS"]
    sel = (est.distance_m > 300) & (est.distance_m < 340)
    ax.plot(
        est.distance_m[sel],
        np.interp(est.distance_m[sel], road.distance_m, road.elevation_m) * 1e3,
        "k",
        label="truth",
    )
    ax.plot(est.distance_m[sel], est.rear_m[sel] * 1e3, label="rear, KF+RTS")
    ax.plot(est.distance_m[sel], est.front_m[sel] * 1e3, label="front, KF+RTS", alpha=0.8)
    ax.set_xlabel("distance (m)")
    ax.set_ylabel("elevation (mm)")
    ax.set_title(f"{name}: profile (the estimate lacks what the 0.15 Hz high-pass removes)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / f"{name}_profile.png", dpi=110)
    plt.close(fig)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--output", default="analysis/out/cases")
    parser.add_argument("--length-m", type=float, default=1000.0)
    parser.add_argument("--speeds-kmh", default="30,50,70,100,130")
    args = parser.parse_args(argv)
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    road = generate_iso8608(length_m=args.length_m, dx_m=0.05, road_class="C", seed=1).profile
    rows = []
    rows += run_case(
        "case1_exact", road, speed_kmh=20, noise_percent=0, model="table3", variant="exact", out=out
    )
    rows += run_case(
        "case1_hcobs",
        road,
        speed_kmh=20,
        noise_percent=0,
        model="table3",
        variant="prepared",
        out=out,
    )
    for v in (float(s) for s in args.speeds_kmh.split(",")):
        rows += run_case(
            f"case2_{v:g}kmh",
            road,
            speed_kmh=v,
            noise_percent=10,
            model="table6",
            variant="prepared",
            out=out,
        )
    (out / "cases.json").write_text(json.dumps(rows, indent=1))
    print(
        f"{'case':<16}{'est':<7}{'tyre':<6}{'PSD ±3 dB (cycle/m)':<22}{'IRI err %':>10}  "
        f"{'RMS err % per 200 m':<28}{'RMS err % (Table 7 band)'}"
    )
    for r in rows:
        band = r["psd_band_cycles_per_m"]
        band_text = "none" if band is None else f"{band[0]:.3g}-{band[1]:.3g}"
        print(
            f"{r['case']:<16}{r['estimator']:<7}{r['tyre']:<6}{band_text:<22}"
            f"{r['iri_error_percent']:>10.2f}  {r['rms_error_percent']!s:<28}"
            f"{r['rms_error_table7_band_percent']}"
        )
    print(f"figures and cases.json in {out}")


if __name__ == "__main__":
    main()
