"""Tests of the road model's structured ALS (:mod:`hcobs.pipeline.road_noise`).

References: the ISO 8608 random walk's intensity in closed form
(``q_w = 2π² n0² Gd(n0) V``, ``docs/method.md`` §3); the pipeline's own R
(:func:`hcobs.estimation.noise.measurement_noise`); and simulated drives
(:func:`hcobs.simulation.drive.simulate_drive`) whose sensor noise and road level are
known exactly (the generated road's harmonics have the ISO amplitudes).
"""

from __future__ import annotations

import numpy as np
import pytest

from hcobs._validation import InputError
from hcobs.models.sensors import parse_sensors
from hcobs.pipeline.options import EstimateOptions
from hcobs.pipeline.road_noise import (
    DEFAULT_ROAD_WINDOW_M,
    RESULT_KEYS,
    ROAD_LEGENDRE_TERMS,
    road_noise_model,
    tune_noise,
)
from hcobs.vehicles import preset

ACC_MPS2, GYRO_RADPS, GD_C_M3 = 0.06, 0.003, 256e-6
SPEED_MPS = 30 / 3.6


def _drive(duration_s: float, seed: int):
    from hcobs.roads import generate_iso8608
    from hcobs.simulation.drive import simulate_drive

    car = preset("table3")
    road = generate_iso8608(
        length_m=round(SPEED_MPS * duration_s + 8), road_class="C", seed=seed
    ).profile
    drive = simulate_drive(
        car,
        road,
        speed_mps=SPEED_MPS,
        acc_noise_mps2=ACC_MPS2,
        gyro_noise_radps=GYRO_RADPS,
        seed=seed,
    )
    return drive.recording, road, car


@pytest.fixture(scope="module")
def five_minutes():
    return _drive(300.0, 1)


def _model(speed_mps=SPEED_MPS, dt_s=0.01, road_window_m=None, rear="exact"):
    """The ALS model; ``road_window_m=None``: the road linear between time samples."""
    car = preset("table3")
    sensors = parse_sensors("acc,gyro,disp,angle", location_m=1.8, vehicle=car)
    return car, road_noise_model(
        car,
        sensors,
        speed_mps=speed_mps,
        dt_s=dt_s,
        highpass_hz=0.15,
        road_window_m=road_window_m,
        rear=rear,
    )


def test_model_size_and_delay_line():
    car, model = _model()
    delay = car.wheelbase_m / SPEED_MPS / 0.01  # 34.44 samples
    assert model.delays_samples[1] == pytest.approx(delay)
    assert model.n_states == 8 + 1 + int(np.floor(delay)) + 1
    # the delay line shifts the front road (state 8) one tap per step
    x = np.zeros(model.n_states)
    x[8] = 1.0
    for _ in range(5):
        x = model.A @ x
    assert x[8 + 5] == pytest.approx(1.0)  # y_f[k-5] after 5 steps
    assert model.A[8, 8] == pytest.approx(1.0)  # the front road a random walk


def test_rear_road_enters_only_through_its_taps():
    _, model = _model()
    delay = model.delays_samples[1]
    used = np.flatnonzero(np.any(model.A[:8, 9:] != 0.0, axis=0)) + 9
    taps = int(np.floor(delay))
    assert set(used - 8) == {taps - 1, taps, taps + 1}


def test_road_basis_is_the_iso_random_walk():
    # the front road's variance per step per m³: q_w dt with q_w = 2π² n0² V (closed form)
    _, model = _model()
    assert model.Q_road[8, 8] == pytest.approx(2 * np.pi**2 * 0.1**2 * SPEED_MPS * 0.01, rel=1e-9)


