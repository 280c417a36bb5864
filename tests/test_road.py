"""Tests of hcobs.roads: Profile, space <-> time, ISO 8608 generator, humps, PSD.

Reference values: closed forms (exact interpolation of polynomials, Parseval's
identity for a sum of harmonics, hump areas), the ISO 8608 class definition
(ISO 8608:2016, Gd(n0) = 16e-6 * 4^k m^3), the paper's Table 7 formulas, and
Welch's variance formula.
"""

from pathlib import Path

import numpy as np
import pytest

from hcobs import InputError
from hcobs.constants import ISO8608_CLASSES
from hcobs.roads import (
    Profile,
    add_hump,
    classify,
    distance_to_time,
    elevation_at_times,
    estimable_band,
    frequency_to_wavenumber,
    generate_iso8608,
    hump,
    hump_elevation,
    iso8608_gd_n0,
    iso8608_psd,
    plot_psd,
    profile_psd,
    time_to_distance,
    wavenumber_to_frequency,
)

DATA = Path(__file__).resolve().parent / "data"


def _load(name):
    d = np.loadtxt(DATA / "roads" / name)
    return Profile(d[:, 0], d[:, 1])


# ------------------------------------------------------------------ Profile


@pytest.mark.parametrize(
    ("x", "y", "word"),
    [
        ([0.0, 1.0, 2.0], [0.0, np.nan, 0.0], "finite"),
        ([0.0, 1.0, 1.0], [0.0, 0.0, 0.0], "strictly increasing"),
        ([0.0, 2.0, 1.0], [0.0, 0.0, 0.0], "strictly increasing"),
        ([0.0, 1.0], [0.0, 0.0, 0.0], "same length"),
        ([0.0], [0.0], "at least 2"),
        ([[0.0, 1.0]], [[0.0, 1.0]], "dimension"),
    ],
)
def test_profile_rejects_bad_input_with_a_named_message(x, y, word):
    with pytest.raises(InputError, match=word):
        Profile(x, y)


def test_profile_arrays_are_read_only_copies():
    x = np.array([0.0, 1.0])
    p = Profile(x, [0.0, 1.0])
    x[0] = -5.0
    assert p.distance_m[0] == 0.0
    with pytest.raises(ValueError):
        p.elevation_m[0] = 1.0


def test_real_profiles_uniform_and_irregular():
    p1, p2 = _load("profile_1.txt"), _load("profile_2.txt")
    assert p1.is_uniform and p1.spacing_m == pytest.approx(0.25, rel=1e-12)
    assert not p2.is_uniform
    with pytest.raises(InputError, match="uniform"):
        _ = p2.spacing_m


def test_resample_linear_exact_on_a_line_and_cubic_exact_on_a_cubic():
    rng = np.random.default_rng(0)
    x = np.sort(rng.uniform(0, 10, 40))
    x = np.concatenate(([0.0], x, [10.0]))
    line = Profile(x, 0.3 * x - 1.0).resample(0.1)
    np.testing.assert_allclose(line.elevation_m, 0.3 * line.distance_m - 1.0, atol=1e-12)
    cubic = Profile(x, x**3 - 2 * x).resample(0.1, method="cubic")
    np.testing.assert_allclose(
        cubic.elevation_m, cubic.distance_m**3 - 2 * cubic.distance_m, atol=1e-9
    )
    assert line.is_uniform and line.n_samples == 101 and line.distance_m[-1] == 10.0


def test_resample_rejects_unknown_method():
    with pytest.raises(InputError, match="method"):
        Profile([0, 1], [0, 0]).resample(0.1, method="spline")


# ------------------------------------------------------------- space <-> time


def test_time_to_distance_constant_and_linear_speed_closed_forms():
    t = np.linspace(0.0, 4.0, 9)
    np.testing.assert_allclose(time_to_distance(t, 10.0, start_m=5.0), 5.0 + 10.0 * t)
    # V = 2 + 3 t is linear in t: trapezoid integration is exact, x = 2 t + 1.5 t^2.
    np.testing.assert_allclose(time_to_distance(t, 2.0 + 3.0 * t), 2 * t + 1.5 * t**2, atol=1e-12)


def test_distance_to_time_inverts_time_to_distance_at_constant_speed():
    x = np.linspace(0.0, 100.0, 11)
    t = distance_to_time(x, 25.0)
    np.testing.assert_allclose(time_to_distance(t, 25.0), x, atol=1e-12)


def test_elevation_at_times_and_leaving_the_profile():
    p = Profile([0.0, 10.0, 20.0], [0.0, 1.0, 0.0])
    np.testing.assert_allclose(elevation_at_times(p, [0.0, 1.0, 1.5], 10.0), [0.0, 1.0, 0.5])
    with pytest.raises(InputError, match="outside the profile"):
        elevation_at_times(p, [0.0, 3.0], 10.0)


