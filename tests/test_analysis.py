"""The analysis scripts' building blocks, and the quick mode of self_calibration_accuracy."""

import json

import numpy as np
import pytest

from analysis.table6_readings import PRINTED_VALUES, readings
from hcobs.vehicles import preset


def test_table6_readings_cover_the_sign_choices_and_the_preset():
    rows = readings()
    labels = [label for label, _ in rows]
    assert len(set(labels)) == 9 and labels[-1] == "as printed"
    assert rows[-1][1] == PRINTED_VALUES
    t3, t6 = preset("table3"), preset("table6")
    signs = set()
    for _, values in rows[:-1]:
        # each reading moves cf, cr, kr off Table 3 by the relative errors printed in the
        # paper's Table 6 (8.1, 2.2 and 8.3 %)
        rel = {k: values[k] / getattr(t3, k) - 1 for k in ("cf", "cr", "kr")}
        np.testing.assert_allclose(np.abs(list(rel.values())), [0.081, 0.022, 0.083], rtol=1e-12)
        signs.add(tuple(np.sign(list(rel.values()))))
    assert len(signs) == 8
    # the preset is exactly one of the eight
    matches = [
        label
        for label, v in rows[:-1]
        if all(np.isclose(v[k], getattr(t6, k), rtol=1e-12) for k in v)
    ]
    assert matches == ["cf- cr- kr+"]


def test_self_calibration_accuracy_scales_the_adapted_parameters_only():
    from analysis.self_calibration_accuracy import scaled_nominal

    adapt = ("cf", "kr", "Lf")
    car, base = scaled_nominal("table6", 1.3, adapt), preset("table6")
    for name, value in base.parameters().items():
        factor = 1.3 if name in adapt else 1.0  # exact arithmetic on the preset's values
        assert getattr(car, name) == value * factor, name
    assert "." not in car.name  # python-control refuses a "." in the models' names


def test_self_calibration_accuracy_gps_bias_scales_the_recorded_speeds_only():
    from analysis.self_calibration_accuracy import Drive, _recording

    plain = _recording(Drive(36.0, 4), 60.0)
    biased = _recording(Drive(36.0, 4, gps_bias=0.01), 60.0)
    fixes = np.isfinite(plain.speed_mps)
    np.testing.assert_array_equal(np.isfinite(biased.speed_mps), fixes)
    # the simulation's true speed is 10 m/s; the phone reports it 1 % too fast
    np.testing.assert_allclose(plain.speed_mps[fixes], 10.0, rtol=1e-12)
    np.testing.assert_allclose(biased.speed_mps[fixes], 10.1, rtol=1e-12)
    np.testing.assert_array_equal(biased.acc_mps2, plain.acc_mps2)


def _row(case, after, true, before=(9.0, 9.0, 9.0)):
    sides = ("front", "rear", "track")
    drive = {"before": dict(zip(sides, before)), "after": dict(zip(sides, after)),
             "true": dict(zip(sides, true))}  # fmt: skip
    return {"case": case, "fit": [drive], "validation": [drive], "parameters": {}, "seconds": 7.0,
            "cpu_seconds": 6.0}  # fmt: skip


def test_self_calibration_accuracy_acceptance_lines_compare_with_the_issue_targets():
    from analysis.self_calibration_accuracy import acceptance

    main = [_row("a", (3.0, 2.0, 2.5), (1.0, 1.0, 1.0)), _row("b", (1.0, 2.9, 1.0), (1, 1, 1))]
    speeds = [_row("c", (5.0, 2.0, 3.0), (4.5, 2.5, 1.9))]  # gaps 0.5, -0.5, 1.1 points
    lines = acceptance(
        {"main": main, "speeds": speeds, "nominal": [_row("d", (3.1, 1, 1), (1, 1, 1))]}
    )
    by_line = {line["line"]: line for line in lines}
    fit = next(v for k, v in by_line.items() if k.startswith("30-50") and k.endswith("fit drives"))
    assert fit["worst_after"] == {"front": 3.0, "rear": 2.9, "track": 2.5} and fit["met"]
    high = next(v for k, v in by_line.items() if k.startswith("70-130"))
    assert high["largest_gap_points"] == {"front": 0.5, "rear": -0.5, "track": 1.1}
    assert high["largest_abs_gap_points"]["rear"] == 0.5 and high["met"] is False
    robust = [v for k, v in by_line.items() if k.startswith("robustness, d")]
    assert len(robust) == 2 and not any(line["met"] for line in robust)  # front 3.1 > 3
    timing = next(v for k, v in by_line.items() if k.startswith("one 1000 m drive"))
    assert timing["fits"] == 4 and timing["largest_cpu_seconds"] == 6.0 and timing["met"]


@pytest.mark.slow
def test_self_calibration_accuracy_quick_runs_and_reports_every_figure(tmp_path):
    from analysis.self_calibration_accuracy import main
    from hcobs.pipeline.self_calibration import DEFAULT_ADAPT

    summary = main(["--quick", "-o", str(tmp_path)])
    written = json.loads((tmp_path / "self_calibration_accuracy.json").read_text())
    assert written["acceptance"] == summary["acceptance"]
    (row,) = written["parts"]["quick"]
    assert list(row["parameters"]) == list(DEFAULT_ADAPT)
    assert row["criterion_after"] < row["criterion_before"]  # the fit lowers the disagreement
    for drive in row["fit"] + row["validation"]:
        # the simulation's own car against table6 (Case 2): the rear is the worse of the two
        assert drive["true"]["rear"] < drive["before"]["rear"]
        assert all(set(drive[k]) == {"front", "rear", "track"} for k in ("before", "after"))
    assert row["seconds"] > 0 and row["evaluations"] > 0


def test_self_calibration_accuracy_pairs_the_truths_own_error_with_after():
    from analysis.self_calibration_accuracy import _truth_pairs

    rows = [
        _row("seed 1", (2.3, 1.0, 1.0), (2.4, 0.5, 0.5)),  # the true model over 2 %: not worse
        _row("seed 2", (2.1, 1.0, 1.0), (0.5, 0.5, 0.5)),  # 2.1 > max(2, 0.5): worse
    ]
    pairs = _truth_pairs(rows)
    assert [p["not_worse"] for p in pairs["per_drive"]] == [True, False]
    assert [p["true_within_2_percent"] for p in pairs["per_drive"]] == [False, True]
    assert pairs["met"] is False and pairs["per_drive"][0]["true"] == "2.40/0.50/0.50"


def test_self_calibration_accuracy_identifiability_is_the_posterior_of_the_fisher():
    from types import SimpleNamespace

    from analysis.self_calibration_accuracy import _identifiability, _weakest_direction

    # closed form for a diagonal information I and prior std s: posterior std
    # (I + 1/s^2)^-1/2, the drives' alone I^-1/2
    result = SimpleNamespace(
        fisher=np.diag([400.0, 100.0]),
        prior_std=np.array([0.3, 0.1]),
        parameters={"cf": 0, "mf": 0},
    )
    out = _identifiability(result)
    assert out["mf"]["posterior_std_percent"] == pytest.approx(100 / np.sqrt(200.0), abs=0.005)
    assert out["mf"]["drives_std_percent"] == pytest.approx(10.0, abs=0.005)
    assert out["mf"]["ratio_to_prior"] == pytest.approx(1 / np.sqrt(2.0), abs=5e-4)
    assert out["cf"]["drives_std_percent"] == pytest.approx(5.0, abs=0.005)
    # in prior units: 400 * 0.09 = 36 and 100 * 0.01 = 1, the weakest 1
    assert _weakest_direction(result) == pytest.approx(1.0)