def test_windowed_road_increments_have_the_triangular_autocorrelation():
    # the front road's variance per step per m³ for a window of tau = b / V <= dt:
    # q_w (dt - tau/3), q_w = 2π² n0² V; its lag-one covariance q_w tau / 6 (closed forms
    # of the triangular autocorrelation of the windowed random walk's rate)
    _, model = _model(road_window_m=DEFAULT_ROAD_WINDOW_M, rear="white")
    delay = model.delays_samples[1]
    # plant, front road, delay line, and the front road's white noise of the last step
    # (the window 0.0707 m lasts 8.5 ms < dt: one step buffered, 2 pieces x 3 Legendre)
    assert model.n_states == 8 + 1 + int(np.floor(delay)) + 1 + 2 * ROAD_LEGENDRE_TERMS
    q_w, tau = 2 * np.pi**2 * 0.1**2 * SPEED_MPS, DEFAULT_ROAD_WINDOW_M / SPEED_MPS
    width = 2 * ROAD_LEGENDRE_TERMS
    buffer = model.n_states - width
    now, before = model.G[8, :width], model.A[8, buffer:]  # e[k] and e[k-1] into y_f[k+1]
    assert q_w * (now @ now + before @ before) == pytest.approx(q_w * (0.01 - tau / 3), rel=1e-9)
    assert q_w * before @ now == pytest.approx(q_w * tau / 6, rel=1e-9)
    # the plant part: the rear tyre's road between the samples, its own white noise
    assert model.Q_road.shape == (width + 8,) * 2


@pytest.mark.parametrize("rear", ["white", "exact"])
def test_a_zero_window_is_van_loans_white_noise_discretisation(rear):
    # reference: Van Loan's exact covariance of the plant and a random-walk road over a
    # step, q_w ∫ e^{Ā s} ē ēᵀ e^{Āᵀ s} ds (scipy.linalg.expm of the block matrix)
    import scipy.linalg

    from hcobs.models.statespace import plant

    car = preset("table3")
    sensors = parse_sensors("acc,gyro", location_m=1.8, vehicle=car)
    model = road_noise_model(
        car, sensors, speed_mps=SPEED_MPS, dt_s=0.01, highpass_hz=0.15, road_window_m=0.0, rear=rear
    )
    sys = plant(car, sensors)
    Abar = np.zeros((9, 9))
    Abar[:8, :8], Abar[:8, 8] = sys.A, np.asarray(sys.B)[:, sys.find_input("yf")]
    M = np.block([[-Abar, np.outer(np.eye(9)[8], np.eye(9)[8])], [np.zeros((9, 9)), Abar.T]])
    E = scipy.linalg.expm(M * 0.01)
    van_loan = E[9:, 9:].T @ E[:9, 9:]
    q_w = 2 * np.pi**2 * 0.1**2 * SPEED_MPS
    # the front's noise columns: one piece of the step (white rear), or the pieces the
    # rear tyre's fractional delay cuts it into (exact rear; every column is the front's)
    width = ROAD_LEGENDRE_TERMS if rear == "white" else model.G.shape[1]
    Q = model.G[:9, :width] @ model.G[:9, :width].T * q_w
    scale = np.sqrt(np.outer(np.diag(van_loan), np.diag(van_loan)))
    assert np.allclose(Q / q_w, van_loan, atol=2e-4 * scale.max())
    assert np.all(np.diag(Q) / q_w <= np.diag(van_loan) * (1 + 1e-9))  # a projection
    # what the channels see of the step's noise: 3 Legendre terms keep 99.9 % of it
    C = model.C[:, :9]
    seen, exact = np.diag(C @ Q @ C.T) / q_w, np.diag(C @ van_loan @ C.T)
    assert np.all(seen >= 0.999 * exact)


def test_sensor_bases_match_the_pipelines_measurement_noise(five_minutes):
    from hcobs.estimation.noise import measurement_noise

    recording, _, _ = five_minutes
    _, model = _model()
    kinds = list(model.channels)
    R = measurement_noise(recording, kinds, acc_noise_mps2=0.07, gyro_noise_radps=0.004)
    assert np.allclose(model.measurement_covariance({"acc": 0.07, "gyro": 0.004}), R, rtol=1e-12)


def test_a_tyre_less_than_a_sample_behind_is_refused():
    with pytest.raises(InputError, match="too fast"):
        _model(speed_mps=40.0, dt_s=0.1)


