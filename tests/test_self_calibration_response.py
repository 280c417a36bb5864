"""The estimator's frequency response and the cross-relation criterion of self-calibration.

References: a simulation (``simulate_drive``) through the estimator's own time-domain
filter and smoother (``PreparedDrive``): a road of three sinusoids gives each tyre's
response at their wavenumbers; white sensor noise alone, prepared as the estimate
prepares it, gives the noise's spectrum in the estimates; a noise-free drive of the
true car gives the criterion's minimum. The closed form of a weighted sum of squares for
the noise weighting.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hcobs._validation import InputError
from hcobs.pipeline.agreement import agreement_band_edges, band_residuals
from hcobs.pipeline.estimator_response import estimator_responses
from hcobs.pipeline.options import EstimateOptions
from hcobs.pipeline.self_calibration import prepare_drive, self_calibrate
from hcobs.roads.iso8608 import generate_iso8608
from hcobs.roads.profile import Profile
from hcobs.signals.channels import prepare_channels
from hcobs.signals.resample import uniform_recording
from hcobs.simulation.drive import simulate_drive
from hcobs.vehicles import preset

DX_M = 0.05
LOCATION_M = 2.0
SPEED_MPS = 50 / 3.6
WAVES_CYCLE_PER_M = (0.05, 0.4, 0.9)


def _amplitude(grid, values, keep, n):
    """Complex amplitude (DFT convention) of wavenumber ``n`` fitted with the others."""
    columns = [np.ones(keep.sum())]
    for m in (n, *(m for m in WAVES_CYCLE_PER_M if m != n)):
        columns += [np.cos(2 * np.pi * m * grid[keep]), np.sin(2 * np.pi * m * grid[keep])]
    c = np.linalg.lstsq(np.column_stack(columns), values[keep], rcond=None)[0]
    return c[1] - 1j * c[2]


def test_tyre_responses_match_a_simulated_road_of_sinusoids():
    car = preset("table3")
    x = np.arange(0.0, 300.0, DX_M)
    z = sum(0.004 * np.sin(2 * np.pi * n * x + k) for k, n in enumerate(WAVES_CYCLE_PER_M))
    recording = simulate_drive(
        car, Profile(x, z), speed_mps=SPEED_MPS, location_m=LOCATION_M, seed=1
    ).recording
    drive = prepare_drive(recording, car, EstimateOptions(location_m=LOCATION_M))
    grid, front, rear, estimators = drive._estimates(car)
    h, r = estimator_responses(
        car,
        drive.sensor_set,
        estimators[0],
        np.array(WAVES_CYCLE_PER_M),
        speed_mps=drive.segments[0].speed_mps,
        highpass_hz=drive.options.highpass_hz,
    )
    assert r is None
    keep = (grid > 80.0) & (grid < 260.0)  # away from the ends' transients
    road = np.interp(grid, x, z)
    for i, n in enumerate(WAVES_CYCLE_PER_M):
        truth = _amplitude(grid, road, keep, n)
        simulated_front = _amplitude(grid, front, keep, n) / truth
        simulated_rear = _amplitude(grid, rear, keep, n) / truth
        # the grid's cubic interpolation (common to both tyres) is left out: < 1 %
        assert abs(simulated_front - h[i, 0]) < 0.01
        assert abs(simulated_rear - h[i, 1]) < 0.01
        # the ratio, all the cross-relation uses: to 1e-3 (5e-3 at 20 m, where the
        # 0.15 Hz high-pass's transients reach into the 300 m record)
        tolerance = 5e-3 if n < 0.1 else 1e-3
        assert abs(simulated_rear / simulated_front - h[i, 1] / h[i, 0]) < tolerance
    # the smoother does render the two tyres differently: a real test of the ratio
    assert abs(h[-1, 1] / h[-1, 0] - 1) > 0.01


def test_noise_responses_give_the_noise_of_a_simulated_drive():
    """White acc and gyro noise alone, prepared and estimated: its band powers as predicted."""
    car = preset("table3")
    road = generate_iso8608(length_m=700.0, dx_m=DX_M, road_class="C", seed=3).profile
    recording = simulate_drive(
        car, road, speed_mps=SPEED_MPS, location_m=LOCATION_M, noise_percent=10, seed=4
    ).recording
    drive = prepare_drive(recording, car, EstimateOptions(location_m=LOCATION_M))
    segment = drive.segments[0]
    rng = np.random.default_rng(5)
    std = segment.sensor_std
    noise_only = dataclasses.replace(
        recording,
        acc_mps2=std["acc"] * rng.standard_normal(recording.acc_mps2.shape),
        gyro_radps=std["gyro"] * rng.standard_normal(recording.gyro_radps.shape),
        disp_m=None,
        angle_rad=None,
    )
    # the drive's own estimator (its R) run on the noise, prepared as the estimate prepares it
    prepared = prepare_channels(
        uniform_recording(noise_only), drive.sensor_set.kinds, highpass_hz=drive.options.highpass_hz
    )
    noise_segment = dataclasses.replace(
        segment, measurements=prepared[: segment.measurements.shape[0]]
    )
    _, front, rear, estimators = drive._estimates(car, [noise_segment])
    start, stop = np.flatnonzero(np.isfinite(front) & np.isfinite(rear))[[0, -1]]
    n = stop - start
    wavenumber = np.fft.rfftfreq(n, DX_M)
    edges = agreement_band_edges()
    in_band = (wavenumber >= edges[0]) & (wavenumber < edges[-1])
    band = np.searchsorted(edges, wavenumber[in_band], side="right") - 1
    run_responses = drive.run_responses(car, estimators)
    _, r = run_responses(start, start + n, wavenumber[in_band])
    for tyre, values in enumerate((front, rear)):
        # as the criterion transforms a run (its end-to-end line removed: little leakage of
        # the integrated channels' strong noise below the band)
        spectrum = np.fft.rfft(_detrended(values[start : start + n]))
        observed = np.bincount(band, np.abs(spectrum[in_band]) ** 2)
        predicted = np.bincount(band, np.sum(np.abs(r[:, tyre]) ** 2, axis=1))
        # pooled over pairs of bands; each bin's power is exponential: a relative sampling
        # error of 1 / sqrt(bins); 3 of them, plus 20 % for what the record's ends add (the
        # high-pass's and the filter's transients; left out of the stationary prediction)
        ratio = observed.reshape(-1, 2).sum(1) / predicted.reshape(-1, 2).sum(1)
        bins = np.bincount(band).reshape(-1, 2).sum(1)
        assert np.all(np.abs(ratio - 1) < 3 / np.sqrt(bins) + 0.2), ratio
        assert abs(np.mean(observed / predicted) - 1) < 0.2


def test_noise_weighting_is_the_weighted_sum_of_squares():
    x = np.arange(8000) * DX_M
    rng = np.random.default_rng(2)
    front = np.cumsum(rng.standard_normal(x.size)) * 1e-3
    rear = front + 1e-4 * rng.standard_normal(x.size)

    def noise(start, stop, wavenumber):
        # one source, front only: ν_k = (2 + n_k)²
        r = np.zeros((wavenumber.size, 2, 1), dtype=complex)
        r[:, 0, 0] = 2.0 + wavenumber
        return r

    result = band_residuals(front, rear, DX_M, noise=noise)
    plain = band_residuals(front, rear, DX_M)
    assert result.noise_weighted and not plain.noise_weighted
    assert float(np.sum(result.residuals**2)) == pytest.approx(result.criterion, rel=1e-12)
    spectrum_difference = np.fft.rfft(_detrended(front) - _detrended(rear))
    wavenumber = np.fft.rfftfreq(x.size, DX_M)
    edges = agreement_band_edges()
    in_band = (wavenumber >= edges[0]) & (wavenumber < edges[-1])
    weighted = np.abs(spectrum_difference[in_band]) ** 2 / (2.0 + wavenumber[in_band]) ** 2
    assert result.criterion == pytest.approx(weighted.mean(), rel=1e-9)


def _detrended(values):
    out = values - np.linspace(values[0], values[-1], values.size)
    return out - out.mean()


def test_cross_relation_fit_of_a_noise_free_drive_stays_at_the_true_car():
    """The difference's minimum lies off the true car (Iz about +0.9 %); the cross-relation's
    on it, since no road is left in it at the model that made the drive."""
    car = preset("table3")
    road = generate_iso8608(length_m=500.0, dx_m=DX_M, road_class="C", seed=11).profile
    recording = simulate_drive(car, road, speed_mps=SPEED_MPS, location_m=LOCATION_M).recording
    errors = {}
    for criterion in ("cross-relation", "difference"):
        result = self_calibrate(
            recording, car, location_m=LOCATION_M, adapt=("Iz", "kf"), criterion=criterion
        )
        errors[criterion] = abs(result.parameters["Iz"].after / car.Iz - 1)
    assert errors["difference"] > 0.004
    assert errors["cross-relation"] < 0.3 * errors["difference"]


def test_unknown_criterion_is_refused():
    with pytest.raises(InputError, match="criterion must be one of"):
        self_calibrate([None], preset("table3"), location_m=LOCATION_M, criterion="likelihood")


def test_a_drive_at_varying_speed_is_not_steady():
    """The responses hold at a constant speed: such a drive is compared by the difference."""
    from hcobs.simulation.speed import SpeedProfile

    car = preset("table3")
    road = generate_iso8608(length_m=300.0, dx_m=DX_M, road_class="C", seed=11).profile
    options = EstimateOptions(location_m=LOCATION_M)
    steady = simulate_drive(car, road, speed_mps=SPEED_MPS, location_m=LOCATION_M, seed=1)
    varying = simulate_drive(
        car,
        road,
        speed_profile=SpeedProfile([0.0, 10.0, 20.0], [10.0, 14.0, 10.0]),
        location_m=LOCATION_M,
        seed=1,
    )
    assert prepare_drive(steady.recording, car, options).steady
    assert not prepare_drive(varying.recording, car, options).steady
