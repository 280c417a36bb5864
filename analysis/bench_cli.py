"""Benchmark: the ``hcobs`` commands as users run them, one process per command.

Each command runs as ``python -m hcobs ...`` in its own process, at the sizes people run
(``--quick``: small sizes, for CI), and is measured for its wall time
(``time.perf_counter`` around the process) and its peak memory: the peak resident set
size (``ru_maxrss``) of that process alone, from the ``os.wait4`` resource usage of the
child in a small launcher process (Linux reports KiB). Each figure is set against a
baseline measured in the same run, since only ratios measured together mean anything on
a shared, noisy machine. Each process's CPU time (user + system, from the same
resource usage) is measured too: on a loaded machine the wall time holds the waiting
for a core, and the CPU time what the work costs, so the estimate's and the start-up's
ratios are printed again from CPU time (a second table; the issue's contract is the
first):

- *start-up*: the median wall time of three ``hcobs design --sensors acc,gyro`` runs, and
  ``python -c "import control"`` (median of three) as the floor of any command; the two
  run in turns (control, design, control, ...), so that a change of the machine's load
  during the runs weighs on both alike; the two 13 km estimates take their turns with
  them (medians of three: one run's import jitter, up to a second here, is a factor 2
  in their ratio to filterpy), and their time with the start-up removed is the median
  over the turns of each run minus the start-up's run of the same turn
  (:func:`paired_work`); the longer commands run once;
- *filterpy*: ``KalmanFilter.batch_filter`` + ``rts_smoother`` (the setup of
  ``analysis/bench_kalman.py``) on the estimate's model (Table 3 half-car, 12 states,
  channels acc, gyro, disp, angle at 1.8 m) and as many samples as the drive has
  (its acc and gyro, disp and angle their running integrals), timed in this process;
- *the whole-profile IRI*: ``hcobs iri`` of the same profile without windows.

The commands: ``hcobs estimate`` of a 13 km drive at 30 km/h (156 000 samples at
100 Hz, made by ``hcobs road generate`` + ``hcobs simulate``) with and without
``-o profile.csv``; of a 1-hour drive at 200 Hz (720 000 samples) and of a 2-hour one
(the scaling); ``hcobs iri`` of a 100 km profile with 200 m windows every 10 m;
``hcobs calibrate`` with its defaults (the paper's GA: 150 generations, population
200, 3 runs, then the refinement) on a simulated hump drive; ``hcobs import`` of a
1-hour 200 Hz Sensor Logger export (:func:`hcobs.phone.sensor_logger.write` of a
synthetic :class:`~hcobs.phone.export.PhoneExport`). The inputs are made in a
temporary folder before any timing.

Bytecode. The commands are measured as a user runs them after ``pip install``, which
compiles every module of the package into ``__pycache__``. A development checkout
(an editable install, or ``PYTHONPATH``) has no bytecode of hcobs until Python writes
it, and with ``PYTHONDONTWRITEBYTECODE`` set (as on some machines and in some
containers) it never does: every process then compiles the sources of all the hcobs
modules it imports again (about 0.3 s of the ``design`` command's start-up), while
numpy, scipy and control, installed by pip, load theirs. The start-up ratio would then
measure the checkout, not the package. So, before making the inputs, the benchmark
compiles the sources of the hcobs package that the commands import (asked of a
process started as they are, :func:`precompile_package`) into its ``__pycache__``
(``compileall``; Python reads that bytecode whatever ``PYTHONDONTWRITEBYTECODE``
says), and prints how many modules it compiled and why. Only missing or stale
bytecode is written, as ``compileall`` checks each source's time stamp.

It prints the measurements, then one table of the ratios that issue #14 asks for,
each beside its target with PASS or FAIL. Run::

    python -m analysis.bench_cli [--quick] [--keep FOLDER]
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = [
    "FULL",
    "QUICK",
    "Measured",
    "Ratio",
    "Sizes",
    "cpu_ratio_rows",
    "filterpy_seconds",
    "filterpy_times",
    "interleaved_medians",
    "interleaved_runs",
    "main",
    "make_inputs",
    "measure",
    "paired_work",
    "precompile_package",
    "ratio_rows",
    "ratio_table",
    "run_commands",
    "synthetic_export",
]

SPEED_KMH = 30.0
#: The road is this much longer than the drive: the front tyre starts a wheelbase ahead.
ROAD_MARGIN_M = 5.0
#: Internal simulation steps per sample for the long drives (the default 20 costs minutes
#: at 200 Hz and changes nothing the estimate's timing depends on).
LONG_SUBSTEPS = 4


@dataclass(frozen=True)
class Sizes:
    """The sizes of one benchmark mode."""

    drive_km: float  # the "13 km drive" at 30 km/h, 100 Hz
    long_s: float  # the "1-hour drive" at 200 Hz (and twice it)
    long_rate_hz: float
    iri_km: float  # the profile of hcobs iri
    export_s: float  # the Sensor Logger export at 200 Hz
    calibrate: tuple[str, ...]  # the GA options (empty: the paper's, the defaults)
    repeats: int  # turns of the start-up baselines and the 13 km estimates (median)


FULL = Sizes(
    drive_km=13.0,
    long_s=3600.0,
    long_rate_hz=200.0,
    iri_km=100.0,
    export_s=3600.0,
    calibrate=(),
    repeats=3,
)
QUICK = Sizes(
    drive_km=1.0,
    long_s=300.0,
    long_rate_hz=200.0,
    iri_km=10.0,
    export_s=300.0,
    calibrate=("--generations", "10", "--population", "40", "--runs", "1"),
    repeats=3,
)


@dataclass(frozen=True)
class Measured:
    """One process: its wall time, s, its peak resident set size, MiB, and its CPU time
    (user + system), s (NaN where not measured).

    For a command that took turns with the start-up, ``work_s`` and ``work_cpu_s`` are
    the medians over the turns of its wall and CPU time minus the start-up's *of the
    same turn* (NaN otherwise): pairing the two runs of a turn cancels the load's
    drift, which the difference of two medians does not.
    """

    wall_s: float
    peak_mib: float
    cpu_s: float = float("nan")
    work_s: float = float("nan")
    work_cpu_s: float = float("nan")


@dataclass(frozen=True)
class Ratio:
    """One line of the result table: a ratio, its target and whether it is met."""

    name: str
    value: float
    target: str
    passed: bool


def hcobs(*args) -> list[str]:
    """The command line of ``hcobs ARGS`` as a user starts it."""
    return [sys.executable, "-m", "hcobs", *map(str, args)]


#: A small launcher (``python -S``: no site, no numpy) that forks and execs the command and
#: reports the child's wall time and ``ru_maxrss``. A child forked from this benchmark
#: would start with the benchmark's resident set as its high-water mark (Linux keeps it
#: across fork and exec), so the command is forked from a process far smaller than any
#: Python that imports numpy.
_LAUNCHER = """
import os, sys, time
report, argv = sys.argv[1], sys.argv[2:]
start = time.perf_counter()
pid = os.fork()
if pid == 0:
    try:
        os.execv(argv[0], argv)
    finally:
        os._exit(127)
