"""Accuracy of the road model's ALS (``hcobs tune-noise``) against the drive length.

Simulated drives (:func:`hcobs.simulation.drive.simulate_drive`) of the table3 car at
30 km/h on ISO 8608 class C roads, with white sensor noise of 0.06 m/s² (acc) and
0.003 rad/s (gyro) per sample; for each length (60 s, 300 s, 1200 s) and seed the
relative error of the estimated acc noise, gyro noise and ``Gd(n0)`` (the generated
road's level is exact: its harmonics have the ISO amplitudes), then the mean and the
spread over the seeds, and how often the truth lies within 2 of the reported standard
errors (sampling and model, ``hcobs.pipeline.road_noise``). Then the whiteness of the
raw channels' innovations (NIS and portmanteau; before: the assumed noise 5 times too
small or too large; after: the ALS estimate) over seeds and speeds. Then, on 300 s
drives, the track IRI error (Eq. 60) with the assumed noise right, 5 times too small
and 5 times too large, against the same with the ALS noise (``hcobs estimate --noise
als``), and the whiteness of the innovations.

Run: ``python analysis/als_road_accuracy.py [--seeds 1 2 3] [--lengths 60 300 1200]``.
The figures of ``hcobs.pipeline.road_noise`` (one BLAS thread, on a loaded two-core
machine): the speed and whiteness tables ``--seeds 31 32 33 --speeds-kmh 15 30 60
--no-lengths --no-iri`` (≈ 10 minutes; then ``--seeds 34 35 36``); the lengths
``--seeds 31 32 33 --no-speeds --no-whiteness --no-iri`` (≈ 10 minutes); the IRI
``--seeds 31 32 33 --no-lengths --no-speeds --no-whiteness``; the cost ``--timing
--seeds 31 --speeds-kmh 15 30 60 --no-lengths --no-speeds --no-whiteness --no-iri``.
``--vehicle golden-car``: the quarter-car (no rear tyre). The ALS road model is
tune_noise's default (the window ``b`` = 0.0707 m, the exact rear) unless
``--road-window-m B`` (its sensitivity), ``--rear white`` or ``--time-sample-road``
(the earlier models) say otherwise.
"""

from __future__ import annotations

import argparse
import os

# one BLAS thread: on a loaded two-core machine a threaded LU of 325 states took 20x longer
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np

TRUE_ACC_MPS2 = 0.06
TRUE_GYRO_RADPS = 0.003
ROAD_CLASS = "C"
SPEED_MPS = 30 / 3.6
#: The vehicle preset, set by main().
VEHICLE = {"preset": "table3"}
#: The ALS road model's options of the run (``road_window_m``, ``rear`` of ``tune_noise``;
#: those not set keep tune_noise's defaults), set by main().
ROAD_MODEL: dict[str, float | str | None] = {}


def _tune(recording, car, options=None):
    """``tune_noise`` with the road model of the run (``--road-window-m``, ``--rear``,
    ``--time-sample-road``)."""
    from hcobs.pipeline.road_noise import tune_noise

    return tune_noise(recording, car, options, **ROAD_MODEL)  # type: ignore[arg-type]


def drive(duration_s: float, seed: int, speed_mps: float = SPEED_MPS):
    """``(recording, road, vehicle)`` of a simulated drive of ``duration_s`` seconds."""
    from hcobs.roads import generate_iso8608
    from hcobs.simulation.drive import simulate_drive
    from hcobs.vehicles import preset

    car = preset(VEHICLE["preset"])
    road = generate_iso8608(
        length_m=round(speed_mps * duration_s + max(car.tyre_positions_m) + 5),
        road_class=ROAD_CLASS, seed=seed,
    ).profile  # fmt: skip
    recording = simulate_drive(
        car, road, speed_mps=speed_mps, acc_noise_mps2=TRUE_ACC_MPS2,
        gyro_noise_radps=TRUE_GYRO_RADPS, seed=seed,
    ).recording  # fmt: skip
    return recording, road, car


def _mean_spread(errors) -> str:
    """Mean ± std over the seeds where the value was identified (``n/a`` in none)."""
    found = np.asarray(errors, dtype=float)
    found = found[np.isfinite(found)]
    if found.size == 0:
        return f"{'n/a':>16}"
    return f"{found.mean():+7.1%} ± {found.std():5.1%}"


def _relative(value, truth) -> float:
    return float("nan") if value is None else value / truth - 1.0


