"""Tests of the half-car (hcobs.vehicles): validation, matrices (Eq. 1–7), presets, files, modes."""

from __future__ import annotations

import numpy as np
import pytest

from hcobs import InputError
from hcobs.vehicles import (
    PARAMETER_NAMES,
    HalfCar,
    load_vehicle,
    modal_analysis,
    preset,
    read_vehicle_toml,
    vehicle_to_toml,
)
from tests.conftest import scale_model_car, truck


def test_table3_natural_frequencies_match_paper(table3):
    # Paper, section 3.1: 1.11, 1.46, 8.43 and 10.02 Hz for the Table 3 vehicle.
    freqs = modal_analysis(table3).natural_frequencies_hz
    np.testing.assert_array_equal(np.round(freqs, 2), [1.11, 1.46, 8.43, 10.02])


def test_table3_mode_labels_come_from_shapes(table3):
    modes = modal_analysis(table3)
    assert [m.label for m in modes.modes] == ["bounce", "pitch", "rear axle hop", "front axle hop"]
    # Closed form: the rear axle on its springs, sqrt((kr + ktr)/mr)/2pi = 8.60 Hz, is
    # nearest to the 8.43 Hz mode; the front one, sqrt((kf + ktf)/mf)/2pi = 10.07 Hz, to 10.02.
    rear = np.sqrt((table3.kr + table3.ktr) / table3.mr) / (2 * np.pi)
    front = np.sqrt((table3.kf + table3.ktf) / table3.mf) / (2 * np.pi)
    assert abs(modes.by_label("rear axle hop").frequency_hz - rear) < 0.2
    assert abs(modes.by_label("front axle hop").frequency_hz - front) < 0.1


def test_damped_modes_agree_with_poles(table3):
    # Each damped mode's frequency and damping ratio follow from its pole: |Im p|/2pi and -Re p/|p|.
    for mode in modal_analysis(table3).modes:
        assert mode.damped_frequency_hz == pytest.approx(abs(mode.pole.imag) / (2 * np.pi))
        assert mode.damping_ratio == pytest.approx(-mode.pole.real / abs(mode.pole))
        assert mode.damped_frequency_hz < mode.frequency_hz


def test_undamped_shapes_are_mass_orthonormal(table3):
    M = table3.mass_matrix()
    shapes = np.column_stack([m.shape for m in modal_analysis(table3).modes])
    np.testing.assert_allclose(shapes.T @ M @ shapes, np.eye(4), atol=1e-12)


@pytest.mark.parametrize("car", [scale_model_car(), truck()], ids=lambda c: c.name)
def test_modes_of_other_scales_are_labelled_uniquely(car):
    labels = [m.label for m in modal_analysis(car).modes]
    assert sorted(labels) == sorted(["bounce", "pitch", "front axle hop", "rear axle hop"])


def test_stiffness_matrix_pattern(table3):
    # Eq. 1–7 entry by entry (docs/method.md §1).
    K = table3.stiffness_matrix()
    kf, kr, Lf, Lr = table3.kf, table3.kr, table3.Lf, table3.Lr
    assert K[0, 0] == kf + kr
    assert K[0, 1] == K[1, 0] == pytest.approx(Lr * kr - Lf * kf)
    assert K[1, 1] == pytest.approx(Lf**2 * kf + Lr**2 * kr)
    assert K[2, 2] == kf + table3.ktf and K[3, 3] == kr + table3.ktr
    np.testing.assert_array_equal(K, K.T)
    C = table3.damping_matrix()
    assert C[2, 2] == table3.cf and C[3, 3] == table3.cr  # tyres undamped
    np.testing.assert_array_equal(table3.input_matrix(), [[0, 0], [0, 0], [4e5, 0], [0, 4e5]])


def test_static_equilibrium_on_a_raised_road(table3):
    # Raise both profiles by 1 cm: the static solution K q = P y is the car lifted rigidly.
    q = np.linalg.solve(table3.stiffness_matrix(), table3.input_matrix() @ [0.01, 0.01])
    np.testing.assert_allclose(q, [0.01, 0.0, 0.01, 0.01], atol=1e-15)


