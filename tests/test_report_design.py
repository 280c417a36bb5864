"""Tests of the design report's steady-state accuracy and the HTML/Markdown design and
observability reports (rendered in headless Chromium)."""

from __future__ import annotations

import numpy as np
import pytest

from hcobs.cli import main
from hcobs.models.sensors import TYPICAL_NOISE_STD
from hcobs.pipeline.estimate import estimate_profile
from hcobs.report.design import estimation_accuracy, observability_vs_location
from hcobs.roads.iso8608 import generate_iso8608
from hcobs.simulation.drive import simulate_drive
from hcobs.vehicles import preset
from tests._html import CHROMIUM, SKIP_REASON, embedded_png_sizes, images_as_loaded


@pytest.fixture(scope="module")
def accuracy():
    return estimation_accuracy(preset("table3"), "acc,gyro,disp,angle", speeds_kmh=(30, 100))


def test_accuracy_is_consistent_with_smoothing_and_table7(accuracy):
    for row in accuracy["rows"]:
        for tyre in ("front", "rear"):
            # RTS: the smoothed variance never exceeds the filtered one.
            assert row[f"smoother_{tyre}_std_m"] <= row[f"filter_{tyre}_std_m"]
            lo, hi = row[f"smoother_{tyre}_band_cycles_per_m"]
            # The preparation removes what lies below the 0.15 Hz high-pass, and nothing can be
            # recovered beyond the phone's Nyquist frequency: the band sits inside Table 7's.
            assert row["table7_lower_cycles_per_m"] < lo < hi < row["table7_upper_cycles_per_m"]
    slow, fast = accuracy["rows"]
    assert fast["smoother_rear_band_cycles_per_m"][1] < slow["smoother_rear_band_cycles_per_m"][1]


def test_accuracy_equals_the_pipelines_stationary_uncertainty():
    # Two routes to the same stationary covariance: the design report's Riccati solution, and
    # the pipeline's filter run on a simulated drive (same model, S, and R from the same sensor
    # noise), read in the middle of the record where it has converged.
    road = generate_iso8608(length_m=400, dx_m=0.05, road_class="C", seed=4).profile
    drive = simulate_drive(
        preset("table3"),
        road,
        speed_mps=30 / 3.6,
        seed=5,
        acc_noise_mps2=TYPICAL_NOISE_STD["acc"],
        gyro_noise_radps=TYPICAL_NOISE_STD["gyro"],
    )
    est = estimate_profile(
        drive.recording,
        preset("table3"),
        acc_noise_mps2=TYPICAL_NOISE_STD["acc"],
        gyro_noise_radps=TYPICAL_NOISE_STD["gyro"],
    )
    report = estimation_accuracy(preset("table3"), "acc,gyro,disp,angle", speeds_kmh=(30,))
    row = report["rows"][0]
    mid = len(est.time_s) // 2
    assert est.rear_time_std_m[mid] == pytest.approx(row["smoother_rear_std_m"], rel=1e-6)
    assert est.front_time_std_m[mid] == pytest.approx(row["smoother_front_std_m"], rel=1e-6)


def test_observability_along_the_body():
    study = observability_vs_location(
        preset("table3"), ("disp,angle", "acc,gyro"), locations_m=[0.0, 1.4, 2.87]
    )
    ranks = {s["sensors"]: s["rank"] for s in study["sets"]}
    assert ranks == {"disp,angle": [12, 12, 12], "acc,gyro": [9, 9, 9]}  # Table 2 everywhere
    assert all(d > 0 for d in study["sets"][0]["min_degree"])


@pytest.fixture(scope="module")
def pages(tmp_path_factory):
    folder = tmp_path_factory.mktemp("reports")
    assert (
        main(
            [
                "design",
                "--sensors",
                "acc,gyro,disp,angle",
                "--speeds-kmh",
                "30,100",
                "--format",
                "html",
                "-o",
                str(folder),
            ]
        )
        == 0
    )
    assert main(["report", "observability", "--format", "html", "-o", str(folder)]) == 0
    return folder


def test_html_pages_are_self_contained(pages):
    design = (pages / "design.html").read_text()
    assert "Steady-state estimation" in design and "Table 7" in design
    assert len(embedded_png_sizes(design)) == 1
    obs = (pages / "observability.html").read_text()
    assert "disp, angle" in obs and len(embedded_png_sizes(obs)) == 1
    assert "http://" not in design + obs and "https://" not in design + obs


@pytest.mark.skipif(CHROMIUM is None, reason=SKIP_REASON)
@pytest.mark.parametrize("name", ["design.html", "observability.html"])
def test_html_figures_load_in_headless_chromium(pages, tmp_path, name):
    text = (pages / name).read_text()
    loaded = images_as_loaded(text, tmp_path)
    assert [(w, h) for _, w, h in loaded] == embedded_png_sizes(text)
    assert all(complete and w > 0 for complete, w, _ in loaded)


def test_markdown_folder_with_figures(tmp_path, capsys):
    assert (
        main(
            [
                "design",
                "--sensors",
                "acc,gyro,disp,angle",
                "--speeds-kmh",
                "30",
                "--accuracy",
                "--format",
                "md",
                "-o",
                str(tmp_path),
            ]
        )
        == 0
    )
    text = (tmp_path / "design.md").read_text()
    assert "![" in text and (tmp_path / "design_recovery.png").read_bytes()[:4] == b"\x89PNG"


def test_design_json_with_accuracy(capsys):
    import json

    assert (
        main(
            [
                "design",
                "--sensors",
                "acc,gyro,disp,angle",
                "--speeds-kmh",
                "30",
                "--accuracy",
                "--format",
                "json",
            ]
        )
        == 0
    )
    report = json.loads(capsys.readouterr().out)
    rows = report["estimation_accuracy"]["rows"]
    assert rows[0]["speed_kmh"] == 30 and "curves" not in report["estimation_accuracy"]
    assert np.isfinite(rows[0]["smoother_rear_std_m"])


def test_unobservable_design_skips_accuracy(tmp_path):
    assert main(["design", "--sensors", "acc,gyro", "--format", "html", "-o", str(tmp_path)]) == 0
    assert "Steady-state estimation" not in (tmp_path / "design.html").read_text()