def length_table(lengths, seeds) -> list[str]:
    """Mean ± spread (std over seeds) of the relative errors, one row per length."""
    from hcobs.roads.iso8608 import iso8608_gd_n0

    gd_true = iso8608_gd_n0(ROAD_CLASS)
    truths = {"acc_noise_mps2": TRUE_ACC_MPS2, "gyro_noise_radps": TRUE_GYRO_RADPS,
              "road_gd_n0_m3": gd_true}  # fmt: skip
    rows = [
        "length_s  acc_error        gyro_error       gd_n0_error      gyro_identified  "
        "within_2_se (acc gyro gd; sampling-only gyro)  gyro_model_sensitive"
    ]
    for length in lengths:
        errors, covered, sampling, sensitive = [], np.zeros(3, int), 0, 0
        for seed in seeds:
            recording, _, car = drive(length, seed)
            result = _tune(recording, car)
            covered += _covered(result, truths, result.std_errors)
            sampling += _covered(result, truths, result.diagnostics["sampling_std_errors"])[1]
            sensitive += result.diagnostics["model_sensitive"]["gyro_noise_radps"]
            errors.append([
                _relative(result.acc_noise_mps2, TRUE_ACC_MPS2),
                _relative(result.gyro_noise_radps, TRUE_GYRO_RADPS),
                _relative(result.road_gd_n0_m3, gd_true),
            ])  # fmt: skip
        e = np.array(errors)
        cells = [_mean_spread(c) for c in e.T]
        found = f"{np.isfinite(e[:, 1]).sum()}/{len(seeds)}"
        cover = " ".join(str(c) for c in covered) + f" / {len(seeds)}; {sampling}"
        rows.append(f"{length:8g}  " + "  ".join(cells) + f"  {found:15}  {cover:45}  {sensitive}")
    return rows


def _covered(result, truths: dict, errors: dict) -> np.ndarray:
    """Per key (acc, gyro, Gd): the truth within 2 of ``errors`` of the estimate."""
    out = []
    for key, truth in truths.items():
        value, error = getattr(result, key), errors[key]
        out.append(value is not None and error is not None and abs(value - truth) <= 2 * error)
    return np.array(out, dtype=int)


def whiteness_table(speeds_kmh, seeds, length_s: float = 300.0) -> list[str]:
    """Raw channels' NIS and portmanteau before (noise 5x off) and after ALS: pass counts."""
    from hcobs.pipeline.options import EstimateOptions

    rows = ["speed_kmh  factor  before NIS/port pass  after NIS/port pass  "
            "after NIS chi2-band pass  after NIS (mean)  after port p (min)"]  # fmt: skip
    for kmh in speeds_kmh:
        for factor in (0.2, 5.0):
            counts, plain, nis, port = np.zeros(4, int), 0, [], []
            for seed in seeds:
                recording, _, car = drive(length_s, seed, kmh / 3.6)
                assumed = EstimateOptions(acc_noise_mps2=TRUE_ACC_MPS2 * factor,
                                          gyro_noise_radps=TRUE_GYRO_RADPS * factor)  # fmt: skip
                w = _tune(recording, car, assumed).whiteness
                counts += [w[k][t]["passed"] for k in ("before", "after")
                           for t in ("nis", "portmanteau")]  # fmt: skip
                low, high = w["after"]["nis"]["chi2_band"]
                plain += low <= w["after"]["nis"]["statistic"] <= high
                nis.append(w["after"]["nis"]["statistic"])
                port.append(w["after"]["portmanteau"]["p_value"])
            n = len(seeds)
            rows.append(
                f"{kmh:9g}  {factor:6g}  {counts[0]}/{n} {counts[1]}/{n}{'':12}"
                f"{counts[2]}/{n} {counts[3]}/{n}{'':11}{plain}/{n}{'':22}"
                f"{np.mean(nis):.4f}{'':10}{np.min(port):.3g}"
            )
    return rows


