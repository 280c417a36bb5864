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


# --------------------------------------------------------------------------------------
# Windowed IRI against the per-window reference: every window recomputed from scratch
# as a profile of its own (restart) or averaged from one run (continuous), the way
# hcobs computed them before the single-pass scheme. The reference filters each run
# with the modal IIR filters of the Golden Car (scipy.signal.lfilter) and adds the
# free response of its initial state over every sample (no truncation).


def _reference_abs_response(y, dx, initial):
    """|z1 - z3| per slope of one run over the elevations y (its own initial state)."""
    from scipy.signal import lfilter

    k = max(1, int(np.floor(0.25 / dx + 0.5 + 1e-9)))
    car = golden_car_discrete(dx)
    slopes = (y[k:] - y[:-k]) / (k * dx)
    if initial == "astm":
        i11 = int(np.floor(11.0 / dx + 0.5 + 1e-9))
        s0 = (y[i11] - y[0]) / (i11 * dx)
        z0 = np.array([s0, 0.0, s0, 0.0])
    else:
        z0 = np.zeros(4)
    lam, vec = np.linalg.eig(car.st)
    beta = np.linalg.solve(vec, car.pr.astype(complex))
    gamma = np.array([1.0, 0.0, -1.0, 0.0]) @ vec
    forced = sum(
        lfilter([gamma[m] * beta[m]], [1.0, -lam[m]], slopes.astype(complex)) for m in range(4)
    )
    steps = np.arange(1, slopes.size + 1)
    free = np.exp(np.outer(steps, np.log(lam))) @ (gamma * np.linalg.solve(vec, z0.astype(complex)))
    return np.abs((forced + free).real)


def _reference_windows(profile, segment_m, step_m, initial, segment_state):
    """(start_m, end_m, IRI m/km) of each window, the per-window loop."""
    if not profile.is_uniform:
        profile = profile.resample(0.05)
    dx, y, x0 = profile.spacing_m, np.asarray(profile.elevation_m), profile.distance_m[0]
    k = max(1, int(np.floor(0.25 / dx + 0.5 + 1e-9)))
    step = segment_m if step_m is None else step_m
    total = (y.size - 1) * dx
    n_windows = int(np.floor((total - segment_m) / step + 1e-9)) + 1
    per_window = round(segment_m / dx)
    whole = _reference_abs_response(y, dx, initial)
    rows = []
    for w in range(n_windows):
        i0 = round(w * step / dx)
        piece = y[i0 : i0 + per_window + 1]
        if segment_state == "restart":
            value = np.mean(_reference_abs_response(piece, dx, initial))
        else:
            value = np.mean(whole[i0 : i0 + piece.size - k])
        rows.append((x0 + i0 * dx, x0 + i0 * dx + per_window * dx, 1000.0 * value))
    return np.array(rows)


def _iso_road(length_m, dx_m, seed):
    from hcobs.roads.iso8608 import generate_iso8608

    return generate_iso8608(length_m=length_m, dx_m=dx_m, seed=seed).profile


_WINDOW_CHOICES = [
    (200.0, 10.0),  # the paper's: step < window
    (200.0, None),  # adjacent windows
    (100.0, 30.0),  # a step that does not divide the window
    (47.3, 7.3),
    (20.0, 25.0),  # a step longer than the window (gaps)
]


@pytest.mark.parametrize("segment_state", ["restart", "continuous"])
@pytest.mark.parametrize("initial", ["astm", "zero"])
@pytest.mark.parametrize(
    "road",
    ["profile_1.txt", "profile_2.txt", "iso_0.05", "iso_0.25_on_a_grade"],
)
def test_windows_equal_the_per_window_reference_to_1e_9(road, initial, segment_state):
    if road.startswith("iso"):
        dx = float(road.split("_")[1])
        profile = _iso_road(800.0, dx, seed=7)
        if "grade" in road:  # a 4 % grade: the states carry a large mean slope
            profile = Profile(profile.distance_m, profile.elevation_m + 0.04 * profile.distance_m)
    else:
        profile = _load(road)
    for segment_m, step_m in [*_WINDOW_CHOICES, (profile.length_m * 0.999, None)]:
        result = iri(
            profile,
            segment_m=segment_m,
            step_m=step_m,
            initial=initial,
            segment_state=segment_state,
        )
        expected = _reference_windows(profile, segment_m, step_m, initial, segment_state)
        assert result.segment_table.shape == expected.shape
        np.testing.assert_array_equal(result.segment_table[:, :2], expected[:, :2])
        np.testing.assert_allclose(result.segment_table[:, 2], expected[:, 2], rtol=1e-9, atol=0)
        assert [s.iri_m_per_km for s in result.segments] == result.segment_table[:, 2].tolist()


def test_whole_profile_equals_the_reference_run():
    profile = _iso_road(2000.0, 0.05, seed=2)
    for initial in ("astm", "zero"):
        expected = 1000.0 * np.mean(_reference_abs_response(profile.elevation_m, 0.05, initial))
        assert iri(profile, initial=initial).iri_m_per_km == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("segment_state", ["restart", "continuous"])
