"""Tests of hcobs.sensitivity: Eq. 58 cascades against finite differences, the paper's findings.

Reference values: central finite differences of the responses of the simulator
(:func:`hcobs.simulation.hump.simulate_hump_drive`, an independent path through
:func:`hcobs.models.statespace.plant`) and of python-control frequency responses of the perturbed
plant; the exact polynomial dependence of M, C, K, P on the parameters; the scale
invariance of Eq. 1; the paper's section 3.3 findings in a measurable form (the
rear/front tyre ratios 6.1, 3.3, 1.3, measured with independent finite differences).
"""

from __future__ import annotations

import control
import numpy as np
import pytest

from hcobs._validation import InputError
from hcobs.models.statespace import first_order, plant
from hcobs.sensitivity import (
    PAPER_LOCATIONS_M,
    SENSITIVITY_PARAMETERS,
    frequency_sensitivity,
    hump_inputs,
    hump_sensitivity,
    identifiability,
    matrix_derivatives,
    sensitivity_system,
)
from hcobs.simulation.hump import simulate_hump_drive
from hcobs.vehicles import preset

from .conftest import scale_model_car, truck

V10 = 10 / 3.6
#: Finite-difference tolerance: max |FD - S| / max |S| over the drive, at a relative step
#: of 1e-4 (measured 6e-8; the O(step^2) truncation error, 6e-6 at a step of 1e-3).
FD_RTOL = 1e-6
FD_STEP = 1e-4


@pytest.fixture(scope="module")
def car():
    return preset("table3")


@pytest.fixture(scope="module")
def paper_hump(car):
    """All parameters, acc at the paper's three locations and gyro, 10 km/h."""
    sensors = ",".join(f"acc@{d}" for d in PAPER_LOCATIONS_M) + ",gyro"
    return hump_sensitivity(car, sensors=sensors)


def _drive_response(vehicle, *, location_m, speed_mps, substeps):
    """acc and gyro of the simulator on the same road as hump_inputs (defaults)."""
    d = simulate_hump_drive(
        vehicle,
        speed_mps=speed_mps,
        approach_m=1.0,
        after_m=3.0 * speed_mps,
        location_m=location_m,
        substeps=substeps,
        seed=0,
    ).drive
    return np.column_stack([d.acc_mps2, d.gyro_radps])


# -------------------------------------------------------------------- matrices and cascade


@pytest.mark.parametrize(
    "vehicle",
    [preset("table3"), scale_model_car(), truck()],
    ids=["table3", "scale_model", "truck"],
)
def test_matrix_derivatives_equal_central_differences(vehicle):
    # M, C, K, P are at most quadratic in every parameter (Lf), so a central difference
    # is exact up to rounding.
    for p in SENSITIVITY_PARAMETERS:
        der = matrix_derivatives(vehicle, p)
        v = getattr(vehicle, p)
        h = 1e-4 * v
        plus, minus = (
            vehicle.replace(**{p: v + h}).matrices(),
            vehicle.replace(**{p: v - h}).matrices(),
        )
        for name, exact, a, b in zip("MCKP", (der.dM, der.dC, der.dK, der.dP), plus, minus):
            fd = (a - b) / (2 * h)
            scale = max(1.0, float(np.max(np.abs(fd))))
            assert np.max(np.abs(fd - exact)) <= 1e-8 * scale, (p, name)
        assert der.d_arm == (-1.0 if p == "Lf" else 0.0)


