"""The tyres' estimates on the distance grid (hcobs.pipeline.tyres): the cubic spline in
the sample index against scipy.ndimage's own spline, and segments_on_grid against
fill_grid's separate profile and standard-deviation passes."""

import numpy as np
from scipy.ndimage import map_coordinates

from hcobs.pipeline.tyres import _cubic_in_index, fill_grid, on_grid, segments_on_grid


def test_cubic_in_index_is_scipys_interpolating_spline():
    """Reference: scipy.ndimage.map_coordinates (order 3, mirror), an independent evaluation
    of the same interpolating cubic B-spline; exact at the samples."""
    rng = np.random.default_rng(3)
    values = np.cumsum(rng.standard_normal(500))
    index = np.sort(rng.uniform(0.0, values.size - 1, 4000))
    index[:3] = [0.0, 1.0, values.size - 1.0]  # the first sample, a knot, the last sample
    expected = map_coordinates(values, [index], order=3, mode="mirror")
    got = _cubic_in_index(values, index)
    assert np.max(np.abs(got - expected)) <= 1e-12 * np.max(np.abs(values))
    knots = np.arange(values.size, dtype=float)
    assert np.allclose(_cubic_in_index(values, knots), values, rtol=0, atol=1e-12)


def _drive(rng, n, start_m, speed_mps, dt_s=0.01):
    speed = speed_mps * (1.0 + 0.05 * np.sin(np.arange(n) / 300.0))
    at = start_m + np.concatenate([[0.0], np.cumsum(speed[:-1] * dt_s)])
    mean = np.cumsum(rng.standard_normal((n, 2)), axis=0) * 1e-4
    std = 1e-3 + 1e-4 * np.abs(np.sin(np.arange(n)[:, None] / np.array([50.0, 70.0])))
    return at, mean, std


def test_segments_on_grid_is_fill_grid_of_profile_and_std():
    """Reference: fill_grid's separate passes (cubic profile, linear std by np.interp); two
    segments that touch, the second with a stop (repeated positions) and a short segment
    (fewer than four samples: linear)."""
    rng = np.random.default_rng(5)
    first = _drive(rng, 3000, 0.0, 8.3)
    second = _drive(rng, 2000, first[0][-1] + 0.02, 8.3)
    second[0][500:520] = second[0][500]  # a stop
    third = _drive(rng, 3, second[0][-1] + 5.0, 8.3)
    segments = (first, second, third)
    travels = [s[0] for s in segments]
    ahead = (2.5, 0.0)
    grid, tyres = segments_on_grid(
        ("front", "rear"),
        ("yf", "yr"),
        ahead,
        travels,
        [s[1] for s in segments],
        [s[2] for s in segments],
        0.05,
    )
    for i, tyre in enumerate(tyres):
        at_m = [t + ahead[i] for t in travels]
        profile = fill_grid(grid, at_m, [s[1][:, i] for s in segments])
        std = fill_grid(grid, at_m, [s[2][:, i] for s in segments], cubic=False)
        assert np.array_equal(np.isnan(tyre.profile_m), np.isnan(profile))
        assert np.array_equal(np.isnan(tyre.std_m), np.isnan(std))
        known = ~np.isnan(profile)
        assert known.sum() > 0.9 * grid.size
        assert np.array_equal(tyre.profile_m[known], profile[known])
        # the std read linearly from the shared fractional index: np.interp's to rounding
        assert np.allclose(tyre.std_m[known], std[known], rtol=1e-12, atol=0)


def test_on_grid_cubic_keeps_the_first_of_repeated_positions():
    """Reference: the same samples without the repeated position."""
    x = np.array([0.0, 1.0, 2.0, 2.0, 3.0, 4.0, 5.0])
    y = np.array([0.0, 1.0, 4.0, 99.0, 9.0, 16.0, 25.0])
    grid = np.linspace(-1.0, 6.0, 29)
    got = on_grid(x, y, grid, cubic=True)
    keep = np.array([True, True, True, False, True, True, True])
    assert np.array_equal(got, on_grid(x[keep], y[keep], grid, cubic=True), equal_nan=True)
    assert np.isnan(got[grid < 0]).all() and np.isnan(got[grid > 5]).all()
