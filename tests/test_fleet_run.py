"""Tests of the fleet's execution on dask.distributed (hcobs.fleet.run) and its outputs.

The fleet is simulated (:func:`hcobs.simulation.fleet.simulate_fleet`: one road, short
drives with GPS positions), written as recording CSVs, with two unreadable inputs
among them: a truncated zip and binary garbage. Every cluster is a local one with
the dashboard off and system-chosen ports, closed by its fixture or by run_fleet.
"""

from __future__ import annotations

import io
import json
import os
import zipfile

import numpy as np
import pytest

from hcobs.fleet.run import (
    DriveFailure,
    DriveOptions,
    DriveOutcome,
    cache_key,
    content_digest,
    drive_seed,
    drive_task,
    local_cluster,
    read_cache,
    run_fleet,
    write_cache,
)
from hcobs.pipeline.options import EstimateOptions
from hcobs.recordings.recording import write_recording
from hcobs.vehicles import preset

N_GOOD = 4
SEGMENT_M = 50.0


def write_fleet(folder, *, n_drives: int = N_GOOD, seed: int = 3) -> tuple[list[str], list[str]]:
    """``(good paths, bad paths)``: simulated drives as recording CSVs, and two broken inputs."""
    from hcobs.simulation.fleet import simulate_fleet

    fleet = simulate_fleet(
        n_drives=n_drives, road_length_m=350.0, start_spread_m=15.0, road_class="B", seed=seed
    )
    good = []
    for drive in fleet.drives:
        path = folder / f"{drive.name}.csv"
        write_recording(path, drive.recording)
        good.append(str(path))
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as archive:
        archive.writestr(
            "Accelerometer.csv", "time,seconds_elapsed,z,y,x\n" + "0,0,0,0,9.8\n" * 500
        )
    truncated = folder / "truncated.zip"
    truncated.write_bytes(buffer.getvalue()[: len(buffer.getvalue()) // 2])
    garbage = folder / "garbage.bin"
    garbage.write_bytes(np.random.default_rng(1).bytes(4000))
    return good, [str(truncated), str(garbage)]


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("drives")
    good, bad = write_fleet(folder)
    # The broken inputs sit among the good ones (their order must not matter).
    return good[:2] + bad[:1] + good[2:] + bad[1:], good, bad


@pytest.fixture(scope="module")
def two_workers(inputs, tmp_path_factory):
    paths, _, _ = inputs
    outdir = tmp_path_factory.mktemp("fleet2") / "new" / "out"  # created by run_fleet
    return outdir, run_fleet(paths, "table3", 1.8, outdir, segment_m=SEGMENT_M, workers=2)


def test_unreadable_inputs_are_reported_and_the_rest_fused(inputs, two_workers):
    paths, _good, bad = inputs
    outdir, run = two_workers
    assert [o.path for o in run.outcomes] == paths  # input order, not completion order
    failures = {o.path: o.reason for o in run.outcomes if isinstance(o, DriveFailure)}
    assert set(failures) == set(bad)
    assert "truncated or broken zip" in failures[bad[0]]
    assert "binary" in failures[bad[1]]
    assert all("\n" not in reason for reason in failures.values())
    assert run.n_fused == N_GOOD and run.engine == "local 2 workers"
    text = (outdir / "drives.csv").read_text()
    rows = text.splitlines()
    assert rows[0].split(",")[:3] == ["file", "status", "reason"] and len(rows) == len(paths) + 1
    for path in bad:
        (row,) = [r for r in rows if r.startswith(path)]
        assert row.split(",")[1] == "failed" and failures[path].split(",")[0] in row
    assert sum(r.split(",")[1] == "ok" for r in rows[1:]) == N_GOOD
    assert sorted(p.name for p in outdir.iterdir() if not p.name.startswith(".")) == sorted(
        ["segments.csv", "profile.csv", "drives.csv", "segments.geojson", "map.html"]
    )


def test_segments_csv_and_geojson(two_workers):
    outdir, _run = two_workers
    header, *rows = (outdir / "segments.csv").read_text().splitlines()
    assert header.split(",") == [
        "start_m", "end_m", "start_latitude_deg", "start_longitude_deg", "end_latitude_deg",
        "end_longitude_deg", "n_drives", "iri_m_per_km", "iri_low_m_per_km", "iri_high_m_per_km",
    ]  # fmt: skip
    table = np.genfromtxt(outdir / "segments.csv", delimiter=",", skip_header=1, ndmin=2)
    assert table.shape == (len(rows), 10)
    assert np.all(np.diff(table[:, 0]) > 0) and np.allclose(table[:, 1] - table[:, 0], SEGMENT_M)
    assert np.all(np.isfinite(table[:, 2:6]))  # positions on every row
    fused = table[:, 6] > 0
    assert np.all((table[fused, 8] <= table[fused, 7]) & (table[fused, 7] <= table[fused, 9]))
    geo = json.loads((outdir / "segments.geojson").read_text())
    assert geo["type"] == "FeatureCollection" and len(geo["features"]) == len(rows)
    first = geo["features"][0]
    assert first["geometry"]["type"] == "LineString"
    lon, lat = first["geometry"]["coordinates"][0]  # RFC 7946: longitude first
    assert (lat, lon) == pytest.approx((table[0, 2], table[0, 3]), abs=1e-6)
    assert first["properties"]["iri_class"] in ("good", "fair", "poor", "unknown")


def test_one_and_two_workers_give_identical_files(inputs, two_workers, tmp_path):
    paths, _, _ = inputs
    outdir2, _ = two_workers
    run = run_fleet(paths, "table3", 1.8, tmp_path, segment_m=SEGMENT_M, workers=1)
    assert run.engine == "local 1 worker"
    for name in ("segments.csv", "profile.csv", "segments.geojson", "map.html"):
        assert (tmp_path / name).read_bytes() == (outdir2 / name).read_bytes(), name


def test_a_rerun_reuses_the_cache(inputs, two_workers, tmp_path):
    import shutil

    paths, good, _ = inputs
    outdir, first = two_workers
    assert first.cache_hits == 0 and first.cache_misses == len(paths)
    assert len(list((outdir / ".cache").glob("*.npz"))) == N_GOOD  # failures are not cached
    before = (outdir / "segments.csv").read_bytes()
    again = run_fleet(paths, "table3", 1.8, outdir, segment_m=SEGMENT_M, workers=2)
    assert again.cache_hits == N_GOOD and again.cache_misses == 2  # the failures, tried again
    assert [isinstance(o, DriveOutcome) and o.cached for o in again.outcomes] == [
        path in good for path in paths
    ]
    assert (outdir / "segments.csv").read_bytes() == before
    # Every drive cached: no engine is started at all.
    shutil.copytree(outdir / ".cache", tmp_path / ".cache")
    cached = run_fleet(good, "table3", 1.8, tmp_path, segment_m=SEGMENT_M, workers=2)
    assert cached.cache_hits == N_GOOD and cached.cache_misses == 0
    assert cached.engine == "none" and cached.timing["setup_s"] == 0.0
    assert first.result is not None and cached.result is not None
    a, b = first.result.segment_columns(), cached.result.segment_columns()
    assert all(np.array_equal(a[name], b[name], equal_nan=True) for name in a)


def _options(**changes) -> DriveOptions:
    return DriveOptions(preset("table3"), EstimateOptions(**changes), posterior_samples=8)


def test_cache_key_changes_with_content_options_and_not_with_the_name(tmp_path):
    a, b, c = tmp_path / "a.csv", tmp_path / "b.csv", tmp_path / "c.csv"
    a.write_text("t_s,acc_mps2,gyro_radps,speed_mps\n0,0,0,1\n0.01,0,0,\n")
    b.write_bytes(a.read_bytes())
    c.write_text(a.read_text().replace("0.01,0,0,", "0.01,0.1,0,"))
    assert content_digest(a) == content_digest(b) != content_digest(c)
    # The reference digest: SHA-256 over "<len(name)>:<name>:<size>:" and the bytes.
    import hashlib

    data = a.read_bytes()
    assert content_digest(a) == hashlib.sha256(f"0::{len(data)}:".encode() + data).hexdigest()
    digest = content_digest(a)
    base = cache_key(digest, _options())
    assert base == cache_key(digest, _options())
    assert base != cache_key(digest, _options(location_m=1.2))
    assert base != cache_key(digest, _options(road_class="B"))
    assert base != cache_key(content_digest(c), _options())
    assert drive_seed(digest) == int(digest[:16], 16) >> 1 < 2**63


def test_a_folder_is_hashed_by_its_files(tmp_path):
    export = tmp_path / "export"
    (export / "sub").mkdir(parents=True)
    (export / "Accelerometer.csv").write_text("x")
    (export / "sub" / "Gyroscope.csv").write_text("y")
    first = content_digest(export)
    export.rename(tmp_path / "renamed")
    assert content_digest(tmp_path / "renamed") == first
    (tmp_path / "renamed" / "sub" / "Gyroscope.csv").rename(tmp_path / "renamed" / "sub" / "G.csv")
    assert content_digest(tmp_path / "renamed") != first


def test_a_missing_path_fails_alone(inputs, tmp_path):
    _, good, _ = inputs
    missing = str(tmp_path / "nope.csv")
    run = run_fleet([good[0], missing, good[1]], "table3", 1.8, tmp_path / "out", workers=1)
    assert isinstance(run.outcomes[1], DriveFailure) and missing in run.outcomes[1].reason
    assert run.n_fused == 2


def test_drive_task_turns_errors_into_one_line(inputs, tmp_path):
    _, good, bad = inputs
    failed = drive_task(bad[1], _options(), 1)
    assert isinstance(failed, DriveFailure) and failed.reason.startswith(bad[1])
    outcome = drive_task(good[0], _options(), 1)
    assert isinstance(outcome, DriveOutcome) and outcome.profile.name == good[0]
    assert np.isfinite(outcome.iri_m_per_km) and outcome.iri_m_per_km > 0


def test_cache_entries_round_trip_and_damage_is_a_miss(inputs, tmp_path):
    _, good, _ = inputs
    outcome = drive_task(good[0], _options(), 5)
    assert isinstance(outcome, DriveOutcome)
    write_cache(tmp_path, "k", outcome)
    back = read_cache(tmp_path, "k", "other-name.csv")
    assert back is not None and back.cached and back.profile.name == "other-name.csv"
    for name in ("distance_m", "elevation_m", "std_m", "latitude_deg", "longitude_deg"):
        assert np.array_equal(
            getattr(back.profile, name), getattr(outcome.profile, name), equal_nan=True
        )
    assert back.profile.speed_mps == outcome.profile.speed_mps
    assert back.iri_m_per_km == outcome.iri_m_per_km and back.warnings == outcome.warnings
    (tmp_path / "k.npz").write_bytes(b"PK\x03\x04 broken")
    assert read_cache(tmp_path, "k", "x") is None
    assert read_cache(tmp_path, "absent", "x") is None


def test_a_given_client_is_used_and_left_open(inputs, tmp_path):
    from distributed import Client

    _, good, _ = inputs
    with local_cluster(1) as cluster, Client(cluster) as client:
        # BLAS and OpenMP at one thread in the worker processes.
        # (A lambda, pickled by value and run there: os.environ.get would carry this
        # process's environ object along.)
        threads = client.run(lambda: __import__("os").environ.get("OMP_NUM_THREADS"))
        assert list(threads.values()) == ["1"]
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        run = run_fleet(good[:2], "table3", 1.8, tmp_path, segment_m=SEGMENT_M, client=client)
        assert run.engine == cluster.scheduler_address and run.n_fused == 2
        assert client.status == "running"
    # The caller's environment is restored once the workers are spawned.
    assert os.environ.get("OMP_NUM_THREADS") == _OMP_AT_IMPORT


_OMP_AT_IMPORT = os.environ.get("OMP_NUM_THREADS")


def test_a_busy_port_8787_is_no_warning(tmp_path):
    """distributed's scheduler serves HTTP on 8787 by default and warns when it is taken
    (a failure under filterwarnings = error): local_cluster must not try it."""
    import socket
    import warnings

    from distributed import Client

    holder = socket.socket()
    try:
        try:
            holder.bind(("127.0.0.1", 8787))
            holder.listen()
        except OSError:
            pass  # already taken by someone else: the case under test all the same
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            with local_cluster(1) as cluster, Client(cluster) as client:
                assert client.submit(sum, [1, 2]).result() == 3
                assert cluster.scheduler.http_server.port != 8787
    finally:
        holder.close()
