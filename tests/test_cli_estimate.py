"""Tests of `hcobs estimate`: the profile CSV, the JSON report, truth metrics and bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hcobs.cli import main


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("estimate")
    road, drive = folder / "road.csv", folder / "drive.csv"
    assert (
        main(
            [
                "road",
                "generate",
                "--class",
                "C",
                "--length-m",
                "300",
                "--dx-m",
                "0.05",
                "--seed",
                "3",
                "-o",
                str(road),
            ]
        )
        == 0
    )
    assert (
        main(
            [
                "simulate",
                "--road",
                str(road),
                "--speed-kmh",
                "30",
                "--noise-percent",
                "10",
                "--seed",
                "4",
                "--quiet",
                "-o",
                str(drive),
            ]
        )
        == 0
    )
    return folder, road, drive


def test_estimate_writes_profile_and_json(files, capsys):
    folder, road, drive = files
    out = folder / "profile.csv"
    capsys.readouterr()
    status = main(
        [
            "estimate",
            str(drive),
            "--vehicle",
            "table6",
            "--truth",
            str(road),
            "--format",
            "json",
            "-o",
            str(out),
        ]
    )
    report = json.loads(capsys.readouterr().out)
    assert status == 0
    header = out.read_text().splitlines()[0]
    assert header == "distance_m,front_m,rear_m,front_std_m,rear_std_m,track_m,track_std_m"
    data = np.genfromtxt(out, delimiter=",", skip_header=1)
    finite = np.isfinite(data[:, 1])
    assert data[finite, 0][0] == pytest.approx(2.87, abs=0.05)  # front starts a wheelbase on
    assert np.all(data[np.isfinite(data[:, 3]), 3] > 0)
    # the track covers the whole grid: the rear alone first, the front alone last
    assert np.all(np.isfinite(data[:, 5]))
    assert data[0, 5] == data[0, 2] and data[-1, 5] == data[-1, 1]
    assert set(report["iri"]) == {"front", "rear", "track"}
    assert report["iri"]["front"]["segments"][0]["end_m"] - report["iri"]["front"]["segments"][0][
        "start_m"
    ] == pytest.approx(200)
    for side in ("front", "rear", "track"):
        truth = report["truth"][side]
        assert truth["iri_relative_error_percent"] < 15
        assert "preparation" in truth["band_convention"]


def test_estimate_text_says_how_rms_is_band_limited(files, capsys):
    _, road, drive = files
    capsys.readouterr()
    assert (
        main(
            [
                "estimate",
                str(drive),
                "--truth",
                str(road),
                "--no-smoother",
                "--filter",
                "steady-state",
            ]
        )
        == 0
    )
    text = capsys.readouterr().out
    assert "steady-state filter" in text and "RMS band limiting" in text and "Eq. 60" in text
    assert "track (both tyres combined): IRI error (Eq. 60)" in text


@pytest.mark.parametrize(
    ("extra", "fragment"),
    [
        (["--sensors", "acc,gyro"], "do not make the profile observable"),
        (["--vehicle", "nope"], "vehicle must be a preset"),
        (["--noise-percent", "-3"], "noise_percent"),
        (["--filter", "magic"], "invalid choice"),
    ],
)
def test_bad_input_exits_2_and_keeps_output(files, capsys, extra, fragment):
    folder, _, drive = files
    out = folder / "kept.csv"
    out.write_text("precious")
    capsys.readouterr()
    argv = ["estimate", str(drive), "-o", str(out), *extra]
    if "invalid choice" in fragment:  # argparse itself exits 2
        with pytest.raises(SystemExit) as stop:
            main(argv)
        assert stop.value.code == 2
    else:
        assert main(argv) == 2
    err = capsys.readouterr().err
    assert fragment in err and "Traceback" not in err
    assert out.read_text() == "precious"


def test_missing_recording_columns(files, capsys):
    folder, _, _ = files
    bad = folder / "bad.csv"
    bad.write_text("t_s,acc_mps2\n0,0\n0.01,0\n")
    capsys.readouterr()
    assert main(["estimate", str(bad)]) == 2
    assert "gyro_radps" in capsys.readouterr().err


def test_isolated_gaps_warn_and_long_gaps_fail(files, capsys):
    folder, _, drive = files
    lines = drive.read_text().splitlines()
    header, rows = lines[0], lines[1:]

    def with_gap(start, count):
        out = list(rows)
        for i in range(start, start + count):
            t, _, gyro, speed = out[i].split(",")
            out[i] = ",".join([t, "", gyro, speed])  # acc missing on these rows
        path = folder / f"gap{count}.csv"
        path.write_text("\n".join([header, *out]) + "\n")
        return path

    capsys.readouterr()
    assert main(["estimate", str(with_gap(1500, 3))]) == 0
    assert "warning: interpolated over 1 gap" in capsys.readouterr().err
    assert main(["estimate", str(with_gap(1500, 40))]) == 2
    err = capsys.readouterr().err
    assert "gap" in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_a_rate_below_the_fastest_mode_is_refused_with_both_named(tmp_path, capsys):
    # table3's highest natural frequency: the front axle hop, 10.02 Hz (hcobs.vehicles.modal).
    # A 15 Hz recording has its Nyquist frequency at 7.5 Hz, below it: exit 2, one line.
    from hcobs.recordings.recording import Recording, write_recording

    rng = np.random.default_rng(1)
    t = np.arange(1200) / 15.0
    speed = np.where(np.arange(t.size) % 15 == 0, 10.0, np.nan)
    path = tmp_path / "slow.csv"
    write_recording(
        path, Recording(t, rng.normal(0, 0.3, t.size), rng.normal(0, 0.01, t.size), speed)
    )
    capsys.readouterr()
    assert main(["estimate", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert "15 Hz" in err and "Nyquist frequency 7.5 Hz" in err
    assert "10.02 Hz (front axle hop)" in err and len(err.splitlines()) == 1


def test_the_json_has_segments_and_a_quality_block(files, capsys):
    _, _, drive = files
    capsys.readouterr()
    assert main(["estimate", str(drive), "--format", "json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert [s["split_before"] for s in report["segments"]] == ["start"]
    quality = report["quality"]
    assert quality["warnings"] == []  # a simulated drive at 30 km/h, firm phone, no holes
    assert 0.9 < quality["front_rear_correlation"] <= 1.0
    assert quality["mount_motion_ratio"] < 2.0
    window = report["iri"]["track"]["segments"][0]
    assert window["start_latitude_deg"] is None  # no positions in this recording


def test_a_phone_export_is_estimated_directly(tmp_path, capsys):
    # A simulated drive with a still start as a Sensor Logger export (random mount, two
    # clocks, biases, 1 Hz GPS with errors and positions): hcobs estimate reads it directly,
    # says the still start was cut off, and its IRI windows carry positions.
    pytest.importorskip("hcobs.phone.detect")
    from hcobs.phone import sensor_logger
    from hcobs.roads import generate_iso8608
    from hcobs.simulation.phone import drive_with_still_start, simulate_phone_export
    from hcobs.vehicles import preset

    road = generate_iso8608(length_m=600, dx_m=0.05, road_class="C", seed=3).profile
    drive = drive_with_still_start(preset("table3"), road, seed=1)
    path = tmp_path / "drive.zip"
    sensor_logger.write(path, simulate_phone_export(drive, seed=2).export)
    geo = tmp_path / "iri.geojson"
    capsys.readouterr()
    assert main(["estimate", str(path), "--format", "json", "--geojson", str(geo)]) == 0
    report = json.loads(capsys.readouterr().out)
    codes = {w["code"] for w in report["quality"]["warnings"]}
    assert "stopped" in codes
    assert report["segments"][0]["split_before"] == "stopped"
    window = report["iri"]["track"]["segments"][0]
    assert abs(window["start_latitude_deg"] - 48.137) < 0.01
    assert json.loads(geo.read_text())["features"]


def test_the_real_walk_gives_no_profile_and_names_its_speed(capsys):
    # The real Sensor Logger excerpt in tests/data (a walk, MIT): imported, but no road
    # profile; one line that names the speed.
    from pathlib import Path

    walk = Path(__file__).parent / "data" / "phone" / "sensorlogger-android-walk"
    capsys.readouterr()
    assert main(["estimate", str(walk)]) == 2
    err = capsys.readouterr().err.strip()
    assert "not a drive" in err and "mean GPS speed" in err and "km/h" in err
    assert len(err.splitlines()) == 1 and "Traceback" not in err


def test_the_text_report_gives_the_quality_numbers(files, capsys):
    _, _, drive = files
    capsys.readouterr()
    assert main(["estimate", str(drive)]) == 0
    out = capsys.readouterr().out
    assert "  quality: front/rear correlation 0.9" in out and "x the model's at 3-" in out
    assert "warning [" not in out  # a clean simulated drive: nothing to warn about


def test_a_low_rate_export_is_warned_once_against_the_vehicles_modes(tmp_path, capsys):
    """30 Hz: the import warns with its generic rate (50 Hz), the estimate with table3's
    front axle hop (10.02 Hz, Nyquist below twice it); the estimate's warning replaces
    the import's, so the JSON says it once, naming the mode."""
    from hcobs.phone import sensor_logger
    from hcobs.roads import generate_iso8608
    from hcobs.simulation.phone import drive_with_still_start, simulate_phone_export
    from hcobs.vehicles import preset

    road = generate_iso8608(length_m=800.0, road_class="B", seed=1).profile
    drive = drive_with_still_start(preset("table3"), road, duration_s=45.0, seed=2)
    sim = simulate_phone_export(drive, seed=3, acc_rate_hz=30.0, gyro_rate_hz=30.0)
    path = tmp_path / "slow.zip"
    sensor_logger.write(path, sim.export)
    assert main(["import", str(path), "-o", str(tmp_path / "r.csv"), "--format", "json"]) == 0
    imported = json.loads(capsys.readouterr().out)["quality"]["warnings"]
    assert [w["code"] for w in imported].count("low-sample-rate") == 1
    assert main(["estimate", str(path), "--format", "json"]) == 0
    warnings = json.loads(capsys.readouterr().out)["quality"]["warnings"]
    low = [w["message"] for w in warnings if w["code"] == "low-sample-rate"]
    assert len(low) == 1 and "10.0" in low[0], low


