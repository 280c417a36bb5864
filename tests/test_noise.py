"""Tests of hcobs.estimation.noise.

References: the closed-form discrete covariance of a white-noise-driven double
integrator ``q [[dt³/3, dt²/2], [dt²/2, dt]]`` (e.g. Bar-Shalom, Li & Kirubarajan,
*Estimation with Applications to Tracking*, 2001, §6.2); direct quadrature of
``∫ expm(Aτ) Qc expm(Aτ)ᵀ dτ`` (scipy.integrate.quad_vec); the ISO 8608 PSD
integrated numerically into a structure function; the ISO road generator of
:mod:`hcobs.roads.iso8608` (another module, written independently).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.integrate
import scipy.linalg

from hcobs import InputError
from hcobs.estimation.noise import (
    iso8608_rate_intensity,
    measurement_covariance,
    measurement_covariance_from_percent,
    process_covariance,
    profile_noise,
    van_loan,
)


def test_van_loan_double_integrator_closed_form():
    q, dt = 0.7, 0.01
    d = van_loan([[0.0, 1.0], [0.0, 0.0]], [[q]], dt, noise_input=[[0.0], [1.0]])
    expected = q * np.array([[dt**3 / 3, dt**2 / 2], [dt**2 / 2, dt]])
    assert np.allclose(d.process_covariance, expected, rtol=1e-12, atol=0)
    assert np.allclose(d.transition_matrix, [[1.0, dt], [0.0, 1.0]], rtol=1e-14)


def test_van_loan_matches_quadrature_on_a_random_system():
    rng = np.random.default_rng(0)
    A = rng.normal(size=(4, 4)) - 2 * np.eye(4)
    G = rng.normal(size=(4, 2))
    Qc = np.array([[2.0, 0.3], [0.3, 0.5]])
    dt = 0.05
    d = van_loan(A, Qc, dt, noise_input=G)

    def integrand(tau):
        E = scipy.linalg.expm(A * tau)
        return E @ G @ Qc @ G.T @ E.T

    ref, _ = scipy.integrate.quad_vec(integrand, 0.0, dt, epsabs=1e-15, epsrel=1e-12)
    assert np.max(np.abs(d.process_covariance - ref)) < 1e-12 * np.max(np.abs(ref)) + 1e-15
    assert np.allclose(d.transition_matrix, scipy.linalg.expm(A * dt))


def test_iso_rate_intensity_equals_the_structure_function_of_the_iso_psd():
    """Reference: E[(h(x+Δx) − h(x))²] = 2 ∫ (1 − cos 2πnΔx) Gd(n) dn, by quadrature."""
    gd, V, dt = 256e-6, 30 / 3.6, 0.01
    dx = V * dt
    n0 = 0.1

    a = 2 * np.pi * dx
    c = 2 * gd * n0**2

    def integrand(n):
        return c * (1 - np.cos(a * n)) / n**2

    head = scipy.integrate.quad(integrand, 0, 50, limit=2000, epsabs=0, epsrel=1e-12)[0]
    # tail: ∫ 1/n² = 1/50 exactly, and the oscillatory part with QUADPACK's Fourier rule
    tail = c * (
        1 / 50 - scipy.integrate.quad(lambda n: 1 / n**2, 50, np.inf, weight="cos", wvar=a)[0]
    )
    ref = head + tail
    q = iso8608_rate_intensity(V, gd_n0_m3=gd)
    assert q * dt == pytest.approx(ref, rel=1e-8)
    assert iso8608_rate_intensity(V, road_class="C") == pytest.approx(q, rel=1e-14)


def test_iso_rate_intensity_against_a_generated_iso_road():
    """Reference: hcobs.roads.iso8608.generate_iso8608; increment variance at lag V·dt over 2 km."""
    from hcobs.roads.iso8608 import generate_iso8608

    road = generate_iso8608(length_m=2000.0, dx_m=0.05, road_class="C", seed=3)
    h = road.profile.elevation_m
    V = 5.0  # m/s: one sample interval of 0.01 s is one 0.05 m road step
    inc = h[1:] - h[:-1]
    q = iso8608_rate_intensity(V, road_class="C")
    # the generated road is band-limited to 10 cycle/m, which lowers the increment
    # variance at a 0.05 m lag by 1 - (2/π²)·∫... ≈ 19 %; compare to the same band
    n = np.linspace(1 / 2000, 10.0, 200001)
    band = np.trapezoid(2 * (1 - np.cos(2 * np.pi * n * 0.05)) * 256e-6 * (n / 0.1) ** -2, n)
    assert inc.var() == pytest.approx(band, rel=0.05)
    assert band < q * 0.01 < 1.3 * band


@pytest.mark.parametrize("model", ["mixed", "double-integrator", "random-walk"])
def test_profile_noise_psd_matches_iso_where_documented(model):
    """Reference: ISO temporal PSD 2 q_w/(2πf)² against the model PSD (closed forms)."""
    V, dt = 30 / 3.6, 0.01
    s = profile_noise(V, dt, road_class="C", model=model)
    q_w = s.iso_intensity
    f = np.array([0.15, 0.3, 1.0, 2.7386, 10.0, 50.0])
    w = 2 * np.pi * f
    iso = 2 * q_w / w**2
    mdl = 2 * s.position_intensity / w**2 + 2 * s.rate_intensity / w**4
    ratio_db = 10 * np.log10(mdl / iso)
    if model == "mixed":
        assert ratio_db[0] == pytest.approx(10 * np.log10(2), abs=1e-9)  # +3 dB at f_low
        assert np.all(ratio_db[1:] < 1.0) and ratio_db[-1] < 1e-4
    elif model == "double-integrator":
        assert s.match_frequency_hz == pytest.approx(np.sqrt(0.15 * 50.0))
        assert ratio_db[3] == pytest.approx(0.0, abs=1e-3)
        assert ratio_db[0] == pytest.approx(-ratio_db[-1], abs=1e-9)  # log-symmetric
    else:
        assert np.allclose(ratio_db, 0.0, atol=1e-12)


def test_profile_noise_covariance_is_van_loan_and_simulates_the_iso_increments():
    """Reference: van_loan on [y, ẏ]; and a simulated track's increment variance = q_w dt."""
    V, dt = 30 / 3.6, 0.01
    s = profile_noise(V, dt, road_class="C")
    d = van_loan([[0.0, 1.0], [0.0, 0.0]], np.diag([s.position_intensity, s.rate_intensity]), dt)
    assert np.allclose(s.covariance[:2, :2], d.process_covariance, rtol=1e-10, atol=0)
    assert np.allclose(s.covariance[2:, 2:], s.covariance[:2, :2])
    assert np.all(s.covariance[:2, 2:] == 0)
    # simulate 10⁶ steps of one track: y increments over one step (rate part is tiny)
    rng = np.random.default_rng(1)
    L = np.linalg.cholesky(s.covariance[:2, :2])
    w = rng.normal(size=(1_000_000, 2)) @ L.T
    assert w[:, 0].var() == pytest.approx(s.iso_intensity * dt, rel=0.01)


