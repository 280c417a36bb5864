"""Tests of ``hcobs tune-noise`` and ``hcobs estimate --noise``: JSON keys, text, bad input.

The drive is an ``hcobs simulate`` recording (table3, 30 km/h, class C, acc noise
0.06 m/s², gyro 0.003 rad/s); the JSON keys are the issue's contract (docs/json.md).
"""

from __future__ import annotations

import json

import pytest

from tests._cli import run

KEYS = ["acc_noise_mps2", "gyro_noise_radps", "road_gd_n0_m3", "road_class"]


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    from hcobs.cli import main

    folder = tmp_path_factory.mktemp("tune")
    road, drive = folder / "road.csv", folder / "drive.csv"
    assert main(["road", "generate", "--class", "C", "--length-m", "600", "--seed", "4",
                 "-o", str(road)]) == 0  # fmt: skip
    assert main(["simulate", "--road", str(road), "--speed-kmh", "30", "--acc-noise-mps2",
                 "0.06", "--gyro-noise-radps", "0.003", "--seed", "4", "--quiet",
                 "-o", str(drive)]) == 0  # fmt: skip
    return road, drive


def test_json_has_exactly_the_contract_keys(capsys, files):
    _, drive = files
    status, out, _ = run(capsys, "tune-noise", drive, "--format", "json", "--lags", "20")
    assert status == 0
    data = json.loads(out)
    assert list(data) == [*KEYS, "identifiable", "whiteness", "solver"]
    assert list(data["identifiable"]) == KEYS
    assert set(data["whiteness"]) == {"before", "after"}
    assert set(data["whiteness"]["after"]) == {"nis", "portmanteau", "channels"}
    assert list(data["whiteness"]["after"]["channels"]) == ["acc", "gyro", "disp", "angle"]
    assert data["solver"]["lags"] == 20
    # a 72 s drive already holds the acc noise within 25 % (measured ≈ +15 %)
    assert data["acc_noise_mps2"] == pytest.approx(0.06, rel=0.25)


def test_text_report_names_units(capsys, files):
    _, drive = files
    status, out, err = run(capsys, "tune-noise", drive, "--quiet")
    assert status == 0 and err == ""
    assert "m/s²" in out and "rad/s" in out and "m³" in out and "whiteness" in out
    # which predictor's innovations are tested, and what the ± holds
    assert "predictor on acc, gyro" in out and "sampling and model" in out


def test_json_solver_holds_the_standard_errors_parts_and_the_tested_filter(capsys, files):
    _, drive = files
    status, out, _ = run(capsys, "tune-noise", drive, "--format", "json", "--lags", "20")
    assert status == 0
    solver = json.loads(out)["solver"]
    for name in ("std_errors", "sampling_std_errors", "model_std_errors", "model_sensitive"):
        assert list(solver[name]) == KEYS[:3]
    assert solver["whiteness_filter"]["channels"] == ["acc", "gyro"]
    assert set(solver["whiteness_all_channels"]) == {"before", "after"}
    # 72 s of drive: ten times twice 20 lags fit, so both alternatives are there
    assert set(solver["model_check"]) == {"all_channels_40_lags", "raw_channels_20_lags"}


@pytest.mark.slow
def test_estimate_reports_which_noise_filtered(capsys, files):
    road, drive = files
    status, out, _ = run(capsys, "estimate", drive, "--format", "json")
    assert status == 0
    assert json.loads(out)["noise"] == {"source": "assumed", "als": None}
    status, out, _ = run(capsys, "estimate", drive, "--format", "json", "--noise", "als",
                         "--truth", road)  # fmt: skip
    assert status == 0
    noise = json.loads(out)["noise"]
    assert noise["source"] == "als" and list(noise["als"])[:4] == KEYS
    status, out, _ = run(capsys, "estimate", drive, "--noise", "als", "--quiet")
    assert status == 0 and "noise from the drive (ALS" in out


def test_the_road_model_options_reach_the_fit(capsys, files):
    _, drive = files
    status, out, _ = run(capsys, "tune-noise", drive, "--format", "json", "--lags", "20")
    assert status == 0
    exact = json.loads(out)["solver"]
    assert (exact["road_window_m"], exact["rear"]) == (pytest.approx(0.0707, abs=1e-4), "exact")
    status, out, _ = run(capsys, "tune-noise", drive, "--format", "json", "--lags", "20",
                         "--road-window-m", "0.1", "--rear", "white")  # fmt: skip
    assert status == 0
    white = json.loads(out)["solver"]
    assert (white["road_window_m"], white["rear"]) == (0.1, "white")
    # the exact rear carries the shadow plant's outputs over the delay: 177 against 50 states
    assert exact["n_states"] > white["n_states"]
    status, _, err = run(capsys, "tune-noise", drive, "--road-window-m", "-1")
    assert status == 2 and "road_window_m" in err and err.count("\n") == 1


def test_too_many_lags_is_exit_2(capsys, files):
    _, drive = files
    status, _, err = run(capsys, "tune-noise", drive, "--lags", "2000")
    assert status == 2 and "too short for 2000 lags" in err and err.count("\n") == 1