@pytest.mark.parametrize(
    ("extra", "option", "got"),
    [
        (["--segment-m", "-200"], "--segment-m", "got -200"),
        (["--segment-m", "0"], "--segment-m", "got 0"),
        (["--segment-m", "inf"], "--segment-m", "got inf"),
        (["--step-m", "nan"], "--step-m", "got nan"),
        (["--step-m", "-10"], "--step-m", "got -10"),
        (["--segment-m", "100", "--step-m", "150"], "--step-m", "at most --segment-m (100 m)"),
        (["--band", "0.5", "0.1"], "--band", "0 <= LOW < HIGH (cycle/m), got 0.5 0.1"),
        (["--band", "-1", "0.1"], "--band", "got -1 0.1"),
        (["--band", "0", "inf"], "--band", "got 0 inf"),
    ],
)
def test_bad_windows_are_refused_before_any_work(files, capsys, extra, option, got):
    """A window or step that is not a positive finite length, or a step past the window:
    exit 2, one line naming the option, what it must be and what it got; nothing written."""
    folder, _, drive = files
    out = folder / "kept-window.csv"
    out.write_text("precious")
    capsys.readouterr()
    assert main(["estimate", str(drive), "-o", str(out), *extra]) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"hcobs estimate: error: {option} must be")
    assert got in lines[0] and captured.out == ""
    assert out.read_text() == "precious"


