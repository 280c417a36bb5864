"""Self-calibration from ordinary drives: the front/rear criterion, the evaluator, the search.

References: the criterion's closed forms (a scaled, delayed or known-filtered copy of a
periodic profile, whose Fourier bins are exact); the estimate itself
(``estimate_profile(..., filter="steady-state")``) for the evaluator; a simulation's
true car for the search; the exact invariance of the equations of motion under a common
scale of masses, stiffnesses and dampings for the identifiability analysis.
"""

from __future__ import annotations

import dataclasses
import itertools
import json

import numpy as np
import pytest

from hcobs._validation import InputError
from hcobs.pipeline.agreement import (
    AGREEMENT_BANDS,
    AGREEMENT_MAX_HZ,
    MIN_COMPARED_BANDS,
    agreement_band,
    agreement_band_edges,
    band_residuals,
    front_rear_disagreement,
    noise_disagreement,
    signal_to_noise_band,
)
from hcobs.pipeline.estimate import estimate_profile
from hcobs.pipeline.options import EstimateOptions
from hcobs.pipeline.quality import AGREEMENT_BAND_CYCLE_PER_M
from hcobs.pipeline.self_calibration import (
    DEFAULT_ADAPT,
    STD_META_SUFFIX,
    _prior_relative_std,
    criterion_information,
    identifiable_parameters,
    prepare_drive,
    self_calibrate,
)
from hcobs.roads.iso8608 import generate_iso8608
from hcobs.simulation.drive import simulate_drive
from hcobs.vehicles import preset
from hcobs.vehicles.files import _toml_loads, vehicle_from_mapping, vehicle_to_toml


def vehicle_from_toml_text(text: str):
    return vehicle_from_mapping(_toml_loads(text))


DX_M = 0.05
N_ROWS = 16_000  # 800 m: 2^7 5^3 rows, a fast FFT length (no trimming)
LOCATION_M = 2.0


def _band_sinusoids(amplitude=1.0):
    """One bin-exact sinusoid in each default band: (wavenumbers, x, front)."""
    edges = agreement_band_edges()
    length_m = N_ROWS * DX_M
    centres = np.sqrt(edges[:-1] * edges[1:])
    wavenumbers = np.round(centres * length_m) / length_m
    x = np.arange(N_ROWS) * DX_M
    front = sum(amplitude * np.sin(2 * np.pi * n * x + k) for k, n in enumerate(wavenumbers))
    return wavenumbers, x, front


def test_identical_profiles_disagree_by_zero():
    rng = np.random.default_rng(3)
    profile = np.cumsum(rng.normal(size=N_ROWS)) * 1e-3
    assert front_rear_disagreement(profile, profile, DX_M) == 0.0


def test_scaled_rear_gives_the_closed_form_in_every_band():
    rng = np.random.default_rng(4)
    front = np.cumsum(rng.normal(size=N_ROWS)) * 1e-3
    a = 0.8
    result = band_residuals(front, a * front, DX_M)
    expected = 2 * (1 - a) ** 2 / (1 + a**2)
    np.testing.assert_allclose(result.per_band, expected, rtol=1e-12)
    assert result.criterion == pytest.approx(expected, rel=1e-12)
    assert float(np.sum(result.residuals**2)) == pytest.approx(expected, rel=1e-12)


def test_delayed_rear_gives_four_sine_squared():
    """To 2 % (or 3e-4): removing the line between the end values (for a periodic
    signal, one step's rise) leaks a little into the bins."""
    wavenumbers, x, front = _band_sinusoids()
    delay_m = 0.4
    rear = sum(np.sin(2 * np.pi * n * (x - delay_m) + k) for k, n in enumerate(wavenumbers))
    result = band_residuals(front, rear, DX_M)
    np.testing.assert_allclose(
        result.per_band, 4 * np.sin(np.pi * wavenumbers * delay_m) ** 2, rtol=2e-2, atol=3e-4
    )


def test_rear_shift_undoes_a_delay():
    wavenumbers, x, front = _band_sinusoids()
    delay_m = 0.03  # a 1 % GPS speed bias on a 2.87 m wheelbase
    rear = sum(np.sin(2 * np.pi * n * (x - delay_m) + k) for k, n in enumerate(wavenumbers))
    assert band_residuals(front, rear, DX_M).per_band[-1] > 0.02
    undone = band_residuals(front, rear, DX_M, rear_shift_m=delay_m)
    np.testing.assert_allclose(undone.per_band, 0.0, atol=3e-4)