def test_speed_must_be_positive():
    with pytest.raises(InputError, match="positive"):
        time_to_distance([0.0, 1.0], [1.0, 0.0])


def test_eq56_and_table7_formulas_and_printed_values():
    assert wavenumber_to_frequency(0.5, 20.0) == 10.0
    assert frequency_to_wavenumber(10.0, 20.0) == 0.5
    printed = {10: (18, 0.05), 30: (6, 0.017), 50: (3.6, 0.01), 70: (2.5, 0.007),
               100: (1.8, 0.005), 130: (1.4, 0.004)}  # fmt: skip
    for kmh, (upper, lower) in printed.items():
        band = estimable_band(kmh / 3.6)
        assert band.upper_cycle_per_m == pytest.approx(50.0 / (kmh / 3.6), rel=1e-12)
        assert band.lower_cycle_per_m == pytest.approx(0.15 / (kmh / 3.6), rel=1e-12)
        assert band.upper_cycle_per_m == pytest.approx(upper, rel=0.1)
        assert band.lower_cycle_per_m == pytest.approx(lower, rel=0.12)


# --------------------------------------------------------------- ISO classes


def test_iso8608_class_levels_and_bounds():
    # ISO 8608: A = 16e-6 m^3 (geometric mean), x4 per class; bounds x/÷ 2.
    for k, name in enumerate(ISO8608_CLASSES):
        level = 16e-6 * 4.0**k
        assert iso8608_gd_n0(name) == pytest.approx(level, rel=1e-15)
        assert classify(level) == name
        assert classify(level * 1.99) == name
        assert classify(level / 1.99) == name
    assert classify(16e-6 * 2.01) == "B"
    assert classify(1e-9) == "A" and classify(10.0) == "H"
    assert iso8608_psd(0.1, gd_n0_m3=1e-4) == pytest.approx(1e-4)
    assert iso8608_psd(0.2, gd_n0_m3=1e-4, waviness=2.0) == pytest.approx(2.5e-5)
    with pytest.raises(InputError, match="road_class"):
        iso8608_gd_n0("I")


# ------------------------------------------------------------- ISO generator


def _harmonic_sum(road, phases_seed):
    """Eq. 53 evaluated directly, sample by sample in numpy (reference)."""
    rng = np.random.default_rng(phases_seed)
    x = road.profile.distance_m - road.profile.distance_m[0]
    length = road.profile.length_m
    d_full = round(length / (x[1] - x[0])) // 2
    phases = rng.uniform(0.0, 2 * np.pi, d_full)
    n = np.arange(1, d_full + 1) / length
    keep = (n >= road.min_wavenumber_cycle_per_m - 1e-12) & (
        n <= road.max_wavenumber_cycle_per_m + 1e-12
    )
    amp = np.sqrt(2 * road.gd_n0_m3 * (n / 0.1) ** -road.waviness / length)
    h = np.zeros_like(x)
    for i in np.flatnonzero(keep):
        h += amp[i] * np.cos(2 * np.pi * n[i] * x + phases[i])
    return h


@pytest.mark.parametrize(
    ("length", "dx", "band"),
    [(20.0, 0.05, (None, None)), (2.05, 0.05, (None, None)), (30.0, 0.1, (0.2, 3.0))],
)
def test_fft_construction_equals_the_harmonic_sum_of_eq53(length, dx, band):
    road = generate_iso8608(length_m=length, dx_m=dx, seed=7, road_class="D",
                            min_wavenumber_cycle_per_m=band[0],
                            max_wavenumber_cycle_per_m=band[1])  # fmt: skip
    direct = generate_iso8608(length_m=length, dx_m=dx, seed=7, road_class="D",
                              min_wavenumber_cycle_per_m=band[0],
                              max_wavenumber_cycle_per_m=band[1], method="sum")  # fmt: skip
    reference = _harmonic_sum(road, 7)
    scale = np.max(np.abs(reference))
    np.testing.assert_allclose(road.profile.elevation_m, reference, atol=1e-12 * scale)
    np.testing.assert_allclose(direct.profile.elevation_m, reference, atol=1e-12 * scale)


def test_generator_variance_is_parseval_sum_of_the_harmonics():
    # Over one period the mean square of Eq. 53 is sum(a_i^2 / 2) = sum G(n_i) dn exactly
    # (below Nyquist: a harmonic at exactly Nyquist samples as a cos(phi) (-1)^k, whose
    # mean square a^2 cos^2(phi) depends on its phase, so the band stops short of it).
    road = generate_iso8608(length_m=200.0, dx_m=0.05, seed=3, max_wavenumber_cycle_per_m=9.999)
    dn = 1 / 200.0
    n = np.arange(1, 2000) * dn
    expected = np.sum(256e-6 * (n / 0.1) ** -2.0 * dn)
    assert np.mean(road.profile.elevation_m[:-1] ** 2) == pytest.approx(expected, rel=1e-10)


