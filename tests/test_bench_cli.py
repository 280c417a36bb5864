"""The building blocks of ``analysis/bench_cli.py`` and the structure of its table.

No timing is asserted (the machine is shared and noisy). References: the ratios are
worked out by hand from made-up measurements; the peak memory of a process that holds
a known buffer (200 MiB of touched bytes) against one that holds nothing.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from analysis import bench_cli
from analysis.bench_cli import Measured, Sizes


def test_the_peak_is_the_commands_own_not_the_benchmarks(tmp_path):
    """A fork of this (numpy-laden) process would start at its high-water mark: the
    launcher keeps a bare interpreter small, and a 200 MiB buffer shows as 200 MiB."""
    bare = bench_cli.measure([sys.executable, "-S", "-c", "pass"], cwd=tmp_path)
    code = "b = bytearray(200 * 2**20); b[::4096] = b'x' * len(b[::4096])"
    big = bench_cli.measure([sys.executable, "-S", "-c", code], cwd=tmp_path)
    assert bare.peak_mib < 40.0 and bare.wall_s > 0.0
    assert 190.0 < big.peak_mib - bare.peak_mib < 260.0


def test_a_failing_command_raises_with_its_stderr(tmp_path):
    with pytest.raises(RuntimeError, match="exited 3: boom"):
        bench_cli.measure(
            [sys.executable, "-c", "import sys; sys.stderr.write('boom'); sys.exit(3)"],
            cwd=tmp_path,
        )


def test_the_synthetic_export_has_the_sizes_asked_for():
    export = bench_cli.synthetic_export(20.0, rate_hz=50.0)
    assert export.acc.n_samples == export.gyro.n_samples == 1000
    assert export.acc.rate_hz == pytest.approx(50.0)
    assert export.gps is not None and export.gps.n_fixes == 20  # 1 Hz over 20 s
    assert np.mean(export.acc.xyz[:, 2]) == pytest.approx(9.81, abs=0.05)  # gravity on z


def _made_up_results(**walls) -> dict:
    """Measurements with the given wall times (s) and peaks (MiB), the rest 1 s, 100 MiB."""
    names = ["import control", "start-up", *bench_cli.commands(bench_cli.QUICK)]
    peaks = walls.pop("peaks", {})
    return {name: Measured(walls.get(name, 1.0), peaks.get(name, 100.0)) for name in names}


def test_the_ratios_are_the_issues_with_their_targets():
    results = _made_up_results(
        **{"start-up": 1.0, "import control": 0.95, "estimate": 1.1, "estimate -o": 1.5},
        **{"calibrate": 2.5, "iri windows": 3.3, "iri whole": 1.0},
        **{"estimate 1x": 3.0, "estimate 2x": 5.0},
        peaks={"estimate 1x": 400.0, "estimate 2x": 900.0},
    )
    rows = bench_cli.ratio_rows(results, filterpy_s=5.0)
    by_name = {row.name.split(" (")[0]: row for row in rows}
    expected = {
        # filterpy 5 s over the estimate's 0.1 s past start-up: 50x; with -o 0.5 s: 10x
        "estimate 13 km per sample vs filterpy, no -o": (50.0, ">= 40", True),
        "estimate 13 km per sample vs filterpy, -o profile.csv": (10.0, ">= 15", False),
        "calibrate": (2.5, "<= 3x", True),
        "iri 200 m every 10 m / whole-profile iri": (3.3, "<= 3x", False),
        "estimate 1-hour 200 Hz peak memory": (400.0, "<= 512 MiB", True),
        "estimate 2x record / 1x: time": (2.0, "<= 2.2x", True),  # (5-1)/(3-1)
        "estimate 2x record / 1x: peak memory": (2.25, "<= 2.2x", False),
        "start-up / import control": (1.0 / 0.95, "<= 1.1x", True),
    }
    assert set(by_name) == set(expected)
    for name, (value, target, passed) in expected.items():
        row = by_name[name]
        assert row.value == pytest.approx(value, rel=1e-12), name
        assert (row.target, row.passed) == (target, passed), name


def test_the_cpu_ratios_are_worked_from_the_cpu_times():
    """Made-up CPU times, the ratios by hand: the wall times play no part."""
    cpu = {"import control": 0.8, "start-up": 1.0, "estimate": 1.2, "estimate -o": 1.5}
    cpu |= {"estimate 1x": 3.0, "estimate 2x": 6.0}
    results = {
        name: Measured(9.0, 100.0, cpu.get(name, 1.0))
        for name in ["import control", "start-up", *bench_cli.commands(bench_cli.QUICK)]
    }
    rows = bench_cli.cpu_ratio_rows(results, filterpy_cpu_s=10.0)
    values = [row.value for row in rows]
    # 10 / 0.2, 10 / 0.5, (6 - 1) / (3 - 1), 1 / 0.8
    assert values == pytest.approx([50.0, 20.0, 2.5, 1.25], rel=1e-12)
    assert [row.passed for row in rows] == [True, True, False, False]


def test_the_table_has_one_line_per_ratio_with_its_verdict():
    rows = bench_cli.ratio_rows(_made_up_results(**{"start-up": 0.5}), filterpy_s=1.0)
    lines = bench_cli.ratio_table(rows).splitlines()
    assert lines[0].split() == ["ratio", "value", "target", "result"]
    assert len(lines) == 1 + len(rows) == 9
    for line, row in zip(lines[1:], rows):
        assert line.startswith(row.name) and line.endswith("PASS" if row.passed else "FAIL")
        assert row.target in line


def test_the_baseline_and_the_command_take_turns(tmp_path):
    """Each run appends its letter to a log: the order is a, b, a, b, a, b."""

    def letter(text):
        return [sys.executable, "-S", "-c", f"open('log', 'a').write({text!r})"]

    medians = bench_cli.interleaved_medians(
        {"a": letter("a"), "b": letter("b")}, cwd=tmp_path, repeats=3
    )
    assert (tmp_path / "log").read_text() == "ababab"
    assert list(medians) == ["a", "b"]
    assert all(m.wall_s > 0 and m.peak_mib > 0 and m.cpu_s >= 0 for m in medians.values())


def test_paired_work_subtracts_the_start_up_of_the_same_turn():
    """Exact arithmetic: the turns' loads drift (start-up 4, 5, 6 s); the command works
    1.0, 1.5, 0.5 s past each: the paired median is 1.0 s, while the difference of the
    medians (6.5 - 5.0 = 1.5 s) mixes the drift in."""
    start = [Measured(4.0, 10.0, 3.0), Measured(5.0, 10.0, 3.5), Measured(6.0, 10.0, 4.0)]
    runs = [Measured(5.0, 50.0, 3.5), Measured(6.5, 60.0, 4.5), Measured(6.5, 55.0, 4.2)]
    paired = bench_cli.paired_work(runs, start)
    assert paired.work_s == pytest.approx(1.0)  # median of 1.0, 1.5, 0.5
    assert paired.work_cpu_s == pytest.approx(0.5)  # median of 0.5, 1.0, 0.2
    assert (paired.wall_s, paired.peak_mib, paired.cpu_s) == (6.5, 55.0, 4.2)  # medians
    assert paired.wall_s - bench_cli._median(start).wall_s == pytest.approx(1.5)


def test_the_ratios_use_the_paired_work_where_it_was_measured():
    walls = {"start-up": 1.0, "estimate": 3.0, "estimate -o": 2.0, "estimate 1x": 3.0}
    results = _made_up_results(**walls, **{"estimate 2x": 5.0})
    results = {name: Measured(m.wall_s, m.peak_mib, 2.0) for name, m in results.items()}
    results["start-up"] = Measured(1.0, 100.0, 1.0)
    results["estimate"] = Measured(3.0, 100.0, 1.0, work_s=0.1, work_cpu_s=0.2)
    by_name = {row.name.split(" (")[0]: row for row in bench_cli.ratio_rows(results, 5.0)}
    assert by_name["estimate 13 km per sample vs filterpy, no -o"].value == pytest.approx(50.0)
    cpu = {row.name.split(" (")[0]: row for row in bench_cli.cpu_ratio_rows(results, 5.0)}
    assert cpu["CPU: estimate 13 km vs filterpy, no -o"].value == pytest.approx(25.0)


def test_the_package_the_commands_import_is_compiled_once(tmp_path):
    """A stand-in package ``hcobs`` in the commands' folder (first on their path): its two
    modules get bytecode that the import system accepts, and a second call has none to do."""
    import importlib.util

    package = tmp_path / "hcobs"
    package.mkdir()
    (package / "__init__.py").write_text("")
    (package / "part.py").write_text("VALUE = 1\n")
    said = []
    assert bench_cli.precompile_package(tmp_path, say=said.append) == 2
    assert "compiled 2 of 2 modules" in said[-1] and str(package) in said[-1]
    for source in ("__init__.py", "part.py"):
        cached = Path(importlib.util.cache_from_source(str(package / source)))
        assert cached.read_bytes()[:4] == importlib.util.MAGIC_NUMBER
    assert bench_cli.precompile_package(tmp_path, say=said.append) == 0
    assert "all 2 modules up to date" in said[-1]


TINY = Sizes(  # the shortest drives the estimate takes (a segment of 13.3 s at least)
    drive_km=0.2,
    long_s=20.0,
    long_rate_hz=50.0,
    iri_km=0.5,
    export_s=20.0,
    calibrate=("--generations", "2", "--population", "10", "--runs", "1", "--no-refine"),
    repeats=1,
)


@pytest.mark.slow
def test_every_command_runs_on_tiny_inputs_and_fills_the_tables(tmp_path):
    """The quick mode's steps end to end at tiny sizes: every process measured."""
    bench_cli.make_inputs(tmp_path, TINY, say=lambda _text: None)
    results = bench_cli.run_commands(tmp_path, TINY, say=lambda _text: None)
    assert list(results) == ["import control", "start-up", *bench_cli.commands(TINY)]
    assert all(r.wall_s > 0 and r.peak_mib > 0 for r in results.values())
    assert (tmp_path / "profile.csv").is_file() and (tmp_path / "imported.csv").is_file()
    assert "IRI" in (tmp_path / "iri-windows.txt").read_text()
    filterpy_s, samples = bench_cli.filterpy_seconds(tmp_path / "drive.csv")
    assert filterpy_s > 0 and abs(samples - 2400) <= 1  # 200 m at 30 km/h, 100 Hz: 24 s
    measurements = bench_cli.measurement_table(results, filterpy_s, samples)
    assert all(name in measurements for name in results)
    assert len(bench_cli.ratio_rows(results, filterpy_s)) == 8