@pytest.mark.slow
def test_five_minute_drive_recovers_acc_noise_and_road(five_minutes):
    recording, _, car = five_minutes
    result = tune_noise(recording, car)  # nominal: 10 % of the signals, class C
    assert all(result.identifiable.values())
    # the bounds are 25 % (acc) and 30 % (Gd); measured -1.5 %, +2 %
    assert result.acc_noise_mps2 == pytest.approx(ACC_MPS2, rel=0.05)
    assert result.road_gd_n0_m3 == pytest.approx(GD_C_M3, rel=0.05)
    assert result.road_class == "C"
    # the gyro noise: measured +6 %; its standard error holds the sampling and model parts
    assert result.gyro_noise_radps == pytest.approx(GYRO_RADPS, rel=0.15)
    assert result.lags == 65  # the rear tyre's delay, 34.4 samples, plus 30
    data = result.to_dict()
    assert list(data) == [*RESULT_KEYS, "identifiable", "whiteness", "solver"]
    assert set(data["identifiable"]) == set(RESULT_KEYS)
    assert data["solver"]["name"] == "nnls" and data["solver"]["status"] == "optimal"
    # the acc channel's innovations: not white with the nominal noise, white after
    before, after = (data["whiteness"][k]["channels"]["acc"] for k in ("before", "after"))
    assert not before["nis"]["passed"] and after["nis"]["passed"]
    # its portmanteau p-value (65 lags) rises from 3e-166 to 0.016, near but not above 0.05
    assert before["portmanteau"]["p_value"] < 1e-100 < 1e-3 < after["portmanteau"]["p_value"]
    # the ALS model's own predictor on all four channels stays coloured (the integrated
    # channels' noise is not white): kept for the record, no longer the tested predictor
    solver = data["solver"]
    assert not solver["whiteness_all_channels"]["after"]["portmanteau"]["passed"]
    # the tested predictor: the raw channels; its NIS fails with the nominal noise and
    # passes with the estimate (its band widened by the estimate's standard errors)
    assert solver["whiteness_filter"]["channels"] == ["acc", "gyro"]
    assert not data["whiteness"]["before"]["nis"]["passed"]
    assert data["whiteness"]["after"]["nis"]["passed"]
    assert data["whiteness"]["after"]["nis"]["statistic_std"] > 0
    # the standard error: sampling and model components in quadrature
    for key in RESULT_KEYS[:3]:
        parts = (solver["sampling_std_errors"][key], solver["model_std_errors"][key])
        assert solver["std_errors"][key] == pytest.approx(np.hypot(*parts), rel=1e-12)


@pytest.mark.slow
def test_als_noise_lowers_the_iri_error_of_a_wrong_assumption(five_minutes):
    from hcobs.pipeline.estimate import estimate_profile
    from hcobs.roads.accuracy import compare_profiles

    recording, road, car = five_minutes

    def iri_error(options):
        estimate = estimate_profile(recording, car, options)
        return compare_profiles(estimate.profile("track"), road, speed_mps=SPEED_MPS)

    for factor in (0.2, 5.0, 1.0):
        assumed = EstimateOptions(
            acc_noise_mps2=ACC_MPS2 * factor, gyro_noise_radps=GYRO_RADPS * factor
        )
        tuned = assumed.replace(**tune_noise(recording, car, assumed).estimate_options())
        before = iri_error(assumed).iri_error_percent
        after = iri_error(tuned).iri_error_percent
        if factor == 1.0:
            assert after < before + 0.05  # percentage points (measured: +0.002)
        else:
            assert after < before


def test_options_the_als_cannot_use_are_refused(five_minutes):
    recording, _, car = five_minutes
    with pytest.raises(InputError, match="integration"):
        tune_noise(recording, car, integration="exact")


def test_a_short_drive_is_refused_for_many_lags():
    recording, _, car = _drive(20.0, 2)
    with pytest.raises(InputError, match="too short for 200 lags"):
        tune_noise(recording, car, lags=200)


def test_estimate_options_carry_only_identified_levels(five_minutes):
    import dataclasses

    recording, _, car = _drive(60.0, 3)
    result = tune_noise(recording, car)
    hidden = dataclasses.replace(result, gyro_noise_radps=None)
    assert "gyro_noise_radps" not in hidden.estimate_options()
    assert set(result.estimate_options()) <= {"acc_noise_mps2", "gyro_noise_radps", "road_gd_n0_m3"}