def test_known_filter_gives_its_gain():
    """A circular moving mean over ``w`` rows has the real gain (Dirichlet kernel)
    ``H = sin(π n w dx) / (w sin(π n dx))``, so ``d = 2 (1 − H)² / (1 + H²)`` at each
    band's sinusoid (to the delay's tolerance)."""
    wavenumbers, _, front = _band_sinusoids()
    w = 81
    rear = np.mean([np.roll(front, j) for j in range(-(w // 2), w // 2 + 1)], axis=0)
    gain = np.sin(np.pi * wavenumbers * w * DX_M) / (w * np.sin(np.pi * wavenumbers * DX_M))
    expected = 2 * (1 - gain) ** 2 / (1 + gain**2)
    assert expected.min() > 5e-3  # away from agreement in every band: a real test
    result = band_residuals(front, rear, DX_M)
    np.testing.assert_allclose(result.per_band, expected, rtol=2e-2, atol=3e-4)


def test_nan_rows_split_the_record_and_each_piece_counts():
    rng = np.random.default_rng(5)
    front = np.cumsum(rng.normal(size=N_ROWS)) * 1e-3
    rear = 0.5 * front
    front[7000:7100] = np.nan
    result = band_residuals(front, rear, DX_M)
    np.testing.assert_allclose(result.per_band, 0.4, rtol=1e-12)
    assert result.bins_per_band.sum() < band_residuals(0.5 * rear, rear, DX_M).bins_per_band.sum()


@pytest.mark.parametrize(
    ("front", "rear", "kwargs", "message"),
    [
        (np.zeros(10), np.zeros(11), {}, "equal shapes"),
        (np.full(10, np.inf), np.zeros(10), {}, "infinity"),
        (np.ones(100), np.ones(100), {}, "too little road"),
        (np.ones(100), np.ones(100), {"band_cycle_per_m": (1.0, 0.5)}, "0 < low < high"),
        (np.ones(100), np.ones(100), {"n_bands": 0}, "n_bands"),
    ],
)
def test_criterion_refuses_bad_input(front, rear, kwargs, message):
    with pytest.raises(InputError, match=message):
        front_rear_disagreement(front, rear, DX_M, **kwargs)


# ------------------------------------------------------------------- on a simulated drive


@pytest.fixture(scope="module")
def short_drive():
    """Table 3 car over 400 m of ISO class C at 50 km/h, 10 % noise, phone at 2.0 m."""
    road = generate_iso8608(length_m=400.0, dx_m=DX_M, road_class="C", seed=11).profile
    return simulate_drive(
        preset("table3"),
        road,
        speed_mps=50 / 3.6,
        location_m=LOCATION_M,
        noise_percent=10,
        seed=12,
    ).recording


@pytest.fixture(scope="module")
def prepared(short_drive):
    return prepare_drive(short_drive, preset("table3"), EstimateOptions(location_m=LOCATION_M))


def test_evaluator_gives_the_estimates_profiles(short_drive, prepared):
    car = preset("table6")
    grid, front, rear = prepared.profiles(car)
    est = estimate_profile(short_drive, car, location_m=LOCATION_M, filter="steady-state")
    np.testing.assert_allclose(grid, est.distance_m)
    scale = np.nanmax(np.abs(est.tyre("front").profile_m))
    np.testing.assert_allclose(front, est.tyre("front").profile_m, rtol=0, atol=1e-8 * scale)
    np.testing.assert_allclose(rear, est.tyre("rear").profile_m, rtol=0, atol=1e-8 * scale)


def test_evaluator_follows_the_estimate_across_a_hole(short_drive):
    keep = np.ones(short_drive.n_samples, dtype=bool)
    keep[1400:1450] = False  # a 0.5 s hole: two moving segments of ~14 s
    names = ("t_s", "acc_mps2", "gyro_radps", "speed_mps")
    holed = dataclasses.replace(short_drive, **{n: getattr(short_drive, n)[keep] for n in names})
    drive = prepare_drive(holed, preset("table3"), EstimateOptions(location_m=LOCATION_M))
    assert len(drive.segments) == 2
    _, front, rear = drive.profiles(preset("table6"))
    est = estimate_profile(holed, preset("table6"), location_m=LOCATION_M, filter="steady-state")
    scale = np.nanmax(np.abs(est.tyre("front").profile_m))
    np.testing.assert_allclose(front, est.tyre("front").profile_m, rtol=0, atol=1e-8 * scale)
    np.testing.assert_allclose(rear, est.tyre("rear").profile_m, rtol=0, atol=1e-8 * scale)
    # NaN on the first wheelbase (the front had not yet passed) and along the 7 m hole
    assert np.isnan(front).sum() * DX_M > preset("table3").wheelbase_m + 5.0


def test_true_car_agrees_better_than_the_wrong_one(prepared):
    assert (
        prepared.residuals(preset("table3")).criterion
        < prepared.residuals(preset("table6")).criterion
    )


def test_self_calibration_moves_a_perturbed_parameter_toward_the_truth(short_drive):
    truth = preset("table3")
    nominal = truth.replace(Lf=1.1 * truth.Lf, name="shifted")
    messages: list[str] = []
    result = self_calibrate(
        short_drive, nominal, location_m=LOCATION_M, adapt=["Lf"], progress=messages.append
    )
    # progress: one message per criterion call, its best criterion never rising
    best = [float(m.rsplit(" ", 1)[1]) for m in messages]
    assert len(best) >= 3 and all(b <= a for a, b in itertools.pairwise(best))
    assert best[-1] < best[0]
    fit = result.parameters["Lf"]
    assert fit.identifiable
    assert abs(fit.after - truth.Lf) < 0.2 * abs(fit.before - truth.Lf)
    assert fit.std is not None and 0 < fit.std < 0.05 * truth.Lf
    assert result.criterion_after < result.criterion_before
    assert result.vehicle.Lf == fit.after
    assert abs(result.drives[0].rear_shift_m) < 0.01  # an unbiased GPS speed: no shift


def test_result_matches_the_contract(short_drive):
    adapt = ("Lf", "kr")
    result = self_calibrate(
        [short_drive, short_drive],
        preset("table6"),
        location_m=LOCATION_M,
        adapt=",".join(adapt),
        names=["a.csv", "b.csv"],
        max_evaluations=20,
    )
    data = json.loads(json.dumps(result.to_dict()))
    assert set(data) >= {
        "parameters",
        "criterion_before",
        "criterion_after",
        "identifiable",
        "drives",
        "evaluations",
        "seconds",
        "method",
    }
    assert list(data["parameters"]) == list(adapt) == list(result.parameters)
    assert set(data["parameters"]["Lf"]) == {"before", "after", "std"}
    assert [d["name"] for d in data["drives"]] == ["a.csv", "b.csv"]
    assert data["drives"][0]["band_cycle_per_m"] == [0.05, 1.0]  # 14 Hz at 50 km/h: > 1
    assert isinstance(data["drives"][0]["rear_shift_m"], float)
    assert result.fisher.shape == (2, 2)
    assert result.vehicle.name == "table6-self-calibrated"
    assert result.nominal == preset("table6")
    for name, fit in result.parameters.items():
        if fit.identifiable:
            assert result.vehicle.meta[name + STD_META_SUFFIX] == pytest.approx(fit.std)
    assert result.evaluations > 0
    # the adapted car is a vehicle file (meta of numbers, strings and lists), read back equal
    assert vehicle_from_toml_text(vehicle_to_toml(result.vehicle)) == result.vehicle


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"adapt": ["kx"]}, "adapt must name"),
        ({"adapt": ["L"]}, "wheelbase"),
        ({"adapt": ["kf", "kf"]}, "distinct"),
        ({"prior": -0.1}, "positive relative"),
        ({"prior": {"mH": 0.1}}, "prior must give"),
        ({"names": ["a", "b"]}, "one name per drive"),
    ],
)
def test_self_calibration_refuses_bad_arguments(short_drive, kwargs, message):
    with pytest.raises(InputError, match=message):
        self_calibrate(short_drive, preset("table6"), location_m=LOCATION_M, **kwargs)