def test_measurement_covariances():
    R = measurement_covariance([0.05, 0.002, 1e-4, 2e-5], channels=["acc", "gyro", "disp", "angle"])
    assert np.allclose(np.diag(R), [0.0025, 4e-6, 1e-8, 4e-10])
    rng = np.random.default_rng(0)
    X = rng.normal(size=(10000, 2)) * [2.0, 0.1]
    Rp = measurement_covariance_from_percent(X, 10)
    assert np.allclose(np.sqrt(np.diag(Rp)), 0.1 * X.std(axis=0))
    with pytest.raises(InputError, match="noise_std of channel gyro must be positive"):
        measurement_covariance([0.05, 0.0], channels=["acc", "gyro"])
    with pytest.raises(InputError, match="constant channel 1"):
        measurement_covariance_from_percent(np.column_stack([X[:, 0], np.ones(10000)]), 10)


def test_process_covariance_and_errors():
    P = process_covariance(np.eye(8), 2 * np.eye(4))
    assert P.shape == (12, 12) and P[11, 11] == 2
    with pytest.raises(InputError, match="S must be positive semi-definite"):
        process_covariance(np.eye(8), -np.eye(4))
    with pytest.raises(InputError, match="exactly one of road_class"):
        profile_noise(8.0, 0.01)
    with pytest.raises(InputError, match="exactly one of road_class"):
        profile_noise(8.0, 0.01, road_class="C", gd_n0_m3=1e-4)
    with pytest.raises(InputError, match="model must be one of"):
        profile_noise(8.0, 0.01, road_class="C", model="ou")


def test_mixed_profile_noise_gives_a_stabilising_riccati_solution_random_walk_does_not():
    """The documented consequence of each model for the 12-state structure (a 2-state track)."""
    from hcobs.estimation.kalman import steady_state

    A = np.array([[1.0, 0.01], [0.0, 1.0]])
    C = np.array([[1.0, 0.0]])
    for model, ok in [("mixed", True), ("double-integrator", True), ("random-walk", False)]:
        S = profile_noise(8.0, 0.01, road_class="C", model=model).covariance[:2, :2]
        if ok:
            assert steady_state(A, C, S, [[1e-6]]).gain.shape == (2, 1)
        else:
            with pytest.raises(InputError, match="no stabilising"):
                steady_state(A, C, S, [[1e-6]])