_, status, usage = os.wait4(pid, 0)
wall_s = time.perf_counter() - start
with open(report, "w") as out:
    cpu_s = usage.ru_utime + usage.ru_stime
    out.write(f"{os.waitstatus_to_exitcode(status)} {wall_s!r} {usage.ru_maxrss} {cpu_s!r}")
"""


def measure(argv: list[str], *, cwd: Path, stdout_name: str = os.devnull) -> Measured:
    """Run ``argv`` in ``cwd`` (stdout to ``stdout_name``); its wall time and peak memory.

    The peak is the command's own ``ru_maxrss`` from ``os.wait4`` in a small launcher
    (KiB on Linux; see ``_LAUNCHER``). A failing command raises ``RuntimeError`` with the
    end of its stderr.
    """
    with tempfile.TemporaryDirectory() as scratch:
        report = Path(scratch) / "usage"
        with open(cwd / stdout_name, "wb") as out, tempfile.TemporaryFile() as err:
            launcher = [sys.executable, "-S", "-c", _LAUNCHER, str(report), *argv]
            subprocess.run(launcher, cwd=cwd, stdout=out, stderr=err, check=True)
            status, wall_s, maxrss_kib, cpu_s = report.read_text().split()
            if int(status) != 0:
                err.seek(0)
                tail = err.read().decode(errors="replace")[-2000:]
                raise RuntimeError(f"{' '.join(argv)} exited {status}: {tail}")
    return Measured(wall_s=float(wall_s), peak_mib=int(maxrss_kib) / 1024.0, cpu_s=float(cpu_s))


def _median(runs: list[Measured]) -> Measured:
    """The median wall time, peak and CPU time of ``runs`` (each its own median)."""
    return Measured(
        wall_s=statistics.median(run.wall_s for run in runs),
        peak_mib=statistics.median(run.peak_mib for run in runs),
        cpu_s=statistics.median(run.cpu_s for run in runs),
    )


def interleaved_runs(
    commands: dict[str, list[str]],
    *,
    cwd: Path,
    repeats: int,
    stdout_names: dict[str, str] | None = None,
) -> dict[str, list[Measured]]:
    """``repeats`` rounds of every command in turn: name -> its runs, in round order.

    Baseline and command take turns (a, b, a, b, ...), so that a load that rises or
    falls during the runs weighs on both alike, not on whichever ran second.
    ``stdout_names`` (name -> file in ``cwd``) keeps a command's output (default: none).
    """
    names = stdout_names or {}
    runs: dict[str, list[Measured]] = {name: [] for name in commands}
    for _ in range(repeats):
        for name, argv in commands.items():
            runs[name].append(measure(argv, cwd=cwd, stdout_name=names.get(name, os.devnull)))
    return runs


def interleaved_medians(
    commands: dict[str, list[str]],
    *,
    cwd: Path,
    repeats: int,
    stdout_names: dict[str, str] | None = None,
) -> dict:
    """:func:`interleaved_runs`, each command's runs reduced to their :func:`_median`."""
    runs = interleaved_runs(commands, cwd=cwd, repeats=repeats, stdout_names=stdout_names)
    return {name: _median(measured) for name, measured in runs.items()}


