"""Sensor placement (hcobs.report.placement): the objective, the search, the relaxation's bound.

References are independent of the placement's own shared model: the objective is checked
against ``estimation_accuracy`` (the numbers ``hcobs design --accuracy`` reports, each set
built on its own), observability against ``hcobs.observability`` on each set's own
augmented model, and the search against a brute force over those two.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import scipy.linalg

from hcobs._validation import InputError
from hcobs.lti.observability import observability
from hcobs.models.sensors import parse_sensors
from hcobs.models.statespace import augmented
from hcobs.report.design import estimation_accuracy
from hcobs.report.placement import (
    BODY_OVERHANG_M,
    parse_locations,
    place_phones,
    place_sensors,
    placement_objective,
)
from hcobs.vehicles import preset

CAR = preset("table3")
#: Seven candidates: two acc and two disp locations, the pitch channels, a velocity.
SEVEN = "acc@0.4,acc@1.8,gyro,disp@2.6,angle,disp@0.4,vel@1.8"


def _design_j(vehicle, sensors, speeds_kmh) -> float:
    """Σ smoother_<tyre>_std_m² of design --accuracy, mean over the speeds (the reference J)."""
    rows = estimation_accuracy(vehicle, sensors, speeds_kmh=speeds_kmh)["rows"]
    stds = [
        [v for key, v in row.items() if key.startswith("smoother_") and key.endswith("_std_m")]
        for row in rows
    ]
    return float(np.mean([sum(s**2 for s in row) for row in stds]))


def _observable(vehicle, labels) -> bool:
    return observability(augmented(vehicle, ",".join(labels))).observable


def _brute_force(vehicle, k, candidates, speeds_kmh) -> list[tuple[float, list[str]]]:
    """Every observable K-subset with its reference J, best first."""
    labels = list(parse_sensors(candidates, vehicle=vehicle).labels)
    scored = [
        (_design_j(vehicle, ",".join(subset), speeds_kmh), list(subset))
        for subset in itertools.combinations(labels, k)
        if _observable(vehicle, subset)
    ]
    return sorted(scored)


@pytest.mark.parametrize(
    ("sensors", "speeds"),
    [
        ("acc,gyro,disp,angle", [30.0]),
        ("acc@0.4,disp@2.6,angle", [10.0, 70.0, 130.0]),
        ("disp@0.4,disp@2.6", [50.0]),
    ],
)
def test_objective_equals_design_accuracy(sensors, speeds):
    j = placement_objective(CAR, sensors, speeds_kmh=speeds)
    assert j == pytest.approx(_design_j(CAR, sensors, speeds), rel=1e-9)


def test_objective_of_a_one_tyre_model_is_the_track_variance():
    car = preset("golden-car")
    j = placement_objective(car, "acc,disp", speeds_kmh=[50.0])
    row = estimation_accuracy(car, "acc,disp", speeds_kmh=[50.0])["rows"][0]
    assert j == pytest.approx(row["smoother_track_std_m"] ** 2, rel=1e-9)


def test_ranking_objectives_equal_design_accuracy_of_each_set():
    # The search slices one model of all candidates; each set built alone must agree.
    result = place_sensors(CAR, 3, SEVEN, speeds_kmh=[30.0, 80.0])
    for entry in result["ranking"][:4]:
        reference = _design_j(CAR, ",".join(entry["sensors"]), [30.0, 80.0])
        assert entry["objective_m2"] == pytest.approx(reference, rel=1e-9)


@pytest.mark.slow
@pytest.mark.parametrize("speeds", [[30.0], [20.0, 60.0, 110.0]])
def test_placement_equals_brute_force_for_every_k_up_to_3(speeds):
    for k in (1, 2, 3):
        reference = _brute_force(CAR, k, SEVEN, speeds)
        if not reference:  # no single channel makes the profile observable
            with pytest.raises(InputError, match="makes the profile observable"):
                place_sensors(CAR, k, SEVEN, speeds_kmh=speeds)
            continue
        result = place_sensors(CAR, k, SEVEN, speeds_kmh=speeds)
        assert result["exhaustive"] and result["method"] == "exhaustive"
        assert result["n_subsets"] == math.comb(7, k) == result["n_evaluated"]
        assert result["n_observable"] == len(reference)
        assert result["chosen"] == reference[0][1]
        assert result["objective_m2"] == pytest.approx(reference[0][0], rel=1e-9)
        assert [e["sensors"] for e in result["ranking"]] == [s for _, s in reference[:10]]


@pytest.mark.slow
def test_placement_equals_brute_force_on_eight_candidates_k2():
    candidates = "acc@0.4,acc@2.4,gyro,vel@1.8,disp@0.4,disp@1.4,disp@2.4,angle"
    reference = _brute_force(CAR, 2, candidates, [50.0])
    result = place_sensors(CAR, 2, candidates, speeds_kmh=[50.0])
    assert result["chosen"] == reference[0][1]
    assert result["objective_m2"] == pytest.approx(reference[0][0], rel=1e-9)
    assert result["n_observable"] == len(reference)


@pytest.mark.slow
@pytest.mark.parametrize(("k", "speeds"), [(2, [30.0]), (3, [30.0, 80.0]), (4, [50.0])])
def test_relaxation_with_swaps_finds_the_exhaustive_optimum(k, speeds):
    exhaustive = place_sensors(CAR, k, SEVEN, speeds_kmh=speeds, method="exhaustive")
    relaxed = place_sensors(CAR, k, SEVEN, speeds_kmh=speeds, method="relaxation")
    assert relaxed["method"] == "relaxation+swap" and not relaxed["exhaustive"]
    assert relaxed["chosen"] == exhaustive["chosen"]
    assert relaxed["objective_m2"] == exhaustive["objective_m2"]
    assert relaxed["relaxation"]["status"] == "optimal"
    # The bound never exceeds the optimum; the certified gap is what is left.
    assert relaxed["bound_m2"] <= exhaustive["objective_m2"]
    assert relaxed["gap_m2"] == pytest.approx(relaxed["objective_m2"] - relaxed["bound_m2"])


@pytest.mark.slow
def test_relaxation_bound_below_optimum_and_exact_when_every_channel_is_taken():
    candidates = "acc@0.4,acc@1.8,disp@2.6,angle,disp@0.4"
    for k in (2, 3, 4, 5):
        optimum = place_sensors(CAR, k, candidates, speeds_kmh=[40.0], method="exhaustive")
        relaxed = place_sensors(CAR, k, candidates, speeds_kmh=[40.0], method="relaxation")
        assert relaxed["bound_m2"] <= optimum["objective_m2"], k
    # K = every candidate: the weights are forced to 1 and the bound is that set's J
    # (within the solver's gap), a check of the relaxation's formulation.
    assert relaxed["bound_m2"] == pytest.approx(optimum["objective_m2"], rel=1e-4)


def test_unobservable_sets_are_never_chosen_though_a_riccati_solver_returns():
    # acc, vel and disp at one point: rank 10 of 12 (pitch unseen). scipy's DARE solver
    # still returns a finite matrix for it (no stabilising solution exists).
    sensors = parse_sensors("acc,vel,disp", vehicle=CAR)
    assert not _observable(CAR, sensors.labels)
    from hcobs.report.design import _accuracy_model, _accuracy_process_covariance

    model, A, C, R = _accuracy_model(
        CAR,
        sensors,
        acc_noise_mps2=0.0125,
        gyro_noise_radps=8.6e-4,
        dt_s=0.01,
        highpass_hz=0.15,
    )
    Q = _accuracy_process_covariance(model, CAR, 50 / 3.6, dt_s=0.01, road_class="C")
    P = scipy.linalg.solve_discrete_are(A.T, C.T, Q, R)
    assert np.all(np.isfinite(P))
    result = place_sensors(CAR, 3, "acc,gyro,vel,disp,angle", speeds_kmh=[50.0])
    assert result["chosen"] != ["acc@1.80", "vel@1.80", "disp@1.80"]
    assert _observable(CAR, result["chosen"])
    for entry in result["ranking"]:
        assert _observable(CAR, entry["sensors"]), entry["sensors"]


@pytest.mark.slow
def test_the_relaxation_and_swaps_end_on_an_observable_set():
    relaxed = place_sensors(
        CAR, 3, "acc,gyro,vel,disp,angle", speeds_kmh=[50.0], method="relaxation"
    )
    assert _observable(CAR, relaxed["chosen"])


def test_no_observable_subset_is_an_input_error():
    # One channel alone never sees the profile; all of them together do.
    with pytest.raises(InputError, match="none of the 5 sets of 1"):
        place_sensors(CAR, 1, "acc@0.4,acc@1.8,gyro,disp@1.8,angle", speeds_kmh=[50.0])
    with pytest.raises(InputError, match="not even all 5 together"):
        place_sensors(CAR, 2, "acc@0.4,acc@1.8,gyro,vel@1.8,angle", speeds_kmh=[50.0])


def test_one_phone_location_equals_the_best_single_phone_set():
    locations = [0.0, 0.9, 1.8, 2.7]
    result = place_phones(CAR, 1, locations, speeds_kmh=[50.0])
    js = {
        d: placement_objective(CAR, f"acc@{d},gyro,disp@{d},angle", speeds_kmh=[50.0])
        for d in locations
    }
    best = min(js, key=js.get)
    assert result["locations_m"] == [best]
    assert result["chosen"] == [f"acc@{best:.2f}", f"disp@{best:.2f}", "gyro", "angle"]
    assert result["objective_m2"] == pytest.approx(js[best], rel=1e-9)


def test_two_phones_equal_the_brute_force_over_pairs():
    locations = parse_locations("0:2.8:0.7")
    result = place_phones(CAR, 2, locations, speeds_kmh=[50.0])
    pairs = {
        (a, b): _design_j(CAR, f"acc@{a},disp@{a},acc@{b},disp@{b},gyro,angle", [50.0])
        for a, b in itertools.combinations(locations, 2)
    }
    best = min(pairs, key=pairs.get)
    assert result["locations_m"] == list(best)
    assert result["objective_m2"] == pytest.approx(pairs[best], rel=1e-9)
    assert result["n_subsets"] == len(pairs) == 10


def test_parse_locations():
    assert parse_locations("0:1:0.25") == [0.0, 0.25, 0.5, 0.75, 1.0]
    assert parse_locations("0.1:0.3:0.1") == [0.1, 0.2, 0.3]  # no 0.30000000000000004 lost
    for bad in ("0:1", "a:1:0.1", "1:0:0.1", "0:1:0", "0:1:-0.1", "0:1:nan", "0:1:0.1:2"):
        with pytest.raises(InputError, match="--locations"):
            parse_locations(bad)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: place_sensors(CAR, 4, "acc,disp,angle"), "at most the 3 candidates"),
        (lambda: place_sensors(CAR, 0, "acc,disp,angle"), "whole number >= 1"),
        (lambda: place_sensors(CAR, 1, "acc,magnetometer"), "sensor channel must be one of"),
        (lambda: place_sensors(CAR, 1, "acc,acc"), "listed twice"),
        (lambda: place_sensors(CAR, 1, "disp@5,angle"), "must lie on the body"),
        (lambda: place_sensors(CAR, 1, "disp,angle", method="greedy"), "method must be"),
        (lambda: place_phones(CAR, 1, [-1.5]), "must lie on the body"),
        (lambda: place_phones(CAR, 3, [0.5, 1.5]), "at most the 2 candidate locations"),
        (lambda: place_phones(preset("golden-car"), 1, [0.5]), "needs a body that pitches"),
    ],
)
def test_bad_input_is_one_line(call, message):
    with pytest.raises(InputError, match=message) as info:
        call()
    assert "\n" not in str(info.value)


def test_the_body_reaches_the_overhang_beyond_each_axle():
    edge = CAR.wheelbase_m + BODY_OVERHANG_M
    result = place_phones(CAR, 1, [-BODY_OVERHANG_M, edge], speeds_kmh=[50.0])
    assert result["locations_m"][0] in (-BODY_OVERHANG_M, edge)
