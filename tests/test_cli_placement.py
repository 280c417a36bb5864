"""Tests of `hcobs design --place` and `--place-phones` (the JSON contract, text, errors)."""

from __future__ import annotations

import json

import pytest

from tests._cli import run

CANDIDATES = "acc@0.4,acc@1.8,gyro,disp@2.6,angle"


def _placement(capsys, *argv):
    status, out, err = run(capsys, "design", *argv, "--format", "json")
    assert status == 0, err
    return json.loads(out)["placement"]


def test_place_json_contract(capsys):
    placement = _placement(capsys, "--place", "3", "--candidates", CANDIDATES, "--speeds-kmh", "50")
    assert {"chosen", "objective_m2", "bound_m2", "method", "exhaustive", "ranking"} <= set(
        placement
    )
    # Labels as design writes them: two decimals for located channels.
    assert set(placement["chosen"]) <= {"acc@0.40", "acc@1.80", "gyro", "disp@2.60", "angle"}
    assert len(placement["chosen"]) == 3
    assert placement["method"] == "exhaustive" and placement["exhaustive"] is True
    assert placement["bound_m2"] == placement["objective_m2"]  # certified by enumeration
    assert placement["ranking"][0] == {
        "sensors": placement["chosen"],
        "objective_m2": placement["objective_m2"],
    }
    objectives = [entry["objective_m2"] for entry in placement["ranking"]]
    assert objectives == sorted(objectives)


def test_place_objective_equals_design_accuracy(capsys):
    placement = _placement(
        capsys, "--place", "3", "--candidates", CANDIDATES, "--speeds-kmh", "30,90"
    )
    status, out, _ = run(
        capsys,
        "design",
        "--sensors",
        ",".join(placement["chosen"]),
        "--accuracy",
        "--speeds-kmh",
        "30,90",
        "--format",
        "json",
    )
    assert status == 0
    rows = json.loads(out)["estimation_accuracy"]["rows"]
    j = sum(r["smoother_front_std_m"] ** 2 + r["smoother_rear_std_m"] ** 2 for r in rows) / 2
    assert placement["objective_m2"] == pytest.approx(j, rel=1e-9)


def test_place_text(capsys):
    status, out, _ = run(
        capsys, "design", "--place", "2", "--candidates", CANDIDATES, "--speeds-kmh", "50"
    )
    assert status == 0
    assert "chosen:     disp@2.60, angle" in out
    assert "method:     exhaustive" in out and "ranking:" in out


@pytest.mark.slow
def test_place_relaxation_reports_its_bound_and_gap(capsys):
    placement = _placement(
        capsys,
        "--place",
        "3",
        "--candidates",
        CANDIDATES,
        "--speeds-kmh",
        "50",
        "--place-method",
        "relaxation",
    )
    assert placement["method"] == "relaxation+swap" and placement["exhaustive"] is False
    assert 0 < placement["bound_m2"] <= placement["objective_m2"]
    assert placement["gap_m2"] == pytest.approx(placement["objective_m2"] - placement["bound_m2"])
    assert set(placement["relaxation"]["weights"]) == {
        "acc@0.40",
        "acc@1.80",
        "gyro",
        "disp@2.60",
        "angle",
    }


def test_place_phones_json(capsys):
    placement = _placement(
        capsys, "--place-phones", "2", "--locations", "0:2.8:0.7", "--speeds-kmh", "50"
    )
    assert placement["phones"] == 2
    assert placement["candidate_locations_m"] == [0.0, 0.7, 1.4, 2.1, 2.8]
    assert len(placement["locations_m"]) == 2
    a, b = placement["locations_m"]
    assert placement["chosen"] == [
        f"acc@{a:.2f}",
        f"disp@{a:.2f}",
        f"acc@{b:.2f}",
        f"disp@{b:.2f}",
        "gyro",
        "angle",
    ]
    assert all("locations_m" in entry for entry in placement["ranking"])


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--place", "6", "--candidates", CANDIDATES], "at most the 5 candidates"),
        (["--place", "2", "--candidates", "acc,sonar"], "sensor channel must be one of"),
        (["--place", "2", "--candidates", "acc@7,disp,angle"], "must lie on the body"),
        (["--place-phones", "1", "--locations=-3:0:0.5"], "must lie on the body"),
        (["--place-phones", "1", "--locations", "0:2.8"], "--locations must be A:B:STEP"),
        (["--place-phones", "1", "--locations", "0:x:0.1"], "--locations must be A:B:STEP"),
        (["--place-phones", "1", "--locations", "2:1:0.1"], "A <= B"),
        (["--place", "2", "--candidates", CANDIDATES, "--sensors", "acc"], "--sensors does not"),
        (["--place", "two", "--candidates", CANDIDATES], "--place must be a whole number"),
        (["--place", "2"], "needs --candidates"),
        (["--place-phones", "1"], "needs --locations"),
        (["--place", "2", "--place-phones", "1", "--candidates", "acc"], "alternatives"),
        (["--candidates", CANDIDATES, "--sensors", "acc"], "goes with --place"),
        ([], "--sensors is required"),
        (["--place", "2", "--candidates", CANDIDATES, "--format", "md"], "text or json"),
        (["--place-phones", "1", "--locations", "0:1:0.5", "--vehicle", "golden-car"], "pitches"),
    ],
)
def test_bad_input_exits_2_with_one_line(capsys, argv, message):
    status, out, err = run(capsys, "design", *argv, "--speeds-kmh", "50")
    assert status == 2
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], err


def test_help_states_the_exhaustive_limit(capsys):
    from hcobs.report.placement import EXHAUSTIVE_LIMIT

    status, out, _ = run(capsys, "design", "--help")
    assert status == 0
    assert f"at most {EXHAUSTIVE_LIMIT}" in " ".join(out.split())
