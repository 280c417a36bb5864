"""Are the whiteness tests of ``hcobs tune-noise`` calibrated? Exact-model records.

Records simulated from the raw channels' ALS model itself
(:func:`hcobs.pipeline.road_noise.raw_channel_model`, table3 car, acc + gyro at the
default phone location, ISO class C, acc 0.06 m/s², gyro 0.003 rad/s per sample): no
model error. The Kalman predictor of the *true* ``(Q, R)`` runs on them as
``tune_noise`` runs it (steady-state gain, state started at 0, ``1 / highpass_hz``
seconds cut at each end), and NIS and the portmanteau test (10 lags) judge its
innovations at ``alpha = 0.05``:

* ``raw``: on the simulated channels as they are;
* ``high-passed``: after the preparation's high-pass (:func:`hcobs.signals.preparation.
  highpass`, 0.15 Hz), as ``tune_noise`` prepares a drive;
* ``high-passed, null``: the same innovations against the high-pass's own null
  autocorrelation (:func:`hcobs.estimation.whiteness.highpass_autocorrelation`).

Each rejection rate should be ≈ 5 % (binomial standard error ≈ 2.2 % over 100 records).

Run: ``python analysis/whiteness_calibration.py [--records 100] [--speeds-kmh 30]
[--duration-s 300]``.
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np

from hcobs.constants import DEFAULT_DT_S as DT_S
from hcobs.constants import HIGHPASS_CUTOFF_HZ as HIGHPASS_HZ

TRUE_ACC_MPS2 = 0.06
TRUE_GYRO_RADPS = 0.003


def raw_model(speed_mps: float):
    from hcobs.models.sensors import parse_sensors
    from hcobs.pipeline.road_noise import raw_channel_model
    from hcobs.vehicles import preset

    car = preset("table3")
    sensors = parse_sensors("acc,gyro", location_m=1.8, vehicle=car)
    model, _ = raw_channel_model(
        car, sensors, speed_mps=speed_mps, dt_s=DT_S, highpass_hz=HIGHPASS_HZ
    )
    return model


def simulate(model, Q: np.ndarray, R: np.ndarray, n: int, rng, burn: int) -> np.ndarray:
    """``y[k] = C x[k] + v[k]``, ``x[k+1] = A x[k] + w[k]`` (``w ~ N(0, Q)`` on all
    states: ``Q`` is the full ``G Q_road Gᵀ``), from 0 after ``burn`` steps dropped."""
    import scipy.signal

    nx = model.n_states
    # factor Q (positive semidefinite, of low rank) by its eigen-decomposition
    values, vectors = np.linalg.eigh(Q)
    keep = values > 1e-12 * values.max()
    F = vectors[:, keep] * np.sqrt(values[keep])
    w = rng.standard_normal((n + burn, F.shape[1])) @ F.T
    system = scipy.signal.StateSpace(model.A, np.eye(nx), model.C, np.zeros((2, nx)), dt=DT_S)
    _, y, _ = scipy.signal.dlsim(system, w)
    v = rng.standard_normal((n + burn, 2)) @ np.linalg.cholesky(R).T
    return (y + v)[burn:]


def rates(speed_kmh: float, records: int, duration_s: float, seed: int) -> list[str]:
    from hcobs.estimation.whiteness import (
        highpass_autocorrelation,
        nis_test,
        portmanteau_test,
    )
    from hcobs.pipeline.road_noise import WHITENESS_LAGS, _predict, _settling_samples
    from hcobs.roads.iso8608 import iso8608_gd_n0
    from hcobs.signals.preparation import highpass

    model = raw_model(speed_kmh / 3.6)
    gd = float(iso8608_gd_n0("C"))
    Q = model.process_covariance(gd)
    # the sensors' white noise, and the R that tune_noise's model gives it: the same
    # noise after the high-pass (hcobs.estimation.noise.noise_variances)
    white = np.diag([TRUE_ACC_MPS2**2, TRUE_GYRO_RADPS**2])
    assert model.channels == ("acc", "gyro")
    R = model.measurement_covariance({"acc": TRUE_ACC_MPS2, "gyro": TRUE_GYRO_RADPS})
    ends = _settling_samples(HIGHPASS_HZ, DT_S)
    n = round(duration_s / DT_S)
    null = highpass_autocorrelation(
        WHITENESS_LAGS, sample_rate_hz=1 / DT_S, highpass_hz=HIGHPASS_HZ
    )
    rng = np.random.default_rng(seed)
    rejected = np.zeros((3, 2), int)
    worst = []
    for _ in range(records):
        y = simulate(model, Q, white, n, rng, burn=2000)
        prepared = highpass(y, sample_rate_hz=1 / DT_S, cutoff_hz=HIGHPASS_HZ)
        for row, (data, noise) in enumerate(((y, white), (prepared, R))):
            _, e, S = _predict(model, data, gd, noise, ends)
            rejected[row] += [
                not nis_test(e, S).passed,
                not portmanteau_test(e, WHITENESS_LAGS).passed,
            ]
            if row == 1:
                rejected[2] += [
                    not nis_test(e, S).passed,
                    not portmanteau_test(e, WHITENESS_LAGS, null_autocorrelation=null).passed,
                ]
                worst.append(float(np.abs(autocorrelation(e, WHITENESS_LAGS)).max()))
    out = [
        f"{speed_kmh:g} km/h, {model.n_states} states, {records} records of {e.shape[0]} "
        f"innovation samples (p = 2, {WHITENESS_LAGS} lags); rejection rate at alpha = 0.05:"
    ]
    for name, (nis, port) in zip(("raw", "high-passed", "high-passed, null"), rejected):
        out.append(f"  {name:20s} NIS {nis / records:6.1%}   portmanteau {port / records:6.1%}")
    out.append(f"  high-passed: mean largest |lag-1..{WHITENESS_LAGS} autocorrelation| "
               f"{np.mean(worst):.4f}; the high-pass's own {null[0]:+.5f}")  # fmt: skip
    return out


def autocorrelation(e: np.ndarray, lags: int) -> np.ndarray:
    """Each channel's lag ``1..lags`` sample autocorrelation, shape ``(lags, p)``."""
    c = e - e.mean(axis=0)
    var = np.einsum("kp,kp->p", c, c)
    return np.array([np.einsum("kp,kp->p", c[j:], c[:-j]) / var for j in range(1, lags + 1)])


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--records", type=int, default=100)
    parser.add_argument("--speeds-kmh", type=float, nargs="+", default=[30.0])
    parser.add_argument("--duration-s", type=float, default=300.0)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    for kmh in args.speeds_kmh:
        print("\n".join(rates(kmh, args.records, args.duration_s, args.seed)))


if __name__ == "__main__":
    main()