def paired_work(runs: list[Measured], baseline: list[Measured]) -> Measured:
    """The :func:`_median` of ``runs`` with ``work_s``/``work_cpu_s``: the medians of
    each run's time minus ``baseline``'s run of the same turn (see :class:`Measured`)."""
    median = _median(runs)
    return Measured(
        wall_s=median.wall_s,
        peak_mib=median.peak_mib,
        cpu_s=median.cpu_s,
        work_s=statistics.median(a.wall_s - b.wall_s for a, b in zip(runs, baseline)),
        work_cpu_s=statistics.median(a.cpu_s - b.cpu_s for a, b in zip(runs, baseline)),
    )


def _stale_sources(folder: Path) -> list[Path]:
    """The ``.py`` files under ``folder`` without up-to-date ``__pycache__`` bytecode.

    Up to date as ``compileall`` and the import system judge it: the bytecode's header
    holds this Python's magic number and the source's modification time.
    """
    import importlib.util
    import struct

    stale = []
    for source in sorted(folder.rglob("*.py")):
        cached = Path(importlib.util.cache_from_source(str(source)))
        mtime = int(source.stat().st_mtime) & 0xFFFF_FFFF
        expect = struct.pack("<4sLL", importlib.util.MAGIC_NUMBER, 0, mtime)
        if not cached.is_file() or cached.read_bytes()[:12] != expect:
            stale.append(source)
    return stale