def test_self_calibration_refuses_a_quarter_car_and_a_short_drive(short_drive):
    with pytest.raises(InputError, match="two axles"):
        self_calibrate(short_drive, preset("golden-car"), location_m=LOCATION_M, adapt=["ks"])
    # the default set names half-car parameters: the reason given is still the axles
    with pytest.raises(InputError, match="two axles"):
        self_calibrate(short_drive, preset("golden-car"), location_m=LOCATION_M)
    # 57 m where both tyres passed: the lowest band (0.0142 cycle/m wide) holds one bin
    road = generate_iso8608(length_m=60.0, dx_m=DX_M, road_class="C", seed=1).profile
    short = simulate_drive(preset("table3"), road, speed_mps=4.0, location_m=LOCATION_M).recording
    with pytest.raises(InputError, match="too little road"):
        self_calibrate(short, preset("table6"), location_m=LOCATION_M, adapt=["Lf"])


def test_prior_comes_from_the_nominal_meta():
    car = preset("table6").replace(meta={"kr" + STD_META_SUFFIX: 0.05 * 28158.0})
    np.testing.assert_allclose(_prior_relative_std(None, ("kr", "cf"), car), [0.05, 0.3])
    np.testing.assert_allclose(_prior_relative_std({"cf": 0.1}, ("kr", "cf"), car), [0.05, 0.1])


