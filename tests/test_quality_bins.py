"""The front/rear check's band bins from polyphase transforms, against one long transform.

References: ``scipy.fft.rfft`` of the zero-padded run read at the band's bins (the
definition), and for the rounding the formulation before the in-place fill and the
split Horner (bins above ``size / 2`` conjugated first), which must agree bitwise.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy import fft

from hcobs.pipeline.quality import _MAX_PHASES, _band_bins


def _concatenated(values, padded, inside):
    """The formulation before: zero-padded copy, the bins above size / 2 conjugated into
    one array, one Horner."""
    highest = int(inside[-1])
    phases = max(p for p in range(1, _MAX_PHASES + 1) if padded % p == 0 and p * highest < padded)
    size = padded // phases
    per_phase = -(-values.size // phases)
    whole = np.zeros(per_phase * phases)
    whole[: values.size] = values
    components = np.zeros((phases, size))
    components[:, :per_phase] = whole.reshape(per_phase, phases).T
    spectra = fft.rfft(components, axis=-1)
    first, half = int(inside[0]), size // 2
    above = spectra[:, size - highest : size - max(first, half + 1) + 1][:, ::-1]
    rows = np.concatenate([spectra[:, first : min(highest, half) + 1], np.conj(above)], axis=1)
    angle = -2.0 * np.pi * inside / padded
    twiddle = np.cos(angle) + 1j * np.sin(angle)
    bins = rows[phases - 1]
    for r in range(phases - 2, -1, -1):
        bins = bins * twiddle + rows[r]
    return bins


@pytest.mark.parametrize(
    ("n", "band"),
    [(20_000, (0.05, 1.0)), (20_003, (0.05, 1.0)), (9_999, (0.2, 0.4)), (12_288, (1.2, 2.5))],
)
def test_band_bins_are_the_long_transform_at_the_band(n, band):
    """Runs of every length modulo the phases, bins below, across and above size / 2 (seed 6)."""
    rng = np.random.default_rng(6)
    values = np.cumsum(rng.standard_normal(n))
    values -= values.mean()
    padded = fft.next_fast_len(2 * n, real=True)
    wavenumber = fft.rfftfreq(padded, 0.05)
    inside = np.flatnonzero((wavenumber >= band[0]) & (wavenumber <= band[1]))
    got = _band_bins(values, padded, inside)
    direct = fft.rfft(values, padded)[inside]
    np.testing.assert_allclose(got, direct, rtol=0, atol=1e-9 * np.abs(direct).max())
    old = _concatenated(values, padded, inside)
    np.testing.assert_array_equal(got.view(float), old.view(float))
