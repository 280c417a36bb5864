"""Tests of ``hcobs fleet``: the JSON summary, exit statuses, OUTDIR, and map.html in Chromium.

The drives are the simulated fleet of tests/test_fleet_run.py (recording CSVs and two
unreadable inputs); the map page is rendered in headless Chromium (Debian's package,
tests/_html.py) and its SVG, hover text, legend and scale bar are read back from the DOM.
"""

from __future__ import annotations

import json
import re

import pytest

from hcobs.cli import main
from tests._html import CHROMIUM, SKIP_REASON, chromium
from tests.test_fleet_run import write_fleet

SEGMENT_M = "50"


@pytest.fixture(scope="module")
def drives(tmp_path_factory):
    return write_fleet(tmp_path_factory.mktemp("drives"), n_drives=3, seed=8)


@pytest.fixture(scope="module")
def fused(drives, tmp_path_factory):
    """``(status, OUTDIR, (stdout, stderr))`` of a JSON run on the drives and the bad inputs."""
    import contextlib
    import io

    good, bad = drives
    outdir = tmp_path_factory.mktemp("cli") / "new" / "fleet-out"  # created by the command
    argv = ["fleet", *good, *bad, "-o", str(outdir), "--vehicle", "table3"]
    argv += ["--segment-m", SEGMENT_M, "--workers", "2", "--format", "json", "--quiet"]
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = main(argv)
    return status, outdir, (out.getvalue(), err.getvalue())


def test_json_summary_and_exit_0(fused, drives):
    status, outdir, (out, err) = fused
    good, bad = drives
    assert status == 0 and err == ""  # --quiet: no progress, no wrote lines
    report = json.loads(out)
    assert set(report["timing"]) >= {"setup_s", "drives_s", "fusion_s"}
    assert all(report["timing"][k] >= 0 for k in ("setup_s", "drives_s", "fusion_s"))
    assert report["timing"]["setup_s"] > 0  # a local cluster was started
    assert report["n_inputs"] == 5 and report["n_fused"] == 3 and report["n_failed"] == 2
    assert report["cache"] == {"hits": 0, "misses": 5}
    assert report["engine"] == "local 2 workers" and report["n_segments"] > 0
    statuses = {row["file"]: (row["status"], row["reason"]) for row in report["drives"]}
    assert all(statuses[path][0] == "failed" and statuses[path][1] for path in bad)
    assert all(statuses[path][0] == "ok" for path in good)
    assert sorted(report["outputs"]) == sorted(str(outdir / n) for n in (
        "segments.csv", "profile.csv", "drives.csv", "segments.geojson", "map.html"))  # fmt: skip


def test_rerun_text_report_uses_the_cache(fused, drives, capsys):
    _, outdir, _ = fused
    good, _ = drives
    assert main(["fleet", *good, "-o", str(outdir), "--vehicle", "table3", "--segment-m",
                 SEGMENT_M]) == 0  # fmt: skip
    out, err = capsys.readouterr()
    assert "3 of 3 drive(s) fused" in out and "cache 3 hit(s), 0 computed" in out
    assert f"hcobs fleet: wrote {outdir / 'map.html'}" in err


