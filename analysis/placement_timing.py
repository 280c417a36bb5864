"""Timings of sensor placement: exhaustive search against the relaxation, by candidate count.

In one process, on the Table 3 half-car (12 states, class C road):

1. **unit costs**: one exact observability test (``hcobs.lti.observability`` on a
   set's augmented model, as ``hcobs design`` runs it) and one stationary
   filter/smoother (:func:`hcobs.estimation.kalman.steady_state`, one speed), median of
   ``--repeat``;
2. **channels**: ``hcobs.report.placement.place_sensors`` choosing ``K`` of 5 to 12
   candidate channels, exhaustively and by the relaxation with rounding and swap
   search: wall time, sets, observability tests run (the rest inferred by inclusion),
   whether both found the same set, the relaxation's bound and certified gap;
3. **phones**: ``place_phones`` for 1 and 2 phones along the body, both ways;
4. **beyond the limit** (``--large``): 3 phones among 29 locations (3654 sets, more than
   :data:`hcobs.report.placement.EXHAUSTIVE_LIMIT`), the relaxation with swaps (what
   ``auto`` runs) against the exhaustive search (minutes).

Only ratios measured in one run are meaningful (the machine is shared).

Run::

    python -m analysis.placement_timing [--k 3] [--speeds-kmh 50] [--repeat 5] [--large]
"""

from __future__ import annotations

import argparse
import statistics
import time

from hcobs.models.sensors import parse_sensors
from hcobs.report import placement
from hcobs.report.design import _accuracy_model, _accuracy_process_covariance, _analyse
from hcobs.vehicles import preset

#: Candidate lists of growing size (each extends the previous one).
CANDIDATES = (
    "acc@0.4,acc@2.4,gyro,disp@1.4,angle",
    "acc@0.4,acc@2.4,gyro,disp@1.4,angle,disp@0.4,vel@1.8",
    "acc@0.4,acc@2.4,gyro,disp@1.4,angle,disp@0.4,vel@1.8,disp@2.4,acc@1.4",
    "acc@0.4,acc@2.4,gyro,disp@1.4,angle,disp@0.4,vel@1.8,disp@2.4,acc@1.4,vel@0.4,disp@1.9,"
    "acc@2.9",
)


def _median_s(function, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def unit_costs(car, speed_kmh: float, repeat: int) -> tuple[float, float]:
    """(one observability test, one steady_state at one speed), s."""
    from hcobs.estimation.kalman import steady_state

    sensors = parse_sensors("acc@0.4,disp@2.4,angle", vehicle=car)
    model, A, C, R = _accuracy_model(
        car, sensors, acc_noise_mps2=0.0125, gyro_noise_radps=8.6e-4, dt_s=0.01, highpass_hz=0.15
    )
    Q = _accuracy_process_covariance(model, car, speed_kmh / 3.6, dt_s=0.01, road_class="C")
    test = _median_s(lambda: _analyse(car, sensors.channels, None, 1e-8), repeat)
    solve = _median_s(lambda: steady_state(A, C, Q, R), repeat)
    return test, solve


def _timed(function, *args, **kwargs):
    start = time.perf_counter()
    result = function(*args, **kwargs)
    return result, time.perf_counter() - start


def _row(name: str, exhaustive: dict, t_exh: float, relaxed: dict, t_rel: float) -> str:
    same = exhaustive["chosen"] == relaxed["chosen"]
    gap = relaxed["relative_gap"]
    return (
        f"{name:>14} {exhaustive['n_subsets']:6d} {exhaustive['n_observable']:6d} "
        f"{exhaustive['n_observability_tests']:6d} {t_exh:8.2f} {t_rel:8.2f} "
        f"{'yes' if same else 'NO':>5} {exhaustive['objective_m2']:10.3e} "
        f"{relaxed['objective_m2']:10.3e} {relaxed['bound_m2']:10.3e} "
        f"{'—' if gap is None else f'{100 * gap:.1f} %':>8}"
    )


def _header() -> str:
    return (
        f"{'case':>14} {'sets':>6} {'obs.':>6} {'tests':>6} {'exh. s':>8} {'relax s':>8} "
        f"{'same':>5} {'J exh m²':>10} {'J relax m²':>10} {'bound m²':>10} {'gap':>8}"
    )


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--k", type=int, default=3)
    parser.add_argument("--speeds-kmh", default="50")
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--large", action="store_true", help="add 3 phones among 29 locations")
    args = parser.parse_args(argv)
    speeds = [float(v) for v in args.speeds_kmh.split(",")]
    car = preset("table3")
    test_s, solve_s = unit_costs(car, speeds[0], args.repeat)
    print(
        f"unit costs: observability test {1e3 * test_s:.1f} ms, steady_state {1e3 * solve_s:.1f} ms"
    )
    print(
        f"(a set without inference: {1e3 * (test_s + len(speeds) * solve_s):.1f} ms at "
        f"{len(speeds)} speed(s); exhaustive limit {placement.EXHAUSTIVE_LIMIT} sets)"
    )
    print(f"\nchannels, K = {args.k}, speeds {args.speeds_kmh} km/h")
    print(_header())
    for spec in CANDIDATES:
        m = len(spec.split(","))
        exh, t_exh = _timed(
            placement.place_sensors, car, args.k, spec, method="exhaustive", speeds_kmh=speeds
        )
        rel, t_rel = _timed(
            placement.place_sensors, car, args.k, spec, method="relaxation", speeds_kmh=speeds
        )
        naive = exh["n_subsets"] * test_s + exh["n_observable"] * len(speeds) * solve_s
        row = _row(f"{m} candidates", exh, t_exh, rel, t_rel)
        print(f"{row}   (testing every set: ~{naive:.1f} s)")
    print(
        f"\nphones along the body (0 to 2.8 m by 0.2 m; 0.1 m for 3), speeds {args.speeds_kmh} km/h"
    )
    print(_header())
    for n in (1, 2, 3) if args.large else (1, 2):
        locations = placement.parse_locations("0:2.8:0.1" if n == 3 else "0:2.8:0.2")
        exh, t_exh = _timed(
            placement.place_phones, car, n, locations, method="exhaustive", speeds_kmh=speeds
        )
        rel, t_rel = _timed(
            placement.place_phones, car, n, locations, method="relaxation", speeds_kmh=speeds
        )
        print(f"{_row(f'{n} phone(s)', exh, t_exh, rel, t_rel)}   at {exh['locations_m']} m")


if __name__ == "__main__":
    main()