def test_axle_masses_default_to_the_spec_sheet_prior():
    # the documented priors: a spec sheet's mass ±10 %, a similar car's other values ±30 %
    car = preset("table6")
    names = ("mf", "cf", "mr", "mH")
    np.testing.assert_allclose(_prior_relative_std(None, names, car), [0.1, 0.3, 0.1, 0.1])
    given = car.replace(meta={"mf" + STD_META_SUFFIX: 0.05 * car.mf})
    np.testing.assert_allclose(_prior_relative_std(None, names, given), [0.05, 0.3, 0.1, 0.1])
    np.testing.assert_allclose(_prior_relative_std(0.2, names, car), [0.2] * 4)


def test_a_mass_is_identifiable_against_its_own_prior():
    # closed form: a diagonal information I in ln(theta) with prior std s leaves the
    # posterior variance 1 / (1 + I s^2) of the prior's; identifiable at I s^2 >= 8.
    # I = 100 (a 10 % std from the drives alone): against a 30 % prior that is 9 (kept),
    # against the spec sheet's 10 % only 1 (held: the drive adds little to the prior)
    information = np.diag([1e4, 100.0])
    names, masses = ("cf", "mf"), ("mf",)
    wide = identifiable_parameters(information, np.array([0.3, 0.3]), names, masses)
    narrow = identifiable_parameters(information, np.array([0.3, 0.1]), names, masses)
    assert wide.tolist() == [True, True] and narrow.tolist() == [True, False]


def test_axle_masses_are_held_together():
    # closed form (diagonal information): I s^2 = 900 for kf and mf, 0 for mr. mr is held;
    # mf, determined alone, is held with it (freed beside a held axle mass it takes up
    # that mass's error); the body mass that sets the scale is held on its own
    prior, masses = np.full(3, 0.3), ("mH", "mf", "mr")
    axles = identifiable_parameters(np.diag([1e4, 1e4, 0.0]), prior, ("kf", "mf", "mr"), masses)
    assert axles.tolist() == [True, False, False]
    scale = identifiable_parameters(np.diag([1e4, 0.0, 1e4]), prior, ("kf", "mH", "mf"), masses)
    assert scale.tolist() == [True, False, True]
    both = identifiable_parameters(np.diag([1e4, 1e4, 1e4]), prior, ("kf", "mf", "mr"), masses)
    assert both.all()


def test_identifiability_holds_the_scale_the_criterion_cannot_see(prepared):
    names = ("mH", "mf", "mr", "cf", "cr", "kf", "kr", "ktf", "ktr", "Iz")
    information = criterion_information(prepared, preset("table3"), names)
    prior = np.full(len(names), 0.3)
    eigenvalues, vectors = np.linalg.eigh(information * 0.09)
    # the common scale of masses, stiffnesses, dampings and inertia leaves M⁻¹K, M⁻¹C
    # and M⁻¹P unchanged: a null direction of the criterion, up to the differences' error
    assert eigenvalues[0] < 1e-4 * eigenvalues[-1]
    np.testing.assert_allclose(np.abs(vectors[:, 0]), 1 / np.sqrt(len(names)), rtol=0.05)
    flags = identifiable_parameters(information, prior, names, preset("table3").mass_parameters)
    assert not flags[:3].all()  # a mass anchors the scale
    assert identifiable_parameters(information[3:, 3:], prior[3:], names[3:]).sum() >= 5


