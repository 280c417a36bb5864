"""Tests of the quarter-car (hcobs.vehicles.QuarterCar, preset golden-car) through every generic
layer: modes, matrices, files, channels, state-space models, observability, the design CLI.

Reference values come from closed forms (the undamped 2-DOF eigenproblem, Newton's second law
written out for the two masses, the statics of a car standing on a raised road) and from exact
rational arithmetic (sympy) for the observability ranks.
"""

from __future__ import annotations

import itertools
import json

import control
import numpy as np
import pytest
import sympy as sp

from hcobs import InputError
from hcobs.lti.observability import observability
from hcobs.models.sensors import available_channels, parse_sensors
from hcobs.models.statespace import (
    augmented,
    augmented_sizes,
    direction_words,
    first_order,
    plant,
)
from hcobs.vehicles import (
    QuarterCar,
    golden_car,
    load_vehicle,
    modal_analysis,
    preset,
    read_vehicle_toml,
    vehicle_to_toml,
)
from tests._cli import run


@pytest.fixture
def car() -> QuarterCar:
    return preset("golden-car")


def closed_form_frequencies_hz(car: QuarterCar) -> np.ndarray:
    """Roots of w^4 - (ks/ms + (ks+kt)/mu) w^2 + ks kt/(ms mu) = 0, as f = w / 2 pi, ascending."""
    b = car.ks / car.ms + (car.ks + car.kt) / car.mu
    c = car.ks * car.kt / (car.ms * car.mu)
    w2 = np.array([(b - np.sqrt(b * b - 4 * c)) / 2, (b + np.sqrt(b * b - 4 * c)) / 2])
    return np.sqrt(w2) / (2 * np.pi)


# -- the vehicle -----------------------------------------------------------------------------------


def test_golden_car_is_the_astm_reference(car):
    # ASTM E1926: ks/ms = 63.3, kt/ms = 653, cs/ms = 6, mu/ms = 0.15, at ms = 250 kg.
    assert car.ms == 250.0 and car.name == "golden-car"
    assert (car.ks / car.ms, car.kt / car.ms, car.cs / car.ms, car.mu / car.ms) == (
        63.3,
        653.0,
        6.0,
        0.15,
    )
    assert car.total_mass == 287.5 and car.wheelbase_m == 0.0 and not car.has_pitch


def test_natural_frequencies_match_the_closed_form(car):
    modes = modal_analysis(car)
    np.testing.assert_allclose(
        modes.natural_frequencies_hz, closed_form_frequencies_hz(car), rtol=1e-12
    )
    assert [m.label for m in modes.modes] == ["bounce", "axle hop"]
    # The Golden Car's frequencies do not depend on the scale of its mass.
    np.testing.assert_allclose(
        modal_analysis(golden_car(1000.0)).natural_frequencies_hz,
        modes.natural_frequencies_hz,
        rtol=1e-12,
    )


def test_matrices_are_newtons_law(car):
    # ms zs'' = -ks (zs - zu) - cs (zs' - zu')
    # mu zu'' = ks (zs - zu) + cs (zs' - zu') - kt (zu - y)
    rng = np.random.default_rng(1)
    q, dq, y = rng.normal(size=2), rng.normal(size=2), rng.normal(size=1)
    spring, damper = car.ks * (q[0] - q[1]), car.cs * (dq[0] - dq[1])
    expected = [
        (-spring - damper) / car.ms,
        (spring + damper - car.kt * (q[1] - y[0])) / car.mu,
    ]
    Ac, Bc = first_order(car)
    np.testing.assert_allclose((Ac @ np.r_[q, dq] + Bc @ y)[2:], expected, rtol=1e-12)
    np.testing.assert_allclose((Ac @ np.r_[q, dq])[:2], dq, rtol=0)
    M, _, _, P = car.matrices()
    np.testing.assert_array_equal(M, np.diag([car.ms, car.mu]))
    np.testing.assert_array_equal(P, [[0.0], [car.kt]])


@pytest.mark.parametrize(
    ("change", "fragment"),
    [({"ms": 0.0}, "ms"), ({"cs": -1.0}, "cs"), ({"kt": float("nan")}, "kt")],
)
def test_invalid_parameters_name_the_key(car, change, fragment):
    with pytest.raises(InputError, match=fragment):
        car.replace(**change)
    assert car.replace(cs=0.0).cs == 0.0  # an undamped suspension is allowed


