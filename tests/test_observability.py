"""Tests of hcobs.lti.observability: exact rational arithmetic (sympy) and the paper's Table 2."""

from __future__ import annotations

import itertools

import control
import numpy as np
import pytest
import sympy as sp
from sympy.polys.matrices import DomainMatrix

from hcobs import InputError
from hcobs.lti.observability import describe_direction, naive_rank, observability
from hcobs.models.sensors import CHANNELS, parse_sensors
from hcobs.models.statespace import augmented, direction_words, discretize
from hcobs.vehicles import HalfCar, preset
from tests.conftest import scale_model_car, truck

ALL_SUBSETS = [",".join(c) for r in range(1, 6) for c in itertools.combinations(CHANNELS, r)]


# -- the oracle: exact rational model built independently of hcobs.models.statespace ----------


def _exact_model(car: HalfCar, sensors: str, location_m: float, n_states: int):
    """A and C of the augmented model in exact rationals (every float is an exact rational)."""
    R = sp.Rational
    p = {k: R(v) for k, v in car.parameters().items()}
    Lf, Lr = p["Lf"], p["L"] - p["Lf"]

    def coupling(f, r, tf, tr):
        return sp.Matrix(
            [
                [f + r, Lr * r - Lf * f, -f, -r],
                [Lr * r - Lf * f, Lf**2 * f + Lr**2 * r, Lf * f, -Lr * r],
                [-f, Lf * f, f + tf, 0],
                [-r, -Lr * r, 0, r + tr],
            ]
        )

    K = coupling(p["kf"], p["kr"], p["ktf"], p["ktr"])
    C = coupling(p["cf"], p["cr"], 0, 0)
    Minv = sp.diag(1 / p["mH"], 1 / p["Iz"], 1 / p["mf"], 1 / p["mr"])
    A = sp.zeros(n_states, n_states)
    A[0:4, 4:8] = sp.eye(4)
    A[4:8, 0:4] = -Minv * K
    A[4:8, 4:8] = -Minv * C
    if n_states == 12:
        A[6, 8], A[7, 10], A[8, 9], A[10, 11] = p["ktf"] / p["mf"], p["ktr"] / p["mr"], 1, 1
    else:
        A[6, 8], A[7, 9] = p["ktf"] / p["mf"], p["ktr"] / p["mr"]
    rows = []
    for channel in parse_sensors(sensors, location_m=location_m):
        arm = 0 if channel.location_m is None else R(channel.location_m) - Lf
        row = sp.zeros(1, n_states)
        if channel.kind == "acc":
            row = A[4, :] + arm * A[5, :]
        elif channel.kind == "gyro":
            row[5] = 1
        elif channel.kind == "vel":
            row[4], row[5] = 1, arm
        elif channel.kind == "disp":
            row[0], row[1] = 1, arm
        else:
            row[1] = 1
        rows.append(row)
    return A, sp.Matrix.vstack(*rows)


def exact_rank(car, sensors, location_m, n_states=12) -> int:
    A, C = _exact_model(car, sensors, location_m, n_states)
    Ad = DomainMatrix.from_Matrix(A).convert_to(sp.QQ)
    block = DomainMatrix.from_Matrix(C).convert_to(sp.QQ)
    blocks = [block]
    for _ in range(n_states - 1):
        block = block * Ad
        blocks.append(block)
    return DomainMatrix.vstack(*blocks).rank()


# -- Table 2 of the paper ------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("sensors", "observable"),
    [
        ("acc,gyro", False),
        ("vel,gyro", False),
        ("disp,angle", True),
        ("disp", False),
        ("angle", False),
        ("acc,gyro,disp,angle", True),
    ],
)
def test_table2(table3, sensors, observable):
    # Paper, Table 2 (12-state model, body channels only), plus the paper's own four channels.
    assert observability(augmented(table3, sensors)).observable is observable


# -- every subset against exact arithmetic ---------------------------------------------------------

CASES = [
    (preset("table3"), 0.43),
    (preset("table3"), 1.4),
    (preset("table3"), 1.8),
    (preset("table3"), 2.87),
    (preset("table6"), 1.8),
    (scale_model_car(), 0.05),
    (scale_model_car(), 0.29),
    (truck(), 1.0),
    (truck(), 4.8),
]


@pytest.mark.parametrize(("car", "location"), CASES, ids=lambda v: getattr(v, "name", str(v)))
def test_ranks_equal_exact_rational_rank(car, location):
    for sensors in ALL_SUBSETS:
        result = observability(augmented(car, sensors, location_m=location))
        assert result.rank == exact_rank(car, sensors, location), sensors
        assert result.unobservable_basis.shape == (12, 12 - result.rank)


def test_ten_state_ranks_equal_exact_rank(table3):
    for sensors in ALL_SUBSETS:
        rank = observability(augmented(table3, sensors, n_states=10)).rank
        assert rank == exact_rank(table3, sensors, 1.8, n_states=10), sensors


