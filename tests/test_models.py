"""Tests of hcobs.models (sensors, statespace): channel rows, StateSpace builders, discretising."""

from __future__ import annotations

import control
import numpy as np
import pytest
import scipy.linalg

from hcobs import InputError
from hcobs.models.sensors import Channel, parse_sensors
from hcobs.models.statespace import augmented, discretize, first_order, plant


def test_parse_sensors_locations_and_defaults():
    s = parse_sensors("acc@0.43, acc@2.47,gyro,disp", location_m=1.2)
    assert s.labels == ("acc@0.43", "acc@2.47", "gyro", "disp@1.20")
    assert s.signal_names == ("acc@0p43", "acc@2p47", "gyro", "disp@1p20")
    assert [c.location_m for c in s] == [0.43, 2.47, None, 1.2]


@pytest.mark.parametrize(
    ("spec", "fragment"),
    [
        ("acc,gyro,baro", "must be one of acc, gyro, vel, disp, angle; got 'baro'"),
        ("acc,,gyro", "comma-separated"),
        ("acc@x", "must be a number of metres"),
        ("acc@nan", "must be finite"),
        ("acc,acc", "listed twice"),
        ("gyro,gyro@2.0", "listed twice"),
    ],
)
def test_parse_sensors_errors(spec, fragment):
    with pytest.raises(InputError, match=fragment):
        parse_sensors(spec)


def test_non_finite_default_location_rejected():
    with pytest.raises(InputError, match="location"):
        parse_sensors("acc", location_m=float("inf"))


def test_first_order_matches_eq_10_to_14(table3):
    Ac, Bc = first_order(table3)
    M, C, K, P = table3.matrices()
    Minv = np.linalg.inv(M)
    expected = np.block([[np.zeros((4, 4)), np.eye(4)], [-Minv @ K, -Minv @ C]])
    np.testing.assert_allclose(Ac, expected)
    np.testing.assert_allclose(Bc, np.vstack([np.zeros((4, 2)), Minv @ P]))


def test_channel_rows_are_rigid_body_kinematics(table3):
    # Drive the plant with a random state and compare each channel with the kinematics of
    # docs/method.md §2 computed from the state and its derivative.
    rng = np.random.default_rng(0)
    Ac, Bc = first_order(table3)
    state, road = rng.normal(size=8), rng.normal(size=2)
    deriv = Ac @ state + Bc @ road
    d = 0.43
    sys = plant(table3, f"acc@{d},gyro,vel@{d},disp@{d},angle")
    y = sys.C @ state + sys.D @ road
    arm = d - table3.Lf
    expected = [
        deriv[4] + arm * deriv[5],
        state[5],
        state[4] + arm * state[5],
        state[0] + arm * state[1],
        state[1],
    ]
    np.testing.assert_allclose(y, expected, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(sys.D, 0.0)  # no feedthrough from the profile to the body


def test_acc_theta_dot_coefficient_sign(table3):
    # docs/method.md §2: the theta' coefficient of acc at the CG is -(Lf^2 cf + Lr^2 cr)/Iz times
    # the arm, not the extracted Eq. 46's (Lf^2 cf - Lr^2 cr).
    c = table3
    row = Channel("acc", c.Lf + 1.0).row(c, first_order(c)[0])
    assert row[5] == pytest.approx(
        -(c.cr * c.Lr - c.cf * c.Lf) / c.mH - (c.Lf**2 * c.cf + c.Lr**2 * c.cr) / c.Iz
    )


def test_plant_names_and_shapes(table3):
    sys = plant(table3)
    assert sys.state_labels == ["x", "theta", "xf", "xr", "x_dot", "theta_dot", "xf_dot", "xr_dot"]
    assert sys.input_labels == ["yf", "yr"]
    assert sys.output_labels == ["acc@1p80", "gyro", "disp@1p80", "angle"]


def test_plant_dc_gain_is_rigid_lift(table3):
    # Statics (no gravity, deviations only): a steady offset of one profile leaves no force in
    # either spring chain, so the body line passes yf above the front axle and yr above the
    # rear: disp at d = yf (1 - d/L) + yr d/L, and angle = (yr - yf)/L.
    d, L = 1.8, table3.L
    gain = control.dcgain(plant(table3, "disp,angle", location_m=d))
    np.testing.assert_allclose(gain, [[1 - d / L, d / L], [-1 / L, 1 / L]], atol=1e-12)


@pytest.mark.parametrize("n_states", [10, 12])
def test_augmented_structure(table3, n_states):
    sys = augmented(table3, "acc,gyro", n_states=n_states)
    Ac, Bc = first_order(table3)
    assert sys.nstates == n_states and sys.input_labels == ["eta_f", "eta_r"]
    np.testing.assert_array_equal(sys.A[:8, :8], Ac)
    np.testing.assert_array_equal(sys.C[:, 8:], 0.0)  # Ca = [C1, 0]
    np.testing.assert_array_equal(sys.A[8:, :8], 0.0)
    if n_states == 12:
        np.testing.assert_array_equal(
            sys.A[8:, 8:], [[0, 1, 0, 0], [0, 0, 0, 0], [0, 0, 0, 1], [0, 0, 0, 0]]
        )
        np.testing.assert_array_equal(sys.A[:8, 8], Bc[:, 0])
        np.testing.assert_array_equal(sys.A[:8, 10], Bc[:, 1])
    else:
        np.testing.assert_array_equal(sys.A[:8, 8:], Bc)


def test_augmented_rejects_other_sizes(table3):
    with pytest.raises(InputError, match="n_states"):
        augmented(table3, n_states=11)


def test_discretize_is_eq_25(table3):
    sys = augmented(table3)
    d = discretize(sys, 0.01)
    np.testing.assert_allclose(d.A, scipy.linalg.expm(sys.A * 0.01), rtol=1e-12, atol=1e-14)
    np.testing.assert_array_equal(d.C, sys.C)
    assert d.dt == 0.01 and d.state_labels == sys.state_labels


def test_discretize_errors(table3):
    with pytest.raises(InputError, match="dt"):
        discretize(augmented(table3), 0.0)
    with pytest.raises(InputError, match="continuous-time"):
        discretize(discretize(augmented(table3)), 0.01)
