"""Benchmark: the paper's full hump calibration (150 generations x 200 x 3 runs, one drive).

In one run on one noise-free hump drive (Table 3 car, 10 km/h, 0.30 x 0.05 m
half-sine, phone at 1.8 m, 100 Hz):

1. **objective**: :func:`hcobs.calibration.objective` for one generation of the three
   runs stepped together (600 individuals) against a plain implementation in the
   same process — the batched ``numpy.linalg.solve`` of ``(K − ω²M + jωC) q = P y``
   over (population, frequency), the matrices from Eq. 1's coupling pattern
   (:func:`hcobs.vehicles.halfcar.coupling_matrix`, broadcast), the hump's complex
   transform, ``|.|²`` summed over the images — and their agreement (median of
   ``--repeat``);
2. **calibration**: :func:`hcobs.calibration.calibrate` with the Table 5 GA, 3 runs,
   then the refinement — timed end to end in the process;
3. **command**: ``hcobs calibrate`` of a 5 % noise drive as a user runs it (one process,
   the paper's configuration with the refinement) against the CLI's start-up, ``hcobs
   design --sensors acc,gyro``, median of ``--cli-repeat`` runs each, alternated;
4. **time-domain baseline** (``--baseline-generations`` > 0): the same objective for
   the same individuals one by one with ``control.forced_response`` of
   :func:`hcobs.models.statespace.plant` over the record's time grid, extrapolated
   to the full calibration;
5. **before/after** (``--previous-repeat`` > 0): the calibration code of
   :data:`BASELINE_COMMIT` (read by ``git show`` and imported under another name,
   :func:`baseline_calibration`) against today's, in the same process, alternated:
   the objective of one generation (600 individuals) and the whole calibration (wall
   and CPU time, best of the repeats), with the equality of the results (the GA
   runs' best individuals, the largest relative difference of J and of the refined
   parameters).

Only ratios measured in one run are meaningful (the machine is shared).

Run::

    python -m analysis.bench_calibration [--repeat 5] [--cli-repeat 3] [--seed 0]
        [--baseline-generations 0] [--baseline-substeps 1] [--previous-repeat 2]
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
from hcobs.calibration.objective import _residuals, misfit_from_residuals
from hcobs.calibration.search import _feasible_draws
from hcobs.simulation.hump import simulate_hump_drive
from hcobs.vehicles import preset

#: The commit whose calibration code is the "before" of the before/after comparison: the
#: code as it stood when issue 14's work on ``hcobs calibrate`` began.
BASELINE_COMMIT = "3332ee47492d82f6d484b1577011de72ad1b8bc4"
#: The calibration modules in the order they import each other.
CALIBRATION_MODULES = (
    "parameters",
    "hump",
    "response",
    "spectra",
    "objective",
    "screening",
    "space",
    "search",
    "orchestration",
)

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
    spectra = []
    for row in (0, 1):
        x = y[row] - np.mean(y[row])
        spectra.append(np.abs(np.fft.rfft(x, measured.n_fft)[band] * dt) ** 2)
    return float(
        misfit_from_residuals(_residuals(spectra[0], spectra[1], measured), measured.options.norm)
    )


def baseline_calibration(commit: str = BASELINE_COMMIT):
    """The calibration package as of ``commit``, imported as ``_baseline_calibration``.

    Each module's source comes from ``git show commit:hcobs/calibration/<name>.py`` with
    its ``hcobs.calibration.`` imports pointed at the copy; everything outside the
    package (vehicles, recordings) is today's. ``None`` without git or the commit.
    """
    import subprocess
    import sys
    import types
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    package = types.ModuleType("_baseline_calibration")
    package.__path__ = []
    sys.modules[package.__name__] = package
    for name in CALIBRATION_MODULES:
        try:
            source = subprocess.run(
                ["git", "-C", str(root), "show", f"{commit}:hcobs/calibration/{name}.py"],
                capture_output=True,
                text=True,
                check=True,
            ).stdout
        except (OSError, subprocess.CalledProcessError):
            return None
        module = types.ModuleType(f"{package.__name__}.{name}")
        sys.modules[module.__name__] = module
        code = source.replace("hcobs.calibration.", f"{package.__name__}.")
        exec(compile(code, f"{commit[:10]}:hcobs/calibration/{name}.py", "exec"), module.__dict__)
        setattr(package, name, module)
    return package


def _run_calibration(module, record, car, args):
    """One calibration (``module`` is today's or the baseline's orchestration); wall, CPU."""
    wall, cpu = time.perf_counter(), time.process_time()
    result = module.calibrate(
        record,
        nominal=car,
        total_mass_kg=TOTAL_MASS_KG,
        location_m=LOCATION_M,
        ga=module_ga_options(module, args),
        runs=args.runs,
        seed=args.seed,
    )
    return result, time.perf_counter() - wall, time.process_time() - cpu


def module_ga_options(module, args):
    """The GA options of the package ``module`` belongs to (its own class)."""
    import sys

    search = sys.modules[module.__name__.rsplit(".", 1)[0] + ".search"]
    return search.GAOptions(generations=args.generations, population=args.population)


def _before_after(args, car, record, individuals) -> dict | None:
    """Baseline against today's code, alternated: objective and calibration, and equality."""
    from hcobs.calibration import orchestration

    old = baseline_calibration()
    if old is None:
        return None
    kw = dict(total_mass_kg=TOTAL_MASS_KG, wheelbase_m=car.L, location_m=LOCATION_M)
    measured = {"old": old.spectra.measure_record(record), "new": measure_record(record)}
    humps = {"old": old.hump.Hump(), "new": Hump()}
    objectives = {"old": old.objective.objective, "new": objective}
    J = {k: objectives[k](individuals, measured[k], **kw, hump=humps[k]) for k in objectives}
    seconds: dict[str, list[float]] = {"old": [], "new": []}
    for _ in range(max(args.repeat, 1)):
        for key, fn in objectives.items():
            t0 = time.process_time()
            fn(individuals, measured[key], **kw, hump=humps[key])
            seconds[key].append(time.process_time() - t0)
    runs: dict[str, list] = {"old": [], "new": []}
    for _ in range(args.previous_repeat):
        for key, module in (("old", old.orchestration), ("new", orchestration)):
            runs[key].append(_run_calibration(module, record, car, args))
    (res_old, *_), (res_new, *_) = runs["old"][0], runs["new"][0]
    p_old = np.array(list(res_old.parameters.values()))
    p_new = np.array(list(res_new.parameters.values()))
    return {
        "objective": {k: min(v) for k, v in seconds.items()},
        "individuals": individuals.shape[0],
        "J_difference": float(np.max(np.abs(J["new"] - J["old"]) / J["old"])),
        "wall": {k: min(r[1] for r in v) for k, v in runs.items()},
        "cpu": {k: min(r[2] for r in v) for k, v in runs.items()},
        "ga_identical": all(
            np.array_equal(a.params, b.params) for a, b in zip(res_old.runs, res_new.runs)
        ),
        "ga_J_difference": max(
            abs(a.objective - b.objective) / a.objective for a, b in zip(res_old.runs, res_new.runs)
        ),
        "refined": (res_old.objective, res_new.objective),
        "parameter_difference": float(np.max(np.abs(p_new - p_old) / np.abs(p_old))),
    }


