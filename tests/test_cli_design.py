"""Tests of `hcobs design` and `hcobs report observability` (the JSON contract, errors)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from tests._cli import run


def test_design_json_contract(capsys):
    status, out, _ = run(capsys, "design", "--sensors", "acc,gyro,disp,angle", "--format", "json")
    assert status == 0
    report = json.loads(out)
    keys = {"vehicle", "natural_frequencies_hz", "modes", "observability", "spatial_band"}
    assert keys <= set(report)
    # Paper: Table 3 frequencies; Table 2 (four channels observable); Table 7 formulas.
    assert [round(f, 2) for f in report["natural_frequencies_hz"]] == [1.11, 1.46, 8.43, 10.02]
    assert [m["label"] for m in report["modes"]] == [
        "bounce",
        "pitch",
        "rear axle hop",
        "front axle hop",
    ]
    assert set(report["modes"][0]) >= {
        "label",
        "frequency_hz",
        "damped_frequency_hz",
        "damping_ratio",
    }
    obs = report["observability"]
    assert (obs["rank"], obs["n_states"], obs["observable"]) == (12, 12, True)
    assert obs["unobservable_directions"] == []
    band = {row["speed_kmh"]: row for row in report["spatial_band"]}
    assert sorted(band) == [10, 30, 50, 70, 100, 130]
    # docs/method.md §6: lower = 0.15 Hz / V and upper = 50 Hz / V, V in m/s.
    assert band[30]["lower_cycles_per_m"] == pytest.approx(0.15 / (30 / 3.6))
    assert band[30]["upper_cycles_per_m"] == pytest.approx(50 / (30 / 3.6))


def test_design_table7_to_printed_precision(capsys):
    # Paper, Table 7. docs/method.md §6: the printed values are truncated or rounded (30 km/h gives
    # 0.018 by the formula, printed 0.017; 70 km/h 0.0077, printed 0.007), so compare them to
    # their printed precision: within 10 % of our value.
    printed = {
        10: (18, 0.05),
        30: (6, 0.017),
        50: (3.6, 0.01),
        70: (2.5, 0.007),
        100: (1.8, 0.005),
        130: (1.4, 0.004),
    }
    _, out, _ = run(capsys, "design", "--sensors", "acc,gyro,disp,angle", "--format", "json")
    for row in json.loads(out)["spatial_band"]:
        upper, lower = printed[int(row["speed_kmh"])]
        assert abs(upper - row["upper_cycles_per_m"]) <= 0.1 * row["upper_cycles_per_m"]
        assert abs(lower - row["lower_cycles_per_m"]) <= 0.1 * row["lower_cycles_per_m"]


def test_design_unobservable_set_explains_and_suggests(capsys):
    status, out, _ = run(capsys, "design", "--sensors", "acc,gyro", "--format", "json")
    obs = json.loads(out)["observability"]
    assert status == 0 and obs["rank"] == 9 and not obs["observable"]
    texts = [d["description"] for d in obs["unobservable_directions"]]
    assert any("front profile" in t for t in texts) and any("ramp" in t for t in texts)
    assert obs["smallest_additions"] == [["disp@1.80", "angle"]]
    status, text, _ = run(capsys, "design", "--sensors", "acc,gyro")
    assert "NOT observable" in text and "disp@1.80 + angle" in text


def test_design_markdown_and_output_file(capsys, tmp_path):
    target = tmp_path / "design.md"
    status, out, _ = run(
        capsys, "design", "--sensors", "acc@0.43,acc@2.47,gyro", "--format", "md", "-o", str(target)
    )
    assert status == 0 and out == ""
    text = target.read_text()
    assert text.startswith("# hcobs design: acc@0.43, acc@2.47, gyro") and "| bounce |" in text


def test_report_observability_reproduces_table2(capsys):
    status, out, _ = run(capsys, "report", "observability", "--format", "json")
    rows = {tuple(r["sensors"]): r for r in json.loads(out)["rows"]}
    assert status == 0 and len(rows) == 31  # every non-empty subset of five channels
    # Paper, Table 2.
    expected = {
        ("acc", "gyro"): False,
        ("gyro", "vel"): False,
        ("disp", "angle"): True,
        ("disp",): False,
        ("angle",): False,
    }
    for key, observable in expected.items():
        assert rows[key]["observable"] is observable
        assert set(rows[key]) == {"sensors", "location_m", "rank", "n_states", "observable"}


def test_report_observability_ten_state_model(capsys):
    _, out, _ = run(
        capsys,
        "report",
        "observability",
        "--model",
        "10",
        "--sensors",
        "disp,angle",
        "--format",
        "json",
    )
    assert [r["n_states"] for r in json.loads(out)["rows"]] == [10, 10, 10]


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (["design", "--sensors", "acc,baro"], "got 'baro'"),
        (["design", "--sensors", "acc", "--location", "inf"], "--location"),
        (["design", "--sensors", "acc", "--vehicle", "nope"], "vehicle must be a preset"),
        (["design", "--sensors", "acc", "--speeds-kmh", "10,-3"], "speed"),
        (["report", "observability", "--sensors", "acc,acc"], "listed twice"),
    ],
)
def test_bad_input_exits_2_with_one_line(capsys, argv, fragment):
    status, out, err = run(capsys, *argv)
    assert status == 2 and out == ""
    assert fragment in err and len(err.strip().splitlines()) == 1


def test_bad_vehicle_files(capsys, tmp_path):
    bad = tmp_path / "car.toml"
    bad.write_text("mH = 840\n")
    status, _, err = run(capsys, "design", "--sensors", "acc", "--vehicle", str(bad))
    assert status == 2 and "missing key 'mf'" in err
    bad.write_text("[[[")
    status, _, err = run(capsys, "design", "--sensors", "acc", "--vehicle", str(bad))
    assert status == 2 and "malformed TOML" in err


def test_failed_run_keeps_existing_output(capsys, tmp_path):
    target = tmp_path / "report.txt"
    target.write_text("precious")
    status, _, _ = run(capsys, "design", "--sensors", "baro", "-o", str(target))
    assert status == 2 and target.read_text() == "precious"
    assert list(tmp_path.iterdir()) == [target]  # no temporary file left behind


def test_console_script_has_no_traceback():
    # The installed entry point: a real process, exit 2, one line, no traceback.
    proc = subprocess.run(
        [sys.executable, "-m", "hcobs", "design", "--sensors", "acc,baro"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