def precompile_package(cwd: Path, *, say: Callable[[str], None] = print) -> int:
    """Compile the hcobs package the commands import into its ``__pycache__``, as pip does.

    The package is the one a process started like the commands (this interpreter, in
    ``cwd``, this environment) imports. Returns how many of its modules had missing or
    stale bytecode (now compiled); see the module docstring for why.
    """
    import compileall

    where = subprocess.run(
        [sys.executable, "-c", "import hcobs; print(hcobs.__file__)"],
        cwd=cwd,
        capture_output=True,
        text=True,
        check=True,
    )
    package = Path(where.stdout.strip()).parent
    sources = list(package.rglob("*.py"))
    stale = _stale_sources(package)
    flag = os.environ.get("PYTHONDONTWRITEBYTECODE")
    why = (
        f"PYTHONDONTWRITEBYTECODE={flag} is set, so each command would compile them again "
        "at every start, which a package installed by pip never does"
        if flag
        else "the first command to import them would compile them inside its measurement, "
        "which pip does at installation"
    )
    if not stale:
        say(f"bytecode of hcobs ({package}): all {len(sources)} modules up to date")
        return 0
    if not compileall.compile_dir(package, quiet=1) or _stale_sources(package):
        raise RuntimeError(f"compileall could not write the bytecode of {package}")
    say(
        f"bytecode of hcobs ({package}): compiled {len(stale)} of {len(sources)} modules "
        f"into __pycache__ before measuring ({why})"
    )
    return len(stale)