def _report_before_after(change: dict | None) -> None:
    if change is None:
        print(f"before/after: the baseline {BASELINE_COMMIT[:10]} is not in this repository")
        return
    print()
    print(f"before/after (baseline {BASELINE_COMMIT[:10]}, same process, best of the repeats)")
    print(f"{'':40}{'before':>10}{'after':>10}{'ratio':>8}")
    rows = (
        (f"objective, {change['individuals']} individuals, CPU s", change["objective"]),
        ("calibration, wall s", change["wall"]),
        ("calibration, CPU s", change["cpu"]),
    )
    for label, pair in rows:
        ratio = pair["old"] / pair["new"]
        print(f"{label:40}{pair['old']:>10.3f}{pair['new']:>10.3f}{ratio:>7.2f}x")
    print(
        f"objective: largest relative difference of J {change['J_difference']:.1e}; GA runs' best "
        f"individuals {'identical' if change['ga_identical'] else 'DIFFERENT'} (their J within "
        f"{change['ga_J_difference']:.1e}); refined J {change['refined'][0]:.10g} -> "
        f"{change['refined'][1]:.10g}, parameters within {change['parameter_difference']:.1e}"
    )


def _arguments(argv):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--baseline-generations", type=int, default=0)
    parser.add_argument("--cli-repeat", type=int, default=3)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--generations", type=int, default=150)
    parser.add_argument("--population", type=int, default=200)
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument(
        "--previous-repeat",
        type=int,
        default=2,
        help="calibrations with the baseline's code and today's, alternated (0: skip)",
    )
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
        "per_gen_ga": ga_seconds / args.generations,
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


