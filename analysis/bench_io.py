"""Benchmark: reading and writing a 1-hour recording and a 13 km profile CSV.

Run with ``python -m analysis.bench_io`` (``--quick`` for a tenth of the rows,
``--memory`` to add the peak traced memory of each write and read, ``--cpu`` to time
with the process's CPU clock instead of the wall clock: steadier on a shared machine).

Sizes (the issue's): the 13 km drive at 30 km/h and 100 Hz (156 001 rows) and a 1-hour
drive at 200 Hz (720 000 rows) of ``t_s, acc_mps2, gyro_radps, speed_mps`` with a GPS
fix (speed and position, ``latitude_deg, longitude_deg``) on one row in 200, as
``hcobs import`` writes it; and the profile CSV of ``hcobs estimate -o`` for the 13 km
drive every 0.05 m (260 059 rows, 7 columns:
``distance_m``, both axles' profiles and standard deviations, the track's), plus the
road profile file (``distance_m,elevation_m``) of the same length.

Each hcobs call is timed in the same process against numpy's own text I/O on the
same arrays: :func:`numpy.savetxt` (``%.10g`` / ``%.9g`` / ``%.12g``, the formats
hcobs writes) and :func:`numpy.loadtxt` of the file savetxt wrote (``nan`` written
out, so loadtxt needs no help with empty fields). "before" is the implementation of
the commit given by ``--before`` (default: the last commit before the numpy
formatter of ``hcobs._files.number_rows`` and the streamed reader), loaded from
``git show <commit>:<file>`` into private modules (its ``_files`` too); pass
``--before ''`` to skip it. Every hcobs file is checked equal to the before one, and
each line gives hcobs/numpy now and before.

Timings are the best of ``--repeat`` runs (wall clock, ``time.perf_counter``).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
import tracemalloc
import types
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np

from hcobs.recordings.recording import Recording, read_recording, write_recording
from hcobs.report.estimate import write_profile_csv
from hcobs.roads.files import read_profile, write_profile
from hcobs.roads.profile import Profile

ROOT = Path(__file__).resolve().parent.parent
BEFORE = "3332ee4"
CLOCK = time.perf_counter


def _best(func, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        start = CLOCK()
        func()
        best = min(best, CLOCK() - start)
    return best


def _peak_mib(func) -> float:
    tracemalloc.start()
    try:
        func()
        return tracemalloc.get_traced_memory()[1] / 2**20
    finally:
        tracemalloc.stop()


def previous_module(commit: str, path: str, name: str) -> types.ModuleType | None:
    """The module ``path`` as it was at ``commit`` (None if git cannot show it)."""
    shown = subprocess.run(
        ["git", "-C", str(ROOT), "show", f"{commit}:{path}"], capture_output=True, text=True
    )
    if shown.returncode != 0:
        return None
    module = types.ModuleType(name)
    sys.modules[name] = module  # dataclasses look their module up
    exec(compile(shown.stdout, f"{commit}:{path}", "exec"), module.__dict__)
    return module


def drive_recording(n_rows: int) -> Recording:
    """A synthetic 200 Hz drive: noise-like acc and gyro, a 1 Hz GPS fix with a position."""
    rng = np.random.default_rng(0)
    fixes = np.arange(n_rows) % 200 == 0
    speed = np.where(fixes, 8.0 + rng.random(n_rows), np.nan)
    return Recording(
        t_s=np.arange(n_rows) / 200.0,
        acc_mps2=rng.standard_normal(n_rows),
        gyro_radps=1e-2 * rng.standard_normal(n_rows),
        speed_mps=speed,
        metadata={"vehicle": "table3", "location_m": "1.8"},
        latitude_deg=np.where(fixes, 48.0 + 1e-2 * rng.random(n_rows), np.nan),
        longitude_deg=np.where(fixes, 11.0 + 1e-2 * rng.random(n_rows), np.nan),
    )


def profile_columns(n_rows: int) -> dict[str, np.ndarray]:
    """The columns of an estimate's profile CSV (front, rear, track), every 0.05 m."""
    rng = np.random.default_rng(1)
    columns = {"distance_m": 0.05 * np.arange(n_rows)}
    for name in ("front", "rear"):
        columns[f"{name}_m"] = 1e-3 * np.cumsum(rng.standard_normal(n_rows)) * 0.05
    for name in ("front", "rear"):
        columns[f"{name}_std_m"] = 1e-4 * (1.0 + rng.random(n_rows))
    columns["track_m"] = 0.5 * (columns["front_m"] + columns["rear_m"])
    columns["track_std_m"] = 1e-4 * (1.0 + rng.random(n_rows))
    return columns