def test_generator_defaults_state_the_class_and_follow_spec_section6():
    road = generate_iso8608(length_m=500.0, seed=1)
    assert road.road_class == "C" and road.gd_n0_m3 == pytest.approx(256e-6)
    assert road.n_harmonics == 5000  # harmonics 1/500 .. Nyquist 10 cycle/m
    assert road.max_wavenumber_cycle_per_m == pytest.approx(10.0)
    assert road.profile.spacing_m == pytest.approx(0.05)
    assert "class C" in road.describe()
    custom = generate_iso8608(length_m=10.0, gd_n0_m3=1e-5, seed=1)
    assert custom.road_class is None and "custom" in custom.describe()


def test_generator_is_reproducible_and_records_fresh_seeds():
    a = generate_iso8608(length_m=50.0, seed=11).profile.elevation_m
    b = generate_iso8608(length_m=50.0, seed=11).profile.elevation_m
    c = generate_iso8608(length_m=50.0, seed=12).profile.elevation_m
    assert np.array_equal(a, b) and not np.allclose(a, c)
    fresh = generate_iso8608(length_m=50.0)
    again = generate_iso8608(length_m=50.0, seed=fresh.seed)
    assert np.array_equal(fresh.profile.elevation_m, again.profile.elevation_m)


def test_generator_follows_the_one_seed_policy():
    # Reference: numpy seeds default_rng(n) with SeedSequence(n), so a SeedSequence of
    # the same entropy draws the same phases; a Generator is accepted, neither recorded.
    by_int = generate_iso8608(length_m=50.0, seed=11)
    by_sequence = generate_iso8608(length_m=50.0, seed=np.random.SeedSequence(11))
    assert np.array_equal(by_int.profile.elevation_m, by_sequence.profile.elevation_m)
    assert by_int.seed == 11 and by_sequence.seed is None
    by_generator = generate_iso8608(length_m=50.0, seed=np.random.default_rng(11))
    assert by_generator.seed is None and "seed" not in by_generator.describe()
    with pytest.raises(InputError, match="seed"):
        generate_iso8608(length_m=50.0, seed=1.5)


def test_band_limited_road_shares_phases_with_full_band_road():
    full = generate_iso8608(length_m=100.0, seed=5)
    low = generate_iso8608(length_m=100.0, seed=5, max_wavenumber_cycle_per_m=1.0)
    high = generate_iso8608(length_m=100.0, seed=5, min_wavenumber_cycle_per_m=1.0 + 1e-6)
    np.testing.assert_allclose(low.profile.elevation_m + high.profile.elevation_m,
                               full.profile.elevation_m, atol=1e-14)  # fmt: skip


@pytest.mark.parametrize(
    ("kwargs", "word"),
    [
        ({"length_m": 10.01, "dx_m": 0.05}, "whole number"),
        ({"length_m": 10.0, "road_class": "C", "gd_n0_m3": 1e-4}, "not both"),
        ({"length_m": 10.0, "road_class": "Z"}, "road_class"),
        ({"length_m": float("nan")}, "finite"),
        ({"length_m": 10.0, "seed": -1}, "seed"),
        (
            {
                "length_m": 10.0,
                "min_wavenumber_cycle_per_m": 3.0,
                "max_wavenumber_cycle_per_m": 2.0,
            },
            "must not exceed",
        ),
    ],
)
def test_generator_rejects_bad_input(kwargs, word):
    with pytest.raises(InputError, match=word):
        generate_iso8608(**kwargs)


def _welch_variance_of_mean(n_segments, nperseg, n_bins):
    """Variance of the mean over bins of PSD_hat / PSD for a Gaussian profile.

    Welch (1967): Var/PSD^2 = (1 + 2 sum_l (1 - l/K) rho(l)^2) / K over the K
    segments (half overlap: only the neighbour correlates); neighbouring bins of a
    windowed DFT are correlated with coefficient |W(1)|^2 / W(0)^2 (and W(2)).
    """
    w = np.hanning(nperseg + 1)[:-1]  # scipy's periodic Hann
    half = nperseg // 2
    rho_time = np.sum(w[:half] * w[half:]) / np.sum(w**2)
    per_bin = (1 + 2 * (1 - 1 / n_segments) * rho_time**2) / n_segments
    spectrum = np.fft.fft(w**2)
    rho1 = abs(spectrum[1] / spectrum[0]) ** 2
    rho2 = abs(spectrum[2] / spectrum[0]) ** 2
    return per_bin * (1 + 2 * rho1 + 2 * rho2) / n_bins


