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


def _trapezoid_gain_by_fft(p: int, fs: float, n_fft: int = 4096):
    """The p-fold trapezoid rule's gain relative to 1 / (j 2π f)^p, measured: the rule
    ``y[k] = y[k-1] + (x[k-1] + x[k]) dt / 2`` (a plain loop) applied p times to the p-th
    difference of a unit impulse, whose response then has finite support, so the FFT of
    input and output give the transfer exactly at the FFT's frequencies (DC left out)."""
    dt = 1.0 / fs
    x = np.zeros(n_fft)
    # (1 - z⁻¹)^p, one sample late: the rule starts from y[0] = 0 (x[-1] = x[0] = 0 here)
    x[1 : p + 2] = np.polynomial.polynomial.polypow([1.0, -1.0], p)
    y = x.copy()
    for _ in range(p):
        out = np.zeros(n_fft)
        for k in range(1, n_fft):
            out[k] = out[k - 1] + (y[k - 1] + y[k]) * dt / 2
        y = out
    f = np.fft.rfftfreq(n_fft, d=dt)[1:]
    transfer = np.fft.rfft(y)[1:] / np.fft.rfft(x)[1:]
    return f, transfer * (2j * np.pi * f) ** p


def test_trapezoid_integrator_response_is_the_fft_of_its_impulse_response():
    """Reference: the FFT of the trapezoid rule's own impulse response (above), not the
    θ cot θ formula; the spectral integrator is exact (gain 1). Tolerance 1e-9: the
    FFT's division by (1 - z⁻¹)^p, ~(ω dt)^p near DC, loses digits (3e-11 measured, p = 2)."""
    from hcobs.signals.preparation import integrator_response, preparation_response

    fs = 100.0
    for p in (1, 2):
        f, measured = _trapezoid_gain_by_fft(p, fs)
        inside = f < 0.45 * fs  # (the gain falls to 0 at Nyquist: relative error meaningless)
        got = integrator_response(f, sample_rate_hz=fs, n_integrations=p, method="trapezoid")
        assert np.max(np.abs(measured.imag)) < 1e-9  # real: zero-phase
        assert np.max(np.abs(got[inside] / measured.real[inside] - 1.0)) < 1e-9
        spectral = preparation_response(f, sample_rate_hz=fs, n_integrations=p)
        chain = preparation_response(f, sample_rate_hz=fs, n_integrations=p, method="trapezoid")
        assert np.max(np.abs(chain[inside] / (spectral * measured.real)[inside] - 1.0)) < 1e-9
        assert np.array_equal(
            integrator_response(f, sample_rate_hz=fs, n_integrations=p), np.ones_like(f)
        )
    assert integrator_response(0.0, sample_rate_hz=fs, n_integrations=2, method="trapezoid") == 1.0


def test_estimator_response_channel_gains_carry_the_measured_trapezoid_gain():
    """Reference: the FFT-measured trapezoid gain (above); the estimator's channel gains
    with the trapezoid rule are the spectral ones times it, per channel's integrations."""
    from hcobs.pipeline.estimator_response import _channel_gains

    fs = 100.0
    kinds = ("acc", "vel", "disp", "angle")
    for p, kind in ((1, "vel"), (2, "disp"), (1, "angle")):
        f, measured = _trapezoid_gain_by_fft(p, fs)
        f, measured = f[f < 0.45 * fs], measured.real[f < 0.45 * fs]
        column = kinds.index(kind)
        for highpass_hz in (None, 0.15):
            options = dict(sample_rate_hz=fs, highpass_hz=highpass_hz)
            trapezoid = _channel_gains(kinds, f, integration="trapezoid", **options)
            spectral = _channel_gains(kinds, f, integration="spectral", **options)
            ratio = trapezoid[:, column] / (spectral[:, column] * measured)
            assert np.max(np.abs(ratio - 1.0)) < 1e-9
            assert np.array_equal(trapezoid[:, 0], spectral[:, 0])  # acc: not integrated


def test_integrator_response_refuses_an_unknown_method():
    import pytest

    from hcobs._validation import InputError
    from hcobs.signals.preparation import integrator_response

    with pytest.raises(InputError, match="method"):
        integrator_response(1.0, sample_rate_hz=100.0, n_integrations=1, method="simpson")