@pytest.mark.parametrize(
    "sensors",
    ["acc@0.43,acc@2.47", "acc@0.43,acc@2.47,gyro", "disp@0.2,disp@2.6", "acc@1.4,disp@2.87,gyro"],
)
def test_several_phones_equal_exact_rank(table3, sensors):
    assert observability(augmented(table3, sensors)).rank == exact_rank(table3, sensors, 1.8)


def test_naive_rank_is_wrong_here(table3):
    # docs/method.md §12: matrix_rank(obsv(A, C)) of the continuous 12-state pair gives 7 for the
    # observable acc,gyro,disp,angle set; the exact rank is 12.
    sys = augmented(table3)
    assert exact_rank(table3, "acc,gyro,disp,angle", 1.8) == 12
    assert naive_rank(sys) < 12
    assert observability(sys).rank == 12


# -- independence of units and of the sampling interval --------------------------------------------


def _rescaled(sys, rng):
    d = np.exp(rng.uniform(np.log(1e-6), np.log(1e6), sys.nstates))
    e = np.exp(rng.uniform(np.log(1e-6), np.log(1e6), sys.noutputs))
    return control.ss(
        sys.A * d[None, :] / d[:, None],
        sys.B / d[:, None],
        sys.C * d[None, :] / e[:, None],
        sys.D / e[:, None],
        dt=sys.dt,
    )


@pytest.mark.parametrize("car", [preset("table3"), truck()], ids=lambda c: c.name)
def test_invariant_under_diagonal_scalings(car):
    rng = np.random.default_rng(2026)
    for sensors in ALL_SUBSETS:
        sys = augmented(car, sensors)
        base = observability(sys)
        for _ in range(3):
            scaled = observability(_rescaled(sys, rng))
            assert scaled.rank == base.rank, sensors
            # The degree of observability is unit-independent too (Curtis–Reid scaling).
            np.testing.assert_allclose(
                [m.degree for m in scaled.modes], [m.degree for m in base.modes], rtol=1e-8
            )


@pytest.mark.parametrize("dt", [1e-3, 0.01, 0.05])
def test_invariant_under_sampling_interval(table3, dt):
    rng = np.random.default_rng(7)
    for sensors in ALL_SUBSETS:
        sys = augmented(table3, sensors)
        expected = exact_rank(table3, sensors, 1.8)
        discrete = discretize(sys, dt)
        assert observability(discrete).rank == expected, (sensors, dt)
        assert observability(_rescaled(discrete, rng)).rank == expected, (sensors, dt)


def test_tolerance_margin_is_wide(table3):
    # Unobservable singular values sit near rounding, observable ones far above rtol: the verdict
    # must not move when rtol moves by two orders of magnitude either way.
    for sensors in ALL_SUBSETS:
        sys = augmented(table3, sensors)
        ranks = {observability(sys, rtol=r).rank for r in (1e-10, 1e-8, 1e-6)}
        assert len(ranks) == 1, sensors


# -- unobservable directions -----------------------------------------------------------------------


def test_acc_gyro_unobservable_directions(table3):
    # docs/method.md §4: for acc & gyro, a constant offset of each profile and a common ramp.
    result = observability(augmented(table3, "acc,gyro"), words=direction_words(table3))
    assert result.rank == 9
    texts = [d.description for d in result.directions]
    assert texts[0].startswith("a constant offset of the front profile (yf)")
    assert texts[1].startswith("a constant offset of the rear profile (yr)")
    assert texts[2].startswith("a steady ramp of both profiles (yf_dot = yr_dot)")
    # Closed form of the offsets: the static solution K q = P y (q settles on the offset).
    K, P = table3.stiffness_matrix(), table3.input_matrix()
    for column, direction in zip(np.eye(2), result.directions[:2]):
        q = np.linalg.solve(K, P @ column)
        np.testing.assert_allclose(direction.vector[:4], q, atol=1e-9)
        np.testing.assert_allclose(direction.vector[4:8], 0.0, atol=1e-12)
    ramp = result.directions[2].vector
    np.testing.assert_allclose(ramp[[4, 6, 7, 9, 11]], 1.0, rtol=1e-9)  # all velocities equal


def test_directions_are_invisible(table3):
    # Every basis vector gives zero output along the whole trajectory: C expm(A t) v = 0.
    import scipy.linalg

    sys = augmented(table3, "acc,gyro,vel")
    result = observability(sys)
    for t in (0.0, 0.37, 2.0):
        y = sys.C @ scipy.linalg.expm(sys.A * t) @ result.unobservable_basis
        assert np.abs(y).max() < 1e-9


def test_describe_direction_falls_back_to_a_combination():
    names = ("a", "b", "c")
    assert describe_direction(np.array([0.0, 2.0, -1.0]), names) == "the combination b - 0.5 c"


def test_errors():
    sys = control.ss(np.zeros((2, 2)), np.zeros((2, 1)), np.zeros((1, 2)), 0)
    with pytest.raises(InputError, match="non-zero output"):
        observability(sys)
    with pytest.raises(InputError, match="rtol"):
        observability(augmented(preset("table3")), rtol=-1.0)