def test_cascade_structure_is_model_then_copies(car):
    sys = sensitivity_system(car, "kf,ktr,Lf", "acc@2.87,gyro,disp@1.4,vel@1.8,angle")
    Ac, Bc = first_order(car)
    assert sys.nstates == 32 and sys.ninputs == 2 and sys.noutputs == 15
    assert sys.input_labels == ["yf", "yr"]
    assert sys.state_labels[:8] == [
        "x",
        "theta",
        "xf",
        "xr",
        "x_dot",
        "theta_dot",
        "xf_dot",
        "xr_dot",
    ]
    assert sys.state_labels[8] == "d(x)/d(kf)"
    assert sys.output_labels[0] == "d(acc@2p87)/d(kf)"
    A = np.asarray(sys.A)
    # Block lower triangular with the model's A on the diagonal: model, then each copy.
    for i in range(4):
        assert np.allclose(A[8 * i : 8 * i + 8, 8 * i : 8 * i + 8], Ac, rtol=0, atol=1e-9)
    assert np.all(A[:8, 8:] == 0)
    # The coupling block of each copy is the derivative of Ac (a second derivation of the
    # equivalent force, directly from first_order by central differences).
    for i, p in enumerate(("kf", "ktr", "Lf"), start=1):
        v = getattr(car, p)
        h = 1e-5 * v
        dA = (
            first_order(car.replace(**{p: v + h}))[0] - first_order(car.replace(**{p: v - h}))[0]
        ) / (2 * h)
        dB = (
            first_order(car.replace(**{p: v + h}))[1] - first_order(car.replace(**{p: v - h}))[1]
        ) / (2 * h)
        block = A[8 * i : 8 * i + 8, :8]
        assert np.allclose(block, dA, rtol=1e-6, atol=1e-9 * np.max(np.abs(dA))), p
        assert np.allclose(
            np.asarray(sys.B)[8 * i : 8 * i + 8],
            dB,
            rtol=1e-6,
            atol=1e-9 * max(1.0, np.max(np.abs(dB))),
        ), p
    assert np.allclose(np.asarray(sys.B)[:8], Bc)


def test_relative_outputs_are_scaled_and_nominal_first(car):
    absolute = sensitivity_system(car, "ktf,Iz", "acc@1.8,gyro")
    rel = sensitivity_system(car, "ktf,Iz", "acc@1.8,gyro", relative=True, include_nominal=True)
    assert rel.output_labels[:2] == ["acc@1p80", "gyro"]
    assert rel.output_labels[2] == "ktf*d(acc@1p80)/d(ktf)"
    scale = np.repeat([car.ktf, car.Iz], 2)[:, None]
    assert np.allclose(np.asarray(rel.C)[2:], scale * np.asarray(absolute.C))
    model = plant(car, "acc,gyro", location_m=1.8)
    assert np.allclose(np.asarray(rel.C)[:2, :8], np.asarray(model.C))
    assert np.all(np.asarray(rel.C)[:2, 8:] == 0)


def test_bad_input_names_the_argument(car):
    with pytest.raises(InputError, match="parameter must be one of"):
        sensitivity_system(car, "L")
    with pytest.raises(InputError, match="distinct"):
        sensitivity_system(car, "kf,kf")
    with pytest.raises(InputError, match="vehicle must be a HalfCar"):
        sensitivity_system({"kf": 1}, "kf")
    with pytest.raises(InputError, match="frequencies_hz"):
        frequency_sensitivity(car, parameters="kf", frequencies_hz=[0.0, 1.0])
    with pytest.raises(InputError, match="noise_std must give a level"):
        identifiability(car, noise_std={"acc": 0.01})


# -------------------------------------------------------------------- finite differences


def test_hump_inputs_match_the_simulated_drive(car):
    u, n_sub, n = hump_inputs(car)
    drive = simulate_hump_drive(
        car, approach_m=1.0, after_m=3.0 * V10, substeps=n_sub, seed=0
    ).drive
    assert drive.n_steps == n
    assert np.array_equal(u[::n_sub, 0], drive.profile_under("yf"))
    assert np.array_equal(u[::n_sub, 1], drive.profile_under("yr"))


@pytest.mark.parametrize(("location_m", "speed_kmh"), [(2.87, 10.0), (1.4, 50.0)])
def test_time_sensitivities_equal_central_differences(car, location_m, speed_kmh):
    v = speed_kmh / 3.6
    hs = hump_sensitivity(car, sensors=f"acc@{location_m},gyro", speed_mps=v)
    base = _drive_response(car, location_m=location_m, speed_mps=v, substeps=hs.substeps)
    # The cascade's nominal outputs are the simulator's channels (same integrator, same road).
    assert np.max(np.abs(hs.nominal - base)) <= 1e-10 * np.max(np.abs(base))
    worst = 0.0
    for i, p in enumerate(hs.parameters):
        value = getattr(car, p)
        h = FD_STEP * value
        fd = (
            _drive_response(
                car.replace(**{p: value + h}),
                location_m=location_m,
                speed_mps=v,
                substeps=hs.substeps,
            )
            - _drive_response(
                car.replace(**{p: value - h}),
                location_m=location_m,
                speed_mps=v,
                substeps=hs.substeps,
            )
        ) / (2 * h)
        s = hs.sensitivity[:, i, :]
        err = np.max(np.abs(fd - s), axis=0) / np.max(np.abs(s), axis=0)
        worst = max(worst, float(err.max()))
        assert np.all(err <= FD_RTOL), (p, err)
    assert worst > 0  # a real comparison, not identical code paths


