"""Tests of hcobs.estimation.whiteness (NIS and the multivariate portmanteau test).

References: the χ² distribution (scipy.stats) of ``n · NIS`` and of the portmanteau
statistic for white Gaussian sequences (checked over many seeds by their false-alarm
rate and a Kolmogorov–Smirnov test); the univariate Ljung–Box statistic
``n (n + 2) Σ r_j² / (n - j)`` written out with ``numpy.correlate`` (Hosking's
statistic is it times ``n / (n + 2)`` for one channel); Hosking's trace formula
evaluated as written (explicit inverses, no whitening); its invariance under a
change of basis of the channels (Hosking 1980). The high-pass's null autocorrelation:
the Wiener–Khinchin integral of the Butterworth design's gain (``scipy.signal``), and
the sample autocorrelation of a Kalman predictor's innovations on high-passed data of
its own model.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal
import scipy.stats

from hcobs.estimation.kalman import kalman_filter
from hcobs.estimation.whiteness import highpass_autocorrelation, nis_test, portmanteau_test
from tests._errors import one_line_error


def ljung_box(x: np.ndarray, lags: int) -> float:
    """The textbook univariate Ljung–Box statistic."""
    centred = x - x.mean()
    full = np.correlate(centred, centred, mode="full")[centred.size - 1 :]
    r = full[1 : lags + 1] / full[0]
    n = x.size
    return float(n * (n + 2) * np.sum(r**2 / (n - np.arange(1, lags + 1))))


def hosking_as_written(e: np.ndarray, lags: int, rho=None) -> float:
    """Hosking's statistic by its trace formula, explicit sums and inverses; with ``rho``
    the lag-j autocovariance measured from the null's, ``Ĉ_j − ((n − j) / n) ρ_j Ĉ_0``."""
    n = e.shape[0]
    c = e - e.mean(axis=0)
    C0 = c.T @ c / n
    C0inv = np.linalg.inv(C0)
    rho = np.zeros(lags) if rho is None else rho
    total = 0.0
    for j in range(1, lags + 1):
        Cj = sum(np.outer(c[k], c[k - j]) for k in range(j, n)) / n
        Cj = Cj - (n - j) / n * rho[j - 1] * C0
        total += np.trace(Cj.T @ C0inv @ Cj @ C0inv) / (n - j)
    return float(n**2 * total)


def test_univariate_portmanteau_is_ljung_box_times_n_over_n_plus_2():
    x = np.random.default_rng(5).normal(size=(300, 1))
    result = portmanteau_test(x, lags=12)
    n = 300
    assert result.statistic == pytest.approx(ljung_box(x[:, 0], 12) * n / (n + 2), rel=1e-10)
    assert result.dof == 12
    assert result.p_value == pytest.approx(scipy.stats.chi2.sf(result.statistic, 12), rel=1e-12)


def test_multivariate_portmanteau_matches_the_trace_formula_and_is_invariant():
    rng = np.random.default_rng(6)
    e = rng.normal(size=(200, 3)) @ [[1.0, 0.4, 0.0], [0.0, 2.0, 0.3], [0.0, 0.0, 0.1]]
    e[1:] += 0.2 * e[:-1]
    result = portmanteau_test(e, lags=5)
    assert result.statistic == pytest.approx(hosking_as_written(e, 5), rel=1e-10)
    assert result.dof == 9 * 5
    basis = rng.normal(size=(3, 3))
    assert portmanteau_test(e @ basis.T, lags=5).statistic == pytest.approx(
        result.statistic, rel=1e-9
    )


