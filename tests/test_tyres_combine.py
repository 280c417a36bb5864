"""combine_tyres over the whole grid and the cubic in the sample index, against direct formulas.

References: the inverse-variance combination written out one grid row at a time in plain
Python (``math``), and the cubic B-spline evaluated by ``scipy.ndimage.map_coordinates``
(the same spline, another implementation). The recording's cached ``dt_s`` and
``speed_at_samples`` against numpy's median and interp recomputed.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.ndimage import map_coordinates

from hcobs.pipeline.tyres import _cubic_in_index, combine_tyres
from hcobs.recordings.recording import Recording


def _combined_row(f, sf, r, sr) -> tuple[float, float]:
    """One row of :func:`combine_tyres`, as its docstring states it."""
    finite_f, finite_r = math.isfinite(f), math.isfinite(r)
    if finite_f and math.isfinite(sf) and finite_r and math.isfinite(sr):
        vf = max(sf * sf, np.finfo(float).tiny)
        vr = max(sr * sr, np.finfo(float).tiny)
        w = vr / (vf + vr)
        h = math.hypot(sf, sr)
        return w * f + (1.0 - w) * r, sf * sr / (h if h > 0 else 1.0)
    if finite_r:
        return r, sr
    if finite_f:
        return f, sf
    return math.nan, math.nan


def _masked(f, sf, r, sr):
    """The formulation before the whole-grid one (rows gathered by mask): equal bitwise."""
    both = np.isfinite(f) & np.isfinite(sf) & np.isfinite(r) & np.isfinite(sr)
    only_f, only_r = np.isfinite(f) & ~both, np.isfinite(r) & ~both
    vf = np.maximum(sf[both] ** 2, np.finfo(float).tiny)
    vr = np.maximum(sr[both] ** 2, np.finfo(float).tiny)
    w = vr / (vf + vr)
    track, std = np.full(f.shape, np.nan), np.full(f.shape, np.nan)
    track[both] = w * f[both] + (1.0 - w) * r[both]
    h = np.hypot(sf[both], sr[both])
    std[both] = sf[both] * sr[both] / np.where(h > 0, h, 1.0)
    track[only_f], std[only_f] = f[only_f], sf[only_f]
    track[only_r], std[only_r] = r[only_r], sr[only_r]
    return track, std


def _assert_equals_the_references(f, sf, r, sr):
    """combine_tyres against the row-by-row formula and, bitwise, the old masked version."""
    track, std = combine_tyres(f, sf, r, sr)
    expected = np.array([_combined_row(*row) for row in zip(f, sf, r, sr)])
    np.testing.assert_array_equal(track, expected[:, 0])
    np.testing.assert_allclose(std, expected[:, 1], rtol=1e-15, atol=0)
    for got, old in zip((track, std), _masked(f, sf, r, sr)):
        np.testing.assert_array_equal(got, old)


def test_combine_tyres_equals_the_row_by_row_formula():
    """Both tyres, one (either), none, a non-finite std, zero stds (seed 3); bitwise equal
    to the masked formulation, and to the row formula but for math.hypot's last bit."""
    rng = np.random.default_rng(3)
    n = 4000
    f, r = rng.standard_normal(n), rng.standard_normal(n)
    sf, sr = rng.random(n) * 1e-3, rng.random(n) * 1e-3
    f[rng.random(n) < 0.1] = np.nan
    r[rng.random(n) < 0.1] = np.nan
    sf[rng.random(n) < 0.05] = np.inf
    sr[rng.random(n) < 0.05] = 0.0
    sf[:3] = sr[:3] = 0.0
    _assert_equals_the_references(f, sf, r, sr)


def test_combine_tyres_where_both_pass_everywhere():
    rng = np.random.default_rng(4)
    f, r, sf, sr = rng.standard_normal((4, 500))
    sf, sr = np.abs(sf), np.abs(sr)
    _assert_equals_the_references(f, sf, r, sr)


def test_cubic_in_index_is_the_interpolating_b_spline():
    """map_coordinates (order 3, mirror ends, its own prefilter) reads the same spline."""
    rng = np.random.default_rng(5)
    values = np.cumsum(rng.standard_normal(3000))
    index = np.sort(rng.random(7000)) * (values.size - 1)
    expected = map_coordinates(values, index[None, :], order=3, mode="mirror")
    np.testing.assert_allclose(_cubic_in_index(values, index), expected, rtol=0, atol=1e-9)


def test_recording_caches_are_the_recomputed_values_and_copies():
    t = np.cumsum(np.full(500, 0.01) + np.linspace(0, 1e-4, 500))
    speed = np.full(500, np.nan)
    speed[::50] = np.linspace(5.0, 9.0, 10)
    rec = Recording(t, np.zeros(500), np.zeros(500), speed)
    assert rec.dt_s == float(np.median(np.diff(t)))
    assert rec.dt_s is rec.dt_s  # computed once
    first = rec.speed_at_samples()
    np.testing.assert_array_equal(first, np.interp(t, t[::50], speed[::50]))
    first[:] = -1.0  # a caller may write into its copy
    np.testing.assert_array_equal(rec.speed_at_samples(), np.interp(t, t[::50], speed[::50]))
    v = np.interp(t, t[::50], speed[::50])
    steps = 0.5 * (v[1:] + v[:-1]) * np.diff(t)
    np.testing.assert_array_equal(rec.distance_m(), np.concatenate(([0.0], np.cumsum(steps))))