# -- vehicle files ---------------------------------------------------------------------------------


def test_toml_round_trip(tmp_path, car):
    custom = car.replace(name="my car", meta={"source": "ASTM E1926", "year": 2020})
    path = tmp_path / "car.toml"
    path.write_text(vehicle_to_toml(custom))
    assert 'model = "quarter-car"' in path.read_text()
    back = read_vehicle_toml(path)
    assert isinstance(back, QuarterCar) and back == custom
    assert dict(back.meta) == {"source": "ASTM E1926", "year": 2020}
    assert load_vehicle(str(path)) == custom and load_vehicle("golden-car") == car


def test_toml_errors_name_the_key(tmp_path):
    path = tmp_path / "car.toml"
    path.write_text('model = "quarter-car"\nms = 250\nmu = 37.5\ncs = 1500\nks = 15825\n')
    with pytest.raises(InputError, match="missing key 'kt'"):
        read_vehicle_toml(path)
    path.write_text(
        'model = "quarter-car"\nms = 250\nmu = 37.5\ncs = 1500\nks = 1\nkt = 1\nIz = 3\n'
    )
    with pytest.raises(InputError, match="unknown key 'Iz'"):
        read_vehicle_toml(path)
    path.write_text('model = "bicycle"\n')
    with pytest.raises(InputError, match="model must be one of half-car, quarter-car"):
        read_vehicle_toml(path)


# -- channels and state-space models ---------------------------------------------------------------


def test_channels_are_at_the_body_without_location(car):
    assert available_channels(car) == ("acc", "vel", "disp")
    # The half-car's default location does not get in the way: it is not used.
    sensors = parse_sensors("acc,vel,disp", location_m=1.8, vehicle=car)
    assert sensors.labels == ("acc", "vel", "disp")
    rng = np.random.default_rng(2)
    state, road = rng.normal(size=4), rng.normal(size=1)
    sys = plant(car, sensors)
    deriv = sys.A @ state + sys.B @ road
    np.testing.assert_allclose(
        sys.C @ state + sys.D @ road, [deriv[2], state[2], state[0]], rtol=1e-12
    )
    np.testing.assert_array_equal(sys.D, 0.0)
    # Statics: on a road raised by 1 m the whole car rises by 1 m.
    np.testing.assert_allclose(control.dcgain(plant(car, "disp")), 1.0, rtol=1e-12)


@pytest.mark.parametrize(
    ("spec", "fragment"),
    [
        ("acc@1.8", "sensor channel acc@1.80: a quarter-car has no body length"),
        ("disp,gyro", "sensor channel gyro: a quarter-car does not pitch"),
        ("angle", "sensor channel angle: a quarter-car does not pitch"),
    ],
)
def test_channels_the_quarter_car_has_not_are_refused(car, spec, fragment):
    with pytest.raises(InputError, match=fragment) as info:
        augmented(car, spec)
    assert "\n" not in str(info.value)


def test_state_and_input_names(car):
    assert augmented_sizes(car) == (6, 5)
    rates = augmented(car, "acc")
    assert rates.state_labels == ["zs", "zu", "zs_dot", "zu_dot", "y", "y_dot"]
    assert rates.input_labels == ["eta"] and plant(car).input_labels == ["y"]
    np.testing.assert_array_equal(rates.A[4:, 4:], [[0, 1], [0, 0]])
    np.testing.assert_array_equal(rates.B[:, 0], [0, 0, 0, 0, 0, 1])
    walk = augmented(car, "acc", n_states=5)
    assert walk.state_labels == ["zs", "zu", "zs_dot", "zu_dot", "y"]
    np.testing.assert_array_equal(walk.A[:4, 4], first_order(car)[1][:, 0])
    with pytest.raises(InputError, match="n_states must be 6"):
        augmented(car, "acc", n_states=12)


# -- observability against exact arithmetic --------------------------------------------------------


