"""Tests of hcobs.roads.roughness (ASTM E1926 / WTP-46 Golden Car).

Reference values: the WTP-46 running-IRI table of the triangular bump
(data/iri/wtp46_triangle_bump_running_iri.csv), Sayers' printed state-transition
coefficients (data/iri/sayers_golden_car_ST_PR.csv) driven by a plain per-sample
loop, the steady-state sinusoidal response of the continuous Golden Car (closed
form), and exact identities (equilibrium on a constant slope, segment sums).
"""

from pathlib import Path

import numpy as np
import pytest

from hcobs import InputError
from hcobs.roads.profile import Profile
from hcobs.roads.roughness import (
    IRI_SPEED_M_S,
    golden_car_continuous,
    golden_car_discrete,
    iri,
)

DATA = Path(__file__).resolve().parent / "data"


def _wtp46_table():
    return np.loadtxt(DATA / "iri" / "wtp46_triangle_bump_running_iri.csv", delimiter=",",
                      comments="#", skiprows=6)  # fmt: skip


def _printed_coefficients(dx):
    rows = {}
    for line in (DATA / "iri" / "sayers_golden_car_ST_PR.csv").read_text().splitlines():
        if line.startswith("#") or line.startswith("dx_m"):
            continue
        f = line.split(",")
        if float(f[0]) == dx:
            rows[(f[1], int(f[2]))] = [float(v) for v in f[3:]]
    st = np.array([rows[("ST", i)] for i in range(1, 5)])
    # ST rows as printed are the rows of the transition matrix; PR row 1 holds PR(1..4).
    return st, np.array(rows[("PR", 1)])


def _loop_iri(y, dx, st, pr, *, initial):
    """Sayers' algorithm as a plain Python loop over samples (reference)."""
    k = max(1, int(np.floor(0.25 / dx + 0.5 + 1e-9)))
    if initial == "astm":
        i11 = int(np.floor(11.0 / dx + 0.5))
        s0 = (y[i11] - y[0]) / (i11 * dx)
        z = [s0, 0.0, s0, 0.0]
    else:
        z = [0.0, 0.0, 0.0, 0.0]
    total = 0.0
    n = len(y) - k
    for j in range(n):
        s = (y[j + k] - y[j]) / (k * dx)
        z = [sum(st[r][c] * z[c] for c in range(4)) + pr[r] * s for r in range(4)]
        total += abs(z[0] - z[2])
    return 1000.0 * total / n


def _load(name):
    d = np.loadtxt(DATA / "roads" / name)
    return Profile(d[:, 0], d[:, 1])


def test_wtp46_running_iri_table_to_1e_4():
    # WTP-46 pp. 41-42: triangular bump 0 (x<1), up to 20 mm at 3 m, down to 0 at 5 m,
    # sampled every 0.25 m from 0; zero initial state; IRI(L) over the profile 0..L.
    table = _wtp46_table()
    assert table.shape == (120, 2)
    x = np.arange(0, 30.0 + 1e-9, 0.25)
    y = np.interp(x, [0.0, 1.0, 3.0, 5.0, 30.0], [0.0, 0.0, 0.020, 0.0, 0.0])
    errors = []
    for length, expected in table:
        n = round(length / 0.25) + 1
        value = iri(Profile(x[:n], y[:n]), initial="zero").iri_m_per_km
        errors.append(value - expected)
    assert np.max(np.abs(errors)) < 1e-4


@pytest.mark.parametrize(("dx", "pr_rtol"), [(0.25, 5e-5), (0.1, 1e-3)])
def test_discretisation_matches_sayers_printed_coefficients(dx, pr_rtol):
    # The printed PR for 0.1 m deviates 7.3e-4 from the exact value (data file header).
    st, pr = _printed_coefficients(dx)
    car = golden_car_discrete(dx)
    np.testing.assert_allclose(car.st, st, rtol=2e-6, atol=1e-9)
    np.testing.assert_allclose(car.pr, pr, rtol=pr_rtol)
    assert car.dt_s == pytest.approx(dx / (80 / 3.6))


@pytest.mark.parametrize("initial", ["astm", "zero"])
def test_vectorised_iri_equals_plain_loop_with_printed_coefficients_on_profile_1(initial):
    p = _load("profile_1.txt")
    st, pr = _printed_coefficients(0.25)
    expected = _loop_iri(p.elevation_m, 0.25, st, pr, initial=initial)
    result = iri(p, initial=initial)
    assert result.iri_m_per_km == pytest.approx(expected, rel=1e-4)
    assert result.base_samples == 1 and not result.resampled_from_irregular


def test_vectorised_iri_equals_plain_loop_with_smoothing_at_fine_spacing():
    # dx = 0.05 m: 5-sample (250 mm) moving average; exact ST/PR in both.
    rng = np.random.default_rng(4)
    y = np.cumsum(rng.standard_normal(3000)) * 2e-4
    car = golden_car_discrete(0.05)
    expected = _loop_iri(y, 0.05, car.st, car.pr, initial="astm")
    result = iri(Profile.from_uniform(y, dx_m=0.05))
    assert result.base_samples == 5
    assert result.iri_m_per_km == pytest.approx(expected, rel=1e-10)