def plain_model_spectra(params, measured, *, total_mass_kg, wheelbase_m, location_m, hump):
    """The plain implementation: batched 4x4 solves over (population, frequency, image)."""
    from hcobs.calibration.parameters import unknown_columns
    from hcobs.vehicles.halfcar import coupling_matrix

    c = {k: v[:, 0] for k, v in unknown_columns(params).items()}
    Lf, Lr = c["Lf"], wheelbase_m - c["Lf"]
    mr = total_mass_kg - c["mH"] - c["mf"]
    K = coupling_matrix(Lf, Lr, c["kf"], c["kr"], c["ktf"], c["ktr"])  # (n, 4, 4), Eq. 1
    C = coupling_matrix(Lf, Lr, c["cf"], c["cr"], 0.0, 0.0)
    M = np.zeros_like(K)
    for i, mass in enumerate((c["mH"], c["Iz"], c["mf"], mr)):
        M[:, i, i] = mass
    terms = measured.options.alias_terms
    f = (
        measured.frequency_hz[None, :]
        - np.arange(-terms, terms + 1)[:, None] * measured.sample_rate_hz
    )
    w = 2 * np.pi * f.ravel()
    V = c["V"][:, None]
    Z = (
        -(w**2)[None, :, None, None] * M[:, None]
        + 1j * w[None, :, None, None] * C[:, None]
        + K[:, None]
    )
    yf = hump.transform(w[None, :] / V) / V
    y = np.zeros((*Z.shape[:2], 4), dtype=complex)
    y[..., 2] = c["ktf"][:, None] * yf  # the tyres' forces on the axles
    y[..., 3] = c["ktr"][:, None] * yf * np.exp(-1j * w[None, :] * wheelbase_m / V)
    q = np.linalg.solve(Z, y[..., None])[..., 0]
    acc = -(w**2) * (q[..., 0] + (location_m - Lf)[:, None] * q[..., 1])
    gyro = 1j * w * q[..., 1]
    n, n_f = params.shape[0], measured.frequency_hz.size
    return tuple((np.abs(x) ** 2).reshape(n, -1, n_f).sum(axis=1) for x in (acc, gyro))


def _objective_ratio(args, measured, individuals, kw) -> dict:
    """hcobs's objective against the plain batched solve, same individuals, alternated."""
    from hcobs.calibration import model_spectra

    fast_a, fast_g = model_spectra(individuals, measured, **kw)
    plain_a, plain_g = plain_model_spectra(individuals, measured, **kw)
    agreement = max(
        float(np.max(np.abs(fast_a - plain_a) / plain_a)),
        float(np.max(np.abs(fast_g - plain_g) / plain_g)),
    )
    fast: list[float] = []
    plain: list[float] = []
    for _ in range(args.repeat):
        for times, fn in ((fast, objective), (plain, None)):
            t0 = time.perf_counter()
            if fn is None:
                plain_model_spectra(individuals, measured, **kw)
            else:
                fn(individuals, measured, **kw)
            times.append(time.perf_counter() - t0)
    return {"fast": float(np.median(fast)), "plain": float(np.median(plain)), "agree": agreement}


