"""Tests of the quality checks: mount motion (hcobs.phone.motion), front against rear
(hcobs.pipeline.quality) and the quality-warning codes (hcobs.phone.quality).

The loose cradle is simulated here, in the vehicle frame: a rocking of the phone
relative to the body adds its angular rate to the pitch rate. Only the gyro is
changed: the tilt of gravity the rocking causes is second order in the angle
(``g φ² / 2``; φ ≈ 0.2 / (2π 13) = 2.4 mrad rms at 13 Hz and 0.2 rad/s, so about
3e-5 m/s²), far below the road's vertical acceleration.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import scipy.signal

from hcobs import InputError
from hcobs.phone.motion import (
    MountMotion,
    _tyre_responses,
    contiguous_runs,
    deweighted_gyro_noise_radps,
    mount_motion,
)
from hcobs.phone.quality import FRONT_REAR_FRACTION_LIMIT, MOUNT_MOTION_RATIO_LIMIT
from hcobs.pipeline.estimate import estimate_profile
from hcobs.pipeline.quality import (
    FrontRear,
    front_rear_agreement,
)
from hcobs.recordings.quality import QUALITY_CODES, QualityWarning
from hcobs.recordings.recording import Recording
from hcobs.roads import generate_iso8608
from hcobs.simulation.drive import simulate_drive
from hcobs.vehicles import golden_car, preset

CAR = preset("table3")


def rocking_radps(n, dt_s, seed, *, frequency_hz=13.0, rms_radps=0.2, damping=0.1, band_hz=None):
    """A cradle's rocking rate, rad/s: white noise through a resonance (or a band-pass).

    The resonance ``2 ζ ω0 s / (s² + 2 ζ ω0 s + ω0²)`` (bilinear; no gain at 0 Hz:
    a cradle rocks, it does not turn steadily) at ``frequency_hz``
    with damping ``damping``, or a 4th-order Butterworth band-pass over
    ``band_hz``; scaled to ``rms_radps``; 2000 samples of settling dropped.
    """
    white = np.random.default_rng(seed).standard_normal(n + 2000)
    fs = 1.0 / dt_s
    if band_hz is None:
        w0 = 2 * np.pi * frequency_hz
        b, a = scipy.signal.bilinear([2 * damping * w0, 0.0], [1.0, 2 * damping * w0, w0**2], fs)
        rate = scipy.signal.lfilter(b, a, white)[2000:]
    else:
        sos = scipy.signal.butter(4, band_hz, btype="bandpass", fs=fs, output="sos")
        rate = scipy.signal.sosfilt(sos, white)[2000:]
    return rate * rms_radps / np.std(rate)


def with_cradle(recording: Recording, seed: int, **rocking) -> Recording:
    """The recording of a phone in a loose cradle: its rocking added to the pitch rate."""
    rate = rocking_radps(recording.n_samples, recording.dt_s, seed, **rocking)
    return dataclasses.replace(recording, gyro_radps=recording.gyro_radps + rate)


def drive(road_class: str, speed_kmh: float, seed: int, *, vehicle=CAR, **noise):
    v = speed_kmh / 3.6
    length = float(max(600, round(v * 45)))
    road = generate_iso8608(length_m=length, road_class=road_class, seed=seed).profile
    noise = noise or {"noise_percent": 10.0}
    return simulate_drive(vehicle, road, speed_mps=v, seed=seed, **noise), road


# ------------------------------------------------------------------ mount motion


@pytest.mark.parametrize(("road_class", "speed_kmh"), [("A", 30), ("D", 100), ("B", 60)])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_firm_mount_is_not_flagged_and_a_loose_cradle_is(road_class, speed_kmh, seed):
    # Class D at 100 km/h is the hardest case for the cradle (the car's own pitch
    # rate is largest there: measured 2.7-2.9x, docs/quality.md).
    sim, _ = drive(road_class, speed_kmh, seed)
    firm = mount_motion(sim.recording, CAR, 1.8)
    assert firm.warning is None
    assert 0.8 < firm.ratio < 1.3 and 0.8 < firm.reference_ratio < 1.3
    loose = mount_motion(with_cradle(sim.recording, seed + 100), CAR, 1.8)
    assert loose.warning is not None and loose.warning.code == "mount-motion"
    assert loose.ratio > MOUNT_MOTION_RATIO_LIMIT
    assert f"{loose.ratio:.2f}x" in loose.warning.message
    # The rocking is at 13 Hz: the message names the octave holding it; the body
    # modes' band is untouched.
    assert "most at 12-24 Hz" in loose.warning.message
    assert loose.reference_ratio < 1.3
    # Its excess is the rocking's 0.2 rad/s (the car's own pitch rate in the band
    # is the predicted part).
    assert loose.excess_rms_radps == pytest.approx(0.2, rel=0.1)


def test_a_firm_mount_with_physical_sensor_noise_is_not_flagged():
    # A phone's white noise instead of the Eq. 55 share: 0.02 m/s^2, 0.005 rad/s.
    sim, _ = drive("A", 30, 4, noise_percent=0.0, acc_noise_mps2=0.02, gyro_noise_radps=0.005)
    motion = mount_motion(sim.recording, CAR, 1.8)
    assert motion.warning is None and motion.ratio < 1.6


@pytest.mark.parametrize(("road_class", "speed_kmh", "seed"), [("A", 30, 2), ("A", 100, 1)])
def test_a_wrong_phone_location_is_not_taken_for_mount_motion(road_class, speed_kmh, seed):
    # The phone at 1.8 m, analysed at 2.6 m: both bands are off (the model, not the
    # mount), so no mount-motion even where the motion band alone is past the limit.
    noise = {"noise_percent": 0.0, "acc_noise_mps2": 0.02, "gyro_noise_radps": 0.005}
    sim, _ = drive(road_class, speed_kmh, seed, **noise)
    off = mount_motion(sim.recording, CAR, 2.6)
    assert off.ratio > 1.9 and off.reference_ratio > 1.2
    assert off.warning is None
    cradled = mount_motion(with_cradle(sim.recording, 5), CAR, 2.6)
    assert cradled.warning is not None


def test_the_model_responses_match_python_control():
    # Reference: control.frequency_response of the same plant (an independent
    # evaluation of C (jw I - A)^-1 B + D).
    import control

    from hcobs.models.statespace import plant

    freq = np.array([0.7, 2.0, 9.5, 30.0])
    h_acc, h_gyro = _tyre_responses(CAR, 1.8, freq)
    sys = plant(CAR, "acc,gyro", location_m=1.8)
    response = control.frequency_response(sys, 2 * np.pi * freq)
    expected = np.asarray(response.complex)  # (outputs, inputs, freq)
    assert np.allclose(h_acc, expected[0].T, rtol=1e-10)
    assert np.allclose(h_gyro, expected[1].T, rtol=1e-10)


def test_a_road_of_the_iso_shape_gives_a_ratio_of_one():
    # The steady-state response, from the closed-form frequency response, to a road
    # of sines on every 1/8 Hz bin up to 45 Hz with amplitudes ~ 1/f (power ~ f^-2,
    # the ISO 8608 shape in time) and random phases; the rear tyre meets it L/V
    # later. Measured and predicted band powers are then the same sums: ratio 1
    # up to the Hann window's leakage: neighbouring bins' cross terms, random with
    # the phases, a few percent.
    v, dt = 15.0, 0.01
    t = np.arange(0, 64.0, dt)
    freq = np.arange(1, 361) / 8.0
    h_acc, h_gyro = _tyre_responses(CAR, 1.8, freq)
    delay = np.exp(-2j * np.pi * freq[:, None] * np.array(CAR.tyre_positions_m) / v)
    phase = np.random.default_rng(3).uniform(0, 2 * np.pi, freq.size)
    road = 1e-3 / freq * np.exp(1j * phase)
    wave = np.exp(2j * np.pi * freq[None, :] * t[:, None])
    acc = np.real(wave @ (road * np.sum(h_acc * delay, axis=1)))
    gyro = np.real(wave @ (road * np.sum(h_gyro * delay, axis=1)))
    speed = np.full(t.size, np.nan)
    speed[::100] = v
    rec = Recording(t_s=t, acc_mps2=acc, gyro_radps=gyro, speed_mps=speed)
    motion = mount_motion(rec, CAR, 1.8)
    assert motion.n_windows == 8
    assert motion.ratio == pytest.approx(1.0, abs=0.08)
    # 20 bins only in the reference band, and the f^-2 power leaks in at its edges.
    assert motion.reference_ratio == pytest.approx(1.0, abs=0.15)
    assert motion.warning is None
    # The same road with the pitch rate doubled: the ratio doubles.
    doubled = mount_motion(dataclasses.replace(rec, gyro_radps=2 * gyro), CAR, 1.8)
    assert doubled.ratio == pytest.approx(2 * motion.ratio, rel=1e-9)


def test_holes_and_stops_are_skipped():
    sim, _ = drive("C", 50, 3)
    rec = sim.recording
    keep = np.ones(rec.n_samples, dtype=bool)
    keep[1000:2000] = False  # a 10 s hole: the rows are absent
    holed = Recording(
        t_s=rec.t_s[keep],
        acc_mps2=rec.acc_mps2[keep],
        gyro_radps=rec.gyro_radps[keep],
        speed_mps=rec.speed_mps[keep],
    )
    assert [p.stop - p.start for p in contiguous_runs(holed.t_s)] == [1000, keep.sum() - 1000]
    whole, part = mount_motion(rec, CAR, 1.8), mount_motion(holed, CAR, 1.8)
    assert part.n_windows < whole.n_windows
    assert part.ratio == pytest.approx(whole.ratio, rel=0.1)
    stopped = dataclasses.replace(rec, speed_mps=np.where(np.isnan(rec.speed_mps), np.nan, 1.0))
    still = mount_motion(stopped, CAR, 1.8)
    assert still.n_windows == 0 and math.isnan(still.ratio) and still.warning is None


def test_a_varying_speed_firm_drive_is_not_flagged():
    # 30 -> 90 km/h over 40 s: each window uses its own speed for the delay.
    from hcobs.simulation.speed import SpeedProfile

    speed = SpeedProfile(np.array([0.0, 40.0]), np.array([30.0, 90.0]) / 3.6)
    road = generate_iso8608(length_m=800.0, road_class="C", seed=8).profile
    sim = simulate_drive(CAR, road, speed_profile=speed, noise_percent=10, seed=8)
    motion = mount_motion(sim.recording, CAR, 1.8)
    assert motion.warning is None and 0.8 < motion.ratio < 1.3
    assert mount_motion(with_cradle(sim.recording, 9), CAR, 1.8).warning is not None


def test_a_body_that_does_not_pitch_is_not_applicable():
    sim, _ = drive("C", 50, 0, vehicle=golden_car())
    assert mount_motion(sim.recording, golden_car(), 1.8) is None


def test_bad_input_is_refused():
    sim, _ = drive("C", 50, 0)
    with pytest.raises(InputError, match="vehicle must be a VehicleModel"):
        mount_motion(sim.recording, "table3", 1.8)
    t = np.arange(200) * 0.2  # 5 Hz: the motion band is above Nyquist
    speed = np.full(t.size, np.nan)
    speed[0] = 10.0
    slow = Recording(t_s=t, acc_mps2=np.zeros(t.size), gyro_radps=np.zeros(t.size), speed_mps=speed)
    with pytest.raises(InputError, match=r"sample rate must exceed 6.67 Hz.*got 5 Hz"):
        mount_motion(slow, CAR, 1.8)


def test_the_deweighted_gyro_noise_adds_the_excess():
    # Closed form: hypot(excess, 10 % of the gyro's standard deviation).
    rec = Recording(
        t_s=[0.0, 0.01, 0.02, 0.03],
        acc_mps2=[0.0] * 4,
        gyro_radps=[0.1, -0.1, 0.1, -0.1],
        speed_mps=[10.0, np.nan, np.nan, np.nan],
    )
    motion = MountMotion(6.0, (3.0, 45.0), 1.0, (), 0.3, 20, None)
    assert deweighted_gyro_noise_radps(motion, rec) == pytest.approx(math.hypot(0.3, 0.01))
    assert motion.as_dict()["mount_motion_ratio"] == 6.0


# --------------------------------------------------------------- front and rear


def test_front_and_rear_agree_with_the_true_model_and_not_with_a_cradle():
    sim, _ = drive("C", 50, 5)
    true = front_rear_agreement(estimate_profile(sim.recording, CAR))
    assert true.warning is None
    assert true.correlation > 0.95 and true.fraction_beyond < 0.1
    assert true.iri_ratio == pytest.approx(1.0, abs=0.05)
    wrong_car = CAR.replace(Lf=2.0, kf=30000.0, Iz=1600.0)
    wrong = front_rear_agreement(estimate_profile(sim.recording, wrong_car))
    assert wrong.warning is not None and wrong.fraction_beyond > FRONT_REAR_FRACTION_LIMIT
    cradle = front_rear_agreement(estimate_profile(with_cradle(sim.recording, 7), CAR))
    assert cradle.warning is not None and cradle.warning.code == "front-rear-disagreement"
    assert cradle.correlation < 0.7 and cradle.fraction_beyond > 0.6
    assert f"{100 * cradle.fraction_beyond:.0f} %" in cradle.warning.message


def test_a_phones_noise_on_a_smooth_road_is_not_taken_for_disagreement():
    # White phone noise (0.02 m/s^2, 0.005 rad/s) on a class A road at 30 km/h, the
    # filter at its default 10 % share: the band is too narrow (measured 0.38-0.41 of
    # the road beyond it) but below the limit; given the noise, the fraction halves.
    noise = {"noise_percent": 0.0, "acc_noise_mps2": 0.02, "gyro_noise_radps": 0.005}
    sim, _ = drive("A", 30, 1, **noise)
    default = front_rear_agreement(estimate_profile(sim.recording, CAR, road_class="A"))
    assert default.warning is None and 0.3 < default.fraction_beyond < FRONT_REAR_FRACTION_LIMIT
    given = estimate_profile(
        sim.recording, CAR, road_class="A", acc_noise_mps2=0.02, gyro_noise_radps=0.005
    )
    assert front_rear_agreement(given).fraction_beyond < 0.5 * default.fraction_beyond


def test_front_rear_closed_form_on_constructed_profiles():
    # Equal profiles: correlation 1, nothing beyond the band, IRI ratio 1. The rear
    # three combined sigmas off everywhere: everything beyond the band.
    sim, _ = drive("B", 40, 6)
    estimate = estimate_profile(sim.recording, CAR)
    front, rear = estimate.tyre("front"), estimate.tyre("rear")
    same = dataclasses.replace(rear, profile_m=front.profile_m, std_m=front.std_m)
    agreed = front_rear_agreement(dataclasses.replace(estimate, tyres=(front, same)))
    assert agreed.correlation == pytest.approx(1.0)
    assert agreed.fraction_beyond == 0.0 and agreed.iri_ratio == pytest.approx(1.0)
    offset = front.profile_m + 3.0 * math.sqrt(2) * front.std_m
    apart = dataclasses.replace(same, profile_m=offset)
    far = front_rear_agreement(dataclasses.replace(estimate, tyres=(front, apart)))
    both = np.isfinite(front.profile_m)
    assert far.fraction_beyond == 1.0
    assert far.common_m == pytest.approx(np.count_nonzero(both) * estimate.dx_m)
    # A hole left empty (NaN) in both: each side is compared on its own.
    holed = [p.copy() for p in (front.profile_m, offset)]
    middle = slice(holed[0].size // 2 - 400, holed[0].size // 2 + 400)
    for values in holed:
        values[middle] = np.nan
    tyres = (
        dataclasses.replace(front, profile_m=holed[0]),
        dataclasses.replace(same, profile_m=holed[0]),
    )
    split = front_rear_agreement(dataclasses.replace(estimate, tyres=tyres))
    assert split.correlation == pytest.approx(1.0) and split.fraction_beyond == 0.0
    assert split.common_m == pytest.approx(far.common_m - 800 * estimate.dx_m)
    assert set(far.as_dict()) == {
        "front_rear_correlation",
        "front_rear_fraction_beyond",
        "front_rear_iri_ratio",
        "front_rear_common_m",
    }


def test_front_rear_not_applicable_to_one_tyre_and_nan_without_overlap():
    sim, _ = drive("C", 50, 0, vehicle=golden_car())
    assert front_rear_agreement(estimate_profile(sim.recording, golden_car())) is None
    sim, _ = drive("C", 50, 0)
    estimate = estimate_profile(sim.recording, CAR)
    front, rear = estimate.tyre("front"), estimate.tyre("rear")
    gone = dataclasses.replace(rear, profile_m=np.full(rear.profile_m.shape, np.nan))
    empty = front_rear_agreement(dataclasses.replace(estimate, tyres=(front, gone)))
    assert isinstance(empty, FrontRear) and empty.warning is None
    assert math.isnan(empty.correlation) and empty.common_m == 0.0


# ------------------------------------------------------------------ the codes


def test_the_codes_are_kept_and_checked():
    for code in ("mount-motion", "front-rear-disagreement", "mount-changed", "gps-sparse"):
        assert code in QUALITY_CODES
    with pytest.raises(InputError, match="code must be one of"):
        QualityWarning("cradle", "x")


# ----------------------------------------------------- a real recording replayed

#: A real recording made in a car (Sensor Logger, Android): 101.5 Hz, 268 s with an 85 s
#: hole in acc and gyro, a cradle rocking at 3-50 Hz that made the pitch rate 4x
#: what the model predicts. The moving mount is the mount alignment's to show.
REPLAY_RATE_HZ, REPLAY_DURATION_S, REPLAY_HOLE_S = 101.5, 268.0, (100.0, 185.0)


def replayed_recording(seed: int = 0):
    """``(firm, cradled)``: a class C drive at 40 km/h with the real recording's symptoms."""
    v, dt = 40 / 3.6, 1 / REPLAY_RATE_HZ
    length = round((v * REPLAY_DURATION_S + 20) / 0.05) * 0.05
    road = generate_iso8608(length_m=length, road_class="C", seed=seed).profile
    sim = simulate_drive(
        CAR, road, speed_mps=v, dt_s=dt, duration_s=REPLAY_DURATION_S, noise_percent=10, seed=seed
    )
    rec = sim.recording
    # The rocking's rms makes the whole pitch rate 4x the car's: 4^2 = 1 + 15.
    rms = math.sqrt(15.0) * float(np.std(sim.gyro_radps))
    rocking = rocking_radps(rec.n_samples, dt, seed + 1, rms_radps=rms, band_hz=(3.0, 45.0))
    keep = (rec.t_s < REPLAY_HOLE_S[0]) | (rec.t_s >= REPLAY_HOLE_S[1])

    def holed(gyro):
        return Recording(
            t_s=rec.t_s[keep],
            acc_mps2=rec.acc_mps2[keep],
            gyro_radps=gyro[keep],
            speed_mps=rec.speed_mps[keep],
        )

    return holed(rec.gyro_radps), holed(rec.gyro_radps + rocking)


