"""Tests of hcobs.lti.foh: the exact first-order-hold simulation of a continuous LTI system.

Reference values: the closed-form step response of a damped oscillator; the lifted
recursion run as a plain Python loop (``recursion="loop"``) for the modal and Schur
forms of :class:`hcobs.lti.iir.LinearRecursion`; ``scipy.signal.lsim`` (linear
interpolation of the input, an independent integrator) for a ramp-and-sine input.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hcobs import InputError
from hcobs.lti.foh import MAX_SUBSTEPS, auto_substeps, simulate_foh
from hcobs.models.statespace import plant
from hcobs.roads import Profile, generate_iso8608
from hcobs.simulation.drive import simulate_drive

LOCATION = 1.8


@pytest.fixture(scope="module")
def road60():
    return generate_iso8608(length_m=60.0, dx_m=0.05, road_class="C", seed=3).profile


def _plant_inputs(car, road, speed_mps, n_steps, substeps, dt=0.01):
    """The drive's plant inputs [yf, yr] on the internal grid (as simulate_drive reads them)."""
    s = speed_mps * np.arange((n_steps - 1) * substeps + 1) * (dt / substeps)
    xp, yp = road.distance_m, road.elevation_m
    return np.column_stack((np.interp(s + car.L, xp, yp), np.interp(s, xp, yp)))


def test_modal_recursion_equals_the_loop(table3, road60):
    # Same lifted recursion, evaluated two ways: modal lfilter and a plain loop.
    sys = plant(table3, "acc,gyro", location_m=LOCATION)
    d = simulate_drive(table3, road60, speed_mps=20.0, substeps=4, duration_s=2.0)
    u = _plant_inputs(table3, road60, 20.0, d.n_steps, 4)
    x0 = d.states[0]
    modal = simulate_foh(sys, u, dt_s=0.01, substeps=4, initial_state=x0, recursion="modal")
    loop = simulate_foh(sys, u, dt_s=0.01, substeps=4, initial_state=x0, recursion="loop")
    assert (modal.recursion, loop.recursion) == ("modal", "loop")
    np.testing.assert_allclose(
        modal.states, loop.states, rtol=0, atol=1e-12 * np.abs(loop.states).max()
    )
    # and simulate_drive used the same machinery on the same input
    np.testing.assert_allclose(
        modal.outputs[:, 0], d.acc_mps2, rtol=0, atol=1e-9 * np.abs(d.acc_mps2).max()
    )


def test_schur_recursion_equals_the_loop(table3, road60):
    # The engine's fallback form, forced on a well-conditioned plant, against the same loop.
    sys = plant(table3, "acc,gyro,disp,angle", location_m=LOCATION)
    u = _plant_inputs(table3, road60, 15.0, 301, 5)
    x0 = np.linspace(-1e-3, 1e-3, 8)
    schur = simulate_foh(sys, u, dt_s=0.01, substeps=5, initial_state=x0, recursion="schur")
    loop = simulate_foh(sys, u, dt_s=0.01, substeps=5, initial_state=x0, recursion="loop")
    assert schur.recursion == "schur"
    np.testing.assert_allclose(
        schur.outputs, loop.outputs, rtol=0, atol=1e-12 * np.abs(loop.outputs).max()
    )


def test_simulate_foh_matches_the_closed_form_of_a_damped_oscillator():
    # Closed form: x'' + 2 z w x' + w^2 x = w^2 u with u = 1 (step) from rest:
    # x = 1 - e^{-z w t} (cos(wd t) + z w / wd sin(wd t)).
    import control

    w, z = 2 * np.pi * 3.0, 0.1
    sys = control.ss([[0, 1], [-(w**2), -2 * z * w]], [[0], [w**2]], [[1, 0]], [[0]])
    res = simulate_foh(sys, np.ones(1001), dt_s=0.01, substeps=10)
    t = np.arange(101) * 0.01
    wd = w * math.sqrt(1 - z**2)
    exact = 1 - np.exp(-z * w * t) * (np.cos(wd * t) + z * w / wd * np.sin(wd * t))
    np.testing.assert_allclose(res.outputs[:, 0], exact, rtol=0, atol=1e-12)


def test_piecewise_linear_input_agrees_with_scipy_lsim():
    # scipy.signal.lsim also holds its input linear between samples (interp=True, its default):
    # on the internal grid both integrate the same piecewise-linear input exactly.
    import control
    from scipy.signal import lsim

    w, z = 2 * np.pi * 1.5, 0.3
    A = [[0.0, 1.0], [-(w**2), -2 * z * w]]
    sys = control.ss(A, [[0.0], [w**2]], [[1.0, 0.0]], [[0.0]])
    t_fine = np.arange(201 * 8 + 1 - 8) * (0.01 / 8)
    u = 0.3 * t_fine + 0.05 * np.sin(2 * np.pi * 7.0 * t_fine)
    res = simulate_foh(sys, u, dt_s=0.01, substeps=8, initial_state=[0.01, 0.0])
    _, y, _ = lsim((A, [[0.0], [w**2]], [[1.0, 0.0]], [[0.0]]), u, t_fine, X0=[0.01, 0.0])
    np.testing.assert_allclose(res.outputs[:, 0], y[::8], rtol=0, atol=1e-10)


def test_substeps_are_checked_and_chosen_from_the_profile_spacing():
    import control

    sys = control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]])
    for bad in (0, 2.5, True, MAX_SUBSTEPS + 1):
        with pytest.raises(InputError, match="substeps must be"):
            simulate_foh(sys, np.zeros(11), dt_s=0.01, substeps=bad)
    with pytest.raises(InputError, match="inputs must have shape"):
        simulate_foh(sys, np.zeros(12), dt_s=0.01, substeps=10)
    with pytest.raises(InputError, match="recursion must be one of"):
        simulate_foh(sys, np.zeros(11), dt_s=0.01, substeps=10, recursion="fast")
    # ceil(V dt / dx): 30 m/s x 0.01 s over 1 mm is 300 internal steps; over 5 cm the minimum 20
    fine = Profile.from_uniform(np.zeros(11), dx_m=0.001)
    assert auto_substeps(fine, 30.0, 0.01) == 300
    assert auto_substeps(Profile.from_uniform(np.zeros(11), dx_m=0.05), 30.0, 0.01) == 20
    assert auto_substeps(Profile.from_uniform(np.zeros(11), dx_m=1e-6), 30.0, 0.01) == MAX_SUBSTEPS
