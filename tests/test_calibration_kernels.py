"""The fast paths of the calibration against the plain forms they replace (issue 14).

References: the coupling pattern of Eq. 1 (:func:`hcobs.vehicles.halfcar.coupling_matrix`),
the integer weighted sum of the mutation bits, :meth:`Hump.energy` of the half-sine, the
plain ``numpy.linalg.solve`` of the 4x4 system (:func:`frequency_response_matrix`), and
the spectra of one individual at a time (rows must not depend on their neighbours, or the
GA runs stepped together would differ from the runs alone).
"""

from __future__ import annotations

import importlib
import math

import numpy as np
import pytest

from hcobs.calibration import Hump, ObjectiveOptions, measure_record, model_spectra
from hcobs.calibration.response import frequency_response_matrix, lever_arms
from hcobs.calibration.search import _bits_to_integers
from hcobs.simulation.hump import simulate_hump_drive
from hcobs.vehicles import preset
from hcobs.vehicles.halfcar import coupling_matrix

# the package exports a function of the same name as the module
objective_module = importlib.import_module("hcobs.calibration.objective")
V10 = 10 / 3.6


def unknowns(car, speed_mps=V10):
    names = ("kf", "kr", "cf", "cr", "ktf", "ktr", "Lf", "mH", "mf", "Iz")
    return np.array([[*(getattr(car, n) for n in names), speed_mps]])


def kw(car, location_m=1.8):
    return {"total_mass_kg": car.total_mass, "wheelbase_m": car.L, "location_m": location_m}


@pytest.fixture(scope="module")
def measured():
    return measure_record(simulate_hump_drive(preset("table3"), seed=2).recording)


def population(car, count, rng):
    """``count`` individuals around ``car``: every unknown scaled by 0.7-1.3."""
    return unknowns(car) * rng.uniform(0.7, 1.3, size=(count, 11))


def test_lever_arms_are_the_coupling_patterns_entries_bit_for_bit():
    rng = np.random.default_rng(0)
    Lf = rng.uniform(0.5, 2.5, size=(50, 1))
    Lr = 2.87 - Lf
    front = coupling_matrix(Lf, Lr, 1.0, 0.0, 0.0, 0.0)
    rear = coupling_matrix(Lf, Lr, 0.0, 1.0, 0.0, 0.0)
    expected = (front[..., 0, 1], rear[..., 0, 1], front[..., 1, 1], rear[..., 1, 1])
    for got, want in zip(lever_arms(Lf, Lr), expected):
        assert got.shape == want.shape
        np.testing.assert_array_equal(got, want)


@pytest.mark.parametrize("bits", [2, 7, 8, 9, 20, 30])
def test_packed_mutation_bits_are_the_weighted_sum_of_the_bits(bits):
    flags = np.random.default_rng(bits).random((40, 11, bits)) < 0.3
    weights = np.int64(1) << np.arange(bits, dtype=np.int64)
    np.testing.assert_array_equal(_bits_to_integers(flags), flags.astype(np.int64) @ weights)


def test_spectra_of_a_row_do_not_depend_on_the_rows_evaluated_with_it(measured, monkeypatch):
    """One individual per block, and the population in blocks of the default size: equal
    bit for bit (what makes run_gas equal to the runs one after the other)."""
    car = preset("table3")
    params = population(car, 61, np.random.default_rng(1))
    together = model_spectra(params, measured, **kw(car), hump=Hump())
    monkeypatch.setattr(objective_module, "_BLOCK_POINTS", 1)
    alone = model_spectra(params, measured, **kw(car), hump=Hump())
    for a, b in zip(together, alone):
        np.testing.assert_array_equal(a, b)


def test_half_sine_weight_equals_the_hump_energy_over_v2_delta2(measured):
    """The one-fraction weight against Hump.energy(w/V) / (V^2 |Delta|^2) (the general path,
    the one other shapes take), over a population: to 1e-12 of each row's largest value."""
    car = preset("table3")
    params = population(car, 30, np.random.default_rng(2))
    c = {"V": params[:, -1:]}
    lattice = objective_module._lattice(
        1,
        measured.frequency_hz.size,
        measured.n_fft,
        1,
        2 * np.pi * measured.sample_rate_hz / measured.n_fft,
    )
    delta = np.random.default_rng(3).uniform(0.5, 2.0, size=(30, lattice.w.size))
    hump = Hump()
    weight, scale = objective_module._half_sine_weight(hump, c["V"], delta, lattice)
    expected = hump.energy(lattice.w / c["V"]) / ((c["V"] * c["V"]) * delta)
    got = weight * scale
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12 * expected.max())


