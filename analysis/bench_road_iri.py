"""Benchmark: IRI on 2 million samples and ISO 8608 generation of a 100 km road.

Run with ``python -m analysis.bench_road_iri`` (add ``--full`` to run the plain
IRI loop on all 2 million samples instead of extrapolating from a prefix).

Each fast implementation is timed against a plain implementation in the same run:

- IRI: :func:`hcobs.roads.iri` (exact state transition in modal form, four
  first-order IIR filters through ``scipy.signal.lfilter``) against Sayers'
  algorithm as a plain Python loop over samples (the published FORTRAN, one 4x4
  update per sample). The loop runs on a prefix (default 200 000 samples) and is
  extrapolated linearly (its cost is O(n)); both give the same IRI on the prefix.
- ISO 8608: :func:`hcobs.roads.generate_iso8608` with ``method="fft"`` against the
  direct harmonic sum of Eq. 53 (``method="sum"``, numpy over samples, a Python
  loop over blocks of harmonics). The sum is O(D N) = O(L²): it is timed on a
  1 km road and extrapolated by (100 km / 1 km)² = 10⁴ to 100 km; the FFT is timed
  on both lengths, so the 1 km ratio is measured, not extrapolated.

- Windowed IRI (200 m windows every 10 m, the paper's) on 100 km at dx = 0.05 m and
  0.25 m against the whole-profile IRI of the same profile, for both conventions
  (``restart``: every window a profile of its own; ``continuous``), with and without
  building the :class:`~hcobs.roads.roughness.IRISegment` objects. The per-window
  scheme hcobs used before (each window filtered from scratch, its free response over
  the whole window) is timed on the first ``--window-prefix`` windows and extrapolated
  linearly to all of them. Then the three profiles of an estimate (front, rear, track
  on one grid): :func:`~hcobs.roads.roughness.iri_many` against three ``iri`` calls.

- New against old: :func:`~hcobs.roads.roughness.iri_many` of this tree against the
  same function of ``--baseline`` (a git revision, default ``main``; its
  ``hcobs/roads/roughness.py`` loaded as a module of its own) on the three profiles of
  an estimate of ``--estimate-km`` (260 000 samples each for 13 km), windowed (both
  conventions) and whole, alternating the two so that the machine's load hits them
  alike; the windows' largest relative difference is printed with the ratios.

Timings are the best of ``--repeat`` runs (wall clock, ``time.perf_counter``, and
CPU time of this process, ``time.process_time``, which a busy machine disturbs less).
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def _best(func, repeat: int, clock=time.perf_counter) -> float:
    best = float("inf")
    for _ in range(repeat):
        start = clock()
        func()
        best = min(best, clock() - start)
    return best


def per_window_restart_iri(profile, segment_m: float, step_m: float, n_windows: int):
    """The per-window scheme: each restart window filtered from scratch (m/km).

    Each window's slopes go through the four modal first-order filters of the Golden
    Car (``scipy.signal.lfilter``) and its ASTM free response is added over the whole
    window, one window after the other.
    """
    from scipy.signal import lfilter

    from hcobs.roads.roughness import golden_car_discrete

    dx, y = profile.spacing_m, np.asarray(profile.elevation_m)
    k = max(1, int(np.floor(0.25 / dx + 0.5 + 1e-9)))
    i11 = int(np.floor(11.0 / dx + 0.5 + 1e-9))
    car = golden_car_discrete(dx)
    lam, vec = np.linalg.eig(car.st)
    gain = (np.array([1.0, 0.0, -1.0, 0.0]) @ vec) * np.linalg.solve(vec, car.pr.astype(complex))
    per_window = round(segment_m / dx)
    values = []
    for w in range(n_windows):
        i0 = round(w * step_m / dx)
        piece = y[i0 : i0 + per_window + 1]
        slopes = (piece[k:] - piece[:-k]) / (k * dx)
        forced = sum(lfilter([gain[m]], [1.0, -lam[m]], slopes.astype(complex)) for m in range(4))
        s0 = (piece[i11] - piece[0]) / (i11 * dx)
        w0 = np.linalg.solve(vec, np.array([s0, 0.0, s0, 0.0], dtype=complex))
        steps = np.arange(1, slopes.size + 1)
        free = np.exp(np.outer(steps, np.log(lam))) @ ((np.array([1, 0, -1, 0]) @ vec) * w0)
        values.append(1000.0 * np.mean(np.abs((forced + free).real)))
    return np.array(values)


def _window_section(dx: float, length_m: float, repeat: int, prefix: int) -> None:
    from hcobs.roads.iso8608 import generate_iso8608
    from hcobs.roads.profile import Profile
    from hcobs.roads.roughness import iri, iri_many

    profile = generate_iso8608(length_m=length_m, dx_m=dx, seed=1).profile
    seg, step = 200.0, 10.0
    iri(profile, segment_m=seg, step_m=step)  # warm-up: imports, first-call costs
    print(f"\nWindowed IRI, {length_m / 1000:g} km at dx = {dx} m ({profile.n_samples} samples), "
          f"{seg:g} m windows every {step:g} m:")  # fmt: skip
    runs = {
        "whole": lambda: iri(profile),
        "restart": lambda: iri(profile, segment_m=seg, step_m=step),
        "restart+objects": lambda: iri(profile, segment_m=seg, step_m=step).segments,
        "continuous": lambda: iri(profile, segment_m=seg, step_m=step, segment_state="continuous"),
    }
    for clock, label in ((time.perf_counter, "wall"), (time.process_time, "CPU")):
        # the runs alternate, so that a change of the machine's load hits them alike
        best = dict.fromkeys(runs, float("inf"))
        for _ in range(repeat):
            for name, func in runs.items():
                best[name] = min(best[name], _best(func, 1, clock))
        ratios = "  ".join(
            f"{name} {best[name] / best['whole']:4.2f}x" for name in runs if name != "whole"
        )
        print(f"  {label:4s} whole-profile IRI {best['whole'] * 1e3:7.1f} ms;  {ratios}")
    result = iri(profile, segment_m=seg, step_m=step)
    n_windows = len(result.segment_table)
    count = min(prefix, n_windows)
    start = time.perf_counter()
    old = per_window_restart_iri(profile, seg, step, count)
    t_old = (time.perf_counter() - start) * n_windows / count
    whole = _best(lambda: iri(profile), repeat)
    rel = np.max(np.abs(result.segment_table[:count, 2] - old) / old)
    print(
        f"  per-window scheme (restart): ~{t_old:6.1f} s wall = ~{t_old / whole:5.0f}x the whole "
        f"(extrapolated from {count} of {n_windows} windows); max rel. diff {rel:.1e}"
    )
    x, y = profile.distance_m, profile.elevation_m
    three = [Profile(x[a:], y[a:] + offset) for a, offset in ((0, 0.0), (60, 0.01), (30, 0.005))]
    t_many = _best(lambda: iri_many(three, segment_m=seg, step_m=step), repeat)
    t_each = _best(lambda: [iri(p, segment_m=seg, step_m=step) for p in three], repeat)
    print(
        f"  three profiles of one grid (an estimate's front, rear, track): iri_many "
        f"{t_many / whole:4.2f}x the whole-profile IRI of one, "
        f"three iri calls {t_each / whole:4.2f}x"
    )


def _load_baseline(revision: str):
    """``hcobs/roads/roughness.py`` of a git revision as a module (None if git cannot give it)."""
    import importlib.util
    import subprocess
    import sys
    import tempfile
    from pathlib import Path

    try:
        source = subprocess.run(
            ["git", "show", f"{revision}:hcobs/roads/roughness.py"],
            capture_output=True, text=True, check=True,
        ).stdout  # fmt: skip
    except (OSError, subprocess.CalledProcessError):
        return None
    path = Path(tempfile.mkdtemp()) / "baseline_roughness.py"
    path.write_text(source)
    spec = importlib.util.spec_from_file_location("baseline_roughness", path)
    if spec is None or spec.loader is None:
        return None
    module = importlib.util.module_from_spec(spec)
    sys.modules["baseline_roughness"] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


def _baseline_section(revision: str, length_m: float, repeat: int) -> None:
    """iri_many of this tree against ``revision``'s on an estimate's three profiles."""
    from hcobs.roads.iso8608 import generate_iso8608
    from hcobs.roads.profile import Profile
    from hcobs.roads.roughness import iri_many

    old = _load_baseline(revision)
    print(f"\nNew against old ({revision}): iri_many of an estimate's three profiles, "
          f"{length_m / 1000:g} km at 0.05 m, 200 m windows every 10 m:")  # fmt: skip
    if old is None:
        print(f"  (no {revision}:hcobs/roads/roughness.py from git; skipped)")
        return
    road = generate_iso8608(length_m=length_m, dx_m=0.05, seed=1).profile
    x, y = road.distance_m, road.elevation_m
    three = [Profile(x[a:], y[a:] + offset) for a, offset in ((0, 0.0), (60, 0.01), (30, 0.005))]
    cases: dict[str, dict] = {
        "whole": {},
        "restart": {"segment_m": 200.0, "step_m": 10.0},
        "continuous": {"segment_m": 200.0, "step_m": 10.0, "segment_state": "continuous"},
    }
    versions = {"old": old.iri_many, "new": iri_many}
    for clock, label in ((time.perf_counter, "wall"), (time.process_time, "CPU")):
        best = {(name, which): float("inf") for name in cases for which in versions}
        for _ in range(repeat):
            for name, options in cases.items():
                for which, run in versions.items():
                    seconds = _best(
                        lambda run=run, options=options: run(three, **options), 1, clock
                    )
                    best[name, which] = min(best[name, which], seconds)
        line = "  ".join(
            f"{name} {best[name, 'new'] * 1e3:6.1f} ms "
            f"(old/new {best[name, 'old'] / best[name, 'new']:4.2f}x)"
            for name in cases
        )
        windowed = best["restart", "new"] / best["whole", "new"]
        print(f"  {label:4s} {line};  restart/whole {windowed:4.2f}x")
    for name, options in cases.items():
        if not options:
            continue
        pairs = zip(iri_many(three, **options), old.iri_many(three, **options))
        rel = max(
            float(np.max(np.abs(a.segment_table[:, 2] / b.segment_table[:, 2] - 1)))
            for a, b in pairs
        )
        print(f"  {name}: windows' max rel. diff new vs old {rel:.1e}")


def plain_loop_iri(y, dx: float, st, pr, *, initial: str = "astm") -> float:
    """Sayers' IRI algorithm as a plain Python loop over samples (m/km)."""
    k = max(1, int(np.floor(0.25 / dx + 0.5 + 1e-9)))
    y = [float(v) for v in y]
    st = [[float(v) for v in row] for row in st]
    pr = [float(v) for v in pr]
    if initial == "astm":
        i11 = int(np.floor(11.0 / dx + 0.5))
        s0 = (y[i11] - y[0]) / (i11 * dx)
        z1, z2, z3, z4 = s0, 0.0, s0, 0.0
    else:
        z1 = z2 = z3 = z4 = 0.0
    (a11, a12, a13, a14), (a21, a22, a23, a24), (a31, a32, a33, a34), (a41, a42, a43, a44) = st
    p1, p2, p3, p4 = pr
    base = k * dx
    total = 0.0
    n = len(y) - k
    for j in range(n):
        s = (y[j + k] - y[j]) / base
        z1, z2, z3, z4 = (
            a11 * z1 + a12 * z2 + a13 * z3 + a14 * z4 + p1 * s,
            a21 * z1 + a22 * z2 + a23 * z3 + a24 * z4 + p2 * s,
            a31 * z1 + a32 * z2 + a33 * z3 + a34 * z4 + p3 * s,
            a41 * z1 + a42 * z2 + a43 * z3 + a44 * z4 + p4 * s,
        )
        total += abs(z1 - z3)
    return 1000.0 * total / n


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=2_000_000, help="IRI profile samples")
    parser.add_argument("--loop-samples", type=int, default=200_000, help="plain-loop prefix")
    parser.add_argument("--full", action="store_true", help="plain loop on all samples")
    parser.add_argument("--repeat", type=int, default=3, help="best of N runs")
    parser.add_argument(
        "--window-km", type=float, default=100.0, help="windowed-IRI profile length"
    )
    parser.add_argument("--window-prefix", type=int, default=100, help="per-window scheme windows")
    parser.add_argument("--baseline", default="main", help="git revision to time iri_many against")
    parser.add_argument(
        "--estimate-km", type=float, default=13.0, help="profile length of the new/old section"
    )
    args = parser.parse_args(argv)

    from hcobs.roads.iso8608 import generate_iso8608
    from hcobs.roads.profile import Profile
    from hcobs.roads.roughness import golden_car_discrete, iri

    dx = 0.05
    print(f"hcobs benchmark: IRI and ISO 8608 generation (best of {args.repeat})")

    # ---------------------------------------------------------------- ISO 8608
    length_km = args.samples * dx / 1000.0
    t_fft_big = _best(
        lambda: generate_iso8608(length_m=length_km * 1000.0, dx_m=dx, seed=1), args.repeat
    )
    road = generate_iso8608(length_m=length_km * 1000.0, dx_m=dx, seed=1)
    small = 1000.0
    t_fft_small = _best(lambda: generate_iso8608(length_m=small, dx_m=dx, seed=1), args.repeat)
    t_sum_small = _best(lambda: generate_iso8608(length_m=small, dx_m=dx, seed=1, method="sum"), 1)
    a = generate_iso8608(length_m=small, dx_m=dx, seed=1).profile.elevation_m
    b = generate_iso8608(length_m=small, dx_m=dx, seed=1, method="sum").profile.elevation_m
    scale = (length_km * 1000.0 / small) ** 2
    t_sum_big = t_sum_small * scale
    print(f"\nISO 8608 class C, dx = {dx} m:")
    print(
        f"  {small / 1000:g} km ({road.n_harmonics // round(length_km * 1000 / small)} "
        f"harmonics x {a.size} samples):"
    )
    print(
        f"    FFT {t_fft_small * 1e3:9.2f} ms   harmonic sum {t_sum_small * 1e3:9.1f} ms   "
        f"ratio {t_sum_small / t_fft_small:8.0f}x (measured)   "
        f"max |diff| {np.max(abs(a - b)):.1e} m"
    )
    print(f"  {length_km:g} km ({road.n_harmonics} harmonics x {road.profile.n_samples} samples):")
    print(
        f"    FFT {t_fft_big * 1e3:9.2f} ms   harmonic sum ~{t_sum_big:9.0f} s "
        f"(1 km time x {scale:.0e})   ratio ~{t_sum_big / t_fft_big:.1e}x (extrapolated)"
    )

    # -------------------------------------------------------------------- IRI
    profile = road.profile
    assert profile.n_samples >= args.samples
    t_fast = _best(lambda: iri(profile), args.repeat)
    result = iri(profile)
    n_loop = profile.n_samples if args.full else min(args.loop_samples, profile.n_samples)
    prefix = Profile(profile.distance_m[:n_loop], profile.elevation_m[:n_loop])
    car = golden_car_discrete(dx)
    start = time.perf_counter()
    loop_value = plain_loop_iri(prefix.elevation_m, dx, car.st, car.pr)
    t_loop = time.perf_counter() - start
    fast_prefix = iri(prefix).iri_m_per_km
    t_loop_full = t_loop * (profile.n_samples - 5) / (n_loop - 5)
    how = "measured" if n_loop == profile.n_samples else f"extrapolated from {n_loop} samples"
    print(f"\nIRI (ASTM E1926, dx = {dx} m, 250 mm moving average), {profile.n_samples} samples:")
    print(f"  lfilter (modal) {t_fast * 1e3:8.1f} ms   IRI {result.iri_m_per_km:.4f} m/km")
    print(f"  plain loop      {t_loop_full:8.2f} s  ({how})   ratio {t_loop_full / t_fast:6.0f}x")
    print(
        f"  agreement on {n_loop} samples: {fast_prefix:.10f} vs {loop_value:.10f} m/km "
        f"(rel. diff {abs(fast_prefix - loop_value) / loop_value:.1e})"
    )

    # --------------------------------------------------------------- windowed IRI
    for window_dx in (0.05, 0.25):
        _window_section(window_dx, args.window_km * 1000.0, args.repeat, args.window_prefix)
    _baseline_section(args.baseline, args.estimate_km * 1000.0, args.repeat)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