def test_the_longest_moving_segment_is_fitted():
    from hcobs.recordings.recording import Recording

    recording, _, car = _drive(100.0, 5)
    keep = (recording.t_s < 30.0) | (recording.t_s >= 31.0)  # a 1 s hole at 30 s
    holed = Recording(
        t_s=recording.t_s[keep],
        acc_mps2=recording.acc_mps2[keep],
        gyro_radps=recording.gyro_radps[keep],
        speed_mps=recording.speed_mps[keep],
    )
    result = tune_noise(holed, car, lags=20)
    assert result.segment["start_s"] == pytest.approx(31.0)
    assert result.segment["split_before"] == "data-gap"
    assert result.n_samples == pytest.approx(100 * (result.segment["duration_s"] - 2 / 0.15), abs=3)


def test_raw_channel_model_drops_only_the_unseen_lift_and_keeps_the_response():
    # reference: the unreduced model's impulse response C A^k G (Markov parameters)
    from hcobs.pipeline.road_noise import raw_channel_model

    car = preset("table3")
    sensors = parse_sensors("acc,gyro,disp,angle", location_m=1.8, vehicle=car)
    full = road_noise_model(car, parse_sensors("acc,gyro", location_m=1.8, vehicle=car),
                            speed_mps=SPEED_MPS, dt_s=0.01, highpass_hz=0.15)  # fmt: skip
    raw, columns = raw_channel_model(car, sensors, speed_mps=SPEED_MPS, dt_s=0.01, highpass_hz=0.15)
    assert columns == (0, 1) and raw.channels == ("acc", "gyro")
    assert raw.n_states == full.n_states - 1  # the car and its road lifted together
    power_full, power_raw = full.G, raw.G
    scale = np.abs(full.C @ full.G).max()
    for _ in range(60):
        assert np.allclose(raw.C @ power_raw, full.C @ power_full, rtol=0, atol=1e-9 * scale)
        power_full, power_raw = full.A @ power_full, raw.A @ power_raw
    # without the lift the predictor of the raw channels exists (A - L C Schur stable), as
    # tune_noise computes it (doubling: the model has 108 states)
    from hcobs.pipeline.road_noise import _doubling_predictor

    R = raw.measurement_covariance({"acc": ACC_MPS2, "gyro": GYRO_RADPS})
    gain, _ = _doubling_predictor(raw, raw.process_covariance(GD_C_M3), R)
    closed = raw.A - gain @ raw.C
    assert np.max(np.abs(np.linalg.eigvals(closed))) < 1.0


def test_integrated_channels_only_have_no_raw_model():
    from hcobs.pipeline.road_noise import raw_channel_model

    car = preset("table3")
    sensors = parse_sensors("disp,angle", location_m=1.8, vehicle=car)
    raw, columns = raw_channel_model(car, sensors, speed_mps=SPEED_MPS, dt_s=0.01, highpass_hz=0.15)
    assert raw is None and columns == ()


@pytest.mark.parametrize("delay", [3.0, 3.4])
def test_rear_road_between_the_samples_is_the_brownian_bridge(delay):
    # reference: with no window (the road a random walk) the road minus its linear
    # interpolation is a Brownian bridge on each sample interval, independent between
    # intervals; through an integrator (A = 0, b = 1) its variance over a step is the
    # bridge covariance min(s, t) - s t / h integrated over each part (scipy dblquad)
    from scipy.integrate import dblquad

    from hcobs.pipeline.road_noise import _rear_detail_covariance

    dt, frac = 0.01, delay - np.floor(delay)

    def bridge(a, b):  # on the unit interval
        return dblquad(lambda s, t: min(s, t) - s * t, a, b, a, b)[0]

    parts = [(0.0, 1.0)] if frac == 0.0 else [(1.0 - frac, 1.0), (0.0, 1.0 - frac)]
    expected = dt**3 * sum(bridge(a, b) for a, b in parts)
    got = _rear_detail_covariance(np.zeros((1, 1)), np.ones((1, 1)), delay, dt, 0.0)[0, 0]
    assert got == pytest.approx(expected, rel=1e-3)