def _cli_times(args, folder) -> dict:
    """``hcobs calibrate`` of a 5 % noise drive and the CLI start-up, alternated, medians."""
    import subprocess
    import sys

    hump = str(folder / "hump.csv")
    run = [sys.executable, "-m", "hcobs"]
    subprocess.run(
        [
            *run,
            "simulate-hump",
            "--vehicle",
            "table3",
            "--speed-kmh",
            "10",
            "--noise-percent",
            "5",
            "--seed",
            "1",
            "-o",
            hump,
        ],
        check=True,
        capture_output=True,
    )
    commands = {
        "start-up": [*run, "design", "--sensors", "acc,gyro"],
        "calibrate": [
            *run,
            "calibrate",
            hump,
            "--nominal",
            "table3",
            "--total-mass-kg",
            "1098",
            "--location",
            "1.8",
            "--seed",
            str(args.seed),
            "-o",
            str(folder / "fit.toml"),
        ],
    }
    times: dict[str, list[float]] = {name: [] for name in commands}
    for _ in range(args.cli_repeat):
        for name, command in commands.items():
            t0 = time.perf_counter()
            subprocess.run(command, check=True, capture_output=True)
            times[name].append(time.perf_counter() - t0)
    return {name: float(np.median(t)) for name, t in times.items()}


def _report(args, record, ratio: dict, fast: dict, cli: dict, slow: dict | None) -> None:
    result, evaluations = fast["result"], fast["evaluations"]
    print(f"hump drive: {record.describe()}")
    print(
        f"GA: {args.generations} generations x {args.population} x {args.runs} runs (stepped "
        f"together), {evaluations} objective evaluations ({result.refine_evaluations} in the "
        "refinement)"
    )
    print()
    n = args.runs * args.population
    print(f"{'':52}{'seconds':>10}")
    print(f"{f'objective, one generation of {n} (hcobs)':52}{ratio['fast']:>10.4f}")
    print(f"{f'objective, one generation of {n} (plain solve)':52}{ratio['plain']:>10.4f}")
    print(f"{'one GA generation of all runs (all included)':52}{fast['per_gen_ga']:>10.4f}")
    print(f"{'full calibration incl. refinement (in process)':52}{fast['full_fast']:>10.2f}")
    print(f"{'hcobs calibrate, 5 % noise drive (command)':52}{cli['calibrate']:>10.2f}")
    print(f"{'start-up: hcobs design --sensors acc,gyro':52}{cli['start-up']:>10.2f}")
    print()
    print(
        f"objective speed-up over the plain batched solve: {ratio['plain'] / ratio['fast']:6.1f}x"
        f" (largest relative difference of the spectra {ratio['agree']:.1e})"
    )
    print(
        f"hcobs calibrate / start-up:{'':22}{cli['calibrate'] / cli['start-up']:6.2f}x"
        "   (issue 14: <= 3)"
    )
    print(
        f"calibration result: J = {result.objective:.3g}, speed {result.speed_mps * 3.6:.4f} km/h"
    )
    if slow is not None:
        per_gen_slow = slow["per_individual"] * args.population
        full_slow = slow["per_individual"] * evaluations
        print(
            f"time-domain baseline: {slow['per_individual']:.5f} s per individual, "
            f"{per_gen_slow:.3f} s per generation of {args.population}, full calibration "
            f"~{full_slow:.0f} s (extrapolated): "
            f"{full_slow / fast['full_fast']:.0f}x the calibration"
        )


def main(argv=None) -> int:
    import tempfile
    from pathlib import Path

    args = _arguments(argv)
    car = preset("table3")
    record = simulate_hump_drive(car, speed_mps=SPEED_MPS, location_m=LOCATION_M, seed=1).recording
    measured = measure_record(record)
    hump = Hump()
    space = search_space(car, total_mass_kg=TOTAL_MASS_KG, location_m=LOCATION_M)
    problem = HumpProblem(space, measured, hump)
    rng = np.random.default_rng(args.seed)
    u, _ = _feasible_draws(problem, args.runs * args.population, rng, None)
    individuals = space.to_physical(u)
    kw = dict(total_mass_kg=TOTAL_MASS_KG, wheelbase_m=car.L, location_m=LOCATION_M, hump=hump)
    ratio = _objective_ratio(args, measured, individuals, kw)
    fast = {**_time_calibration(args, car, record)}
    with tempfile.TemporaryDirectory() as folder:
        cli = _cli_times(args, Path(folder))
    slow = None
    if args.baseline_generations > 0:
        timed = individuals[: args.baseline_generations * args.population]
        slow = _time_baseline(args, timed, space, record, measured, hump)
    _report(args, record, ratio, fast, cli, slow)
    change = _before_after(args, car, record, individuals) if args.previous_repeat > 0 else None
    if args.previous_repeat > 0:
        _report_before_after(change)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
