"""Tests of `hcobs report sensitivity`: JSON contract, renderers, files, errors, headless Chromium.

Reference values: the library's own sensitivities
(:func:`hcobs.sensitivity.hump_sensitivity`,
themselves checked against finite differences in test_sensitivity.py), the PNG header of
every embedded figure (width and height read from its IHDR chunk), and the paper's findings
(section 3.3) in a measurable form.
"""

from __future__ import annotations

import base64
import json
import re

import numpy as np
import pytest

from hcobs.cli import build_parser, main
from hcobs.sensitivity import hump_sensitivity
from hcobs.vehicles import preset
from tests._cli import run
from tests._html import (
    CHROMIUM,
    PNG_SIGNATURE,
    SKIP_REASON,
    chromium,
    embedded_png_sizes,
    images_as_loaded,
    png_size,
)

#: Parameters of the lighter runs: Figs. 8-11's stiffnesses plus the masses the
#: identifiability table needs (total mass known).
PARAMS = "mH,mf,mr,kf,kr,ktf,ktr"


@pytest.fixture(scope="module")
def json_report():
    """The JSON report at the paper's three locations and 10, 20, 50 km/h (one run)."""
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        status = main(
            [
                "report",
                "sensitivity",
                "--format",
                "json",
                "--parameters",
                PARAMS,
                "--speed-kmh",
                "10,20,50",
            ]
        )
    assert status == 0
    return json.loads(buf.getvalue())


@pytest.fixture(scope="module")
def html_report(tmp_path_factory):
    folder = tmp_path_factory.mktemp("html") / "report"
    status = main(
        ["report", "sensitivity", "--format", "html", "--location", "2.87,1.4", "-o", str(folder)]
    )
    assert status == 0
    return folder / "sensitivity.html"


# ------------------------------------------------------------------------------- JSON


def test_json_rows_contract(json_report):
    rows = json_report["rows"]
    assert all(
        set(r) == {"parameter", "channel", "location_m", "speed_kmh", "peak_relative"} for r in rows
    )
    params = PARAMS.split(",")
    assert json_report["parameters"] == params
    assert json_report["locations_m"] == [2.87, 1.8, 1.4]
    assert json_report["speeds_kmh"] == [10.0, 20.0, 50.0]
    assert len(rows) == len(params) * 2 * 3 * 3
    assert "series" not in json_report  # the curves live in the figures
    assert {"vehicle", "drive", "ratios", "frequency", "identifiability"} <= set(json_report)
    assert json_report["drive"]["shape"] == "half-sine"
    assert (json_report["drive"]["hump_length_m"], json_report["drive"]["hump_height_m"]) == (
        0.30,
        0.05,
    )


def test_json_peaks_are_the_library_sensitivities(json_report):
    car = preset("table3")
    hs = hump_sensitivity(car, parameters=PARAMS, sensors="acc@1.8,gyro", speed_mps=20 / 3.6)
    peak = hs.peak_relative()
    rows = {
        (r["parameter"], r["channel"], r["location_m"], r["speed_kmh"]): r["peak_relative"]
        for r in json_report["rows"]
    }
    for i, p in enumerate(hs.parameters):
        assert rows[(p, "acc", 1.8, 20.0)] == pytest.approx(peak[i, 0], rel=1e-12)
        assert rows[(p, "gyro", 1.8, 20.0)] == pytest.approx(peak[i, 1], rel=1e-12)
        # Definition: max over time of |p dy/dp| over the default hump drive.
        assert peak[i, 0] == pytest.approx(np.max(np.abs(hs.series(p, "acc@1.80"))))


def test_json_shows_the_papers_findings(json_report):
    rows = {
        (r["parameter"], r["channel"], r["location_m"], r["speed_kmh"]): r["peak_relative"]
        for r in json_report["rows"]
    }
    # Gyro independent of the phone location (rigid body).
    for p in PARAMS.split(","):
        for kmh in (10.0, 20.0, 50.0):
            assert (
                rows[(p, "gyro", 2.87, kmh)]
                == rows[(p, "gyro", 1.8, kmh)]
                == rows[(p, "gyro", 1.4, kmh)]
            )
    # Rear/front tyre ratio of acc: 6.1, 3.3, 1.3 at 10 km/h (independent finite differences).
    ratio = {
        (r["location_m"], r["speed_kmh"]): r["ratio"]
        for r in json_report["ratios"]
        if (r["rear"], r["front"]) == ("ktr", "ktf")
    }
    for d, spec in ((2.87, 6.1), (1.8, 3.3), (1.4, 1.3)):
        assert ratio[(d, 10.0)] == pytest.approx(spec, rel=0.05)
    assert ratio[(2.87, 10.0)] > ratio[(1.8, 10.0)] > ratio[(1.4, 10.0)]
    # Suspension stiffness sensitivities fall steadily from 10 to 50 km/h.
    for p in ("kf", "kr"):
        for ch, d in (("acc", 2.87), ("acc", 1.8), ("acc", 1.4), ("gyro", 1.8)):
            values = [rows[(p, ch, d, kmh)] for kmh in (10.0, 20.0, 50.0)]
            assert values[0] > values[1] > values[2], (p, ch, d)