def test_identifiability_of_hand_made_information():
    prior = np.full(3, 0.3)
    flags = identifiable_parameters(np.diag([1e4, 0.0, 1e4]), prior, ("kf", "kr", "cf"))
    assert flags.tolist() == [True, False, True]
    scale_blind = 1e4 * (np.eye(3) - np.full((3, 3), 1 / 3))  # all but the common scale
    flags = identifiable_parameters(scale_blind, prior, ("kf", "mH", "cf"), masses=("mH",))
    assert flags.tolist() == [True, False, True]
    blind = np.array([1.0, 0.7, 1.0]) / np.sqrt(2.49)  # mH weighs 0.7 of the most: still held
    weak_mass = 1e4 * (np.eye(3) - np.outer(blind, blind))
    flags = identifiable_parameters(weak_mass, prior, ("kf", "mH", "cf"), masses=("mH",))
    assert flags.tolist() == [True, False, True]
    assert identifiable_parameters(weak_mass, prior).tolist() == [False, True, True]


def test_fast_drives_compare_below_the_temporal_cut():
    assert agreement_band(30 / 3.6) == AGREEMENT_BAND_CYCLE_PER_M
    assert agreement_band(130 / 3.6) == (0.05, pytest.approx(AGREEMENT_MAX_HZ / (130 / 3.6)))


def test_default_adapt_leaves_the_masses():
    assert not {"mH", "mf", "mr", "L"} & set(DEFAULT_ADAPT)
    assert AGREEMENT_BANDS == 12


# ------------------------------------------------- the band by signal-to-noise, the stds


def test_noise_disagreement_of_an_opposite_noise_is_four():
    _, _, front = _band_sinusoids()
    # noise equal to the estimates at the front and opposite at the rear: |2F|² / |F|²
    ratio = noise_disagreement(front, front, front, -front, DX_M)
    np.testing.assert_allclose(ratio, 4.0, rtol=1e-9)
    assert noise_disagreement(front, front, 0 * front, 0 * front, DX_M).max() == 0.0


def test_band_stops_where_the_noise_takes_over():
    wavenumbers, x, front = _band_sinusoids()
    # noise of a third of the signal's amplitude in the 8th band and above, opposite at
    # the tyres: (2/3)² / 1 = 0.44 there, above the 0.1 allowed; none below
    noise = sum(np.sin(2 * np.pi * n * x) / 3 for n in wavenumbers[7:])
    edges = agreement_band_edges()
    band = signal_to_noise_band(front, front, noise, -noise, DX_M, speed_mps=5.0)
    assert band == (edges[0], pytest.approx(edges[7]))
    # noise everywhere: the lowest MIN_COMPARED_BANDS stay
    everywhere = sum(np.sin(2 * np.pi * n * x) for n in wavenumbers)
    band = signal_to_noise_band(front, front, everywhere, -everywhere, DX_M, speed_mps=5.0)
    assert band[1] == pytest.approx(edges[MIN_COMPARED_BANDS])
    # never above the temporal cut: at 130 km/h below 14 Hz / speed
    band = signal_to_noise_band(front, front, 0 * front, 0 * front, DX_M, speed_mps=130 / 3.6)
    assert band == agreement_band(130 / 3.6)


def test_true_car_band_by_noise_keeps_the_city_band(prepared):
    # Table 3 on its own drive at 50 km/h: its sensor noise explains under 0.1 per band
    assert prepared.select_band(preset("table3")) == AGREEMENT_BAND_CYCLE_PER_M
    assert prepared.runs >= 2


def test_reported_std_counts_the_held_axle_masses(short_drive):
    kwargs = {"location_m": LOCATION_M, "adapt": ["ktf", "Lf"], "max_evaluations": 12}
    sure = preset("table6").replace(meta={"mf" + STD_META_SUFFIX: 0.001 * 114.0})
    unsure = preset("table6").replace(meta={"mf" + STD_META_SUFFIX: 0.2 * 114.0})
    fit_sure = self_calibrate(short_drive, sure, **kwargs).parameters["ktf"]
    fit_unsure = self_calibrate(short_drive, unsure, **kwargs).parameters["ktf"]
    assert fit_sure.after == pytest.approx(fit_unsure.after)  # the fit is the same ...
    # ... its std never below the noise's, and ktf follows mf (ktf / mf is what one drive
    # sees): a 20 % mf gives a ktf std of the order of 20 % (the sure one keeps the
    # misfit between bands of a car whose other parameters are held at Table 6's)
    assert fit_sure.std >= fit_sure.noise_std > 0
    assert fit_unsure.std > 1.5 * fit_sure.std
    assert 0.1 < fit_unsure.std / fit_unsure.after < 0.4
    with pytest.raises(InputError, match="band must be"):
        self_calibrate(short_drive, sure, band="wide", **kwargs)