def test_frequency_sensitivities_equal_central_differences(car):
    f = np.array([0.5, 1.1, 1.5, 3.0, 8.4, 10.0, 20.0])
    fs = frequency_sensitivity(car, sensors="acc@2.87,gyro,disp@1.8", frequencies_hz=f)
    w = 2 * np.pi * f

    def H(vehicle):
        resp = control.frequency_response(plant(vehicle, "acc@2.87,gyro,disp@1.8"), w)
        return np.moveaxis(np.asarray(resp.complex), -1, 0)  # (n_f, n_out, 2)

    for i, p in enumerate(fs.parameters):
        value = getattr(car, p)
        h = FD_STEP * value
        fd = value * (H(car.replace(**{p: value + h})) - H(car.replace(**{p: value - h}))) / (2 * h)
        mag = fs.magnitude[:, i, :, :]
        scale = np.max(mag, axis=0, keepdims=True)
        assert np.all(np.abs(np.abs(fd) - mag) <= FD_RTOL * scale), p


def test_frequency_road_input_combines_the_wheelbase_delay(car):
    f = np.array([0.7, 2.0, 9.0])
    v = 30 / 3.6
    fs = frequency_sensitivity(
        car, parameters="kr", sensors="acc@1.8", frequencies_hz=f, speed_mps=v
    )
    assert fs.inputs == ("yf", "yr", "road")
    sys = sensitivity_system(car, "kr", "acc@1.8", relative=True)
    H = np.asarray(control.frequency_response(sys, 2 * np.pi * f).complex)[0]  # (2, n_f)
    expected = np.abs(H[0] + H[1] * np.exp(-2j * np.pi * f * car.L / v))
    assert np.allclose(fs.magnitude[:, 0, 0, 2], expected, rtol=1e-12)
    peak, where = fs.peak()
    assert peak.shape == (1, 1, 3) and set(where.ravel()) <= set(f)


def test_scale_invariance_of_eq1(paper_hump):
    # Closed form: scaling every mass, inertia, damping and stiffness by one factor leaves
    # M^-1 K, M^-1 C and M^-1 P unchanged, so the relative sensitivities of those ten
    # parameters sum to zero at every sample and for every channel.
    names = [p for p in paper_hump.parameters if p != "Lf"]
    idx = [paper_hump.parameters.index(p) for p in names]
    total = paper_hump.relative[:, idx, :].sum(axis=1)
    scale = np.max(np.abs(paper_hump.relative[:, idx, :]), axis=(0, 1))
    assert np.all(np.max(np.abs(total), axis=0) <= 1e-9 * scale)


# -------------------------------------------------------------------- the paper's findings


def test_gyro_sensitivity_does_not_depend_on_location(car):
    # Paper section 3.3, Fig. 8: the body is rigid, one pitch rate.
    runs = [
        hump_sensitivity(car, parameters="kr,ktf,Lf", sensors=f"acc@{d},gyro")
        for d in PAPER_LOCATIONS_M
    ]
    gyro = [run.sensitivity[:, :, 1] for run in runs]
    assert np.all(np.max(np.abs(gyro[0]), axis=0) > 0)
    for other in gyro[1:]:
        assert np.array_equal(other, gyro[0])
    # ... while the acceleration does depend on it.
    assert not np.allclose(runs[0].sensitivity[:, :, 0], runs[2].sensitivity[:, :, 0])


def test_rear_front_tyre_ratio_falls_as_the_phone_moves_forward(paper_hump):
    # The paper's section 3.3, measured with independent finite differences: ktr/ktf peak
    # |p dacc/dp| is 6.1 at 2.87 m, 3.3 at 1.8 m and 1.3 at 1.4 m. Our numbers: 6.13, 3.26, 1.29.
    peak = paper_hump.peak_relative()
    P = paper_hump.parameters
    ratios = [peak[P.index("ktr"), j] / peak[P.index("ktf"), j] for j in range(3)]
    for ours, spec in zip(ratios, (6.1, 3.3, 1.3)):
        assert ours == pytest.approx(spec, rel=0.05)
    assert ratios[0] > ratios[1] > ratios[2] > 1.0
    assert ratios[2] < 1.5  # "similar" near the CG


