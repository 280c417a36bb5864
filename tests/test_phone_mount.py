"""The mount alignment (:mod:`hcobs.phone.mount`) on simulated exports.

Reference values: the true mounts of :func:`hcobs.simulation.phone.simulate_phone_export`
(uniform random rotations, ``scipy.spatial.transform.Rotation.random``); the Euler
convention's matrices written by hand (``R = R_z(yaw) R_y(pitch) R_x(roll)``) and the
phone axes of the documented examples; the true change time of a simulated move.
"""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from hcobs._validation import InputError
from hcobs.phone.mount import (
    MOUNT_WINDOW_S,
    UNKNOWN_YAW_DEG,
    Mount,
    estimate_mount,
    manual_mount,
    parse_mount,
)
from hcobs.roads import generate_iso8608
from hcobs.simulation import SpeedProfile, simulate_drive
from hcobs.simulation.phone import drive_with_still_start, simulate_phone_export
from hcobs.vehicles import preset

N_MOUNTS = 50


def angle_deg(estimated: np.ndarray, true: np.ndarray) -> float:
    """The angle of the rotation between two mounts, degrees."""
    return float(np.degrees(Rotation.from_matrix(estimated @ true.T).magnitude()))


@pytest.fixture(scope="module")
def road():
    return generate_iso8608(length_m=2000.0, road_class="B", seed=1).profile


@pytest.fixture(scope="module")
def drive(road):
    """60 s: 5 s still, 2 m/s^2 to 15 m/s, 10 s cruise, braking at 2.5 m/s^2 to 8 m/s."""
    return drive_with_still_start(preset("table3"), road, duration_s=60.0, seed=1)


@pytest.fixture(scope="module")
def long_drive(road):
    """120 s with a still start and three accelerations and brakings."""
    times = [0, 5, 12.5, 30, 34, 60, 64, 90, 94, 120]
    speeds = [1e-3, 1e-3, 15, 15, 8, 8, 15, 15, 8, 8]
    profile = SpeedProfile(np.array(times, float), np.array(speeds, float))
    return simulate_drive(preset("table3"), road, speed_profile=profile, duration_s=120, seed=2)


def test_fifty_random_mounts_within_one_degree(drive):
    # two clocks (100 and 98 Hz, jitter), acc and gyro biases, noise, 1 Hz GPS with 3 m
    # of Gauss-Markov position error and 0.2 m/s of speed error: the defaults
    mounts = Rotation.random(N_MOUNTS, random_state=7).as_matrix()
    errors, bounds = [], []
    for i, true in enumerate(mounts):
        sim = simulate_phone_export(drive, mount=true, seed=100 + i, gps_error_m=5.0)
        estimate = estimate_mount(sim.export)
        assert len(estimate.pieces) == 1 and estimate.warnings == ()
        piece = estimate.pieces[0]
        errors.append(angle_deg(piece.phone_to_vehicle, true))
        bounds.append(3 * np.linalg.norm(piece.uncertainty_deg))
    errors = np.array(errors)
    summary = (
        f"mount error over {N_MOUNTS} random mounts: max {errors.max():.3f} deg, "
        f"95th percentile {np.percentile(errors, 95):.3f} deg, median {np.median(errors):.3f} deg"
    )
    print(summary)
    assert errors.max() < 1.0, summary
    assert np.all(errors < np.array(bounds)), "an error beyond 3 sigma of the stated uncertainty"


def test_curves_and_a_rocking_cradle_keep_the_mount(drive):
    true = Rotation.random(random_state=3).as_matrix()
    curvy = simulate_phone_export(drive, mount=true, seed=4, curvature_per_m=1 / 300)
    loose = simulate_phone_export(drive, mount=true, seed=4, cradle=(13.0, 0.2))
    for sim in (curvy, loose):
        assert angle_deg(estimate_mount(sim.export).pieces[0].phone_to_vehicle, true) < 1.0


