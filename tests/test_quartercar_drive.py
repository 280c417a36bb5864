"""The quarter-car end to end: simulate a golden-car drive, estimate it back with acc,disp.

Reference: the IRI of the true profile (:func:`hcobs.roads.accuracy.iri_relative_error`
computes it with :mod:`hcobs.roads.roughness` on the truth itself); the bound is the
quality of the half-car estimated with its true model (issue #12: within 3 %).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from hcobs.cli import main
from hcobs.pipeline.estimate import estimate_profile
from hcobs.roads import generate_iso8608
from hcobs.roads.accuracy import iri_relative_error
from hcobs.roads.files import write_profile
from hcobs.simulation.drive import simulate_drive
from hcobs.vehicles import golden_car

SPEED = 30 / 3.6


@pytest.fixture(scope="module")
def road():
    return generate_iso8608(length_m=1000.0, dx_m=0.05, road_class="C", seed=1).profile


def test_golden_car_drive_estimated_back_within_3_percent_iri(road):
    car = golden_car()
    drive = simulate_drive(car, road, speed_mps=SPEED, noise_percent=10, seed=1)
    assert drive.road_inputs == ("y",) and set(drive.channels) == {"acc", "disp"}
    np.testing.assert_array_equal(drive.gyro_radps, 0.0)  # the body does not pitch
    est = estimate_profile(drive.recording, car, sensors="acc,disp")
    # one tyre: its estimate is the track, and the CSV has no per-axle columns
    assert list(est.columns()) == ["distance_m", "track_m", "track_std_m"]
    assert est.profile_names == ("track",) and est.location_m is None
    np.testing.assert_array_equal(est.track_m, est.tyre("track").profile_m)
    error_percent = iri_relative_error(est.profile("track"), road)[0]
    assert error_percent <= 3.0


def test_golden_car_on_the_command_line(road, tmp_path, capsys):
    road_file = tmp_path / "road.csv"
    write_profile(road_file, road)
    rec = tmp_path / "rec.csv"
    assert (
        main(
            [
                "simulate",
                "--vehicle",
                "golden-car",
                "--road",
                str(road_file),
                "--seed",
                "1",
                "--noise-percent",
                "10",
                "--quiet",
                "-o",
                str(rec),
            ]
        )
        == 0
    )
    out_csv = tmp_path / "profile.csv"
    assert (
        main(
            [
                "estimate",
                str(rec),
                "--vehicle",
                "golden-car",
                "--sensors",
                "acc,disp",
                "--truth",
                str(road_file),
                "--format",
                "json",
                "-o",
                str(out_csv),
            ]
        )
        == 0
    )
    report = json.loads(capsys.readouterr().out)
    assert set(report["iri"]) == {"track"} and set(report["truth"]) == {"file", "track"}
    assert report["truth"]["track"]["iri_relative_error_percent"] <= 3.0
    assert out_csv.read_text().splitlines()[0] == "distance_m,track_m,track_std_m"

    # Without --sensors the default is the paper's channels that the body has: acc and disp.
    assert main(["estimate", str(rec), "--vehicle", "golden-car", "--format", "json"]) == 0
    assert json.loads(capsys.readouterr().out)["sensors"] == ["acc", "disp"]