def _line(label: str, new_s: float, numpy_s: float, numpy_name: str, before_s) -> str:
    text = (
        f"  {label:<6} hcobs {new_s:7.3f} s | {numpy_name} {numpy_s:7.3f} s "
        f"(hcobs/numpy {new_s / numpy_s:4.2f})"
    )
    if before_s is not None:
        text += (
            f" | before {before_s:7.3f} s (before/numpy {before_s / numpy_s:4.2f}; "
            f"{before_s / new_s:4.1f}x faster now)"
        )
    return text


def bench_recording(folder: Path, n_rows: int, repeat: int, old, memory: bool) -> None:
    rec = drive_recording(n_rows)
    names = ("t_s", "acc_mps2", "gyro_radps", "speed_mps", "latitude_deg", "longitude_deg")
    data = np.column_stack([getattr(rec, n) for n in names])
    new_path, numpy_path, old_path = (folder / f"{k}.csv" for k in ("new", "numpy", "old"))
    write_s = _best(lambda: write_recording(new_path, rec), repeat)
    savetxt_s = _best(lambda: np.savetxt(numpy_path, data, fmt="%.10g", delimiter=","), repeat)
    read_s = _best(lambda: read_recording(new_path), repeat)
    loadtxt_s = _best(lambda: np.loadtxt(numpy_path, delimiter=","), repeat)
    old_write = old_read = None
    if old is not None:
        old_rec = old.Recording(**{n: getattr(rec, n) for n in names}, metadata=rec.metadata)
        old_write = _best(lambda: old.write_recording(old_path, old_rec), repeat)
        old_read = _best(lambda: old.read_recording(old_path), repeat)
        assert new_path.read_bytes() == old_path.read_bytes(), "the recording text changed"
    back = read_recording(new_path)
    for j, name in enumerate(names):
        np.testing.assert_array_equal(
            getattr(back, name), np.loadtxt(numpy_path, delimiter=",")[:, j]
        )
    size_mb = new_path.stat().st_size / 1e6
    print(f"recording: {n_rows} rows x 6 columns (GPS fix 1 row in 200), {size_mb:.1f} MB")
    print(_line("write", write_s, savetxt_s, "np.savetxt", old_write))
    print(_line("read", read_s, loadtxt_s, "np.loadtxt", old_read))
    if memory:
        peaks = [
            _peak_mib(lambda: write_recording(new_path, rec)),
            _peak_mib(lambda: read_recording(new_path)),
        ]
        text = f"  peak traced memory: write {peaks[0]:.0f} MiB, read {peaks[1]:.0f} MiB"
        if old is not None:
            old_peaks = [
                _peak_mib(lambda: old.write_recording(old_path, old_rec)),
                _peak_mib(lambda: old.read_recording(old_path)),
            ]
            text += f" (before: write {old_peaks[0]:.0f} MiB, read {old_peaks[1]:.0f} MiB)"
        print(text)


