"""Benchmark: the fleet's per-drive phase on 1 and 2 local worker processes.

A simulated fleet (:func:`hcobs.simulation.fleet.simulate_fleet`: ``--drives`` drives of
one road of ``--road-m`` metres at 30-100 km/h, so each drive lasts at least
``road / 100 km/h``, 65 s for the default 1800 m) is written as recording CSVs and
run through :func:`hcobs.fleet.run.run_fleet` without the cache, alternately with 1
and 2 workers (``--repeat`` rounds, order 1, 2, 2, 1, ... so that a drift of the
machine's load hurts both alike). Reported: ``timing.drives_s`` (the per-drive phase:
hashing, tasks, results) of each run, the engine's start (``setup_s``), the median
ratio 1-worker / 2-worker drives_s, whether the fused segments were identical, and
the load average before and after (``os.getloadavg``). Only the ratio is
meaningful (the machine is shared); the target on 2 cores is 1.7 or more. A drive's
estimate takes about 0.5 s of CPU per 100 s of recording, so the default phase lasts
only a few seconds and another process's burst moves the ratio; ``--drives 16
--road-m 3000`` gives a steadier one.

Run::

    python -m analysis.bench_fleet [--drives 8] [--road-m 1800] [--repeat 1] [--seed 0]
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
from pathlib import Path

import numpy as np


def write_drives(folder: Path, n_drives: int, road_m: float, seed: int) -> list[str]:
    """The fleet's drives as recording CSVs; their paths and each drive's duration printed."""
    from hcobs.recordings.recording import write_recording
    from hcobs.simulation.fleet import simulate_fleet

    fleet = simulate_fleet(n_drives=n_drives, road_length_m=road_m, start_spread_m=20.0, seed=seed)
    paths = []
    for drive in fleet.drives:
        path = folder / f"{drive.name}.csv"
        write_recording(path, drive.recording)
        paths.append(str(path))
    durations = [d.recording.duration_s for d in fleet.drives]
    print(
        f"{n_drives} drives of {road_m:g} m: {min(durations):.0f}-{max(durations):.0f} s "
        f"(total {sum(durations):.0f} s of recording)"
    )
    return paths


def run_once(paths, workers: int, folder: Path):
    """``(timing, segment IRI, drives estimated, drives fused)`` of one run without the cache."""
    from hcobs.fleet.run import DriveOutcome, run_fleet

    run = run_fleet(paths, "table3", 1.8, folder / f"out-{workers}", workers=workers, cache=False)
    iri = run.result.iri_m_per_km if run.result is not None else None
    estimated = sum(isinstance(o, DriveOutcome) for o in run.outcomes)
    return run.timing, iri, estimated, run.n_fused


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--drives", type=int, default=8)
    parser.add_argument("--road-m", type=float, default=1800.0)
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    print(f"load average before: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        paths = write_drives(folder, args.drives, args.road_m, args.seed)
        drives_s: dict[int, list[float]] = {1: [], 2: []}
        results = {}
        for round_ in range(args.repeat):
            for workers in (1, 2) if round_ % 2 == 0 else (2, 1):
                timing, iri, estimated, fused = run_once(paths, workers, folder)
                drives_s[workers].append(timing["drives_s"])
                results[workers] = iri
                print(
                    f"  {workers} worker(s): setup {timing['setup_s']:.2f} s, drives "
                    f"{timing['drives_s']:.2f} s, fusion {timing['fusion_s']:.2f} s, close "
                    f"{timing['close_s']:.2f} s; "
                    f"{estimated} of {len(paths)} estimated, {fused} fused"
                )
    one, two = statistics.median(drives_s[1]), statistics.median(drives_s[2])
    same = results[1] is not None and np.array_equal(results[1], results[2], equal_nan=True)
    print(f"drives_s median: 1 worker {one:.2f} s, 2 workers {two:.2f} s, ratio {one / two:.2f}")
    print(f"fused segment IRI identical for 1 and 2 workers: {same}")
    print(f"load average after: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")


if __name__ == "__main__":
    main()