def _setup(argv: list[str], cwd: Path) -> None:
    """Make an input (not timed); a failure raises with the command's stderr."""
    done = subprocess.run(argv, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    if done.returncode != 0:
        message = done.stderr.decode(errors="replace")[-2000:]
        raise RuntimeError(f"{' '.join(argv)} exited {done.returncode}: {message}")


def _drive(cwd: Path, name: str, duration_s: float, rate_hz: float, *extra) -> None:
    """A simulated drive at 30 km/h over an ISO 8608 class C road: ``name``.csv."""
    length_m = math.ceil(SPEED_KMH / 3.6 * duration_s + ROAD_MARGIN_M)  # whole metres
    _setup(
        hcobs(
            "road",
            "generate",
            "--class",
            "C",
            "--length-m",
            length_m,
            "--seed",
            1,
            "-o",
            f"road-{name}.csv",
        ),
        cwd,
    )
    _setup(
        hcobs(
            "simulate",
            "--road",
            f"road-{name}.csv",
            "--speed-kmh",
            SPEED_KMH,
            "--rate-hz",
            rate_hz,
            "--duration-s",
            duration_s,
            "--noise-percent",
            10,
            "--seed",
            2,
            "--quiet",
            *extra,
            "-o",
            f"{name}.csv",
        ),
        cwd,
    )


def synthetic_export(duration_s: float, rate_hz: float = 200.0, *, seed: int = 5):
    """A Sensor Logger :class:`~hcobs.phone.export.PhoneExport` of a drive, phone in the car's axes.

    The speed swings between 5 and 11 m/s (period 120 s; the forward acceleration is its
    derivative), the body shakes vertically (0.5 m/s² white), the gyroscope reads
    0.01 rad/s noise, and a 1 Hz GPS fix moves north at that speed. Benchmark data: the
    import's work depends on the number of samples, not on their realism.
    """
    from hcobs.phone.export import GpsTrack, PhoneExport, SensorStream

    rng = np.random.default_rng(seed)
    t_s = np.arange(int(duration_s * rate_hz)) / rate_hz
    omega = 2 * np.pi / 120.0
    acc = np.column_stack(
        [
            3.0 * omega * np.cos(omega * t_s),
            np.zeros_like(t_s),
            9.81 + 0.5 * rng.standard_normal(t_s.size),
        ]
    )
    gyro = 0.01 * rng.standard_normal((t_s.size, 3))
    fix_s = np.arange(0.0, t_s[-1], 1.0)
    speed_mps = 8.0 + 3.0 * np.sin(omega * fix_s)
    north_m = 8.0 * fix_s - 3.0 / omega * (np.cos(omega * fix_s) - 1.0)
    gps = GpsTrack(
        fix_s,
        48.137 + north_m / 111_195.0,
        np.full(fix_s.size, 11.575),
        speed_mps,
        np.full(fix_s.size, 4.0),
    )
    return PhoneExport(
        "sensor-logger",
        "android",
        SensorStream(t_s, acc, "acceleration"),
        SensorStream(t_s, gyro, "gyroscope"),
        gps,
        start_epoch_s=1.7e9,
    )


def make_inputs(cwd: Path, sizes: Sizes, *, say: Callable[[str], None] = print) -> None:
    """Every input of the benchmark in ``cwd`` (not timed)."""
    from hcobs.phone import sensor_logger

    drive_s = sizes.drive_km * 1000.0 / (SPEED_KMH / 3.6)
    say(f"making the inputs in {cwd} ...")
    _drive(cwd, "drive", drive_s, 100.0)
    _drive(cwd, "long", sizes.long_s, sizes.long_rate_hz, "--substeps", LONG_SUBSTEPS)
    _drive(cwd, "long2", 2 * sizes.long_s, sizes.long_rate_hz, "--substeps", LONG_SUBSTEPS)
    _setup(
        hcobs(
            "road",
            "generate",
            "--class",
            "C",
            "--length-m",
            sizes.iri_km * 1000.0,
            "--seed",
            3,
            "-o",
            "road-iri.csv",
        ),
        cwd,
    )
    _setup(hcobs("simulate-hump", "--seed", 4, "--quiet", "-o", "hump.csv"), cwd)
    sensor_logger.write(cwd / "export.zip", synthetic_export(sizes.export_s))


#: name -> (command arguments, stdout file); the order in which they run.
def commands(sizes: Sizes) -> dict[str, tuple[list[str], str]]:
    """The measured commands (after the inputs exist)."""
    calibrate = ("calibrate", "hump.csv", "--nominal", "table3", "--total-mass-kg", 1098)
    return {
        "estimate": (hcobs("estimate", "drive.csv"), "estimate.txt"),
        "estimate -o": (hcobs("estimate", "drive.csv", "-o", "profile.csv"), "estimate-o.txt"),
        "estimate 1x": (hcobs("estimate", "long.csv"), "long.txt"),
        "estimate 2x": (hcobs("estimate", "long2.csv"), "long2.txt"),
        "iri windows": (
            hcobs("iri", "road-iri.csv", "--segment-m", 200, "--step-m", 10),
            "iri-windows.txt",
        ),
        "iri whole": (hcobs("iri", "road-iri.csv"), "iri-whole.txt"),
        "calibrate": (hcobs(*calibrate, *sizes.calibrate, "--quiet"), "calibrate.txt"),
        "import": (hcobs("import", "export.zip", "-o", "imported.csv"), "import.txt"),
    }


def run_commands(cwd: Path, sizes: Sizes, *, say: Callable[[str], None] = print) -> dict:
    """Baselines and commands, measured: name -> :class:`Measured`."""
    to_run = commands(sizes)
    # The 13 km estimates take their turns with the start-up they are measured against
    # (a second of import jitter on this size is a factor 2 in their ratio to filterpy);
    # the long commands run once.
    interleaved = {
        "import control": ([sys.executable, "-c", "import control"], os.devnull),
        "start-up": (hcobs("design", "--sensors", "acc,gyro"), os.devnull),
        "estimate": to_run.pop("estimate"),
        "estimate -o": to_run.pop("estimate -o"),
    }
    for name in ("estimate", "estimate -o"):
        say(f"  {name}: {' '.join(interleaved[name][0][2:])} ({sizes.repeats} turns)")
    runs = interleaved_runs(
        {name: argv for name, (argv, _) in interleaved.items()},
        cwd=cwd,
        repeats=sizes.repeats,
        stdout_names={name: stdout for name, (_, stdout) in interleaved.items()},
    )
    results = {name: _median(runs[name]) for name in ("import control", "start-up")}
    for name in ("estimate", "estimate -o"):
        results[name] = paired_work(runs[name], runs["start-up"])
    for name, (argv, stdout_name) in to_run.items():
        say(f"  {name}: {' '.join(argv[2:])}")
        results[name] = measure(argv, cwd=cwd, stdout_name=stdout_name)
    return results


def _filterpy_model(dt_s: float):
    """The estimate's default model for the Table 3 car: (A, C, Q) as bench_kalman builds it."""
    from hcobs.estimation import kalman, noise
    from hcobs.models.statespace import augmented, discretize
    from hcobs.vehicles import preset

    sysd = discretize(augmented(preset("table3"), "acc,gyro,disp,angle", location_m=1.8), dt_s)
    A, C = kalman.model_matrices(sysd)
    S = noise.profile_noise(SPEED_KMH / 3.6, dt_s, road_class="C").covariance
    Q = noise.process_covariance(np.diag([1e-10] * 4 + [1e-8] * 4), S)
    return A, C, Q


def filterpy_seconds(recording_path: Path) -> tuple[float, int]:
    """``(seconds, samples)`` of filterpy's batch_filter + rts_smoother on the drive's samples."""
    wall_s, _, samples = filterpy_times(recording_path)
    return wall_s, samples


def filterpy_times(recording_path: Path) -> tuple[float, float, int]:
    """``(wall s, CPU s, samples)`` of filterpy's batch_filter + rts_smoother on the drive's
    samples (the CPU time of this process, all its threads)."""
    from analysis.bench_kalman import filterpy_filter_smoother
    from hcobs.estimation import noise
    from hcobs.recordings.recording import read_recording

    recording = read_recording(recording_path)
    dt_s = float(np.median(np.diff(recording.t_s)))
    A, C, Q = _filterpy_model(dt_s)
    acc, gyro = recording.acc_mps2, recording.gyro_radps
    disp = np.cumsum(np.cumsum(acc - acc.mean()) * dt_s) * dt_s
    angle = np.cumsum(gyro - gyro.mean()) * dt_s
    Y = np.column_stack([acc, gyro, disp, angle])
    R = noise.measurement_covariance_from_percent(Y, 10.0)
    P_prev = np.diag([1e-4] * 4 + [1e-2] * 4 + [1e-4, 1e-2, 1e-4, 1e-2])
    start, start_cpu = time.perf_counter(), time.process_time()
    filterpy_filter_smoother(A, C, Q, R, Y, np.zeros(A.shape[0]), P_prev)
    return time.perf_counter() - start, time.process_time() - start_cpu, Y.shape[0]


def _at_least(name: str, value: float, target: float) -> Ratio:
    return Ratio(name, value, f">= {target:g}", bool(value >= target))


def _at_most(name: str, value: float, target: float, unit: str = "x") -> Ratio:
    return Ratio(name, value, f"<= {target:g}{unit}", bool(value <= target))


def ratio_rows(results: dict, filterpy_s: float) -> list[Ratio]:
    """The ratios of issue #14's "What must be shown", from the measurements."""
    start_s = results["start-up"].wall_s

    def work_s(name: str) -> float:  # the command's time, start-up removed (paired if it can)
        paired = results[name].work_s
        return paired if math.isfinite(paired) else results[name].wall_s - start_s

    long1, long2 = results["estimate 1x"], results["estimate 2x"]
    return [
        _at_least(
            "estimate 13 km per sample vs filterpy, no -o (x faster)",
            filterpy_s / work_s("estimate"),
            40.0,
        ),
        _at_least(
            "estimate 13 km per sample vs filterpy, -o profile.csv (x faster)",
            filterpy_s / work_s("estimate -o"),
            15.0,
        ),
        _at_most(
            "calibrate (paper GA + refinement) / start-up",
            results["calibrate"].wall_s / start_s,
            3.0,
        ),
        _at_most(
            "iri 200 m every 10 m / whole-profile iri",
            results["iri windows"].wall_s / results["iri whole"].wall_s,
            3.0,
        ),
        _at_most("estimate 1-hour 200 Hz peak memory (MiB)", long1.peak_mib, 512.0, " MiB"),
        _at_most(
            "estimate 2x record / 1x: time (start-up removed)",
            work_s("estimate 2x") / work_s("estimate 1x"),
            2.2,
        ),
        _at_most("estimate 2x record / 1x: peak memory", long2.peak_mib / long1.peak_mib, 2.2),
        _at_most("start-up / import control", start_s / results["import control"].wall_s, 1.1),
    ]


def cpu_ratio_rows(results: dict, filterpy_cpu_s: float) -> list[Ratio]:
    """The estimate's and the start-up's ratios of :func:`ratio_rows` from CPU time."""
    start_s = results["start-up"].cpu_s

    def work_s(name: str) -> float:  # the command's CPU time, start-up's removed (paired)
        paired = results[name].work_cpu_s
        return paired if math.isfinite(paired) else results[name].cpu_s - start_s

    return [
        _at_least(
            "CPU: estimate 13 km vs filterpy, no -o (x)", filterpy_cpu_s / work_s("estimate"), 40.0
        ),
        _at_least(
            "CPU: estimate 13 km vs filterpy, -o profile.csv (x)",
            filterpy_cpu_s / work_s("estimate -o"),
            15.0,
        ),
        _at_most(
            "CPU: estimate 2x record / 1x (start-up removed)",
            work_s("estimate 2x") / work_s("estimate 1x"),
            2.2,
        ),
        _at_most("CPU: start-up / import control", start_s / results["import control"].cpu_s, 1.1),
    ]


def measurement_table(
    results: dict, filterpy_s: float, samples: int, filterpy_cpu_s: float = float("nan")
) -> str:
    """Every measurement: wall time, peak memory and CPU time per process."""
    lines = [f"{'process':<18}{'wall s':>9}{'peak MiB':>10}{'cpu s':>9}"]
    for name, result in results.items():
        lines.append(f"{name:<18}{result.wall_s:>9.3f}{result.peak_mib:>10.1f}{result.cpu_s:>9.3f}")
    lines.append(
        f"{'filterpy':<18}{filterpy_s:>9.3f}{'':>10}{filterpy_cpu_s:>9.3f}  (in-process, "
        f"{samples} samples; {1e6 * filterpy_s / samples:.1f} us/sample)"
    )
    return "\n".join(lines)


def ratio_table(rows: list[Ratio]) -> str:
    """The result table: ratio, target, PASS/FAIL."""
    width = max(len(row.name) for row in rows)
    lines = [f"{'ratio':<{width}}  {'value':>9}  {'target':<12}result"]
    for row in rows:
        verdict = "PASS" if row.passed else "FAIL"
        lines.append(f"{row.name:<{width}}  {row.value:>9.3g}  {row.target:<12}{verdict}")
    return "\n".join(lines)


def _arguments(argv):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small sizes (CI, < 1 minute)")
    parser.add_argument("--keep", default=None, metavar="FOLDER", help="make the inputs here")
    return parser.parse_args(argv)


def _load() -> str:
    """The machine's load averages (1, 5, 15 min): how far the timings are from quiet."""
    return "load average " + ", ".join(f"{value:.2f}" for value in os.getloadavg())


def _benchmark(cwd: Path, sizes: Sizes) -> None:
    precompile_package(cwd)
    make_inputs(cwd, sizes)
    print(f"measuring (one process per command; {_load()}) ...")
    results = run_commands(cwd, sizes)
    filterpy_s, filterpy_cpu_s, samples = filterpy_times(cwd / "drive.csv")
    print(f"measured ({_load()} on {os.cpu_count()} cores)")
    print()
    print(measurement_table(results, filterpy_s, samples, filterpy_cpu_s))
    print()
    print(ratio_table(ratio_rows(results, filterpy_s)))
    print()
    print("the same ratios from CPU time (user + system; without the waiting for a core):")
    print(ratio_table(cpu_ratio_rows(results, filterpy_cpu_s)))


def main(argv=None) -> int:
    args = _arguments(argv)
    sizes = QUICK if args.quick else FULL
    print(
        f"python {sys.version.split()[0]}, {os.cpu_count()} cores, "
        f"{'quick' if args.quick else 'full'} sizes: {sizes}"
    )
    if args.keep is not None:
        folder = Path(args.keep)
        folder.mkdir(parents=True, exist_ok=True)
        _benchmark(folder, sizes)
        return 0
    with tempfile.TemporaryDirectory(prefix="hcobs-bench-cli-") as scratch:
        _benchmark(Path(scratch), sizes)
    return 0


if __name__ == "__main__":
    sys.exit(main())