def segment_estimates(recording: Recording, **options):
    """The profile of each contiguous piece, estimated on its own (the hole left out)."""
    estimates = []
    for run in contiguous_runs(recording.t_s):
        t = recording.t_s[run]
        speed = recording.speed_mps[run].copy()
        if np.all(np.isnan(speed)):
            continue
        piece = Recording(
            t_s=t - t[0],
            acc_mps2=recording.acc_mps2[run],
            gyro_radps=recording.gyro_radps[run],
            speed_mps=speed,
        )
        estimates.append(estimate_profile(piece, CAR, **options))
    return estimates


@pytest.fixture(scope="module")
def replay():
    return replayed_recording()


def test_the_real_recording_replayed_is_flagged(replay):
    firm, cradled = replay
    # Rows k/101.5 s: k < 10150 before the hole, 18778 <= k <= 27202 after it.
    assert [p.stop - p.start for p in contiguous_runs(cradled.t_s)] == [10150, 8425]
    said = mount_motion(cradled, CAR, 1.8)
    assert said.warning is not None and said.warning.code == "mount-motion"
    assert said.band_hz == (3.0, pytest.approx(0.9 * REPLAY_RATE_HZ / 2))
    # Below 3 Hz the model still holds, as on the real recording.
    assert said.reference_ratio < 1.5
    assert mount_motion(firm, CAR, 1.8).warning is None
    for estimate in segment_estimates(cradled):
        agreement = front_rear_agreement(estimate)
        assert agreement.warning is not None
        assert agreement.warning.code == "front-rear-disagreement"
    for estimate in segment_estimates(firm):
        assert front_rear_agreement(estimate).warning is None


