"""The high-pass gain of the spectral integrator (hcobs.signals.preparation) against the
Butterworth closed form, and prepare_channels's one high-pass call for both sensors."""

import numpy as np
import scipy.signal

from hcobs.recordings.recording import Recording
from hcobs.signals.channels import prepare_channels
from hcobs.signals.preparation import _sos_gain_squared, highpass, integrate


def test_sos_gain_is_the_butterworth_closed_form():
    """Reference: the bilinear Butterworth high-pass of order N,
    |H|² = 1 / (1 + (tan(ωc/2) / tan(ω/2))^(2N)); scipy's sosfreqz is only within 3e-8
    of it near DC (cancellation of cos ω near 1), the real form within 1e-11."""
    fs = 100.0
    f = np.linspace(0.0, 49.9, 50001)[1:]
    w, wc = 2 * np.pi * f / fs, 2 * np.pi * 0.15 / fs
    for order in (1, 2, 4):
        sos = scipy.signal.butter(order, 0.15, btype="highpass", fs=fs, output="sos")
        exact = 1.0 / (1.0 + (np.tan(wc / 2) / np.tan(w / 2)) ** (2 * order))
        got = _sos_gain_squared(sos, f, fs)
        assert np.max(np.abs(got - exact) / exact) < 1e-11
    assert _sos_gain_squared(sos, np.array([0.0]), fs)[0] == 0.0


def test_prepare_channels_high_passes_each_sensor_as_alone():
    """Reference: highpass and integrate of each sensor on its own."""
    rng = np.random.default_rng(11)
    n, fs = 4000, 100.0
    t = np.arange(n) / fs
    acc, gyro = rng.standard_normal(n), 0.01 * rng.standard_normal(n)
    speed = np.full(n, np.nan)
    speed[::100] = 8.0
    rec = Recording(t, acc, gyro, speed)
    got = prepare_channels(rec, ["acc", "gyro", "disp", "angle"])
    assert np.array_equal(got[:, 0], highpass(acc, sample_rate_hz=fs))
    assert np.array_equal(got[:, 1], highpass(gyro, sample_rate_hz=fs))
    disp = integrate(acc, sample_rate_hz=fs, n_integrations=2)
    angle = integrate(gyro, sample_rate_hz=fs, n_integrations=1)
    assert np.allclose(got[:, 2], disp, rtol=0, atol=1e-12 * np.abs(disp).max())
    assert np.allclose(got[:, 3], angle, rtol=0, atol=1e-12 * np.abs(angle).max())