def test_a_speed_with_the_hump_resonance_on_a_bin_takes_the_limit(measured):
    """V such that pV (p = pi / length) is exactly a bin's angular frequency: 0/0 there in the
    fraction; the spectra stay finite and equal the plain 4x4 solve (alias_terms 0)."""
    car = preset("table3")
    m = measure_record(
        simulate_hump_drive(car, seed=2).recording, options=ObjectiveOptions(alias_terms=0)
    )
    hump = Hump()
    bin_radps = 2 * np.pi * m.frequency_hz[60]
    speed = bin_radps / (math.pi / hump.length_m)
    sa, sg = model_spectra(unknowns(car, speed), m, **kw(car), hump=hump)
    acc, gyro = frequency_response_matrix(
        car, m.frequency_hz, speed_mps=speed, location_m=1.8, hump=hump
    )
    assert np.all(np.isfinite(sa)) and np.all(np.isfinite(sg))
    for model, plain in ((sa[0], np.abs(acc) ** 2), (sg[0], np.abs(gyro) ** 2)):
        # the resonance bin itself to 1e-9; the hump's zeros (3pV lies on a bin too: ~1e-33
        # against a peak of ~1e-1) to 1e-12 of the largest value
        np.testing.assert_allclose(model[60], plain[60], rtol=1e-9)
        np.testing.assert_allclose(model, plain, rtol=1e-9, atol=1e-12 * plain.max())


def test_other_hump_shapes_equal_the_plain_solve(measured):
    """The trapezoid through Hump.energy: spectra equal the 4x4 solve summed over the images."""
    car = preset("table6")
    hump = Hump(shape="trapezoid")
    sa, sg = model_spectra(unknowns(car, 3.5), measured, **kw(car), hump=hump)
    ea, eg = np.zeros_like(measured.frequency_hz), np.zeros_like(measured.frequency_hz)
    for image in (-1, 0, 1):
        f = measured.frequency_hz - image * measured.sample_rate_hz
        a, g = frequency_response_matrix(car, f, speed_mps=3.5, location_m=1.8, hump=hump)
        ea, eg = ea + np.abs(a) ** 2, eg + np.abs(g) ** 2
    np.testing.assert_allclose(sa[0], ea, rtol=1e-9)
    np.testing.assert_allclose(sg[0], eg, rtol=1e-9)


def _frequencies_verdict(params, screening):
    """The screening as it was: the eigenvalues (natural_frequencies) against the bands."""
    from hcobs.calibration.screening import _feasible_by_frequencies

    return _feasible_by_frequencies(
        params, total_mass_kg=1098.0, wheelbase_m=2.87, screening=screening
    )


def test_inertia_screening_equals_the_eigenvalues_over_and_beyond_the_box():
    """The closed-form inertia count against numpy.linalg.eigvalsh's natural frequencies:
    the same verdict for 100 000 individuals of the Table 4 box and of a box twice as wide,
    and for narrower bands."""
    from hcobs.calibration import Screening, feasible, search_space

    space = search_space(preset("table3"), total_mass_kg=1098, location_m=1.8)
    rng = np.random.default_rng(7)
    boxes = (rng.random((50_000, 11)), rng.uniform(-0.5, 1.5, (50_000, 11)))
    for screening in (Screening(), Screening(low_max_hz=1.3, high_range_hz=(8.0, 11.0))):
        for u in boxes:
            params = np.abs(space.to_physical(u))
            got = feasible(params, total_mass_kg=1098.0, wheelbase_m=2.87, screening=screening)
            np.testing.assert_array_equal(got, _frequencies_verdict(params, screening))
            assert 0 < np.count_nonzero(got) < got.size  # both verdicts occur


def test_individuals_at_a_band_edge_get_the_eigenvalues_verdict():
    """Individuals scaled so that a natural frequency sits on a band edge (to rounding): the
    inertia count is unsure there and the eigenvalues decide, as before."""
    from hcobs.calibration import Screening, feasible, natural_frequencies

    car = preset("table3")
    base = unknowns(car, 3.0)
    f = natural_frequencies(base, total_mass_kg=1098.0, wheelbase_m=2.87)[0]
    rows = []
    for index, edge in ((1, 2.0), (2, 5.0), (3, 15.0)):
        # the stiffnesses and the tyres scale every natural frequency alike: squared ratio
        factor = (edge / f[index]) ** 2
        for nudge in (1 - 1e-15, 1.0, 1 + 1e-15):
            p = base.copy()
            p[0, [0, 1, 4, 5]] *= factor * nudge
            p[0, 2:4] *= math.sqrt(factor * nudge)
            rows.append(p[0])
    params = np.array(rows)
    got = feasible(params, total_mass_kg=1098.0, wheelbase_m=2.87)
    np.testing.assert_array_equal(got, _frequencies_verdict(params, Screening()))
