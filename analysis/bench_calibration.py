"""Benchmark: the paper's full hump calibration (150 generations x 200 x 3 runs, one drive).

In one run on one noise-free hump drive (Table 3 car, 10 km/h, 0.30 x 0.05 m
half-sine, phone at 1.8 m, 100 Hz):

1. **hcobs**: :func:`hcobs.calibration.calibrate` with the Table 5 GA, 3 runs, then
   the Nelder–Mead refinement — timed end to end, with the objective for one
   generation (200 individuals, batched frequency responses) timed separately
   (median of ``--repeat``);
2. **baseline**: the same objective for the same individuals evaluated one by one
   with a time-domain simulation — ``control.forced_response`` of
   :func:`hcobs.models.statespace.plant` over the record's time grid (inputs the front and
   rear hump profiles at the individual's speed, linear between samples), then the
   same energy spectra and Eq. 9. ``--baseline-generations`` generations are timed
   and the full calibration (150 x 3 generations, the same number of evaluations
   as the GA made) is extrapolated.

It prints the absolute times, the speed-up per generation and for the whole
calibration, and the agreement of the two objectives on the baseline individuals
(they differ where the 100 Hz linear input of ``forced_response`` misses the
hump's shape). Only ratios measured in one run are meaningful.

Run::

    python -m analysis.bench_calibration [--baseline-generations 2] [--baseline-substeps 1]
        [--repeat 5] [--seed 0]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from hcobs.calibration import (
    GAOptions,
    Hump,
    HumpProblem,
    calibrate,
    measure_record,
    objective,
    search_space,
)
from hcobs.calibration.objective import _misfit
from hcobs.calibration.search import _feasible_draws
from hcobs.simulation.hump import simulate_hump_drive
from hcobs.vehicles import preset

SPEED_MPS = 10 / 3.6
LOCATION_M = 1.8
TOTAL_MASS_KG = 1098.0


def time_domain_objective(params, space, record, measured, hump, substeps=1):
    """Eq. 9 for one individual from ``control.forced_response`` (the baseline).

    With ``substeps`` > 1 the simulation runs on a grid that many times finer than the
    record (the hump's shape resolved better) and its output is taken every ``substeps``.
    """
    import control

    from hcobs.models.statespace import plant
    from hcobs.roads.humps import hump_elevation

    vehicle = space.vehicle(params)
    speed = float(params[-1])
    sys = plant(vehicle, "acc,gyro", location_m=LOCATION_M)
    n = record.n_samples
    t = np.arange((n - 1) * substeps + 1) * (record.dt_s / substeps)
    start = measured.event_start_s  # any time works: the objective has no phase
    front = hump_elevation(
        speed * (t - start), shape=hump.shape, length_m=hump.length_m, height_m=hump.height_m
    )
    rear = hump_elevation(
        speed * (t - start) - vehicle.L,
        shape=hump.shape,
        length_m=hump.length_m,
        height_m=hump.height_m,
    )
    response = control.forced_response(sys, T=t, U=np.vstack([front, rear]))
    y = np.asarray(response.outputs)[:, ::substeps]
    dt = 1.0 / measured.sample_rate_hz
    freq = np.fft.rfftfreq(measured.n_fft, dt)
    band = np.isin(np.round(freq, 9), np.round(measured.frequency_hz, 9))
    total = 0.0
    for row, data in ((0, measured.acc), (1, measured.gyro)):
        x = y[row] - np.mean(y[row])
        S = np.abs(np.fft.rfft(x, measured.n_fft)[band] * dt) ** 2
        total += float(_misfit(S, data, measured.options.norm))  # Eq. 9's term, same norm
    return total


def _arguments(argv):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--baseline-generations", type=int, default=2)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--generations", type=int, default=150)
    parser.add_argument("--population", type=int, default=200)
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument(
        "--baseline-substeps",
        type=int,
        default=1,
        help="forced_response on a grid this many times finer than the record "
        "(1: the record's 100 Hz grid)",
    )
    return parser.parse_args(argv)


def _median_seconds(fn, repeat: int) -> float:
    fn()  # warm-up
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def _time_calibration(args, car, record) -> dict:
    """The full calibration: wall time, GA time per generation, objective evaluations."""
    t0 = time.perf_counter()
    result = calibrate(
        record,
        nominal=car,
        total_mass_kg=TOTAL_MASS_KG,
        location_m=LOCATION_M,
        ga=GAOptions(generations=args.generations, population=args.population),
        runs=args.runs,
        seed=args.seed,
    )
    full_fast = time.perf_counter() - t0
    ga_seconds = sum(r.seconds for r in result.runs)
    return {
        "result": result,
        "full_fast": full_fast,
        "per_gen_ga": ga_seconds / (args.runs * args.generations),
        "evaluations": sum(r.evaluations for r in result.runs) + result.refine_evaluations,
    }


def _time_baseline(args, individuals, space, record, measured, hump) -> dict:
    """The same individuals one by one in the time domain (control.forced_response)."""
    sub = args.baseline_substeps
    time_domain_objective(individuals[0], space, record, measured, hump, sub)  # warm-up
    t0 = time.perf_counter()
    J_slow = np.array(
        [time_domain_objective(p, space, record, measured, hump, sub) for p in individuals]
    )
    per_individual = (time.perf_counter() - t0) / individuals.shape[0]
    return {"J_slow": J_slow, "per_individual": per_individual}


def _report(args, record, individuals, fast: dict, slow: dict, J_fast_all) -> None:
    result, evaluations = fast["result"], fast["evaluations"]
    per_gen_fast, per_gen_ga, full_fast = (
        fast["per_gen_fast"],
        fast["per_gen_ga"],
        fast["full_fast"],
    )
    per_individual, J_slow = slow["per_individual"], slow["J_slow"]
    per_gen_slow = per_individual * args.population
    full_slow = per_individual * evaluations
    rank = np.corrcoef(np.argsort(np.argsort(J_fast_all)), np.argsort(np.argsort(J_slow)))[0, 1]
    rel = np.abs(J_slow - J_fast_all) / J_fast_all
    print(f"hump drive: {record.describe()}")
    print(
        f"GA: {args.generations} generations x {args.population} x {args.runs} runs, "
        f"{evaluations} objective evaluations ({result.refine_evaluations} in the refinement)"
    )
    print()
    print(f"{'':44}{'seconds':>12}")
    print(f"{'hcobs: objective of one generation (batched)':44}{per_gen_fast:>12.4f}")
    print(f"{'hcobs: one GA generation (all included)':44}{per_gen_ga:>12.4f}")
    print(f"{'hcobs: full calibration incl. refinement':44}{full_fast:>12.2f}")
    print(
        f"{'baseline: one individual (forced_response)':44}{per_individual:>12.5f}"
        f"   (input grid {record.dt_s / args.baseline_substeps * 1e3:g} ms)"
    )
    print(f"{'baseline: one generation':44}{per_gen_slow:>12.3f}")
    print(
        f"{'baseline: full calibration (extrapolated)':44}{full_slow:>12.0f}"
        f"   ({full_slow / 3600:.2f} h, from {individuals.shape[0]} individuals timed)"
    )
    print()
    print(f"speed-up per generation, objective only: {per_gen_slow / per_gen_fast:8.1f}x")
    print(f"speed-up per generation, GA included:    {per_gen_slow / per_gen_ga:8.1f}x")
    print(f"speed-up, full calibration:              {full_slow / full_fast:8.1f}x")
    print()
    print(
        f"objective agreement on the {individuals.shape[0]} baseline individuals: "
        f"median relative difference {np.median(rel):.2e}, 90th percentile "
        f"{np.quantile(rel, 0.9):.2e}, rank correlation {rank:.4f}"
    )
    print(
        f"calibration result: J = {result.objective:.3g}, speed {result.speed_mps * 3.6:.4f} km/h"
    )


def main(argv=None) -> int:
    args = _arguments(argv)
    car = preset("table3")
    record = simulate_hump_drive(car, speed_mps=SPEED_MPS, location_m=LOCATION_M, seed=1).recording
    measured = measure_record(record)
    hump = Hump()
    space = search_space(car, total_mass_kg=TOTAL_MASS_KG, location_m=LOCATION_M)
    problem = HumpProblem(space, measured, hump)
    rng = np.random.default_rng(args.seed)
    u, _ = _feasible_draws(problem, args.baseline_generations * args.population, rng, None)
    individuals = space.to_physical(u)
    kw = dict(total_mass_kg=TOTAL_MASS_KG, wheelbase_m=car.L, location_m=LOCATION_M, hump=hump)
    gen = individuals[: args.population]
    # 1. the batched objective for one generation; 2. the full calibration
    per_gen_fast = _median_seconds(lambda: objective(gen, measured, **kw), args.repeat)
    fast = {**_time_calibration(args, car, record), "per_gen_fast": per_gen_fast}
    # 3. baseline: the same individuals one by one in the time domain
    slow = _time_baseline(args, individuals, space, record, measured, hump)
    _report(args, record, individuals, fast, slow, objective(individuals, measured, **kw))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