def test_nis_matches_the_direct_sum_and_chi_square_band():
    rng = np.random.default_rng(7)
    S = np.array([[2.0, 0.5], [0.5, 1.0]])
    e = rng.multivariate_normal([0.0, 0.0], S, size=400)
    result = nis_test(e, S)
    direct = np.mean([x @ np.linalg.inv(S) @ x for x in e])
    assert result.statistic == pytest.approx(direct, rel=1e-12)
    assert result.dof == 800
    assert result.lower == pytest.approx(scipy.stats.chi2.ppf(0.025, 800) / 400, rel=1e-12)
    assert result.upper == pytest.approx(scipy.stats.chi2.ppf(0.975, 800) / 400, rel=1e-12)
    # one covariance per sample gives the same with S repeated
    repeated = nis_test(e, np.broadcast_to(S, (400, 2, 2)))
    assert repeated.statistic == pytest.approx(result.statistic, rel=1e-12)
    assert result.to_dict()["band"] == [result.lower, result.upper]


@pytest.mark.slow
def test_white_gaussian_innovations_pass_at_the_nominal_rate():
    # 300 records: the false-alarm rate of each test near alpha = 0.05 (3 sigma of a
    # binomial proportion: 0.013 .. 0.087), and the statistics chi-square distributed
    rng = np.random.default_rng(8)
    S = np.diag([1.0, 4.0])
    nis, port = [], []
    for _ in range(300):
        e = rng.normal(size=(500, 2)) * np.sqrt(np.diag(S))
        nis.append(nis_test(e, S))
        port.append(portmanteau_test(e, lags=10))
    for results in (nis, port):
        rate = np.mean([not r.passed for r in results])
        assert 0.013 < rate < 0.087, rate
    assert scipy.stats.kstest([r.statistic * 500 for r in nis], "chi2", args=(1000,)).pvalue > 1e-3
    assert scipy.stats.kstest([r.statistic for r in port], "chi2", args=(40,)).pvalue > 1e-3


def test_coloured_innovations_fail_the_portmanteau_but_not_nis():
    # AR(1), coefficient 0.3, scaled to unit variance: the size is right, the colour is not
    rng = np.random.default_rng(9)
    a = 0.3
    x = scipy.signal.lfilter([np.sqrt(1 - a**2)], [1.0, -a], rng.normal(size=(5000, 2)), axis=0)
    assert not portmanteau_test(x).passed
    assert portmanteau_test(x).p_value < 1e-10
    assert nis_test(x[100:], np.eye(2)).passed


def test_a_kalman_filter_on_its_own_model_passes_both_tests():
    # hcobs's filter reports the prior innovation covariance per step (a CovarianceSequence)
    A, C, Q, R = [[0.95, 0.1], [0.0, 0.9]], [[1.0, 0.0]], np.diag([0.01, 0.04]), [[0.25]]
    rng = np.random.default_rng(13)
    x, y = np.zeros(2), []
    for w, v in zip(rng.multivariate_normal([0.0, 0.0], Q, size=3000), rng.normal(0, 0.5, 3000)):
        y.append(np.array(C) @ x + v)
        x = np.array(A) @ x + w
    filtered = kalman_filter(A, C, Q, R, np.array(y), P0=np.eye(2))
    assert nis_test(filtered.innovation, filtered.innovation_covariance).passed
    assert portmanteau_test(filtered.innovation).passed


def test_nis_fails_when_the_covariance_is_wrong():
    e = np.random.default_rng(10).normal(size=(2000, 1))
    assert not nis_test(e, [[2.0]]).passed
    assert not nis_test(e, [[0.5]]).passed