def bench_profiles(folder: Path, n_rows: int, repeat: int, old_files, old_roads) -> None:
    columns = profile_columns(n_rows)
    estimate: Any = SimpleNamespace(columns=lambda: columns)  # all that profile_csv reads
    data = np.column_stack(list(columns.values()))
    new_path, numpy_path, old_path = (folder / f"p_{k}.csv" for k in ("new", "numpy", "old"))
    write_s = _best(lambda: write_profile_csv(new_path, estimate), repeat)
    savetxt_s = _best(lambda: np.savetxt(numpy_path, data, fmt="%.9g", delimiter=","), repeat)
    old_s = None
    if old_files is not None:

        def write_before():
            rows = old_files.number_rows(list(columns.values()), digits=9)
            old_files.write_chunks_atomic(old_path, [",".join(columns) + "\n", *rows])

        old_s = _best(write_before, repeat)
        assert new_path.read_bytes() == old_path.read_bytes(), "the profile CSV text changed"
    print(
        f"estimate profile CSV: {n_rows} rows x 7 columns, {new_path.stat().st_size / 1e6:.1f} MB"
    )
    print(_line("write", write_s, savetxt_s, "np.savetxt", old_s))

    road = Profile(columns["distance_m"], columns["track_m"])
    road_path, road_old = folder / "road.csv", folder / "road_old.csv"
    rows = np.column_stack((road.distance_m, road.elevation_m))
    write_s = _best(lambda: write_profile(road_path, road), repeat)
    savetxt_s = _best(lambda: np.savetxt(numpy_path, rows, fmt="%.12g", delimiter=","), repeat)
    read_s = _best(lambda: read_profile(road_path), repeat)
    loadtxt_s = _best(lambda: np.loadtxt(numpy_path, delimiter=","), repeat)
    old_write = old_read = None
    if old_roads is not None:
        old_write = _best(lambda: old_roads.write_profile(road_old, road), repeat)
        old_read = _best(lambda: old_roads.read_profile(road_old), repeat)
        assert road_path.read_bytes() == road_old.read_bytes(), "the profile file text changed"
    np.testing.assert_array_equal(
        read_profile(road_path).elevation_m, np.loadtxt(numpy_path, delimiter=",")[:, 1]
    )
    print(
        f"road profile CSV (distance_m,elevation_m): {n_rows} rows, "
        f"{road_path.stat().st_size / 1e6:.1f} MB"
    )
    print(_line("write", write_s, savetxt_s, "np.savetxt", old_write))
    print(_line("read", read_s, loadtxt_s, "np.loadtxt", old_read))


def before_modules(commit: str):
    """The I/O modules of ``commit``, wired to that commit's ``hcobs._files``."""
    old_files = previous_module(commit, "hcobs/_files.py", "_before_files_io")
    if old_files is None:
        return None, None, None
    old_rec = previous_module(commit, "hcobs/recordings/recording.py", "_before_recording")
    old_roads = previous_module(commit, "hcobs/roads/files.py", "_before_roads")
    for module in (old_rec, old_roads):
        if module is not None:  # they imported today's writers: use the commit's own
            for name in ("number_rows", "write_chunks_atomic"):
                setattr(module, name, getattr(old_files, name))
    return old_files, old_rec, old_roads


def main(argv=None) -> None:
    global CLOCK
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a tenth of the rows")
    parser.add_argument("--repeat", type=int, default=1, help="best of this many runs")
    parser.add_argument("--before", default=BEFORE, help="commit of the previous code ('' to skip)")
    parser.add_argument("--memory", action="store_true", help="peak traced memory too (slow)")
    parser.add_argument("--cpu", action="store_true", help="time with the process CPU clock")
    args = parser.parse_args(argv)
    CLOCK = time.process_time if args.cpu else time.perf_counter
    scale = 10 if args.quick else 1
    old_files = old = old_roads = None
    if args.before:
        old_files, old, old_roads = before_modules(args.before)
        if old_files is None:
            print(f"(no 'before' column: git cannot show commit {args.before!r})")
    clock = "CPU" if args.cpu else "wall"
    print(f"bench_io: best of {args.repeat} ({clock} clock); 'before' = {args.before or '(none)'}")
    with tempfile.TemporaryDirectory() as name:
        for n_rows in (156_001, 720_000):
            bench_recording(Path(name), n_rows // scale, args.repeat, old, args.memory)
        bench_profiles(Path(name), 260_059 // scale, args.repeat, old_files, old_roads)


if __name__ == "__main__":
    main()
