"""Tests of `hcobs simulate` and `hcobs simulate-hump` (files, stdout, errors).

Reference values: the library functions called directly with the same
arguments (the command is a thin layer over them), and the format of
:mod:`hcobs.recordings.recording`.
"""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from hcobs.recordings.recording import read_recording
from hcobs.roads.files import write_profile
from hcobs.roads.iso8608 import generate_iso8608
from hcobs.simulation.drive import simulate_drive, simulate_hump_drive
from hcobs.vehicles import preset
from tests._cli import run


@pytest.fixture
def road_file(tmp_path):
    road = generate_iso8608(length_m=40.0, road_class="C", seed=5).profile
    path = tmp_path / "road.csv"
    write_profile(path, road)
    return path


def test_simulate_writes_the_library_recording(capsys, tmp_path, road_file):
    out_path = tmp_path / "drive.csv"
    status, out, err = run(
        capsys,
        "simulate",
        "--vehicle",
        "table3",
        "--road",
        road_file,
        "--speed-kmh",
        30,
        "--location",
        1.8,
        "--noise-percent",
        10,
        "--seed",
        1,
        "-o",
        out_path,
    )
    assert status == 0 and out == ""
    assert err.startswith("hcobs simulate: table3 over") and err.count("\n") == 1
    rec = read_recording(out_path)
    from hcobs.roads.files import read_profile

    direct = simulate_drive(
        preset("table3"), read_profile(road_file), speed_mps=30 / 3.6, noise_percent=10, seed=1
    )
    np.testing.assert_allclose(rec.acc_mps2, direct.recording.acc_mps2, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(rec.gyro_radps, direct.recording.gyro_radps, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(rec.gps_speed_mps, 30 / 3.6, rtol=1e-9)
    assert rec.metadata["seed"] == "1" and rec.metadata["noise_percent"] == "10"


def test_simulate_to_stdout_with_truth_and_exact_columns(capsys, tmp_path, road_file):
    truth = tmp_path / "truth.csv"
    status, out, err = run(
        capsys,
        "simulate",
        "--road",
        road_file,
        "--seed",
        2,
        "--exact-disp-angle",
        "--truth",
        truth,
        "--quiet",
        "--duration-s",
        2,
    )
    assert status == 0 and err == ""
    assert "t_s,acc_mps2,gyro_radps,speed_mps,disp_m,angle_rad" in out
    lines = truth.read_text().splitlines()
    assert lines[1].startswith("t_s,rear_distance_m,front_distance_m,speed_mps,front_profile_m")
    assert len(lines) == 2 + 201  # comment, header, 2 s at 100 Hz


def test_speed_profile_option(capsys, tmp_path, road_file):
    speed = tmp_path / "speed.csv"
    speed.write_text("t_s,speed_kmh\n0,20\n2,40\n")
    out_path = tmp_path / "drive.csv"
    status, _, _ = run(
        capsys,
        "simulate",
        "--road",
        road_file,
        "--speed-profile",
        speed,
        "--gps-rate-hz",
        2,
        "-o",
        out_path,
        "--quiet",
    )
    assert status == 0
    rec = read_recording(out_path)
    np.testing.assert_allclose(
        rec.gps_speed_mps[:5], np.array([20, 25, 30, 35, 40]) / 3.6, rtol=1e-9
    )


def test_simulate_hump_is_reproducible_and_hides_the_hump_in_truth_keys(capsys, tmp_path):
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    for path in (a, b):
        status, _, err = run(
            capsys,
            "simulate-hump",
            "--speed-kmh",
            10,
            "--noise-percent",
            5,
            "--seed",
            1,
            "-o",
            path,
        )
        assert status == 0 and "half-sine hump 0.3 m x 0.05 m" in err
    assert a.read_text() == b.read_text()
    rec = read_recording(a)
    direct = simulate_hump_drive(preset("table3"), noise_percent=5, seed=1)
    np.testing.assert_allclose(rec.acc_mps2, direct.recording.acc_mps2, rtol=1e-9, atol=1e-15)
    assert float(rec.metadata["truth_front_hump_time_s"]) == pytest.approx(
        direct.front_hump_time_s, rel=1e-5
    )
    status, _, _ = run(
        capsys,
        "simulate-hump",
        "--road-class",
        "A",
        "--approach-m",
        4,
        "--hump-shape",
        "trapezoid",
        "--seed",
        3,
        "-o",
        b,
        "--quiet",
    )
    assert status == 0
    assert read_recording(b).metadata["road_under_hump"] == "ISO 8608 class A"


@pytest.mark.parametrize(
    ("argv", "word"),
    [
        (["simulate", "--road", "missing.csv"], "No such file"),
        (["simulate", "--road", "ROAD", "--speed-kmh", -3], "--speed-kmh must be positive"),
        (["simulate", "--road", "ROAD", "--speed-kmh", 30, "--speed-profile", "SPEED"], "not both"),
        (["simulate", "--road", "ROAD", "--noise-percent", -1], "noise_percent"),
        (["simulate", "--road", "ROAD", "--vehicle", "nope"], "vehicle must be a preset"),
        (["simulate", "--road", "ROAD", "--duration-s", 1000], "duration_s must be at most"),
        (["simulate", "--road", "ROAD", "--substeps", 0], "substeps"),
        (["simulate", "--road", "ROAD", "--rate-hz", 0], "--rate-hz must be positive"),
        (["simulate", "--road", "ROAD", "--location", "nan"], "location_m"),
        (["simulate-hump", "--hump-length-m", 0], "hump_length_m must be positive"),
        (["simulate-hump", "--road-class", "Z"], "road_class must be one of"),
        (["simulate-hump", "--seed", -1], "seed must be"),
        (["simulate-hump", "--hump-shape", "square"], "invalid choice"),
        (["simulate-hump", "-o", "NOFOLDER/x.csv"], "does not exist"),
    ],
)
def test_bad_input_exits_2_with_one_line_and_no_output(capsys, tmp_path, road_file, argv, word):
    speed = tmp_path / "speed.csv"
    speed.write_text("t_s,speed_kmh\n0,20\n")
    out_path = tmp_path / "out.csv"
    argv = [str(road_file) if a == "ROAD" else str(speed) if a == "SPEED" else a for a in argv]
    argv = [str(tmp_path / "nofolder" / "x.csv") if a == "NOFOLDER/x.csv" else a for a in argv]
    if "-o" not in argv:
        argv += ["-o", out_path]
    status, out, err = run(capsys, *argv)
    assert status == 2 and out == ""
    assert word in err and err.count("\n") == 1 and "Traceback" not in err
    assert not out_path.exists()
    assert sorted(os.listdir(tmp_path)) == sorted(["road.csv", "speed.csv"])


def test_failed_run_keeps_an_existing_output(capsys, tmp_path, road_file):
    out_path = tmp_path / "drive.csv"
    out_path.write_text("precious\n")
    status, _, _ = run(
        capsys, "simulate", "--road", road_file, "--noise-percent", -1, "-o", out_path
    )
    assert status == 2 and out_path.read_text() == "precious\n"


def test_entry_point_runs_without_traceback(tmp_path):
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "hcobs",
            "simulate-hump",
            "--hump-height-m",
            "nan",
            "-o",
            str(tmp_path / "h.csv"),
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 2 and "hump_height_m must be a finite number" in proc.stderr
    assert "Traceback" not in proc.stderr and not (tmp_path / "h.csv").exists()