def _exact_rank(car: QuarterCar, kinds) -> int:
    """Rank of the observability matrix of the 6-state model, in exact rationals."""
    R = sp.Rational
    ms, mu, cs, ks, kt = (R(v) for v in (car.ms, car.mu, car.cs, car.ks, car.kt))
    A = sp.zeros(6, 6)
    A[0, 2] = A[1, 3] = A[4, 5] = 1
    A[2, :] = sp.Matrix([[-ks / ms, ks / ms, -cs / ms, cs / ms, 0, 0]])
    A[3, :] = sp.Matrix([[ks / mu, -(ks + kt) / mu, cs / mu, -cs / mu, kt / mu, 0]])
    rows = {"acc": A[2, :], "vel": sp.Matrix([[0, 0, 1, 0, 0, 0]])}
    rows["disp"] = sp.Matrix([[1, 0, 0, 0, 0, 0]])
    C = sp.Matrix.vstack(*(rows[k] for k in kinds))
    return sp.Matrix.vstack(*(C * A**i for i in range(6))).rank()


def test_ranks_equal_exact_rank(car):
    for size in (1, 2, 3):
        for kinds in itertools.combinations(("acc", "vel", "disp"), size):
            rank = observability(augmented(car, ",".join(kinds))).rank
            assert rank == _exact_rank(car, kinds), kinds


def test_acc_misses_the_offset_and_the_ramp(car):
    result = observability(augmented(car, "acc"), words=direction_words(car))
    texts = [d.description for d in result.directions]
    assert texts == [
        "a constant offset of the profile (y), with the body and axle settled on it",
        "a steady ramp of the profile (y_dot), with the car rising with it (zs_dot = zu_dot)",
    ]


# -- the design command ----------------------------------------------------------------------------


def test_design_golden_car_json(capsys, car):
    status, out, _ = run(
        capsys, "design", "--vehicle", "golden-car", "--sensors", "acc,disp", "--format", "json"
    )
    report = json.loads(out)
    assert status == 0 and report["sensors"] == ["acc", "disp"]
    obs = report["observability"]
    assert (obs["rank"], obs["n_states"], obs["observable"]) == (6, 6, True)
    np.testing.assert_allclose(
        report["natural_frequencies_hz"], closed_form_frequencies_hz(car), rtol=1e-12
    )
    assert [m["label"] for m in report["modes"]] == ["bounce", "axle hop"]
    assert report["vehicle"]["model"] == "quarter-car" and report["vehicle"]["ks"] == car.ks
    assert report["model"]["states"] == ["zs", "zu", "zs_dot", "zu_dot", "y", "y_dot"]


def test_design_golden_car_acc_alone_says_what_to_add(capsys):
    status, out, _ = run(
        capsys, "design", "--vehicle", "golden-car", "--sensors", "acc", "--format", "json"
    )
    obs = json.loads(out)["observability"]
    assert status == 0 and not obs["observable"] and obs["rank"] == 4
    assert obs["smallest_additions"] == [["disp"]]
    assert [d["removed_by"] for d in obs["unobservable_directions"]] == [["disp"], ["vel", "disp"]]
    status, text, _ = run(capsys, "design", "--vehicle", "golden-car", "--sensors", "acc")
    assert status == 0 and "NOT observable" in text
    assert "Smallest additions that make the profile observable: disp" in text
    f_bounce, f_hop = closed_form_frequencies_hz(preset("golden-car"))
    assert f"bounce        {f_bounce:.2f}" in text and f"axle hop     {f_hop:.2f}" in text


def test_design_golden_car_without_rate_states(capsys):
    status, out, _ = run(
        capsys,
        "design",
        "--vehicle",
        "golden-car",
        "--sensors",
        "acc,disp",
        "--model",
        "5",
        "--format",
        "json",
    )
    assert status == 0 and json.loads(out)["observability"]["n_states"] == 5


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (["--sensors", "acc", "--location", "1.8"], "--location: a quarter-car has no body length"),
        (["--sensors", "acc", "--model", "12"], "--model must be 6"),
        (["--sensors", "acc@1.8"], "a channel location is not allowed"),
        (["--sensors", "acc,gyro"], "does not pitch"),
    ],
)
def test_design_golden_car_bad_input_exits_2(capsys, argv, fragment):
    status, out, err = run(capsys, "design", "--vehicle", "golden-car", *argv)
    assert status == 2 and out == "" and fragment in err and len(err.strip().splitlines()) == 1


def test_report_observability_golden_car(capsys):
    status, out, _ = run(
        capsys, "report", "observability", "--vehicle", "golden-car", "--format", "json"
    )
    table = json.loads(out)
    rows = {tuple(r["sensors"]): r for r in table["rows"]}
    assert status == 0 and len(rows) == 7 and table["location_m"] is None
    assert rows[("disp",)]["observable"] and not rows[("acc", "vel")]["observable"]