def test_suspension_stiffness_sensitivities_fall_from_10_to_50_kmh(car):
    # The paper's section 3.3: kf and kr sensitivities fall steadily from 10 to 50 km/h.
    peaks = []
    for kmh in (10, 20, 30, 40, 50):
        hs = hump_sensitivity(
            car, parameters="kf,kr,cf", sensors="acc@1.8,gyro", speed_mps=kmh / 3.6
        )
        peaks.append(hs.peak_relative())
    peaks = np.array(peaks)  # (speed, parameter, channel)
    assert np.all(np.diff(peaks[:, :2, :], axis=0) < 0)
    assert np.all(peaks[-1, :2, :] < 0.6 * peaks[0, :2, :])
    # ... while the damping one is not monotonic below 20 km/h (it rises from 10 to 20).
    assert peaks[1, 2, 0] > peaks[0, 2, 0]


# -------------------------------------------------------------------- identifiability


def test_fisher_information_from_the_sensitivities(car, paper_hump):
    sigma = {"acc": 0.02, "gyro": 1e-3}
    ident = identifiability(
        car,
        location_m=2.87,
        noise_std=sigma,
        total_mass_known=False,
        parameters=("ktf", "ktr", "Lf"),
        sensitivity=hump_sensitivity(car, parameters="ktf,ktr,Lf", sensors="acc@2.87,gyro"),
    )
    rel = paper_hump.relative
    idx = [paper_hump.parameters.index(p) for p in ("ktf", "ktr", "Lf")]
    S = np.concatenate([rel[:, idx, 0] / 0.02, rel[:, idx, 3] / 1e-3])  # acc@2.87 and gyro
    assert np.allclose(ident.fisher, S.T @ S, rtol=1e-10)
    cov = np.linalg.inv(S.T @ S)
    assert np.allclose(ident.crb_relative, np.sqrt(np.diag(cov)), rtol=1e-8)
    assert np.allclose(np.diag(ident.correlation), 1.0)
    # The bound scales with the noise level.
    doubled = identifiability(
        car,
        location_m=2.87,
        noise_std={"acc": 0.04, "gyro": 2e-3},
        total_mass_known=False,
        parameters=("ktf", "ktr", "Lf"),
    )
    assert np.allclose(doubled.crb_relative, 2 * ident.crb_relative, rtol=1e-10)


def test_total_mass_must_be_known(car, paper_hump):
    # Without the total mass the information is singular (the scale invariance above).
    free = identifiability(car, location_m=2.87, total_mass_known=False)
    assert free.condition_number > 1e13 and np.all(np.isinf(free.crb_relative))
    known = identifiability(car, location_m=2.87)
    assert known.estimated == tuple(p for p in SENSITIVITY_PARAMETERS if p != "mr")
    assert np.all(np.isfinite(known.crb_relative)) and known.condition_number < 1e6
    # mr's bound follows from dmr = -dmH - dmf: in relative terms var(mr) = g^T cov g.
    i_h, i_f, i_r = (known.parameters.index(p) for p in ("mH", "mf", "mr"))
    crb, corr = known.crb_relative, known.correlation
    cov = corr * np.outer(crb, crb)
    g = np.array([car.mH, car.mf]) / car.mr
    var = g @ cov[np.ix_([i_h, i_f], [i_h, i_f])] @ g
    assert np.sqrt(var) == pytest.approx(crb[i_r], rel=1e-8)


def test_parameters_near_the_phone_are_identified_better(car):
    # Paper section 3.3: above the rear axle the rear tyre is identified better than the
    # front; at the CG the two are close.
    rear = identifiability(car, location_m=2.87)
    cg = identifiability(car, location_m=1.4)
    P = rear.parameters
    assert rear.crb_relative[P.index("ktr")] < 0.8 * rear.crb_relative[P.index("ktf")]
    ratio_cg = cg.crb_relative[P.index("ktr")] / cg.crb_relative[P.index("ktf")]
    assert 0.8 < ratio_cg < 1.25
    pairs = rear.strongest_correlations(2)
    assert len(pairs) == 2 and abs(pairs[0][2]) >= abs(pairs[1][2])
