"""Where the raw channels' innovations after ``hcobs tune-noise``'s ALS are coloured.

The drives of ``analysis/als_road_accuracy.py``'s whiteness table (table3 car, class C,
5 minutes, acc 0.06 m/s², gyro 0.003 rad/s, the assumed noise 5 times too small or
too large). For each drive, the innovations that ``whiteness["after"]`` tests (the raw
channels' predictor with the ALS estimate, caught from ``tune_noise``'s model check):

* the portmanteau p-value (10 lags) against a white null (the test before the
  high-pass null) and against the high-pass's null
  (:func:`hcobs.estimation.whiteness.highpass_autocorrelation`, what ``tune_noise``
  reports), jointly and per channel;
* per channel, the mean of the lag-1..10 sample autocorrelations (the high-pass's own is
  −0.0042; the sampling standard error of one is ``1 / √n`` ≈ 0.006, of the mean of ten
  ≈ 0.002), and the largest ``|r_j − ρ_j|`` with its lag, in units of ``1 / √n``;
* the largest cross-correlation ``|r_acc,gyro(j)|``, ``0 < |j| ≤ 10``, in units of
  ``1 / √n``;
* the joint portmanteau p-value (high-pass null) of the same predictor with the *true*
  noise and ``Gd(n0)``: a model error shows there too, an error of the estimate does not.

Then the pass counts per speed. Run: ``python analysis/whiteness_failures.py --seeds 31
32 33 34 35 36 --speeds-kmh 15 30 60`` (≈ 15 minutes on a loaded two-core machine).
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np


def _correlations(e: np.ndarray, lags: int) -> tuple[np.ndarray, np.ndarray]:
    """``(r, x)``: each channel's lag 1..lags autocorrelation (lags, p) and the
    cross-correlation of channels 0 and 1 at lags −lags..lags."""
    from whiteness_calibration import autocorrelation

    c = e - e.mean(axis=0)
    s = np.sqrt(np.einsum("kp,kp->p", c, c))
    auto = autocorrelation(e, lags)
    cross = [c[j:, 0] @ c[: c.shape[0] - j, 1] if j > 0 else
             c[: c.shape[0] + j, 0] @ c[-j:, 1] for j in range(-lags, lags + 1) if j]  # fmt: skip
    return auto, np.array(cross) / (s[0] * s[1])


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[31, 32, 33, 34, 35, 36])
    parser.add_argument("--speeds-kmh", type=float, nargs="+", default=[15.0, 30.0, 60.0])
    parser.add_argument("--factors", type=float, nargs="+", default=[0.2, 5.0])
    args = parser.parse_args(argv)

    import sys

    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    import als_road_accuracy as bench

    import hcobs.pipeline.road_noise as rn
    from hcobs.constants import DEFAULT_DT_S
    from hcobs.estimation.whiteness import highpass_autocorrelation, portmanteau_test
    from hcobs.pipeline.options import EstimateOptions
    from hcobs.roads.iso8608 import iso8608_gd_n0

    gd_true = float(iso8608_gd_n0(bench.ROAD_CLASS))

    caught = {}
    model_check = rn._model_check

    def spy(*a, **k):
        check = model_check(*a, **k)
        caught["raw"], caught["prepared"] = check.raw, a[0]
        return check

    rn._model_check = spy
    lags = rn.WHITENESS_LAGS
    null = highpass_autocorrelation(lags, sample_rate_hz=1.0 / DEFAULT_DT_S)  # the drives' rate
    print(
        "speed  seed factor  n      p(white)  p(null)   reported  | acc: p(w) p(null) "
        "mean r  max|r-rho|@lag | gyro: p(w) p(null) mean r  max|r-rho|@lag | max|x| p(true)  "
        "acc_err gyro_err gd_err"
    )
    passes: dict[float, np.ndarray] = {}
    for kmh in args.speeds_kmh:
        passes[kmh] = np.zeros(4, int)
        for seed in args.seeds:
            recording, _, car = bench.drive(300.0, seed, kmh / 3.6)
            for factor in args.factors:
                assumed = EstimateOptions(
                    acc_noise_mps2=bench.TRUE_ACC_MPS2 * factor,
                    gyro_noise_radps=bench.TRUE_GYRO_RADPS * factor,
                )
                result = rn.tune_noise(recording, car, assumed)
                e = caught["raw"].innovations
                n = e.shape[0]
                white = portmanteau_test(e, lags).p_value
                nulled = portmanteau_test(e, lags, null_autocorrelation=null).p_value
                reported = result.whiteness["after"]["portmanteau"]["p_value"]
                prepared = caught["prepared"]
                true_R = prepared.raw.measurement_covariance(
                    {"acc": bench.TRUE_ACC_MPS2, "gyro": bench.TRUE_GYRO_RADPS}
                )
                Y_raw = prepared.Y[:, list(prepared.raw_columns)]
                _, e_true, _ = rn._predict(prepared.raw, Y_raw, gd_true, true_R, prepared.ends)
                truth = portmanteau_test(e_true, lags, null_autocorrelation=null).p_value
                auto, cross = _correlations(e, lags)
                cells = []
                for ch in range(2):
                    pw = portmanteau_test(e[:, [ch]], lags).p_value
                    pn = portmanteau_test(e[:, [ch]], lags, null_autocorrelation=null).p_value
                    excess = np.abs(auto[:, ch] - null) * np.sqrt(n)
                    j = int(np.argmax(excess))
                    cells.append(f"{pw:8.2g} {pn:8.2g} {auto[:, ch].mean():+.4f} "
                                 f"{excess[j]:4.1f}@{j + 1:<2d}")  # fmt: skip
                errors = [
                    np.nan if v is None else v / t - 1
                    for v, t in ((result.acc_noise_mps2, bench.TRUE_ACC_MPS2),
                                 (result.gyro_noise_radps, bench.TRUE_GYRO_RADPS),
                                 (result.road_gd_n0_m3, gd_true))
                ]  # fmt: skip
                passes[kmh] += [white >= 0.05, nulled >= 0.05, reported >= 0.05, truth >= 0.05]
                print(f"{kmh:5g} {seed:5d} {factor:5g} {n:6d} {white:9.2g} {nulled:9.2g} "
                      f"{reported:9.2g} | " + " | ".join(cells)
                      + f" | {np.abs(cross).max() * np.sqrt(n):5.1f} {truth:9.2g}  "
                      + " ".join(f"{x:+.3f}" for x in errors))  # fmt: skip
    total = len(args.seeds) * len(args.factors)
    for kmh, (white, nulled, reported, truth) in passes.items():
        print(
            f"{kmh:g} km/h: portmanteau passed, white null {white}/{total}, "
            f"high-pass null {nulled}/{total}, as reported {reported}/{total}; "
            f"with the true noise (high-pass null) {truth}/{total}"
        )


if __name__ == "__main__":
    main()