def test_json_identifiability_table(json_report):
    ident = json_report["identifiability"]
    assert ident["total_mass_known"] is True
    assert len(ident["rows"]) == 9  # 3 locations x 3 speeds
    first = ident["rows"][0]
    assert (first["location_m"], first["speed_kmh"]) == (2.87, 10.0)
    assert set(first["crb_relative"]) == set(PARAMS.split(","))
    assert all(0 < v < 1 for v in first["crb_relative"].values())
    corr = np.array(first["correlation"])
    assert np.allclose(np.diag(corr), 1.0) and np.allclose(corr, corr.T, atol=1e-6)
    # Above the rear axle the rear tyre is bounded tighter than the front one.
    assert first["crb_relative"]["ktr"] < first["crb_relative"]["ktf"]
    freq = json_report["frequency"][0]
    assert set(freq) == {
        "parameter",
        "channel",
        "location_m",
        "input",
        "peak_relative",
        "peak_frequency_hz",
    }


# ------------------------------------------------------------------------------- text, md


def test_text_and_markdown_to_stdout(capsys):
    status, out, _ = run(
        capsys, "report", "sensitivity", "--parameters", PARAMS, "--location", "2.87"
    )
    assert status == 0
    assert "Peak relative sensitivity" in out and "ktr/ktf" in out and "Cramér–Rao" in out
    line = next(ln for ln in out.splitlines() if ln.strip().startswith("ktr "))
    assert float(line.split()[1]) == pytest.approx(33.01, rel=1e-3)
    status, md, _ = run(
        capsys,
        "report",
        "sensitivity",
        "--parameters",
        PARAMS,
        "--location",
        "2.87",
        "--format",
        "md",
    )
    assert status == 0 and md.startswith("# hcobs report sensitivity")
    assert "| parameter |" in md and "![" not in md  # no figure files on stdout


def test_markdown_folder_writes_linked_figures(tmp_path, capsys):
    out = tmp_path / "md"
    status, stdout, _ = run(
        capsys,
        "report",
        "sensitivity",
        "--parameters",
        PARAMS,
        "--location",
        "1.8",
        "--format",
        "md",
        "-o",
        str(out),
    )
    assert status == 0 and stdout == ""
    md = (out / "sensitivity.md").read_text(encoding="utf-8")
    links = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)
    assert "sensitivity_gyro_10kmh.png" in links and "sensitivity_acc_1p80_10kmh.png" in links
    for link in links:
        assert (out / link).read_bytes()[:8] == PNG_SIGNATURE
    assert sorted(p.name for p in out.iterdir()) == sorted([*links, "sensitivity.md"])


# ------------------------------------------------------------------------------- HTML


def test_html_is_self_contained(html_report):
    text = html_report.read_text(encoding="utf-8")
    assert text.startswith("<!DOCTYPE html>")
    assert not re.search(r"(src|href)=\"(https?:)?//", text)  # nothing from the network
    images = re.findall(r'<img alt="[^"]*" src="data:image/png;base64,([A-Za-z0-9+/=]+)"', text)
    # gyro, acc at two locations, frequency, identifiability (one speed: no speed figure)
    assert len(images) == 5 == text.count("<img")
    for data in images:
        width, height = png_size(base64.b64decode(data))
        assert width > 300 and height > 200


@pytest.mark.skipif(CHROMIUM is None, reason=SKIP_REASON)
def test_html_figures_load_in_headless_chromium(html_report, tmp_path):
    text = html_report.read_text(encoding="utf-8")
    expected = embedded_png_sizes(text)
    loaded = images_as_loaded(text, tmp_path)
    assert len(loaded) == len(expected) == 5
    for (complete, width, height), (png_w, png_h) in zip(loaded, expected):
        assert complete and width > 0 and (width, height) == (png_w, png_h)
    # A screenshot of the report itself (looked at by a person; here: written, not blank).
    shot = tmp_path / "shot.png"
    chromium(
        "--window-size=1200,2400", f"--screenshot={shot}", html_report.as_uri(), tmp_path=tmp_path
    )
    data = shot.read_bytes()
    assert png_size(data) == (1200, 2400)
    assert len(data) > 50_000  # a page of text and plots, not a blank canvas


# ------------------------------------------------------------------------------- errors


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--location", "1.8,x"], "--location must be a finite number"),
        (["--speed-kmh", "0"], "speed (km/h) must be positive"),
        (["--parameters", "kf,L"], "parameter must be one of"),
        (["--noise-std", "0.01"], "--noise-std must be two positive numbers"),
        (["--vehicle", "nowhere.toml"], "vehicle must be a preset"),
        (["--parameters", "kf,kr"], "must include mH, mf and mr"),
    ],
)
def test_bad_input_exits_2_with_one_line_and_no_output(tmp_path, capsys, args, message):
    out = tmp_path / "out"
    status, stdout, err = run(capsys, "report", "sensitivity", *args, "-o", str(out))
    assert status == 2 and stdout == ""
    assert len(err.strip().splitlines()) == 1 and message in err
    assert not out.exists()


def test_output_must_be_a_folder(tmp_path, capsys):
    target = tmp_path / "file.txt"
    target.write_text("keep me", encoding="utf-8")
    status, _, err = run(capsys, "report", "sensitivity", "-o", str(target))
    assert status == 2 and "must be a folder" in err
    assert target.read_text(encoding="utf-8") == "keep me"
    status, _, err = run(capsys, "report", "sensitivity", "-o", str(tmp_path / "a" / "b"))
    assert status == 2 and "does not exist" in err


def test_report_group_lists_both_reports():
    # report_sensitivity adds itself to the `report` group that cli/design.py defines.
    parser = build_parser()
    report = parser._subparsers._group_actions[0].choices["report"]
    kinds = report._subparsers._group_actions[0].choices
    assert {"observability", "sensitivity"} <= set(kinds)