def test_constant_slope_is_an_equilibrium_of_the_astm_initial_state():
    # z1 = z3 = slope, z2 = z4 = 0 is the steady state on a ramp: IRI is 0 exactly.
    p = Profile.from_uniform(0.02 * np.arange(401) * 0.25, dx_m=0.25)
    assert iri(p).iri_m_per_km == pytest.approx(0.0, abs=1e-10)
    assert iri(p, initial="zero").iri_m_per_km > 1.0  # starting at rest is not


def test_long_sinusoid_matches_the_continuous_steady_state_response():
    # Closed form: for y = A sin(2 pi x / lam) at speed V, the rectified slope
    # r = (zs' - zu') / V has amplitude |w H(jw)| A / V with H = c (jwI - A)^-1 B,
    # w = 2 pi V / lam; mean |r| = 2/pi of the amplitude. The 250 mm moving average
    # multiplies the slope amplitude by sinc(b / lam). Transients (< 20 m) are
    # diluted over 4 km.
    amp, lam, dx = 0.004, 8.0, 0.05
    x = np.arange(0, 4000.0 + 1e-9, dx)
    a_mat, b_vec = golden_car_continuous()
    w = 2 * np.pi * IRI_SPEED_M_S / lam
    h = np.array([1.0, 0, -1.0, 0]) @ np.linalg.solve(1j * w * np.eye(4) - a_mat, b_vec)
    expected = 1000 * (2 / np.pi) * abs(w * h) * amp / IRI_SPEED_M_S * np.sinc(0.25 / lam)
    value = iri(Profile(x, amp * np.sin(2 * np.pi * x / lam))).iri_m_per_km
    assert value == pytest.approx(expected, rel=5e-3)


def test_segments_continuous_partition_and_restart_first_window():
    p = _load("profile_1.txt")
    # 544 m profile: 4 adjacent 136 m windows; in continuous mode at dx = 0.25
    # (no smoothing) each window averages its own 544 slopes of the single run.
    cont = iri(p, segment_m=136.0, segment_state="continuous")
    assert len(cont.segments) == 4
    assert np.mean([s.iri_m_per_km for s in cont.segments]) == pytest.approx(
        cont.iri_m_per_km, rel=1e-12
    )
    restart = iri(p, segment_m=136.0, segment_state="restart")
    # the first window starts where the whole run starts, with the same initial state
    assert restart.segments[0].iri_m_per_km == pytest.approx(cont.segments[0].iri_m_per_km,
                                                             rel=1e-12)  # fmt: skip
    # later windows differ: the state carries over in one and restarts in the other
    assert restart.segments[2].iri_m_per_km != pytest.approx(cont.segments[2].iri_m_per_km,
                                                             rel=1e-6)  # fmt: skip
    sub = Profile(p.distance_m[544:1089], p.elevation_m[544:1089])  # 614..750 m
    assert restart.segments[1].iri_m_per_km == pytest.approx(iri(sub).iri_m_per_km, rel=1e-12)


def test_overlapping_windows_like_the_paper():
    p = _load("profile_1.txt")
    res = iri(p, segment_m=200.0, step_m=10.0)
    assert len(res.segments) == 35  # starts 478, 488, ..., 818 (818 + 200 <= 1022)
    assert res.segments[0].start_m == 478.0 and res.segments[-1].end_m == 1018.0
    assert res.convention()["step_m"] == 10.0


def test_real_profiles_both_processed_and_the_irregular_one_is_smoother():
    p1, p2 = _load("profile_1.txt"), _load("profile_2.txt")
    r1, r2 = iri(p1), iri(p2)
    assert r2.resampled_from_irregular and r2.spacing_m == pytest.approx(0.05)
    # profile_2 is profile_1 interpolated at irregular points (0.025-0.494 m): where the
    # points are sparser than 0.25 m vertices are cut, a low-pass: lower IRI, within 10 %.
    assert 0.9 * r1.iri_m_per_km < r2.iri_m_per_km < r1.iri_m_per_km
    explicit = iri(p2.resample(0.05))
    assert r2.iri_m_per_km == pytest.approx(explicit.iri_m_per_km, rel=1e-12)


@pytest.mark.parametrize(
    ("profile", "kwargs", "word"),
    [
        (Profile.from_uniform(np.zeros(40), dx_m=0.25), {}, "11 m"),
        (Profile.from_uniform(np.zeros(4), dx_m=0.05), {"initial": "zero"}, "too short"),
        (Profile.from_uniform(np.zeros(100), dx_m=0.25), {"segment_m": 50.0}, "segment_m"),
        (Profile.from_uniform(np.zeros(100), dx_m=0.25), {"step_m": 5.0}, "needs segment_m"),
        (Profile.from_uniform(np.zeros(100), dx_m=0.25), {"initial": "ASTM"}, "initial"),
        (
            Profile.from_uniform(np.zeros(100), dx_m=0.25),
            {"segment_state": "carry"},
            "segment_state",
        ),
    ],
)
def test_iri_rejects_bad_input(profile, kwargs, word):
    with pytest.raises(InputError, match=word):
        iri(profile, **kwargs)