def test_a_last_window_past_the_end_holds_the_samples_there_are(segment_state):
    # 102 samples of 0.25 m (25.25 m), windows of 12.875 m (51.5 -> 52 samples) every
    # 4.125 m (16.5 samples): the last starts at round(49.5) = 50 and its 52 samples
    # would end at 102, one past the last sample (101). It keeps the 51 there are and
    # reports its nominal end, like a slice of the profile would.
    rng = np.random.default_rng(1)
    profile = Profile.from_uniform(np.cumsum(rng.standard_normal(102)) * 1e-3, dx_m=0.25)
    result = iri(profile, segment_m=12.875, step_m=4.125, initial="zero",
                 segment_state=segment_state)  # fmt: skip
    expected = _reference_windows(profile, 12.875, 4.125, "zero", segment_state)
    assert result.segment_table[-1, 0] == 12.5 and result.segment_table[-1, 1] == 25.5
    np.testing.assert_allclose(result.segment_table, expected, rtol=1e-9, atol=0)


def test_a_window_longer_than_the_profile_or_shorter_than_the_astm_slope_is_refused():
    profile = _iso_road(200.0, 0.25, seed=3)
    with pytest.raises(InputError, match="must not exceed the profile length 200 m, got 201"):
        iri(profile, segment_m=201.0)
    with pytest.raises(InputError, match=r"segment 0 is too short .* initial='astm': 10 m"):
        iri(profile, segment_m=10.0, step_m=1.0)
    assert len(iri(profile, segment_m=10.0, step_m=1.0, segment_state="continuous").segments) == 191


def test_iri_many_equals_iri_of_each_profile():
    from hcobs.roads.roughness import iri_many

    road = _iso_road(3000.0, 0.05, seed=5)
    x, y = road.distance_m, road.elevation_m
    pieces = [
        Profile(x[:20000], y[:20000]),  # three stretches of one grid, like an estimate's
        Profile(x[20500:52000], y[20500:52000] + 0.01),
        Profile(x[20400:21000], y[20400:21000]),  # 30 m: no 200 m window
        _load("profile_1.txt"),  # another spacing: its own pass
        Profile(x[:100], y[:100]),  # 4.95 m: too short for the ASTM slope
    ]
    for state in ("restart", "continuous"):
        out = iri_many(pieces, segment_m=200.0, step_m=10.0, segment_state=state)
        for piece, item in zip(pieces, out):
            try:
                expected = iri(piece, segment_m=200.0, step_m=10.0, segment_state=state)
            except InputError as exc:
                assert isinstance(item, InputError) and str(item) == str(exc)
                continue
            assert item.iri_m_per_km == pytest.approx(expected.iri_m_per_km, rel=1e-12)
            np.testing.assert_allclose(item.segment_table, expected.segment_table, rtol=1e-12)
    assert isinstance(out[2], InputError) and "segment_m must not exceed" in str(out[2])
    assert isinstance(out[4], InputError) and "11 m" in str(out[4])


@pytest.mark.parametrize("dense_elements", [2_000_000, 1000, 0])
@pytest.mark.parametrize("segment_state", ["restart", "continuous"])
def test_windows_whose_free_response_dominates_equal_the_reference(
    monkeypatch, dense_elements, segment_state
):
    # A car at rest (initial="zero") on a 10 % grade with 1 µm roughness: every
    # window's free response is ~1e5 times its forced one and decays over the whole
    # window. The dense block of
    # the windows' first steps covers it all, or stops early (a small block: the levels
    # take the rest), or is skipped; the reference is the per-window loop.
    import hcobs.roads.roughness as roughness

    monkeypatch.setattr(roughness, "_DENSE_ELEMENTS", dense_elements)
    rng = np.random.default_rng(4)
    x = np.arange(0.0, 60.0001, 0.05)
    profile = Profile(x, 0.1 * x + 1e-6 * np.cumsum(rng.standard_normal(x.size)))
    result = iri(profile, segment_m=20.0, step_m=0.35, initial="zero", segment_state=segment_state)
    expected = _reference_windows(profile, 20.0, 0.35, "zero", segment_state)
    np.testing.assert_allclose(result.segment_table, expected, rtol=1e-9, atol=0)


@pytest.mark.parametrize("block", [3, 7, 64])
def test_windows_and_whole_equal_the_reference_for_any_block_size(monkeypatch, block):
    # The forced run is evaluated in blocks (the modal states carried between them, a
    # window's start anywhere in a block) and the sums Σ_{t>=i} σ_t λ^(t-i) at the
    # windows' bounds in blocks too (the last ones past the row's end); the results
    # must not depend on their sizes. Reference: the per-window loop.
    import hcobs.roads.roughness as roughness

    monkeypatch.setattr(roughness, "_AHEAD_BLOCK", block)
    monkeypatch.setattr(roughness, "_FORCED_STEPS", block)
    monkeypatch.setattr(roughness, "_FORCED_CHUNK", 5)  # several chunks of blocks
    rng = np.random.default_rng(9)
    x = np.arange(0.0, 40.0001, 0.05)
    profile = Profile(x, 0.00025 * np.cumsum(rng.standard_normal(x.size)))
    for segment_state in ("restart", "continuous"):
        result = iri(profile, segment_m=12.0, step_m=0.35, segment_state=segment_state)
        expected = _reference_windows(profile, 12.0, 0.35, "astm", segment_state)
        np.testing.assert_allclose(result.segment_table, expected, rtol=1e-9, atol=0)
    whole = 1000.0 * np.mean(_reference_abs_response(profile.elevation_m, 0.05, "astm"))
    np.testing.assert_allclose(result.iri_m_per_km, whole, rtol=1e-12)