def test_bad_inputs_give_one_line_errors():
    e = np.random.default_rng(11).normal(size=(100, 2))
    one_line_error(lambda: nis_test(e, np.eye(3)), "S", "shape")
    one_line_error(lambda: nis_test(e, -np.eye(2)), "S", "positive definite")
    one_line_error(lambda: nis_test(e, [[1.0, 0.2], [0.0, 1.0]]), "S", "symmetric")
    one_line_error(lambda: nis_test(e, np.eye(2), alpha=1.5), "alpha")
    bad = e.copy()
    bad[3, 1] = np.inf
    one_line_error(lambda: nis_test(bad, np.eye(2)), "innovations", "non-finite")
    one_line_error(lambda: portmanteau_test(bad), "innovations", "non-finite")
    one_line_error(lambda: portmanteau_test(e, lags=30), "lags", "1..24")
    one_line_error(lambda: portmanteau_test(e, lags=0), "lags")
    one_line_error(lambda: portmanteau_test(np.ones((100, 1))), "innovations", "singular")
    one_line_error(lambda: portmanteau_test(e[:, 0]), "innovations", "dimension")
    one_line_error(
        lambda: portmanteau_test(e, lags=3, null_autocorrelation=[0.0, 0.0]),
        "null_autocorrelation",
        "shape",
    )
    one_line_error(
        lambda: portmanteau_test(e, lags=2, null_autocorrelation=[0.5, 0.0]),
        "null_autocorrelation",
        "small",
    )
    one_line_error(lambda: highpass_autocorrelation(0, sample_rate_hz=100.0), "lags")


def test_nis_band_widened_by_an_estimated_covariance():
    # reference: the χ² band (scipy.stats.chi2) and the normal quantile (scipy.stats.norm)
    rng = np.random.default_rng(11)
    e = rng.normal(size=(1000, 2)) * 1.03
    known = nis_test(e, np.eye(2))
    widened = nis_test(e, np.eye(2), statistic_std=0.05)
    z = scipy.stats.norm.isf(0.025)
    assert widened.statistic == known.statistic and widened.statistic_std == 0.05
    assert widened.chi2_band == (known.lower, known.upper) == known.chi2_band
    assert widened.lower == pytest.approx(2 - np.hypot(2 - known.lower, z * 0.05), rel=1e-12)
    assert widened.upper == pytest.approx(2 + np.hypot(known.upper - 2, z * 0.05), rel=1e-12)
    scale = np.sqrt(2 * 2 / 1000 + 0.05**2)
    expected = 2 * scipy.stats.norm.sf(abs(widened.statistic - 2) / scale)
    assert widened.p_value == pytest.approx(expected, rel=1e-12)
    # 3 % too large a noise: outside the known band, inside the widened one
    assert not known.passed and widened.passed
    assert widened.to_dict()["statistic_std"] == 0.05


@pytest.mark.parametrize("bad", [-0.1, float("nan"), True, "0.1"])
def test_nis_statistic_std_must_be_a_non_negative_number(bad):
    from hcobs._validation import InputError

    with pytest.raises(InputError, match="statistic_std"):
        nis_test(np.ones((10, 1)), np.eye(1), statistic_std=bad)


def test_highpass_autocorrelation_is_the_wiener_khinchin_integral_of_the_filter():
    # reference: ρ_j = ∫ |H(e^{iω})|⁴ cos(ω j) dω / ∫ |H|⁴ dω over the circle, H the
    # Butterworth design of the preparation (order 2, 0.15 Hz at 100 Hz) from
    # scipy.signal, applied forwards and backwards (|H|² twice); the rectangle rule on
    # 2¹⁸ points of the whole circle (periodic: converges geometrically)
    sos = scipy.signal.butter(2, 0.15, btype="highpass", fs=100.0, output="sos")
    omega, H = scipy.signal.sosfreqz(sos, worN=2**18, whole=True)
    power = np.abs(H) ** 4
    expected = [np.sum(power * np.cos(omega * j)) / np.sum(power) for j in range(1, 13)]
    rho = highpass_autocorrelation(12, sample_rate_hz=100.0, highpass_hz=0.15)
    assert rho == pytest.approx(expected, abs=1e-10)
    assert -0.0043 < rho.min() <= rho.max() < -0.0041  # about the 0.4 % the high-pass removes


def test_portmanteau_against_a_null_matches_the_trace_formula():
    rng = np.random.default_rng(21)
    e = rng.normal(size=(200, 2)) @ [[1.0, 0.3], [0.0, 0.5]]
    rho = np.array([-0.02, 0.01, -0.005, 0.0, 0.03])
    result = portmanteau_test(e, lags=5, null_autocorrelation=rho)
    assert result.statistic == pytest.approx(hosking_as_written(e, 5, rho), rel=1e-10)
    assert result.dof == 4 * 5
    assert result.to_dict()["null_autocorrelation"] == pytest.approx(rho)
    assert portmanteau_test(e, lags=5).to_dict()["null_autocorrelation"] == []