def test_a_step_equal_to_the_window_is_accepted(files, capsys):
    """Adjacent windows (step = window) are the ASTM E1926 reporting intervals."""
    _, _, drive = files
    capsys.readouterr()
    argv = ["estimate", str(drive), "--segment-m", "100", "--step-m", "100", "--format", "json"]
    assert main(argv) == 0
    report = json.loads(capsys.readouterr().out)
    segments = report["iri"]["track"]["segments"]
    assert segments and all(s["end_m"] - s["start_m"] == pytest.approx(100.0) for s in segments)


def test_a_long_estimate_shows_its_stages_unless_quiet(files, capsys, monkeypatch):
    """Stages on stderr from PROGRESS_MIN_SAMPLES on (lowered here to this drive's size)."""
    from hcobs.cli import _common
    from hcobs.recordings.recording import read_recording

    folder, _, drive = files
    n = read_recording(drive).n_samples
    out = folder / "long-profile.csv"
    capsys.readouterr()
    assert main(["estimate", str(drive), "-o", str(out)]) == 0
    assert "stage " not in capsys.readouterr().err  # below 100 000 samples: no progress
    monkeypatch.setattr(_common, "PROGRESS_MIN_SAMPLES", n)
    assert main(["estimate", str(drive), "-o", str(out)]) == 0
    err = capsys.readouterr().err
    staged = [line for line in err.splitlines() if "stage" in line or ": done [" in line]
    assert [line.split(" [")[0] for line in staged] == [
        "hcobs estimate: stage 2/4",
        "hcobs estimate: stage 3/4",
        "hcobs estimate: stage 4/4",
        "hcobs estimate: done",
    ]
    assert staged[0].endswith(f"]: filter and smoother ({n} samples)")
    assert staged[1].endswith("]: IRI and report") and staged[2].endswith("]: write")
    assert f"wrote {out}" in err
    assert main(["estimate", str(drive), "-o", str(out), "--quiet"]) == 0
    err = capsys.readouterr().err
    assert "stage " not in err and "wrote" not in err