def test_all_failed_is_exit_2_in_one_line_and_nothing_replaced(drives, tmp_path, capsys):
    _, bad = drives
    (tmp_path / "segments.csv").write_text("earlier run\n")
    assert main(["fleet", *bad, "-o", str(tmp_path), "--vehicle", "table3", "--quiet"]) == 2
    _out, err = capsys.readouterr()
    assert len(err.strip().splitlines()) == 1
    assert err.startswith("hcobs fleet: error: no drive fused (2 failed, 0 rejected of 2)")
    assert (tmp_path / "segments.csv").read_text() == "earlier run\n"
    assert not (tmp_path / "map.html").exists()


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--workers", "0"], "--workers must be a positive integer, got 0"),
        (["--segment-m", "-5"], "--segment-m must be a positive finite length in m, got -5"),
        (["--mount", "1,2"], "mount"),
    ],
)
def test_bad_options_are_exit_2(drives, tmp_path, capsys, extra, message):
    good, _ = drives
    assert main(["fleet", good[0], "-o", str(tmp_path), "--vehicle", "table3", *extra]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1


def test_workers_and_scheduler_exclude_each_other(drives, tmp_path, capsys):
    good, _ = drives
    with pytest.raises(SystemExit) as exc:
        main(["fleet", good[0], "-o", str(tmp_path), "--vehicle", "table3", "--workers", "1",
              "--scheduler", "tcp://127.0.0.1:1"])  # fmt: skip
    assert exc.value.code == 2 and "not allowed with argument" in capsys.readouterr().err


def test_an_existing_scheduler_runs_the_same_path(drives, tmp_path, capsys):
    from hcobs.fleet.run import local_cluster

    good, _ = drives
    with local_cluster(1) as cluster:
        argv = ["fleet", *good[:2], "-o", str(tmp_path), "--vehicle", "table3", "--format",
                "json", "--quiet", "--scheduler", cluster.scheduler_address]  # fmt: skip
        assert main(argv) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["engine"] == cluster.scheduler_address and report["n_fused"] == 2


def test_map_is_self_contained(fused):
    _, outdir, _ = fused
    page = (outdir / "map.html").read_text()
    assert "http://" not in page and "https://" not in page and "<script src" not in page
    assert page.count('class="seg"') == page.count("<title>") - 1  # one tooltip per segment
    assert "23 CFR 490.313" in page and 'id="scale-bar"' in page


_PROBE = """<script>
window.addEventListener('load', function () {
  var segs = Array.from(document.querySelectorAll('polyline.seg'));
  segs[0].dispatchEvent(new MouseEvent('mouseover', {bubbles: true}));
  var svg = document.getElementById('map');
  var out = document.createElement('pre');
  out.id = 'hcobs-probe';
  out.textContent = JSON.stringify({
    n: segs.length,
    lengths: segs.map(function (s) { return s.getTotalLength(); }),
    colours: segs.map(function (s) { return getComputedStyle(s).stroke; }),
    info: document.getElementById('info').textContent,
    scale: document.querySelector('#scale-bar rect').getBBox().width,
    map: [svg.width.baseVal.value, svg.height.baseVal.value]
  });
  document.body.appendChild(out);
});
</script>
</body>"""


@pytest.mark.skipif(CHROMIUM is None, reason=SKIP_REASON)
def test_map_draws_in_headless_chromium(fused, tmp_path):
    _, outdir, _ = fused
    page = (outdir / "map.html").read_text()
    probe = tmp_path / "probe.html"
    probe.write_text(page.replace("</body>", _PROBE), encoding="utf-8")
    result = chromium(
        "--virtual-time-budget=10000", "--dump-dom", probe.as_uri(), tmp_path=tmp_path
    )
    match = re.search(r'<pre id="hcobs-probe">(.*?)</pre>', result.stdout, re.S)
    assert match, f"no probe output (exit {result.returncode}): {result.stderr[-500:]}"
    seen = json.loads(match.group(1))
    _header, *rows = (outdir / "segments.csv").read_text().splitlines()
    assert seen["n"] == len(rows) > 0
    assert all(length > 5 for length in seen["lengths"])  # every segment drew a line
    assert set(seen["colours"]) <= {"rgb(26, 152, 80)", "rgb(243, 156, 18)", "rgb(215, 48, 39)",
                                    "rgb(158, 158, 158)"}  # fmt: skip
    first = rows[0].split(",")
    assert seen["info"].startswith(f"{float(first[0]):.0f}–{float(first[1]):.0f} m: IRI ")
    assert "95 % interval" in seen["info"]
    assert seen["scale"] > 0 and seen["map"][0] == 900


def synthetic_run(iri_m_per_km, *, positions: bool = True):
    """A FleetRun around a FleetResult built by hand: segments of 100 m going north-east
    from 48° N 11° E (1e-3° per 100 m), the given IRI (NaN: no drive), intervals ±10 %."""
    import numpy as np

    from hcobs.fleet.fuse import FleetResult
    from hcobs.fleet.run import FleetRun

    iri = np.asarray(iri_m_per_km, dtype=float)
    n = iri.size
    distance = np.arange(0, 100 * n + 0.5, 0.5)
    nan = np.full(distance.shape, np.nan)
    result = FleetResult(
        distance_m=distance, elevation_m=np.zeros_like(distance),
        std_m=np.full_like(distance, 1e-3),
        n_drives_m=np.full(distance.shape, 2),
        latitude_deg=48 + distance * 1e-5 if positions else nan,
        longitude_deg=11 + distance * 1e-5 if positions else nan,
        segment_start_m=100.0 * np.arange(n), segment_end_m=100.0 * np.arange(1, n + 1),
        segment_n_drives=np.where(np.isfinite(iri), 2, 0), iri_m_per_km=iri,
        iri_low_m_per_km=0.9 * iri, iri_high_m_per_km=1.1 * iri, drive_names=("a", "b"),
        dx_m=0.5, segment_m=100.0, confidence=0.95, n_bootstrap=10, posterior_samples=False,
        fusion="inverse-variance", seed=1,
    )  # fmt: skip
    return FleetRun(outcomes=(), alignments=(), result=result, timing={}, cache_hits=0,
                    cache_misses=0, engine="none")  # fmt: skip


def test_map_colours_are_the_cfr_classes():
    # 23 CFR 490.313(b)(1): good < 95 in/mi (1.4994 m/km), fair 95-170, poor > 170 in/mi.
    from hcobs.fleet.map import IRI_CLASSES, map_html

    assert IRI_CLASSES[0][2] == pytest.approx(1.4994, abs=1e-4)
    assert IRI_CLASSES[1][2] == pytest.approx(2.6831, abs=1e-4)
    page = map_html(synthetic_run([1.2, 2.0, 3.5, float("nan")]))
    strokes = re.findall(r'<polyline class="seg"[^>]*stroke="(#[0-9a-f]{6})"', page)
    assert strokes == ["#1a9850", "#f39c12", "#d73027", "#9e9e9e"]
    assert "0–100 m: IRI 1.20 m/km (95 % interval 1.08–1.32), 2 drive(s), good" in page
    assert "300–400 m: IRI – m/km (95 % interval –––), 0 drive(s), unknown" in page
    # North-east: the last point lies right of and above the first (SVG y grows down).
    first = re.search(r'points="([^"]+)"', page).group(1).split()
    (x0, y0), (x1, y1) = (map(float, p.split(",")) for p in (first[0], first[-1]))
    assert x1 > x0 and y1 < y0


def test_map_without_positions_says_so_and_tiles_only_on_request():
    from hcobs.fleet.map import map_html

    page = map_html(synthetic_run([2.0, 2.1], positions=False))
    assert "No segment has GPS positions" in page and "<polyline" not in page
    plain = map_html(synthetic_run([2.0, 2.1]))
    assert "<image" not in plain and "tile" not in plain.lower().replace("title", "")
    tiled = map_html(synthetic_run([2.0, 2.1]), tiles="https://tiles.example/{z}/{x}/{y}.png")
    urls = re.findall(r'<image href="https://tiles.example/(\d+)/(\d+)/(\d+).png"', tiled)
    assert 1 <= len(urls) <= 64 and len({z for z, _, _ in urls}) == 1
