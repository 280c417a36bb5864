"""Tests of hcobs.simulation.drive: drives over profiles and humps.

Reference values: closed forms (a constant profile gives the rigid static lift;
a constant grade gives the rigid ramp, which a first-order hold integrates
exactly; the steady response to a sinusoidal road is the plant's frequency
response ``C (jωI − A)⁻¹ B + D`` evaluated with numpy, the front input leading
the rear by ``2π n L``; the distance along a linear speed ramp is
``v0 t + a t² / 2``), an independent solver (``scipy.integrate.solve_ivp``,
DOP853 at rtol 1e-12, restarted at every kink of the piecewise-linear road), and
variance-based bounds for the seeded noise.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from hcobs import InputError
from hcobs.lti.foh import auto_substeps
from hcobs.models.statespace import plant
from hcobs.roads import Profile, generate_iso8608
from hcobs.simulation.drive import simulate_drive
from hcobs.simulation.hump import simulate_hump_drive
from hcobs.simulation.speed import SpeedProfile

LOCATION = 1.8


@pytest.fixture(scope="module")
def road60():
    return generate_iso8608(length_m=60.0, dx_m=0.05, road_class="C", seed=3).profile


def _rel(a, b):
    """Largest difference relative to the standard deviation of the reference."""
    return float(np.max(np.abs(a - b)) / np.std(b))


# ----------------------------------------------------------------- closed forms


def test_constant_profile_gives_the_rigid_static_lift(table3):
    # Closed form: on a level road at height c the static equilibrium K q = P [c, c] is the rigid
    # lift q = [c, 0, c, c]; nothing moves, so acc = gyro = 0, disp = c, angle = 0.
    c = 0.02
    road = Profile([0.0, 40.0], [c, c])
    d = simulate_drive(table3, road, speed_mps=10.0)
    np.testing.assert_allclose(d.states[:, :4], np.tile([c, 0, c, c], (d.n_steps, 1)), atol=1e-15)
    # Rounding only: the modal recursion (complex IIR filters) accumulates ~1e-14 m/s.
    np.testing.assert_allclose(d.states[:, 4:], 0.0, atol=3e-14)
    np.testing.assert_allclose(d.acc_mps2, 0.0, atol=1e-12)
    np.testing.assert_allclose(d.gyro_radps, 0.0, atol=1e-14)
    np.testing.assert_allclose(d.disp_m, c, atol=1e-15)
    np.testing.assert_allclose(d.angle_rad, 0.0, atol=1e-15)


def test_constant_grade_is_integrated_exactly(table3):
    # Closed form: on y = a x at speed V every point rises at V a and the car moves rigidly:
    # theta = -a, x = a (s + Lr), xf = a (s + L), xr = a s, disp at d = a (s + L - d), acc = 0.
    # The inputs are linear in time, which the first-order hold integrates exactly, so the
    # result is exact to rounding at every sample, not only in the limit.
    a, V, car = 0.01, 12.0, table3
    road = Profile([0.0, 80.0], [0.0, 80.0 * a])
    x0 = np.array([a * car.Lr, -a, a * car.L, 0.0, a * V, 0.0, a * V, a * V])
    d = simulate_drive(car, road, speed_mps=V, initial_state=x0)
    s = d.distance_under("yr")
    np.testing.assert_allclose(s, V * d.time_s, rtol=1e-14)
    np.testing.assert_allclose(d.disp_m, a * (s + car.L - LOCATION), rtol=0, atol=1e-12)
    # Rounding only (a relative 2e-12 of the modal recursion's complex filters).
    np.testing.assert_allclose(d.angle_rad, -a, rtol=5e-12)
    np.testing.assert_allclose(d.acc_mps2, 0.0, atol=1e-9)
    np.testing.assert_allclose(d.gyro_radps, 0.0, atol=1e-12)
    np.testing.assert_allclose(d.states[:, 2], a * (s + car.L), rtol=0, atol=1e-12)


@pytest.mark.parametrize(("n_cycle_per_m", "speed_mps"), [(0.2, 10.0), (1.0, 10.0), (0.5, 25.0)])
def test_steady_sinusoid_equals_the_frequency_response(table3, n_cycle_per_m, speed_mps):
    # Closed form: y(x) = amp sin(2 pi n x); the rear sees amp sin(w t), the front
    # amp sin(w t + 2 pi n L), w = 2 pi n V (Eq. 56). After the transient the outputs are
    # Im[(H_f e^{i 2 pi n L} + H_r) amp e^{i w t}], H = C (i w I - A)^-1 B + D from numpy.
    car, amp, n = table3, 0.01, n_cycle_per_m
    length = 20.0 * speed_mps + car.L
    x = np.arange(0.0, length + 1e-9, 0.002)
    road = Profile(x, amp * np.sin(2 * np.pi * n * x))
    d = simulate_drive(car, road, speed_mps=speed_mps, initial_state="zero")
    sys = plant(car, "acc,gyro,disp,angle", location_m=LOCATION)
    A, B, C, D = (np.asarray(m) for m in (sys.A, sys.B, sys.C, sys.D))
    w = 2 * np.pi * n * speed_mps
    H = C @ np.linalg.solve(1j * w * np.eye(8) - A, B) + D
    gain = H[:, 0] * np.exp(1j * 2 * np.pi * n * car.L) + H[:, 1]
    late = d.time_s > 14.0
    t = d.time_s[late]
    for i, y in enumerate((d.acc_mps2, d.gyro_radps, d.disp_m, d.angle_rad)):
        expected = np.imag(gain[i] * amp * np.exp(1j * w * t))
        # FOH error (w h)^2 / 12 <= 1e-4 and profile interpolation (2 pi n dx)^2 / 8 <= 2e-4
        assert np.max(np.abs(y[late] - expected)) <= 1e-3 * abs(gain[i]) * amp


# ------------------------------------------------------------------ convergence


@pytest.mark.parametrize(("speed_kmh", "tolerance"), [(30, 3e-4), (100, 2e-3)])
def test_halving_the_internal_step_changes_little(table3, road60, speed_kmh, tolerance):
    # Measured (class C road, dx 0.05 m), max difference / channel std, default 20 substeps vs 40:
    # 30 km/h acc 9.2e-5, gyro 3.5e-5, disp 9.2e-7, angle 4.9e-6; 100 km/h 8.1e-4, 6.6e-4, 6e-5,
    # 4.4e-4. The error is O(h^2), with a constant that depends on where the kinks of the
    # piecewise-linear road fall within an internal step, so one halving may gain 2 or 8; two
    # halvings (80 vs 160) gain 16 at 30 km/h and 12 at 100 km/h.
    V = speed_kmh / 3.6
    runs = {n: simulate_drive(table3, road60, speed_mps=V, substeps=n) for n in (20, 40, 80, 160)}
    for name in ("acc_mps2", "gyro_radps", "disp_m", "angle_rad"):
        first = _rel(getattr(runs[20], name), getattr(runs[40], name))
        later = _rel(getattr(runs[80], name), getattr(runs[160], name))
        assert first < tolerance, name
        assert first / later > 8, name  # second order: 16 in the limit


def test_agrees_with_solve_ivp_on_a_short_drive(table3, road60):
    # Independent solver: DOP853 at rtol 1e-12 on x' = A x + B u(t) with the exact
    # piecewise-linear road, restarted at every time a tyre crosses a profile sample (kink).
    from scipy.integrate import solve_ivp

    car, V, T = table3, 30 / 3.6, 1.5
    d = simulate_drive(car, road60, speed_mps=V, duration_s=T)
    sys = plant(car, "acc,gyro,disp,angle", location_m=LOCATION)
    A, B, C, D = (np.asarray(m) for m in (sys.A, sys.B, sys.C, sys.D))
    xp, yp = road60.distance_m, road60.elevation_m

    def u(t):
        s = V * np.asarray(t)
        return np.array([np.interp(s + car.L, xp, yp), np.interp(s, xp, yp)])

    kinks = np.unique(np.concatenate([xp / V, (xp - car.L) / V]))
    edges = np.concatenate(([0.0], kinks[(kinks > 0) & (kinks < T)], [d.time_s[-1]]))
    states = np.empty((d.n_steps, 8))
    states[0] = x = d.states[0]
    for a, b in itertools.pairwise(edges):
        inside = np.flatnonzero((d.time_s > a) & (d.time_s <= b))
        sol = solve_ivp(
            lambda t, x: A @ x + B @ u(t),
            (a, b),
            x,
            method="DOP853",
            rtol=1e-12,
            atol=1e-14,
            dense_output=True,
        )
        if inside.size:
            states[inside] = sol.sol(d.time_s[inside]).T
        x = sol.y[:, -1]
    outputs = states @ C.T + u(d.time_s).T @ D.T
    # Measured, max difference / std, 20 substeps: acc 1.1e-4, gyro 6.5e-5, disp 1.3e-6,
    # angle 8.3e-6 (40 substeps: 4.2e-5, 2.4e-5, 5e-7, 3.1e-6).
    for i, name in enumerate(("acc_mps2", "gyro_radps", "disp_m", "angle_rad")):
        assert _rel(getattr(d, name), outputs[:, i]) < 3e-4, name


# --------------------------------------------------------------------- geometry


def test_tyres_stay_on_the_profile_and_the_drive_ends_at_its_end(table3, road60):
    V = 30 / 3.6
    d = simulate_drive(table3, road60, speed_mps=V)
    xp, yp = road60.distance_m, road60.elevation_m
    np.testing.assert_allclose(d.distance_under("yr"), V * d.time_s, rtol=1e-13)
    np.testing.assert_allclose(
        d.distance_under("yf") - d.distance_under("yr"), table3.L, rtol=1e-13
    )
    np.testing.assert_allclose(
        d.profile_under("yr"), np.interp(d.distance_under("yr"), xp, yp), atol=1e-15
    )
    np.testing.assert_allclose(
        d.profile_under("yf"), np.interp(d.distance_under("yf"), xp, yp), atol=1e-15
    )
    assert d.distance_under("yr")[0] == xp[0]
    assert d.distance_under("yf")[-1] <= xp[-1] < d.distance_under("yf")[-1] + V * d.dt_s
    assert d.n_steps == math.floor((60.0 - table3.L) / V / 0.01) + 1


def test_speed_profile_is_exact_and_the_rear_sees_the_front_road_l_later(table3, road60):
    # Closed form: v = 5 + t (m/s) for 10 s, then 15 m/s: s = 5 t + t^2 / 2.
    sp = SpeedProfile([0.0, 10.0], [5.0, 15.0])
    d = simulate_drive(table3, road60, speed_profile=sp)
    t = d.time_s
    s = np.where(t <= 10, 5 * t + t**2 / 2, 100 + 15 * (t - 10))
    np.testing.assert_allclose(d.distance_under("yr"), s, rtol=1e-13)
    np.testing.assert_allclose(d.speed_mps, np.minimum(5 + t, 15.0), rtol=1e-13)
    # Each tyre reads the road at its own distance: the rear at s(t), the front at s(t) + L, so
    # the rear meets every road point exactly L of travel after the front.
    xp, yp = road60.distance_m, road60.elevation_m
    np.testing.assert_allclose(d.profile_under("yr"), np.interp(s, xp, yp), atol=1e-13)
    np.testing.assert_allclose(d.profile_under("yf"), np.interp(s + table3.L, xp, yp), atol=1e-13)
    # A constant speed profile is the constant speed.
    a = simulate_drive(table3, road60, speed_mps=8.0)
    b = simulate_drive(table3, road60, speed_profile=SpeedProfile([0.0, 3.0], [8.0, 8.0]))
    np.testing.assert_array_equal(a.acc_mps2, b.acc_mps2)


def test_profile_coarser_and_finer_than_v_dt(table3):
    # A straight line sampled coarsely (1 m) or finely (1 mm) is the same road.
    a_slope = 0.005
    coarse = Profile(np.arange(0.0, 31.0, 1.0), a_slope * np.arange(0.0, 31.0, 1.0))
    x = np.arange(0.0, 30.0005, 0.001)
    fine = Profile(x, a_slope * x)
    dc = simulate_drive(table3, coarse, speed_mps=10.0)
    df = simulate_drive(table3, fine, speed_mps=10.0)
    assert df.substeps == auto_substeps(fine, 10.0, 0.01) == 100
    np.testing.assert_allclose(dc.acc_mps2, df.acc_mps2, rtol=0, atol=1e-8)
    np.testing.assert_allclose(dc.disp_m, df.disp_m, rtol=0, atol=1e-10)


# ------------------------------------------------------------------ noise, GPS


def test_noise_per_eq55_and_physical_units_seeded(table3, road60):
    V = 30 / 3.6
    clean = simulate_drive(table3, road60, speed_mps=V, seed=1)
    noisy = simulate_drive(table3, road60, speed_mps=V, noise_percent=10, seed=1)
    again = simulate_drive(table3, road60, speed_mps=V, noise_percent=10, seed=1)
    other = simulate_drive(table3, road60, speed_mps=V, noise_percent=10, seed=2)
    np.testing.assert_array_equal(clean.recording.acc_mps2, clean.acc_mps2)
    np.testing.assert_array_equal(noisy.recording.acc_mps2, again.recording.acc_mps2)
    assert not np.allclose(noisy.recording.acc_mps2, other.recording.acc_mps2)
    n = noisy.n_steps
    bound = 5 / math.sqrt(2 * n)  # 5 standard errors of a sample standard deviation
    for meas, true in (
        (noisy.recording.acc_mps2, noisy.acc_mps2),
        (noisy.recording.gyro_radps, noisy.gyro_radps),
    ):
        target = 0.10 * np.std(true)  # Eq. 55: Ep = 10 % of the channel's std
        assert abs(np.std(meas - true) / target - 1) < bound
    assert noisy.acc_noise_std_mps2 == pytest.approx(0.1 * np.std(noisy.acc_mps2))
    phys = simulate_drive(
        table3,
        road60,
        speed_mps=V,
        acc_noise_mps2=0.05,
        gyro_noise_radps=0.002,
        noise_percent=10,
        seed=1,
    )
    assert phys.acc_noise_std_mps2 == pytest.approx(math.hypot(0.05, 0.1 * np.std(phys.acc_mps2)))
    assert (
        abs(np.std(phys.recording.gyro_radps - phys.gyro_radps) / phys.gyro_noise_std_radps - 1)
        < bound
    )
    # Independent streams: changing the gyro noise level leaves the acc noise unchanged.
    only_acc = simulate_drive(table3, road60, speed_mps=V, acc_noise_mps2=0.05, seed=1)
    both = simulate_drive(
        table3, road60, speed_mps=V, acc_noise_mps2=0.05, gyro_noise_radps=0.01, seed=1
    )
    np.testing.assert_array_equal(only_acc.recording.acc_mps2, both.recording.acc_mps2)


def test_gps_fixes_at_1hz_on_their_rows(table3, road60):
    sp = SpeedProfile([0.0, 5.0], [6.0, 9.0])
    d = simulate_drive(table3, road60, speed_profile=sp, seed=4)
    rec = d.recording
    fixes = np.flatnonzero(~np.isnan(rec.speed_mps))
    np.testing.assert_array_equal(fixes, np.arange(0, d.n_steps, 100))
    np.testing.assert_allclose(rec.gps_time_s, np.arange(fixes.size) * 1.0, atol=1e-12)
    np.testing.assert_allclose(rec.gps_speed_mps, sp.speed_at(rec.gps_time_s), rtol=1e-14)
    # Linear speed between fixes: the recording's distance equals the truth.
    inside = d.time_s <= rec.gps_time_s[-1]
    np.testing.assert_allclose(rec.distance_m()[inside], d.distance_under("yr")[inside], rtol=1e-12)
    noisy = simulate_drive(table3, road60, speed_mps=8.0, gps_rate_hz=20, gps_noise_mps=0.3, seed=4)
    err = noisy.gps_speed_mps - 8.0
    assert abs(np.std(err) / 0.3 - 1) < 5 / math.sqrt(2 * err.size)
    assert noisy.gps_time_s.size == noisy.time_s[::5].size


def test_results_are_read_only_and_describe_themselves(table3, road60):
    d = simulate_drive(table3, road60, speed_mps=10.0, duration_s=2.0, seed=7)
    with pytest.raises(ValueError, match="read-only"):
        d.acc_mps2[0] = 1.0
    with pytest.raises(AttributeError):
        d.dt_s = 0.02
    assert d.seed == 7 and d.recording.metadata["seed"] == "7"
    assert "201 samples at 100 Hz" in d.describe()
    exact = d.recording_with_exact()
    np.testing.assert_array_equal(exact.disp_m, d.disp_m)
    assert set(d.truth_columns()) >= {"t_s", "front_profile_m", "rear_profile_m", "disp_m"}


@pytest.mark.parametrize(
    ("kwargs", "word"),
    [
        ({"speed_mps": None}, "exactly one"),
        ({"speed_profile": SpeedProfile([0.0], [3.0])}, "exactly one"),
        ({"speed_mps": -1.0}, "speed_mps must be positive"),
        ({"noise_percent": -5}, "noise_percent must be non-negative"),
        ({"duration_s": 100.0}, "duration_s must be at most"),
        ({"substeps": 0}, "substeps must be a positive integer"),
        ({"substeps": 2.5}, "substeps must be a positive integer"),
        ({"seed": -3}, "seed must be"),
        ({"initial_state": "moving"}, "initial_state must be one of"),
        ({"initial_state": np.zeros(3)}, "initial_state must have shape 8"),
        ({"location_m": float("nan")}, "location_m must be a finite number"),
    ],
)
def test_bad_input_is_named(table3, road60, kwargs, word):
    args = {"speed_mps": 10.0, **kwargs}
    with pytest.raises(InputError, match=word):
        simulate_drive(table3, road60, **args)


def test_profile_must_be_longer_than_the_wheelbase(table3):
    with pytest.raises(InputError, match="longer than the wheelbase"):
        simulate_drive(table3, Profile([0.0, 2.0], [0.0, 0.0]), speed_mps=10.0)


# -------------------------------------------------------------------------- humps


def test_hump_drive_geometry_and_hidden_position(table3):
    hd = simulate_hump_drive(table3, seed=1)
    d, V = hd.drive, 10 / 3.6
    assert 5.0 <= hd.approach_m <= 15.0
    assert hd.hump_start_m == pytest.approx(table3.L + hd.approach_m)
    # The front tyre is flat until the hump, then the half-sine of 0.05 m; the rear L later.
    before = d.time_s < hd.front_hump_time_s
    np.testing.assert_array_equal(d.profile_under("yf")[before], 0.0)
    np.testing.assert_array_equal(d.acc_mps2[before], 0.0)  # static start on a flat road
    assert d.profile_under("yf").max() == pytest.approx(0.05, abs=2e-4)
    assert hd.rear_hump_time_s - hd.front_hump_time_s == pytest.approx(table3.L / V)
    # ~15 m of free vibration after the rear tyre leaves the hump
    run_out = d.distance_under("yr")[-1] - (hd.hump_start_m + hd.hump_length_m)
    assert 15.0 - V * d.dt_s <= run_out <= 15.0 + 0.01
    meta = hd.recording.metadata
    assert float(meta["truth_front_hump_time_s"]) == pytest.approx(hd.front_hump_time_s, 1e-5)
    # Different seeds put the hump at different times; the same seed reproduces everything.
    other = simulate_hump_drive(table3, seed=2)
    assert abs(other.front_hump_time_s - hd.front_hump_time_s) > 0.1
    again = simulate_hump_drive(table3, seed=1, noise_percent=5)
    np.testing.assert_array_equal(again.drive.acc_mps2, d.acc_mps2)
    again2 = simulate_hump_drive(table3, seed=1, noise_percent=5)
    np.testing.assert_array_equal(again.recording.acc_mps2, again2.recording.acc_mps2)


def test_hump_drive_options(table3):
    hd = simulate_hump_drive(
        table3,
        approach_m=6.0,
        shape="trapezoid",
        hump_length_m=0.5,
        hump_height_m=0.03,
        road_class="A",
        seed=3,
        after_m=10.0,
    )
    assert hd.approach_m == 6.0 and hd.road_class == "A"
    assert hd.front_hump_time_s == pytest.approx(6.0 / (10 / 3.6))
    # Rough approach: the car moves before the hump.
    before = hd.drive.time_s < hd.front_hump_time_s
    assert np.std(hd.drive.acc_mps2[before]) > 0
    assert "trapezoid hump 0.5 m x 0.03 m" in hd.describe()
    with pytest.raises(InputError, match="hump_length_m must be positive"):
        simulate_hump_drive(table3, hump_length_m=0.0)
    with pytest.raises(InputError, match="approach_range_m must have low <= high"):
        simulate_hump_drive(table3, approach_range_m=(9.0, 3.0))


def test_profile_starting_away_from_zero(table3, road60):
    shifted = Profile(road60.distance_m + 1000.0, road60.elevation_m)
    a = simulate_drive(table3, road60, speed_mps=10.0)
    b = simulate_drive(table3, shifted, speed_mps=10.0)
    np.testing.assert_allclose(b.distance_under("yr"), a.distance_under("yr") + 1000.0, rtol=1e-14)
    np.testing.assert_allclose(b.acc_mps2, a.acc_mps2, rtol=0, atol=1e-9)


@pytest.mark.slow
def test_a_13_km_drive_at_30_kmh(table3):
    # The size of the paper's benchmark: 156 000 samples (about 1 s here; no timing assertion).
    road = generate_iso8608(length_m=13005.0, road_class="C", seed=1).profile
    d = simulate_drive(table3, road, speed_mps=30 / 3.6, noise_percent=10, seed=1)
    assert d.n_steps == math.floor((13005.0 - table3.L) / (30 / 3.6) / 0.01) + 1
    assert d.recursion == "modal" and d.substeps == 20
    assert np.all(np.isfinite(d.states))
    assert d.recording.gps_time_s.size == math.floor(d.time_s[-1]) + 1
