"""How much Case 2 depends on the reading of Table 6's three unreadable entries.

Run from a source checkout after installing hcobs::

    python -m analysis.table6_readings            # 30 km/h, road seeds 1-4
    python -m analysis.table6_readings --seeds 1-8 --speed-kmh 50

The paper prints cf 368, cr 391 and kr 21660 as estimates of Table 3's 2500, 2500
and 26000 N s/m, N s/m and N/m, which they cannot be. ``hcobs.vehicles.halfcar.preset``
explains the reading hcobs takes: the printed relative errors (8.1, 2.2 and 8.3 %)
applied to Table 3, with the directions the printed estimates show (cf and cr
low, kr high). This script measures Case 2 (10 % noise, Eq. 55; 0.15 Hz
high-pass; ISO 8608 class C, 1000 m; Table 3 car simulated, the model read from
Table 6; filter and RTS smoother) under all eight sign choices of those three
errors, and under the three entries used as printed, so that the dependence of
the IRI errors (Eq. 60, 200 m windows every 10 m) on that choice is in plain sight.
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import json
import warnings
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from hcobs.pipeline.estimate import estimate_profile
from hcobs.roads.accuracy import compare_profiles
from hcobs.roads.iso8608 import generate_iso8608
from hcobs.signals.preparation import SignalWarning
from hcobs.simulation.drive import simulate_drive
from hcobs.vehicles import preset

#: relative errors printed in Table 6 for the three entries, percent
PRINTED_ERRORS = {"cf": 8.1, "cr": 2.2, "kr": 8.3}
#: the three entries as printed
PRINTED_VALUES = {"cf": 368.0, "cr": 391.0, "kr": 21660.0}


def readings():
    """``(label, {cf, cr, kr})`` for the eight sign choices and the printed values."""
    t3 = preset("table3")
    out = []
    for signs in itertools.product((-1, 1), repeat=3):
        values = {
            k: getattr(t3, k) * (1 + s * e / 100)
            for s, (k, e) in zip(signs, PRINTED_ERRORS.items())
        }
        label = " ".join(f"{k}{'+' if s > 0 else '-'}" for s, k in zip(signs, PRINTED_ERRORS))
        out.append((label, values))
    out.append(("as printed", dict(PRINTED_VALUES)))
    return out


def _one_seed(args):
    seed, speed_kmh, length_m = args
    warnings.simplefilter("ignore", SignalWarning)  # resampling notices: not measured here
    speed = speed_kmh / 3.6
    road = generate_iso8608(length_m=length_m, dx_m=0.05, road_class="C", seed=seed).profile
    drive = simulate_drive(preset("table3"), road, speed_mps=speed, noise_percent=10, seed=2)
    rows = []
    for label, values in readings():
        model = dataclasses.replace(preset("table6"), **values)
        est = estimate_profile(drive.recording, model, noise_percent=10.0)
        errors = {
            side: float(compare_profiles(p, road, speed_mps=speed).iri_error_percent)
            for side, p in (
                ("front", est.front_profile()),
                ("rear", est.rear_profile()),
                ("track", est.track_profile()),
            )
        }
        rows.append({"seed": seed, "reading": label, **values, **errors})
    return rows


def _seeds(text):
    if "-" in text:
        lo, hi = (int(s) for s in text.split("-"))
        return list(range(lo, hi + 1))
    return [int(s) for s in text.split(",")]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="1-4", help="road seeds, e.g. 1-8 or 1,3,5")
    parser.add_argument("--speed-kmh", type=float, default=30.0)
    parser.add_argument("--length-m", type=float, default=1000.0)
    parser.add_argument("-o", "--output", default="analysis/out/table6_readings.json")
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args(argv)
    seeds = _seeds(args.seeds)
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        rows = [
            r
            for chunk in pool.map(_one_seed, [(s, args.speed_kmh, args.length_m) for s in seeds])
            for r in chunk
        ]
    out = Path(args.output)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(rows, indent=1))
    default = preset("table6")
    print(
        f"Case 2 at {args.speed_kmh:g} km/h, KF+RTS, IRI error % (Eq. 60), "
        f"road seeds {seeds}: min-max over seeds"
    )
    print(
        f"{'reading':<18}{'cf':>8}{'cr':>8}{'kr':>9}   {'front':>11}  {'rear':>11}  {'track':>11}"
    )
    for label, values in readings():
        mine = [r for r in rows if r["reading"] == label]
        cells = []
        for side in ("front", "rear", "track"):
            e = np.array([r[side] for r in mine])
            cells.append(f"{e.min():5.2f}-{e.max():5.2f}")
        mark = " (hcobs)" if all(np.isclose(values[k], getattr(default, k)) for k in values) else ""
        print(
            f"{label:<18}{values['cf']:>8.1f}{values['cr']:>8.1f}{values['kr']:>9.0f}   "
            f"{cells[0]:>11}  {cells[1]:>11}  {cells[2]:>11}{mark}"
        )
    print(f"rows in {out}")


if __name__ == "__main__":
    main()