def test_table6_rebuilt_values():
    car = preset("table6")
    assert (car.cf, car.cr, car.kr) == (2297.5, 2445.0, 28158.0)
    # The printed relative errors (Table 6) against Table 3, to their printed digits.
    t3 = preset("table3")
    for key, percent in {"cf": 8.1, "cr": 2.2, "kr": 8.3, "mH": 0.8, "Iz": 6.2}.items():
        err = abs(getattr(car, key) - getattr(t3, key)) / getattr(t3, key) * 100
        assert round(err, 1) == percent
    # The signs: the printed estimates cf 368, cr 391, kr 21660 are the printed errors
    # applied to cf = cr = 400 N s/m and kr = 20000 N/m (exact arithmetic, to the printed
    # digits), and the rebuilt values are off Table 3 in the same directions.
    for printed, base, percent in ((368, 400, -8.1), (391, 400, -2.2), (21660, 20000, 8.3)):
        assert round(base * (1 + percent / 100)) == printed
    assert car.cf < t3.cf and car.cr < t3.cr and car.kr > t3.kr


@pytest.mark.parametrize(
    ("change", "fragment"),
    [
        ({"mH": 0.0}, "mH"),
        ({"kf": -1.0}, "kf"),
        ({"cf": -0.1}, "cf"),
        ({"Lf": 2.87}, "Lf must be strictly between 0"),
        ({"Lf": 0.0}, "Lf"),
        ({"Iz": float("nan")}, "Iz"),
        ({"ktr": float("inf")}, "ktr"),
        ({"mf": "heavy"}, "mf"),
    ],
)
def test_invalid_parameters_are_rejected_with_their_name(table3, change, fragment):
    with pytest.raises(InputError, match=fragment):
        table3.replace(**change)


def test_zero_damping_is_allowed(table3):
    assert table3.replace(cf=0.0, cr=0.0).cf == 0.0


def test_vehicle_is_immutable(table3):
    with pytest.raises(AttributeError):
        table3.mH = 1.0  # type: ignore[misc]


def test_toml_round_trip_keeps_meta(tmp_path, table3):
    car = table3.replace(meta={"speed_kmh": 10.2, "seed": 3, "inputs": ["a.csv", "b.csv"]})
    path = tmp_path / "car.toml"
    path.write_text(vehicle_to_toml(car))
    back = read_vehicle_toml(path)
    assert back == car
    assert dict(back.meta) == {"speed_kmh": 10.2, "seed": 3, "inputs": ["a.csv", "b.csv"]}
    assert load_vehicle(str(path)) == car


def _write(tmp_path, text):
    path = tmp_path / "v.toml"
    path.write_text(text)
    return path


def test_vehicle_file_errors_name_the_key(tmp_path, table3):
    base = {k: getattr(table3, k) for k in PARAMETER_NAMES}
    text = "\n".join(f"{k} = {v!r}" for k, v in base.items() if k != "kr")
    with pytest.raises(InputError, match="missing key 'kr'"):
        read_vehicle_toml(_write(tmp_path, text))
    text = "\n".join(f"{k} = {v!r}" for k, v in base.items()) + "\nwheel_radius = 0.3\n"
    with pytest.raises(InputError, match="unknown key 'wheel_radius'"):
        read_vehicle_toml(_write(tmp_path, text))
    text = "\n".join(f"{k} = {v!r}" for k, v in base.items()).replace("mf = 106.0", "mf = -106.0")
    with pytest.raises(InputError, match="mf"):
        read_vehicle_toml(_write(tmp_path, text))
    with pytest.raises(InputError, match="malformed TOML"):
        read_vehicle_toml(_write(tmp_path, "mH = = 3"))
    text = "\n".join(f"{k} = {v!r}" for k, v in base.items()).replace("cf = 2500.0", 'cf = "soft"')
    with pytest.raises(InputError, match="cf must be a number"):
        read_vehicle_toml(_write(tmp_path, text))


def test_load_vehicle_rejects_unknown_names():
    with pytest.raises(InputError, match="preset"):
        load_vehicle("table99")


def test_halfcar_requires_all_parameters():
    with pytest.raises(TypeError):
        HalfCar(mH=1.0)  # type: ignore[call-arg]