def speed_table(speeds_kmh, seeds, length_s: float = 300.0) -> list[str]:
    """Mean ± spread of the relative errors at other speeds (the road moves more per
    sample), how often the truth is within 2 reported standard errors (acc, gyro, Gd)
    and how often each is flagged model-sensitive."""
    from hcobs.roads.iso8608 import iso8608_gd_n0

    truths = {"acc_noise_mps2": TRUE_ACC_MPS2, "gyro_noise_radps": TRUE_GYRO_RADPS,
              "road_gd_n0_m3": iso8608_gd_n0(ROAD_CLASS)}  # fmt: skip
    rows = ["speed_kmh  acc_error        gyro_error       gd_n0_error      lags  "
            "within_2_se (acc gyro gd)  model_sensitive (acc gyro gd)"]  # fmt: skip
    for kmh in speeds_kmh:
        errors, lags, covered, flagged = [], 0, np.zeros(3, int), np.zeros(3, int)
        for seed in seeds:
            recording, _, car = drive(length_s, seed, kmh / 3.6)
            result = _tune(recording, car)
            lags = result.lags
            covered += _covered(result, truths, result.std_errors)
            flagged += [result.diagnostics["model_sensitive"][key] for key in truths]
            errors.append([_relative(getattr(result, key), truth)
                           for key, truth in truths.items()])  # fmt: skip
        cells = [_mean_spread(c) for c in np.array(errors).T]
        n = len(seeds)
        cover = " ".join(str(c) for c in covered) + f" / {n}"
        flags = " ".join(str(c) for c in flagged) + f" / {n}"
        rows.append(f"{kmh:9g}  " + "  ".join(cells) + f"  {lags:4d}  {cover:25}  {flags}")
    return rows


def _iri_error(recording, road, car, options) -> float:
    from hcobs.pipeline.estimate import estimate_profile
    from hcobs.roads.accuracy import compare_profiles

    estimate = estimate_profile(recording, car, options)
    comparison = compare_profiles(estimate.profile("track"), road, speed_mps=SPEED_MPS)
    return float(comparison.iri_error_percent)


def iri_table(seeds, length_s: float = 300.0) -> list[str]:
    """Track IRI error with the assumed noise (×1, ×0.2, ×5 the truth) and with the ALS's."""
    from hcobs.pipeline.options import EstimateOptions

    rows = ["seed  factor  iri_error_assumed_%  iri_error_als_%  before; after: NIS p (acc NIS p)"]
    for seed in seeds:
        recording, road, car = drive(length_s, seed)
        for factor in (1.0, 0.2, 5.0):
            assumed = EstimateOptions(
                acc_noise_mps2=TRUE_ACC_MPS2 * factor,
                gyro_noise_radps=TRUE_GYRO_RADPS * factor,
                road_class=ROAD_CLASS,
            )
            tuned = _tune(recording, car, assumed)
            als = assumed.replace(**tuned.estimate_options())
            w = tuned.whiteness
            white = "; ".join(
                f"{w[k]['nis']['statistic']:.3g} {w[k]['portmanteau']['p_value']:.2g} "
                f"(acc {w[k]['channels']['acc']['nis']['statistic']:.3g} "
                f"{w[k]['channels']['acc']['portmanteau']['p_value']:.2g})"
                for k in ("before", "after")
            )
            rows.append(
                f"{seed:4d}  {factor:6g}  {_iri_error(recording, road, car, assumed):19.3f}  "
                f"{_iri_error(recording, road, car, als):15.3f}  {white}"
            )
    return rows


def _median_s(run, repeats: int = 3) -> float:
    import time

    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    return float(np.median(times))


def _part_times(result, seed: int, length_s: float) -> tuple[float, float, float, float]:
    """Seconds of the exact model's predictor (QZ, doubling) and innovations (Schur-form
    recursion, LinearRecursion's dense blocks) on white data of the drive's length."""
    import functools

    from hcobs.estimation import als
    from hcobs.estimation.kalman import steady_state
    from hcobs.lti.iir import LinearRecursion
    from hcobs.pipeline.road_noise import _doubling_predictor

    model = result.model
    Q = model.process_covariance(result.road_gd_n0_m3)
    R = model.measurement_covariance({"acc": TRUE_ACC_MPS2, "gyro": TRUE_GYRO_RADPS})
    qz = _median_s(functools.partial(steady_state, model.A, model.C, Q, R))
    doubling = _median_s(functools.partial(_doubling_predictor, model, Q, R))
    L, _ = _doubling_predictor(model, Q, R)
    y = np.random.default_rng(seed).normal(size=(int(length_s * 100), model.C.shape[0]))
    blocks = _median_s(functools.partial(als.predictor_innovations, model.A, model.C, L, y))
    # the predictor's recursion in the Schur form (LinearRecursion's choice below
    # DENSE_MIN_STATES states), with the same output C x̂
    schur = LinearRecursion(model.A - L @ model.C, L, method="schur", output_matrix=model.C)
    schur_s = _median_s(functools.partial(schur.run, y), 1)
    return qz, doubling, schur_s, blocks