# ------------------------------------------------- front/rear band-passed correlation
# Reference: hcobs.roads.accuracy.band_limit (one zero-padded FFT of 2n points and its
# inverse per profile) and numpy's sums and corrcoef of its output.


def _band_limited(values, dx_m):
    from hcobs.pipeline.quality import AGREEMENT_BAND_CYCLE_PER_M
    from hcobs.roads.accuracy import band_limit

    low, high = AGREEMENT_BAND_CYCLE_PER_M
    return band_limit(values, dx_m, lambda n: ((n >= low) & (n <= high)).astype(float))


@pytest.mark.parametrize(
    ("n", "dx_m"),
    [(800, 0.05), (1001, 0.05), (4099, 0.07), (50001, 0.05), (3001, 0.5), (777, 1.0), (64, 10.0)],
)
def test_band_moments_equal_the_sums_of_the_band_limited_profiles(n, dx_m):
    # 0.5 m puts the Nyquist bin in the band (1 cycle/m), 10 m leaves no bin in it.
    from hcobs.pipeline.quality import _band_moments

    rng = np.random.default_rng(n)
    front = 0.3 + 1e-3 * np.cumsum(rng.standard_normal(n))
    rear = front + 1e-4 * rng.standard_normal(n)
    a, b = _band_limited(front, dx_m), _band_limited(rear, dx_m)
    expected = np.array([a.sum(), b.sum(), a @ a, b @ b, a @ b])
    # each sum against its natural size (Cauchy-Schwarz bounds of the sums)
    aa, bb = a @ a, b @ b
    scale = np.array([math.sqrt(n * aa), math.sqrt(n * bb), aa, bb, math.sqrt(aa * bb)])
    got = _band_moments(front, rear, dx_m)
    assert np.all(np.abs(got - expected) <= 1e-13 * np.maximum(scale, 1e-300))


def test_band_correlation_equals_corrcoef_of_the_band_limited_runs_laid_end_to_end():
    from hcobs.pipeline.quality import _band_correlation

    rng = np.random.default_rng(3)
    front = 1e-3 * np.cumsum(rng.standard_normal(30000))
    rear = np.roll(front, 3) + 2e-4 * rng.standard_normal(front.size)
    runs = [slice(0, 12000), slice(12100, 12500), slice(13000, 30000)]  # 20 m: too short
    kept = [runs[0], runs[2]]
    a = np.concatenate([_band_limited(front[run], 0.05) for run in kept])
    b = np.concatenate([_band_limited(rear[run], 0.05) for run in kept])
    expected = float(np.corrcoef(a, b)[0, 1])
    assert 0.5 < expected < 0.999
    assert _band_correlation(front, rear, runs, 0.05) == pytest.approx(expected, rel=1e-12)
    assert math.isnan(_band_correlation(front, rear, [runs[1]], 0.05))  # no run long enough
    flat = np.zeros(front.size)
    assert math.isnan(_band_correlation(flat, rear, runs, 0.05))  # a constant profile