def _ramp_integral(r, window_s):
    """``∫_{−∞}^{r} k``, ``k(r) = clip(r / τ, 0, 1)`` (the windowed road's memory of a step)."""
    r = np.asarray(r, dtype=float)
    return np.where(r <= 0, 0.0, np.where(r <= window_s, r**2 / (2 * window_s), r - window_s / 2))


def _integrator_responses(delay: float, window_s: float, dt: float, horizon: int):
    """The exact-rear model of two integrators, ``ẋ_1 = ȳ(t)`` and ``ẋ_2 = ȳ(t − delay·dt)``
    (``q_w = 1``): the response of ``y[i]`` to the noise ``e[j]``, ``[i − j]``."""
    from hcobs.pipeline.road_noise import _exact_rear_road, _Road

    road = _Road(np.zeros((2, 2)), np.eye(2), [0, 1], [delay])
    A, G, Q_road, lines = _exact_rear_road(road, dt, 1.0, window_s, np.eye(2))
    assert np.allclose(Q_road, np.eye(G.shape[1]))
    C = np.zeros((2, A.shape[0]))
    C[:, :2] = np.eye(2)
    start, length = lines[0]
    C[:, start + 2 * (length - 1) : start + 2 * length] += np.eye(2)
    responses = np.zeros((horizon, 2, G.shape[1]))
    power = G
    for i in range(1, horizon):
        responses[i] = C @ power
        power = A @ power
    return responses


@pytest.mark.parametrize("delay, window", [(3.4, 0.7), (3.0, 0.7), (2.85, 2.3)])
def test_exact_rear_is_the_windowed_brownian_road_delayed(delay, window):
    # reference: the windowed random walk ȳ(t) = ∫ k(t − s) dW(s) in closed form. With
    # integrators for a plant, y_1[i] = ∫_0^{i h} ȳ, y_2[i] = ∫_0^{i h} ȳ(t − d): the
    # stationary combinations u[k] = Δy_2[k] − Δy_1[k − D] (the rear against the front
    # D samples before) and w[k] = Δy_1[k] − Δy_1[k − 1] are ∫ κ dW with κ piecewise
    # quadratic from the ramp's integral; their covariances ∫ κ_a κ_b ds by Gauss–Legendre
    # between the kinks (exact for quartics). The model's kernels are piecewise quadratic
    # too, so three Legendre terms per piece hold them exactly: agreement to rounding.
    dt, horizon = 0.01, 40
    window_s, D = window * dt, int(np.floor(delay))
    responses = _integrator_responses(delay, window_s, dt, horizon + 6)

    def u(j):
        return [(j + 1, 1, 1.0), (j, 1, -1.0), (j - D + 1, 0, -1.0), (j - D, 0, 1.0)]

    def w(j):
        return [(j + 1, 0, 1.0), (j, 0, -2.0), (j - 1, 0, 1.0)]

    statistics = [u(0), u(1), *(w(i - D) for i in range(-2, 4))]
    model = np.zeros((len(statistics), horizon + 6, responses.shape[2]))
    for row, combination in enumerate(statistics):
        for offset, channel, weight in combination:
            i = horizon + offset
            model[row, :i] += weight * responses[i - np.arange(i), channel]
    model = model.reshape(len(statistics), -1)
    covariance = model @ model.T

    def shift_s(channel):
        return delay * dt if channel == 1 else 0.0

    kinks = [-5 * dt, (horizon + 3) * dt]
    for combination in statistics:
        for offset, channel, _ in combination:
            for t in ((horizon + offset) * dt - shift_s(channel), -shift_s(channel)):
                kinks += [t, t - window_s]
    edges = np.unique(np.clip(kinks, kinks[0], kinks[1]))
    nodes, weights = np.polynomial.legendre.leggauss(4)
    s = (edges[:-1, None] + np.diff(edges)[:, None] * (nodes + 1) / 2).ravel()
    ds = (np.diff(edges)[:, None] * weights / 2).ravel()
    kernels = np.array(
        [
            sum(
                weight
                * (
                    _ramp_integral((horizon + offset) * dt - shift_s(channel) - s, window_s)
                    - _ramp_integral(-shift_s(channel) - s, window_s)
                )
                for offset, channel, weight in combination
            )
            for combination in statistics
        ]
    )
    expected = (kernels * ds) @ kernels.T
    scale = float(np.max(np.diag(expected)))
    correlation = expected / np.sqrt(np.outer(np.diag(expected), np.diag(expected)))
    assert np.max(np.abs(correlation[:2, 2:])) > 0.5  # the rear echoes the front
    assert np.allclose(covariance, expected, rtol=0, atol=1e-10 * scale)