def test_the_estimate_maps_gravity_up_and_acceleration_forward(drive):
    true = Rotation.random(random_state=11).as_matrix()
    sim = simulate_phone_export(drive, mount=true, seed=5)
    mount = estimate_mount(sim.export).pieces[0]
    still = sim.export.acc.time_s < 4.5
    up = mount.to_vehicle(sim.export.acc.xyz[still].mean(axis=0))
    assert np.degrees(np.arccos(up[2] / np.linalg.norm(up))) < 0.5
    speeding = (sim.export.acc.time_s > 6.0) & (sim.export.acc.time_s < 12.0)
    along = mount.to_vehicle(sim.export.acc.xyz[speeding]).mean(axis=0)
    assert along[0] == pytest.approx(2.0, abs=0.1)  # 2 m/s^2 forward, not backward
    assert mount.source == "estimated"
    assert mount.start_s == pytest.approx(0.0, abs=0.02) and mount.end_s == pytest.approx(
        60, abs=0.02
    )


def test_a_mount_that_moves_is_detected_and_the_drive_split(long_drive):
    first, second = Rotation.random(2, random_state=3).as_matrix()
    sim = simulate_phone_export(long_drive, mount=first, mount_changes=[(70.0, second)], seed=5)
    estimate = estimate_mount(sim.export)
    assert len(estimate.changes_s) == 1
    assert abs(estimate.changes_s[0] - 70.0) < MOUNT_WINDOW_S
    assert [w.code for w in estimate.warnings] == ["mount-changed"]
    assert "70." in estimate.warnings[0].message
    before, after = estimate.pieces
    assert before.end_s == after.start_s == estimate.changes_s[0]
    assert angle_deg(before.phone_to_vehicle, first) < 1.0
    assert angle_deg(after.phone_to_vehicle, second) < 1.0
    assert estimate.piece_index([10.0, 69.0, 75.0]).tolist() == [
        0,
        0 if estimate.changes_s[0] > 69 else 1,
        1,
    ]


def test_a_mount_turned_only_about_the_vertical_is_detected(long_drive):
    first = Rotation.random(random_state=3).as_matrix()
    turned = Rotation.from_euler("z", 30, degrees=True).as_matrix() @ first
    sim = simulate_phone_export(long_drive, mount=first, mount_changes=[(70.0, turned)], seed=5)
    estimate = estimate_mount(sim.export)
    # the yaw shows only on a straight acceleration (at 90-94 s): the change is found at
    # the window after it, within a window of the truth
    assert len(estimate.changes_s) == 1 and abs(estimate.changes_s[0] - 70.0) < MOUNT_WINDOW_S
    assert angle_deg(estimate.pieces[-1].phone_to_vehicle, turned) < 1.0


def test_a_firm_mount_over_a_long_drive_is_one_piece(long_drive):
    true = Rotation.random(random_state=8).as_matrix()
    estimate = estimate_mount(simulate_phone_export(long_drive, mount=true, seed=6).export)
    assert len(estimate.pieces) == 1 and estimate.warnings == ()
    assert angle_deg(estimate.pieces[0].phone_to_vehicle, true) < 1.0


def test_without_gps_the_vertical_is_kept_and_the_yaw_flagged(drive):
    true = Rotation.random(random_state=12).as_matrix()
    export = replace(simulate_phone_export(drive, mount=true, seed=5).export, gps=None)
    estimate = estimate_mount(export)
    (piece,) = estimate.pieces
    assert [w.code for w in estimate.warnings] == ["mount-uncertain"]
    assert "--mount roll,pitch,yaw" in estimate.warnings[0].message
    assert piece.uncertainty_deg[2] == UNKNOWN_YAW_DEG
    up_estimated = piece.phone_to_vehicle.T @ [0.0, 0.0, 1.0]
    up_true = true.T @ [0.0, 0.0, 1.0]
    assert np.degrees(np.arccos(up_estimated @ up_true)) < 1.0


def test_without_a_still_start_the_low_passed_force_gives_the_vertical(road):
    speed = SpeedProfile(np.array([0.0, 10, 14, 30, 34]), np.array([10.0, 10, 18, 18, 10]))
    drive = simulate_drive(preset("table3"), road, speed_profile=speed, duration_s=60, seed=2)
    true = Rotation.random(random_state=1).as_matrix()
    sim = simulate_phone_export(drive, mount=true, seed=5)
    estimate = estimate_mount(sim.export)
    assert estimate.warnings == ()
    assert angle_deg(estimate.pieces[0].phone_to_vehicle, true) < 1.0
    with pytest.raises(InputError, match=r"--mount roll,pitch,yaw") as info:
        estimate_mount(replace(sim.export, gps=None))  # no still window, no GPS
    assert "no still window" in str(info.value) and "\n" not in str(info.value)