def timing_table(speeds_kmh, seed: int, length_s: float = 300.0) -> list[str]:
    """Wall time of ``tune_noise`` per road model, and of the exact-rear model's Kalman
    predictor (QZ against doubling) and its innovations (Schur-form recursion against
    blocks), all in this process (medians of three for the parts)."""
    import time

    from hcobs.pipeline.road_noise import tune_noise

    rows = ["speed_kmh  states (time-sample white exact)  tune_noise_s (time-sample white exact)  "
            "exact: predictor QZ/doubling s  innovations Schur/blocks s"]  # fmt: skip
    for kmh in speeds_kmh:
        recording, _, car = drive(length_s, seed, kmh / 3.6)
        states, seconds, results = [], [], []
        for road in ({"road_window_m": None}, {"rear": "white"}, {"rear": "exact"}):
            start = time.perf_counter()
            results.append(tune_noise(recording, car, **road))
            seconds.append(time.perf_counter() - start)
            states.append(results[-1].model.n_states)
        qz, doubling, schur, blocks = _part_times(results[-1], seed, length_s)
        rows.append(
            f"{kmh:9g}  {states[0]:5d} {states[1]:5d} {states[2]:5d}{'':16}"
            f"{seconds[0]:7.1f} {seconds[1]:7.1f} {seconds[2]:7.1f}{'':18}"
            f"{qz:6.2f} / {doubling:5.2f}{'':17}{schur:6.2f} / {blocks:5.2f}"
        )
    return rows


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    parser.add_argument("--lengths", type=float, nargs="+", default=[60.0, 300.0, 1200.0])
    parser.add_argument("--speeds-kmh", type=float, nargs="+", default=[15.0, 60.0])
    parser.add_argument("--no-iri", action="store_true", help="skip the IRI table")
    parser.add_argument("--no-lengths", action="store_true", help="skip the length table")
    parser.add_argument("--no-speeds", action="store_true", help="skip the speed table")
    parser.add_argument("--timing", action="store_true",
                        help="the cost table (seed: the first; speeds: --speeds-kmh)")  # fmt: skip
    parser.add_argument("--no-whiteness", action="store_true", help="skip the whiteness table")
    parser.add_argument("--vehicle", default="table3", help="preset (golden-car: quarter-car)")
    parser.add_argument(
        "--road-window-m",
        type=float,
        default=None,
        help="the ALS model's road window b (default: tune_noise's)",
    )
    parser.add_argument(
        "--rear",
        choices=("exact", "white"),
        default=None,
        help="the windowed model's rear tyre (default: tune_noise's)",
    )
    parser.add_argument("--time-sample-road", action="store_true",
                        help="the road linear between time samples (no window)")  # fmt: skip
    args = parser.parse_args(argv)
    VEHICLE["preset"] = args.vehicle
    if args.road_window_m is not None:
        ROAD_MODEL["road_window_m"] = args.road_window_m
    if args.time_sample_road:
        ROAD_MODEL["road_window_m"] = None
    if args.rear is not None:
        ROAD_MODEL["rear"] = args.rear
    print(f"{args.vehicle}, road model {ROAD_MODEL or 'default'}, {SPEED_MPS * 3.6:g} km/h, "
          f"class {ROAD_CLASS}, acc {TRUE_ACC_MPS2} m/s², gyro {TRUE_GYRO_RADPS} rad/s; "
          f"seeds {args.seeds}")  # fmt: skip
    if args.timing:
        print("\n".join(timing_table(args.speeds_kmh, args.seeds[0])))
        print()
    if not args.no_lengths:
        print("\n".join(length_table(args.lengths, args.seeds)))
        print()
    if not args.no_speeds:
        print("\n".join(speed_table(args.speeds_kmh, args.seeds)))
        print()
    if not args.no_whiteness:
        speeds = sorted({round(SPEED_MPS * 3.6, 9), *args.speeds_kmh})
        print("\n".join(whiteness_table(speeds, args.seeds)))
    if not args.no_iri:
        print()
        print("\n".join(iri_table(args.seeds)))


if __name__ == "__main__":
    main()