def test_shadow_plant_at_a_whole_sample_delay_is_the_front_plant_on_the_rear_input():
    # reference: the front tyre's kernel (window kernel of the plant augmented with the
    # road, F(dt − clip(s)) − F(dt − clip(s + τ))) with the rear tyre's input column: at a
    # whole-sample delay the shadow plant runs exactly the front's road
    from hcobs.models.statespace import plant
    from hcobs.pipeline.road_noise import _shadow_kernel, _window_kernel

    car = preset("table3")
    sys = plant(car, parse_sensors("acc,gyro", location_m=1.8, vehicle=car))
    Ac, B = np.asarray(sys.A), np.asarray(sys.B)
    b_rear = B[:, sys.find_input("yr")]
    Abar = np.zeros((9, 9))
    Abar[:8, :8], Abar[:8, 8] = Ac, b_rear
    dt, window_s = 0.01, 0.012
    s = np.linspace(-0.03, 0.012, 97)
    front = _window_kernel(Abar, np.eye(9)[8], s, dt, window_s)[:, :8]
    shadow = _shadow_kernel(Ac, b_rear, s, 0.0, dt, window_s)
    assert np.allclose(shadow, front, rtol=0, atol=1e-12 * np.abs(front).max())


def test_exact_rear_model_size_and_its_delay_line():
    # plant x_F (8), front road, the shadow plant (8), the last steps' road noise, then the
    # delay line of the shadow's four outputs: D = floor(34.44) = 34 steps
    _, model = _model(road_window_m=DEFAULT_ROAD_WINDOW_M)
    p, D = 4, int(np.floor(model.delays_samples[1]))
    small = model.n_states - p * D
    width = model.G.shape[1]
    # the front window (8.5 ms) reaches one step back, the shadow (0.44 + 0.85 steps) two
    assert small == 8 + 1 + 8 + 2 * width
    # the rear tyre's outputs are the line's last entry, the shadow's D steps before
    x = np.zeros(model.n_states)
    x[9 + 3] = 1.0  # a shadow state: the plant's channels C_1 would see it as
    seen = model.C[:, :8] @ np.eye(8)[3]
    for _ in range(D):
        assert np.allclose(model.C @ x, 0.0)  # not yet at the rear tyre
        x = model.A @ x
    assert np.allclose(model.C @ x, seen, rtol=1e-12, atol=0)


def test_riccati_doubling_matches_the_qz_solution():
    # reference: scipy's DARE (QZ of the pencil), as hcobs.estimation.kalman.steady_state
    # solves it; its predictor part only (the smoother's Lyapunov equation is not needed,
    # and on this model's near-uncontrollable modes LAPACK may warn in it)
    from hcobs.estimation.kalman import _stationary_prior
    from hcobs.pipeline.road_noise import _doubling_predictor

    _, model = _model(speed_mps=60 / 3.6, road_window_m=DEFAULT_ROAD_WINDOW_M)
    Q = model.process_covariance(GD_C_M3)
    R = model.measurement_covariance({"acc": ACC_MPS2, "gyro": GYRO_RADPS})
    L, S = _doubling_predictor(model, Q, R)
    _, reference_S, reference_K, _ = _stationary_prior(model.A, model.C, Q, R)
    assert np.allclose(S, reference_S, rtol=1e-10, atol=0)
    assert np.allclose(L, model.A @ reference_K, rtol=0, atol=1e-9 * np.abs(L).max())


def test_the_default_model_is_the_windowed_road_with_the_exact_rear():
    import inspect

    for function in (road_noise_model, tune_noise):
        parameters = inspect.signature(function).parameters
        assert parameters["road_window_m"].default == DEFAULT_ROAD_WINDOW_M
        assert parameters["rear"].default == "exact"
    with pytest.raises(InputError, match="rear"):
        _model(road_window_m=DEFAULT_ROAD_WINDOW_M, rear="delayed")