def test_the_manual_override_is_used_as_given(drive):
    sim = simulate_phone_export(drive, seed=5)
    given = parse_mount("10, -20, 30")
    estimate = estimate_mount(sim.export, mount=given)
    (piece,) = estimate.pieces
    assert np.array_equal(piece.phone_to_vehicle, given.phone_to_vehicle)
    assert piece.source == "manual" and piece.uncertainty_deg is None
    assert estimate.warnings == () and estimate.changes_s == ()
    assert piece.start_s == sim.export.acc.time_s[0] or piece.start_s == sim.export.gyro.time_s[0]
    json.dumps(estimate.as_dict())  # JSON-ready
    with pytest.raises(InputError, match="mount must be a Mount"):
        estimate_mount(sim.export, mount="0,0,0")


def _rx(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _ry(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def test_the_angle_convention():
    roll, pitch, yaw = 10.0, -20.0, 30.0
    mount = manual_mount(roll, pitch, yaw)
    by_hand = _rz(np.radians(yaw)) @ _ry(np.radians(pitch)) @ _rx(np.radians(roll))
    assert np.allclose(mount.phone_to_vehicle, by_hand, atol=1e-12)
    assert (mount.roll_deg, mount.pitch_deg, mount.yaw_deg) == pytest.approx((roll, pitch, yaw))
    flat_top_forward = manual_mount(0, 0, -90).phone_to_vehicle
    assert np.allclose(flat_top_forward @ [0, 1, 0], [1, 0, 0], atol=1e-12)  # top forward
    assert np.allclose(flat_top_forward @ [0, 0, 1], [0, 0, 1], atol=1e-12)  # screen up
    upright = manual_mount(90, 0, -90).phone_to_vehicle
    assert np.allclose(upright @ [0, 1, 0], [0, 0, 1], atol=1e-12)  # top up
    assert np.allclose(upright @ [0, 0, 1], [-1, 0, 0], atol=1e-12)  # screen to the driver
    as_dict = mount.as_dict()
    assert as_dict["source"] == "manual" and as_dict["uncertainty_deg"] is None
    assert np.allclose(as_dict["phone_to_vehicle"], by_hand)


@pytest.mark.parametrize("text", ["", "1,2", "1,2,3,4", "a,b,c", "nan,0,0", "1;2;3", "inf,0,0"])
def test_parse_mount_refuses_what_is_not_three_angles(text):
    with pytest.raises(InputError, match="--mount must be roll,pitch,yaw in degrees") as info:
        parse_mount(text)
    assert "\n" not in str(info.value)


def test_parse_mount_reads_spaces_and_signs():
    assert parse_mount(" 90 , 0 , -90 ").yaw_deg == pytest.approx(-90.0)
    with pytest.raises(InputError, match="--mount must be"):
        parse_mount(None)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    "matrix, message",
    [(np.ones((3, 3)), "rotation matrix"), (np.diag([1.0, 1.0, -1.0]), "reflection")],
)
def test_a_mount_must_be_a_rotation(matrix, message):
    with pytest.raises(InputError, match=message):
        Mount(matrix)


def test_estimate_refuses_what_is_not_an_export():
    with pytest.raises(InputError, match="PhoneExport"):
        estimate_mount("export.zip")


def test_span_means_are_scipy_cumulative_trapezoid_bit_for_bit():
    # Reference: the former code path, scipy.integrate.cumulative_trapezoid then np.interp.
    from types import SimpleNamespace

    from scipy.integrate import cumulative_trapezoid

    from hcobs.phone.mount import _span_means

    rng = np.random.default_rng(3)
    time_s = np.cumsum(rng.uniform(0.004, 0.006, size=5000))
    stream = SimpleNamespace(time_s=time_s, xyz=rng.normal(size=(5000, 3)) * 9.81)
    t0 = np.sort(rng.uniform(time_s[0], time_s[-1] - 1.0, size=40))
    t1 = t0 + rng.uniform(0.1, 1.0, size=40)
    integral = cumulative_trapezoid(stream.xyz, time_s, axis=0, initial=0.0)
    at = [np.column_stack([np.interp(x, time_s, c) for c in integral.T]) for x in (t0, t1)]
    np.testing.assert_array_equal(_span_means(stream, t0, t1), (at[1] - at[0]) / (t1 - t0)[:, None])