def test_generated_psd_matches_target_level_within_a_variance_bound():
    seeds = range(6)
    ratios = []
    bound = None
    for seed in seeds:
        road = generate_iso8608(length_m=1000.0, dx_m=0.05, seed=seed, road_class="C")
        psd = profile_psd(road.profile)
        assert psd.road_class == "C"
        nperseg = round(psd.segment_length_m / 0.05)
        sigma = np.sqrt(_welch_variance_of_mean(psd.n_segments, nperseg, psd.n_fit_bins))
        bound = 4 * sigma
        ratio = psd.gd_n0_m3 / 256e-6
        assert abs(ratio - 1) < bound, (seed, ratio, bound)
        ratios.append(ratio)
    ratios = np.array(ratios)
    assert abs(ratios.mean() - 1) < bound / np.sqrt(len(ratios))
    # The scatter across seeds is not larger than the Gaussian-theory sigma allows.
    assert ratios.std(ddof=1) < 2 * bound / 4
    assert bound < 0.15  # the bound is informative: a 2x or sqrt(2)x level error fails


def test_profile_psd_of_a_sine_puts_its_variance_in_one_peak():
    # Closed form: a sine of amplitude A has variance A^2/2 = integral of the one-sided PSD.
    x = np.arange(0, 409.6, 0.05)
    y = 0.004 * np.sin(2 * np.pi * 0.5 * x)
    psd = profile_psd(Profile(x, y), segment_length_m=64.0)  # 0.5 cycle/m on bin 32
    df = psd.wavenumber_cycle_per_m[1] - psd.wavenumber_cycle_per_m[0]
    assert np.sum(psd.psd_m3) * df == pytest.approx(0.004**2 / 2, rel=1e-2)
    assert psd.wavenumber_cycle_per_m[np.argmax(psd.psd_m3)] == pytest.approx(0.5)


def test_profile_psd_rejects_irregular_and_short_profiles():
    with pytest.raises(InputError, match="uniformly spaced"):
        profile_psd(_load("profile_2.txt"))
    with pytest.raises(InputError, match="at least 32"):
        profile_psd(Profile.from_uniform(np.zeros(10), dx_m=0.1))


def test_plot_psd_draws_profile_fit_and_class_bounds():
    road = generate_iso8608(length_m=200.0, seed=3)
    ax = plot_psd(profile_psd(road.profile))
    assert len(ax.lines) == len(ISO8608_CLASSES) + 1 + 2
    assert {t.get_text().strip() for t in ax.texts} == set(ISO8608_CLASSES)


# ----------------------------------------------------------------------- humps


def test_half_sine_hump_defaults_peak_and_area():
    p = hump(dx_m=0.0005)
    assert p.elevation_m.max() == pytest.approx(0.05, rel=1e-6)
    assert p.length_m == pytest.approx(10.3)
    area = np.trapezoid(p.elevation_m, p.distance_m)
    assert area == pytest.approx(2 * 0.05 * 0.30 / np.pi, rel=1e-5)  # ∫ h sin(pi s/l) = 2hl/pi


def test_trapezoid_and_circular_humps_closed_forms():
    x = np.linspace(0, 0.3, 30001)
    trap = hump_elevation(x, shape="trapezoid", length_m=0.3, height_m=0.05, ramp_length_m=0.05)
    assert np.trapezoid(trap, x) == pytest.approx(0.05 * (0.3 - 0.05), rel=1e-6)
    circ = hump_elevation(x, shape="circular", length_m=0.3, height_m=0.05)
    radius = (0.3**2 / 4 + 0.05**2) / (2 * 0.05)
    centre = 0.05 - radius
    np.testing.assert_allclose((x - 0.15) ** 2 + (circ - centre) ** 2, radius**2, rtol=1e-9)
    assert circ[0] == pytest.approx(0.0, abs=1e-12) and circ.max() == pytest.approx(0.05)
    with pytest.raises(InputError, match="circular"):
        hump_elevation(x, shape="circular", length_m=0.3, height_m=0.2)


def test_add_hump_on_a_rough_road_adds_exactly_the_hump():
    road = generate_iso8608(length_m=20.0, dx_m=0.01, seed=1).profile
    bumped = add_hump(road, start_m=8.0, shape="trapezoid")
    expected = hump_elevation(road.distance_m, shape="trapezoid", start_m=8.0)
    np.testing.assert_allclose(bumped.elevation_m - road.elevation_m, expected, atol=1e-15)
    with pytest.raises(InputError, match="inside the profile"):
        add_hump(road, start_m=19.9)
    with pytest.raises(InputError, match="shape"):
        hump(shape="square")