@pytest.mark.slow
def test_high_passed_white_noise_fails_the_white_null_and_passes_the_high_pass_null():
    # HP(white), the innovations of a right model on high-passed channels: 300 records of
    # the size tune_noise tests (28 666 samples, 2 channels, 10 lags). The white null's
    # noncentrality n p Σ ρ_j² ≈ 10 makes it reject ≈ 28 % (scipy.stats.ncx2); against
    # the high-pass's null the rate is the nominal 5 % (3 binomial sigma: 1.2 .. 8.8 %)
    from hcobs.signals.preparation import highpass

    rng = np.random.default_rng(22)
    n, lags = 28666, 10
    rho = highpass_autocorrelation(lags, sample_rate_hz=100.0, highpass_hz=0.15)
    expected = scipy.stats.ncx2.sf(scipy.stats.chi2.isf(0.05, 40), 40, n * 2 * np.sum(rho**2))
    white, nulled = [], []
    for _ in range(300):
        e = highpass(rng.normal(size=(n + 2000, 2)), sample_rate_hz=100.0)[1000:-1000]
        white.append(not portmanteau_test(e, lags).passed)
        nulled.append(portmanteau_test(e, lags, null_autocorrelation=rho))
    assert 0.25 < expected < 0.31
    assert abs(np.mean(white) - expected) < 3 * np.sqrt(expected * (1 - expected) / 300)
    assert 0.012 < np.mean([not r.passed for r in nulled]) < 0.088
    statistics = [r.statistic for r in nulled]
    assert scipy.stats.kstest(statistics, "chi2", args=(40,)).pvalue > 1e-3


def test_a_predictor_on_high_passed_data_of_its_own_model_has_the_high_pass_colour():
    # the predictor is linear and time-invariant, so its innovations on high-passed data
    # are its white innovations high-passed: every lag 1..10 autocorrelation ≈ ρ_j ≈ −0.0042
    # (reference: highpass_autocorrelation, checked above against scipy's design); the
    # mean of 10 lags over 400 000 samples has a sampling spread ≈ 0.0016 / sqrt(10)
    from hcobs.estimation.kalman import steady_state
    from hcobs.signals.preparation import highpass

    A, C, Q, R = np.array([[0.95, 0.1], [0.0, 0.9]]), np.array([[1.0, 0.0]]), 0.02, 0.25
    rng = np.random.default_rng(23)
    n = 400_000
    w = rng.normal(size=n) * np.sqrt(Q)
    # x1[k] = 0.1 x2[k − 1] + 0.95 x1[k − 1], x2[k] = 0.9 x2[k − 1] + w[k − 1]
    x1 = scipy.signal.lfilter([0.0, 0.0, 0.1], np.poly(A), w)
    y = highpass(x1 + rng.normal(size=n) * np.sqrt(R), sample_rate_hz=100.0)
    L = steady_state(A, C, np.diag([0.0, Q]), [[R]]).predictor_gain
    # the steady-state predictor as a transfer function from y to e: 1 − C (zI − A + LC)⁻¹ L
    num, den = scipy.signal.ss2tf(A - L @ C, L, -C, [[1.0]])
    e = scipy.signal.lfilter(num[0], den, y)[2000:-2000]
    c = e - e.mean()
    r = np.array([c[j:] @ c[:-j] for j in range(1, 11)]) / (c @ c)
    rho = highpass_autocorrelation(10, sample_rate_hz=100.0)
    assert abs(r.mean() - rho.mean()) < 0.0015  # 3 sampling sigma
    assert abs(r.mean()) > 0.0025  # and not white: 8 sigma from zero
    assert portmanteau_test(e[:, None], 10, null_autocorrelation=rho).passed
