"""A fleet of drives on ``dask.distributed``: each drive a task, then alignment and fusion.

:func:`run_fleet` is the library side of ``hcobs fleet``:

1. **Engine** (``timing.setup_s``): the caller's ``distributed.Client``, or one
   connected to a scheduler address (``tcp://…``), or a ``LocalCluster`` of worker
   processes started here (:func:`local_cluster`: ``n_workers`` processes of one
   thread each, the dashboard off, every port chosen by the system). The three are
   one code path: only where the client comes from differs. Every worker then
   imports the estimate's libraries (:func:`warm_up`). No engine is started when
   every drive is in the cache.
2. **Per-drive phase** (``timing.drives_s``): each drive is one task,
   :func:`drive_task`, sent by ``client.map`` and collected with ``as_completed``.
   The task gets the *path* (never arrays) and reads it like ``hcobs import`` (an
   hcobs recording CSV as it is, any phone export imported,
   :func:`hcobs.phone.convert.load_recording`), estimates the profile with posterior
   samples and returns a :class:`DriveOutcome` holding the
   :class:`hcobs.fleet.profiles.DriveProfile`, or a :class:`DriveFailure` with the
   reason on one line (an unreadable export, a walk, …): the other drives go on.
3. **Alignment and fusion** (``timing.fusion_s``):
   :func:`hcobs.fleet.align.align_drives` and :func:`hcobs.fleet.fuse.fuse_drives`
   on the drives that succeeded, in input order (never in the order the tasks
   finished, so the result does not depend on the number of workers).

Cache (``OUTDIR/.cache``): a drive's outcome is stored as ``<key>.npz`` under its
key, the SHA-256 of the drive's content (the file's bytes; a folder's files, by
relative path and bytes), of everything that changes its estimate (the vehicle's
parameters as its TOML text, the phone location and every other estimate option,
the import options ``app``, ``columns``, ``mount``, ``speed_kmh``, the number of
posterior samples), of the hcobs version and of the cache format
(:data:`CACHE_FORMAT`). A rerun reuses it; any change of these makes a new key (a
miss), and an entry that cannot be read is a miss too (computed again and
rewritten). The segment length and the route do not enter it: they act after the
per-drive phase, which a rerun with a new ``segment_m`` skips. Failures are not
cached (they are cheap to find again, and a failure may not be the file's fault).

Determinism: the posterior samples of a drive are drawn from a seed taken from its
content hash (:func:`drive_seed`), so a drive gives the same samples whichever
worker runs it and in whatever order, and the fusion's bootstrap seed is taken from
the drives' cache keys (:func:`fusion_seed`); 1 and N workers give identical results,
and so does a rerun from the cache.

Workers use one BLAS thread each (``OMP_NUM_THREADS``, ``OPENBLAS_NUM_THREADS``,
``MKL_NUM_THREADS`` set to 1 before the local worker processes are spawned): the
drives are the parallelism, and BLAS threads on top of them would only contend for
the same cores. Workers of a scheduler given by address are started by whoever
started them (``dask worker`` sets the same variables by default).
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import json
import logging
import os
import time
import zipfile
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from hcobs._validation import InputError
from hcobs.pipeline.options import INTERVAL_DRAWS

if TYPE_CHECKING:
    from hcobs.fleet.profiles import DriveProfile
    from hcobs.pipeline.options import EstimateOptions
    from hcobs.vehicles.base import VehicleModel

__all__ = [
    "BLAS_THREAD_VARIABLES",
    "CACHE_FORMAT",
    "DEFAULT_POSTERIOR_SAMPLES",
    "DriveFailure",
    "DriveOptions",
    "DriveOutcome",
    "FleetRun",
    "cache_key",
    "content_digest",
    "default_workers",
    "drive_seed",
    "drive_task",
    "fusion_seed",
    "local_cluster",
    "read_cache",
    "run_fleet",
    "warm_up",
    "write_cache",
]

#: Version of the cache entries' layout; a change makes every old entry a miss.
CACHE_FORMAT = 1
#: Posterior sample profiles drawn per drive (the fusion's bootstrap takes one of a drive's
#: samples per replicate; the drives' resampling dominates the interval's spread, so a few
#: tens suffice, as for the single-drive interval of ``hcobs estimate --iri-intervals``).
#: Each costs ``8 n_grid`` bytes in the cache (30 of them: 0.48 MB per 100 m at 5 cm).
DEFAULT_POSTERIOR_SAMPLES = INTERVAL_DRAWS
#: The thread-count variables of the BLAS and OpenMP libraries numpy and scipy load.
BLAS_THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
_READ_BLOCK = 1 << 20


@dataclass(frozen=True)
class DriveOptions:
    """Everything the per-drive task needs besides the path (small and picklable).

    Attributes
    ----------
    vehicle : VehicleModel
    estimate : EstimateOptions
        The estimate's options (``location_m`` among them).
    app, columns, mount, speed_kmh
        How a phone export is read, as ``hcobs import`` takes them
        (:func:`hcobs.phone.convert.load_recording`); ``mount`` as text
        ``"roll,pitch,yaw"`` in degrees or None.
    posterior_samples : int
        Sample profiles drawn from each drive's posterior.
    """

    vehicle: VehicleModel
    estimate: EstimateOptions
    app: str = "auto"
    columns: str | None = None
    mount: str | None = None
    speed_kmh: float | None = None
    posterior_samples: int = DEFAULT_POSTERIOR_SAMPLES

    def fingerprint(self) -> dict:
        """The options as plain data, for the cache key (the vehicle as its TOML text)."""
        from hcobs.vehicles.files import vehicle_to_toml

        return {
            "vehicle": vehicle_to_toml(self.vehicle),
            "estimate": dataclasses.asdict(self.estimate),
            "app": self.app,
            "columns": self.columns,
            "mount": self.mount,
            "speed_kmh": self.speed_kmh,
            "posterior_samples": self.posterior_samples,
        }


@dataclass(frozen=True)
class DriveFailure:
    """A drive that could not be estimated: its path and the reason (one line)."""

    path: str
    reason: str


@dataclass(frozen=True)
class DriveOutcome:
    """A drive estimated: its profile, its own IRI and what its checks found.

    Attributes
    ----------
    path : str
    profile : DriveProfile
    iri_m_per_km : float
        IRI of the drive's own profile (its unbroken stretches, weighted by length;
        NaN if none is long enough), m/km.
    warnings : tuple of str
        The quality warnings' codes (import and estimate).
    cached : bool
        True when read from the cache rather than computed in this run.
    """

    path: str
    profile: DriveProfile
    iri_m_per_km: float
    warnings: tuple[str, ...] = ()
    cached: bool = False


@dataclass(frozen=True)
class FleetRun:
    """What :func:`run_fleet` did.

    Attributes
    ----------
    outcomes : tuple of DriveOutcome or DriveFailure
        One per input, in input order.
    alignments : tuple
        :func:`hcobs.fleet.align.align_drives`'s result for the estimated drives (in
        their input order; empty when none).
    result : FleetResult or None
        :func:`hcobs.fleet.fuse.fuse_drives`'s result; None when no drive was fused.
    timing : dict
        ``setup_s``, ``drives_s``, ``fusion_s`` (wall times of the engine's start, of
        the per-drive phase and of alignment + fusion, s), ``close_s`` (the engine's
        shutdown, when started here: a local cluster's processes take a second or two
        to stop) and ``write_s`` (the outputs).
    cache_hits, cache_misses : int
    engine : str
        ``"local N workers"``, the scheduler's address, or ``"none"`` (all cached).
    outputs : tuple of str
        The files written in OUTDIR.
    """

    outcomes: tuple
    alignments: tuple
    result: Any
    timing: dict
    cache_hits: int
    cache_misses: int
    engine: str
    outputs: tuple[str, ...] = field(default=())

    @property
    def n_fused(self) -> int:
        """The number of drives fused (accepted by the alignment)."""
        if self.result is None:
            return 0
        return sum(1 for a in self.alignments if a.accepted)


def _hash_path(digest, path: Path, root: Path) -> None:
    """Feed a file's relative name and bytes to ``digest``."""
    name = path.relative_to(root).as_posix() if path != root else ""
    digest.update(f"{len(name)}:{name}:{path.stat().st_size}:".encode())
    with path.open("rb") as handle:
        for block in iter(lambda: handle.read(_READ_BLOCK), b""):
            digest.update(block)


def content_digest(path) -> str:
    """SHA-256 (hex) of a drive's content: a file's bytes, or a folder's files.

    A folder (an unzipped export) is hashed file by file in sorted order of their
    relative paths, each with its path and size, so renaming a file inside it changes
    the digest and renaming the folder does not.

    Raises
    ------
    InputError
        The path does not exist or cannot be read.
    """
    root = Path(path)
    digest = hashlib.sha256()
    try:
        if root.is_dir():
            for item in sorted(p for p in root.rglob("*") if p.is_file()):
                _hash_path(digest, item, root)
        else:
            _hash_path(digest, root, root)
    except OSError as exc:
        raise InputError(f"{path}: {exc.strerror or exc}") from None
    return digest.hexdigest()


def cache_key(digest: str, options: DriveOptions) -> str:
    """The cache key (hex SHA-256) of a drive's content digest under ``options``."""
    from hcobs import __version__

    text = json.dumps(
        {
            "format": CACHE_FORMAT,
            "hcobs": __version__,
            "content": digest,
            "options": options.fingerprint(),
        },
        sort_keys=True,
    )
    return hashlib.sha256(text.encode()).hexdigest()


def drive_seed(digest: str) -> int:
    """The posterior-sampling seed of a drive: the first 63 bits of its content digest."""
    return int(digest[:16], 16) >> 1


def _estimate_options(options: DriveOptions, seed: int) -> EstimateOptions:
    """The estimate's options with the drive's posterior draws (none when 0 are asked)."""
    if options.posterior_samples == 0:
        return options.estimate
    return options.estimate.replace(posterior_samples=options.posterior_samples, seed=seed)


def _load(path: str, options: DriveOptions):
    """``(Recording, warning codes)`` of a path, read as ``hcobs import`` reads it."""
    from hcobs.phone.convert import load_recording
    from hcobs.phone.mount import parse_mount

    mount = parse_mount(options.mount) if options.mount is not None else None
    recording, conversion = load_recording(
        path,
        app=options.app,
        columns=options.columns,
        mount=mount,
        speed_kmh=options.speed_kmh,
    )
    codes = () if conversion is None else tuple(w.code for w in conversion.quality)
    return recording, codes


def _profile_iri_m_per_km(profile: DriveProfile) -> float:
    """IRI of a drive's profile: its unbroken stretches' IRI, weighted by their length."""
    from hcobs.recordings.segments import true_runs
    from hcobs.roads.profile import Profile
    from hcobs.roads.roughness import iri_many

    values = np.asarray(profile.elevation_m)
    runs = [(a, b) for a, b in true_runs(np.isfinite(values)) if b - a >= 2]
    pieces = [Profile(profile.distance_m[a:b], values[a:b]) for a, b in runs]
    results = [r for r in iri_many(pieces) if not isinstance(r, InputError)]
    weights = np.array([r.n_slopes for r in results], dtype=float)
    if not results or weights.sum() == 0:
        return float("nan")
    return float(np.average([r.iri_m_per_km for r in results], weights=weights))


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__


def drive_task(path: str, options: DriveOptions, seed: int) -> DriveOutcome | DriveFailure:
    """One drive: read (any format ``hcobs import`` reads), estimate, its DriveProfile.

    A top-level function, so that worker processes can unpickle it. Bad input
    (:class:`hcobs.InputError`, a file that cannot be opened) gives a
    :class:`DriveFailure` with its one-line message; so does any other error, named
    as an internal error with its type, so that one drive never stops the fleet.
    Warnings raised on the way (a resampled clock, …) are not printed by the worker:
    the quality warnings' codes are kept in the outcome.
    """
    import warnings

    from hcobs.fleet.profiles import DriveProfile
    from hcobs.pipeline.estimate import estimate_profile

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            recording, codes = _load(path, options)
            estimate = estimate_profile(
                recording, options.vehicle, _estimate_options(options, seed)
            )
        profile = DriveProfile.from_estimate(estimate, path)
        iri_value = _profile_iri_m_per_km(profile)
    except InputError as exc:
        return DriveFailure(path, _one_line(exc))
    except OSError as exc:
        return DriveFailure(path, f"{exc.strerror or _one_line(exc)}: {exc.filename or path}")
    except Exception as exc:  # one drive's bug must not stop the others
        return DriveFailure(path, f"internal error ({type(exc).__name__}): {_one_line(exc)}")
    return DriveOutcome(
        path, profile, iri_value, warnings=codes + tuple(w.code for w in estimate.warnings)
    )


def _cache_path(cache_dir: Path, key: str) -> Path:
    return cache_dir / f"{key}.npz"


def _field_kind(value) -> str:
    """How a DriveProfile field is stored: ``array``, ``float``, ``int``, ``str`` or ``none``."""
    if value is None:
        return "none"
    if isinstance(value, np.ndarray):
        return "array"
    for kind, types in (("str", str), ("int", (int, np.integer)), ("float", (float, np.floating))):
        if isinstance(value, types) and not isinstance(value, bool):
            return kind
    raise InputError(f"cannot cache a drive profile field of type {type(value).__name__}")


def write_cache(cache_dir: Path, key: str, outcome: DriveOutcome) -> None:
    """Store an outcome as ``<key>.npz`` (atomically; no pickles: plain arrays and a manifest)."""
    from hcobs._files import atomic_write

    arrays: dict[str, Any] = {}
    manifest = {}
    for item in dataclasses.fields(outcome.profile):
        value = getattr(outcome.profile, item.name)
        manifest[item.name] = _field_kind(value)
        if value is not None:
            arrays[f"profile.{item.name}"] = np.asarray(value)
    meta = {"manifest": manifest, "iri_m_per_km": outcome.iri_m_per_km}
    meta["warnings"] = list(outcome.warnings)
    arrays["meta"] = np.array(json.dumps(meta))
    cache_dir.mkdir(parents=True, exist_ok=True)
    with atomic_write(_cache_path(cache_dir, key), "wb") as handle:
        np.savez(handle, **arrays)


def read_cache(cache_dir: Path, key: str, path: str) -> DriveOutcome | None:
    """The cached outcome of ``key`` under the name ``path``; None if absent or unreadable."""
    from hcobs.fleet.profiles import DriveProfile

    file = _cache_path(cache_dir, key)
    if not file.is_file():
        return None
    convert: dict[str, Callable[[Any], Any]] = {
        "array": np.asarray,
        "float": float,
        "int": int,
        "str": str,
    }
    try:
        # An open handle of our own: np.load leaks the one it opens when a zip is broken.
        with file.open("rb") as handle, np.load(handle, allow_pickle=False) as data:
            meta = json.loads(str(data["meta"]))
            values: dict[str, Any] = {
                name: None if kind == "none" else convert[kind](data[f"profile.{name}"])
                for name, kind in meta["manifest"].items()
            }
        values["name"] = path  # the same content may come under another name
        profile = DriveProfile(**values)
        iri_value = float(meta["iri_m_per_km"])
        codes = tuple(str(code) for code in meta["warnings"])
    except (OSError, ValueError, KeyError, TypeError, EOFError, zipfile.BadZipFile):
        return None  # a damaged or older entry: computed again and rewritten
    return DriveOutcome(path, profile, iri_value, warnings=codes, cached=True)


@contextlib.contextmanager
def _single_thread_blas() -> Iterator[None]:
    """BLAS and OpenMP at one thread in the processes spawned inside the block.

    ``distributed``'s nanny copies its ``pre-spawn-environ`` into the environment
    before spawning a worker, but lets a variable already set win; here they are
    forced to 1 for the spawn and the caller's environment is restored after.
    """
    import dask

    saved = {name: os.environ.get(name) for name in BLAS_THREAD_VARIABLES}
    os.environ.update(dict.fromkeys(BLAS_THREAD_VARIABLES, "1"))
    environ = dict(dask.config.get("distributed.nanny.pre-spawn-environ", {}))
    environ.update(dict.fromkeys(BLAS_THREAD_VARIABLES, 1))
    try:
        with dask.config.set({"distributed.nanny.pre-spawn-environ": environ}):
            yield
    finally:
        for name, value in saved.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value


def local_cluster(n_workers: int, *, dashboard_address: str | None = None):
    """A ``distributed.LocalCluster`` of ``n_workers`` processes of one thread each.

    The dashboard is off unless an address is given (``":0"``: a free port); the
    scheduler and the workers listen on ports the system picks (none fixed, so a
    second cluster on the machine never collides). BLAS threads are 1 in every
    worker. Close it (it is a context manager).
    """
    from distributed import LocalCluster

    # The scheduler serves HTTP (health, metrics; the dashboard if asked) on 8787 by
    # default, and warns when it is taken (a second cluster); without a dashboard its
    # server listens on a free port of the loopback interface instead.
    http = {} if dashboard_address else {"dashboard": False, "dashboard_address": "127.0.0.1:0"}
    with _single_thread_blas():
        return LocalCluster(
            n_workers=n_workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address=dashboard_address,
            scheduler_port=0,
            worker_dashboard_address=None,
            scheduler_kwargs=http,
            # Its own log lines (a slow worker killed at close, ...) are not the user's news.
            silence_logs=logging.ERROR,
        )


def default_workers() -> int:
    """The cores this process may use (``os.sched_getaffinity`` where there is one)."""
    if hasattr(os, "sched_getaffinity"):
        return max(len(os.sched_getaffinity(0)), 1)
    return max(os.cpu_count() or 1, 1)


@contextlib.contextmanager
def _engine(client, scheduler: str | None, workers: int | None, n_tasks: int, dashboard):
    """``(client, description)``: the caller's, one on ``scheduler``, or a local cluster's."""
    if client is not None:
        yield client, str(client.scheduler.address)
        return
    from distributed import Client

    if scheduler is not None:
        try:
            connected = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise InputError(f"--scheduler: cannot connect to {scheduler!r}: {exc}") from None
        with connected:
            yield connected, scheduler
        return
    n_workers = min(workers or default_workers(), max(n_tasks, 1))
    with local_cluster(n_workers, dashboard_address=dashboard) as cluster, Client(cluster) as c:
        yield c, f"local {n_workers} worker{'s' if n_workers > 1 else ''}"


@dataclass
class _Phase:
    """The per-drive phase as it goes: outcomes by input index, counts, times."""

    outcomes: list
    keys: list
    hits: int = 0
    misses: int = 0
    setup_s: float = 0.0
    close_s: float = 0.0
    engine: str = "none"
    bar: Any = None

    def done(self, index: int, outcome) -> None:
        self.outcomes[index] = outcome
        if self.bar is not None:
            finished = sum(o is not None for o in self.outcomes)
            status = "ok" if isinstance(outcome, DriveOutcome) else "failed"
            self.bar.update(finished, f"{Path(outcome.path).name} {status}")


def _look_up(paths, options: DriveOptions, cache_dir: Path | None, phase: _Phase) -> dict:
    """Hash each input and take what the cache has; ``{key: (seed, [input indices])}`` left."""
    pending: dict[str, tuple[int, list[int]]] = {}
    for index, path in enumerate(paths):
        try:
            digest = content_digest(path)
        except InputError as exc:
            phase.done(index, DriveFailure(path, _one_line(exc)))
            continue
        key = phase.keys[index] = cache_key(digest, options)
        cached = None if cache_dir is None else read_cache(cache_dir, key, path)
        if cached is not None:
            phase.hits += 1
            phase.done(index, cached)
            continue
        pending.setdefault(key, (drive_seed(digest), []))[1].append(index)
    return pending


def _named(outcome, path: str):
    """The outcome of a task under the name of one of the inputs that share its content."""
    if outcome.path == path:
        return outcome
    if isinstance(outcome, DriveFailure):
        return DriveFailure(path, outcome.reason)
    profile = dataclasses.replace(outcome.profile, name=path)
    return dataclasses.replace(outcome, path=path, profile=profile)


def _size_bytes(path: str) -> int:
    """A drive's size: its file's bytes, or its folder's files' bytes."""
    root = Path(path)
    if root.is_dir():
        return sum(p.stat().st_size for p in root.rglob("*") if p.is_file())
    return root.stat().st_size


def _submit(client, paths, pending: dict, options, cache_dir, phase: _Phase) -> None:
    """The tasks of the drives not cached, collected as they finish (cached on success)."""
    from distributed import as_completed

    # Longest drives first (by their bytes): the last tasks to start are the short ones,
    # so the workers finish close together (longest-processing-time-first ordering).
    keys = sorted(pending, key=lambda key: -_size_bytes(paths[pending[key][1][0]]))
    futures = client.map(
        drive_task,
        [paths[pending[key][1][0]] for key in keys],
        [options] * len(keys),
        [pending[key][0] for key in keys],
        key=[f"hcobs-drive-{key[:32]}" for key in keys],
        pure=False,
    )
    by_future = {future.key: key for future, key in zip(futures, keys)}
    for future in as_completed(futures):
        key = by_future[future.key]
        phase.misses += 1
        if future.status == "error":  # the task could not run (e.g. its worker died)
            path = paths[pending[key][1][0]]
            outcome = DriveFailure(path, f"task failed: {_one_line(future.exception())}")
        else:
            outcome = future.result()
        if isinstance(outcome, DriveOutcome) and cache_dir is not None:
            write_cache(cache_dir, key, outcome)
        for index in pending[key][1]:
            phase.done(index, _named(outcome, paths[index]))


def warm_up() -> None:
    """Import what a drive's task needs (run on every worker as the engine starts).

    The estimate imports python-control, SciPy and matplotlib on first use: about 5 s
    of CPU in a fresh process here, six times one drive's estimate. Paid while the
    engine starts (``timing.setup_s``, all workers at once), it is not charged to the
    first drive of each worker in the per-drive phase.
    """
    import importlib

    for name in (
        "control",
        "scipy.signal",
        "hcobs.estimation.kalman",
        "hcobs.fleet.profiles",
        "hcobs.phone.convert",
        "hcobs.pipeline.estimate",
        "hcobs.roads.roughness",
    ):
        importlib.import_module(name)


def _drive_phase(paths, options, cache_dir, engine_args: dict, progress: bool) -> _Phase:
    from hcobs._progress import ProgressBar

    phase = _Phase(outcomes=[None] * len(paths), keys=[None] * len(paths))
    if progress:
        phase.bar = ProgressBar("hcobs fleet: drives", len(paths), noun="drive")
    pending = _look_up(paths, options, cache_dir, phase)
    if pending:
        started_s = time.monotonic()
        with _engine(n_tasks=len(pending), **engine_args) as (client, engine):
            client.run(warm_up)
            phase.setup_s, phase.engine = time.monotonic() - started_s, engine
            _submit(client, paths, pending, options, cache_dir, phase)
            closing_s = time.monotonic()
        phase.close_s = time.monotonic() - closing_s
    if phase.bar is not None:
        phase.bar.close()
    return phase


def fusion_seed(keys: Sequence[str]) -> int:
    """The fusion's bootstrap seed: 63 bits of the SHA-256 of the drives' cache keys, in order.

    The same drives under the same options give the same interval, run after run and
    whatever the number of workers; another set of drives, another draw.
    """
    digest = hashlib.sha256("\n".join(keys).encode()).hexdigest()
    return int(digest[:16], 16) >> 1


def _fuse(phase: _Phase, segment_m: float, route):
    """``(alignments, FleetResult or None)`` of the estimated drives, in input order."""
    from hcobs.fleet.align import align_drives
    from hcobs.fleet.fuse import fuse_drives

    done = [(o, k) for o, k in zip(phase.outcomes, phase.keys) if isinstance(o, DriveOutcome)]
    if not done:
        return (), None
    profiles = [o.profile for o, _ in done]
    alignments = tuple(align_drives(profiles, route=route))
    if not any(a.accepted for a in alignments):
        return alignments, None
    seed = fusion_seed([k for _, k in done])
    return alignments, fuse_drives(profiles, list(alignments), segment_m=segment_m, seed=seed)


def _outdir(outdir) -> Path:
    folder = Path(outdir)
    if folder.exists() and not folder.is_dir():
        raise InputError(f"-o/--output must be a folder, got the file {str(folder)!r}")
    folder.mkdir(parents=True, exist_ok=True)
    return folder


def _drive_options(vehicle, location_m: float, options, import_options: dict, samples: int):
    from hcobs.pipeline.options import EstimateOptions
    from hcobs.vehicles.files import load_vehicle

    model = load_vehicle(vehicle) if isinstance(vehicle, (str, os.PathLike)) else vehicle
    estimate = (options or EstimateOptions()).replace(location_m=location_m)
    return DriveOptions(model, estimate, posterior_samples=samples, **import_options)


def run_fleet(
    paths: Sequence,
    vehicle,
    location_m: float,
    outdir,
    *,
    segment_m: float = 100.0,
    client=None,
    workers: int | None = None,
    scheduler: str | None = None,
    route=None,
    options: EstimateOptions | None = None,
    app: str = "auto",
    columns: str | None = None,
    mount: str | None = None,
    speed_kmh: float | None = None,
    posterior_samples: int = DEFAULT_POSTERIOR_SAMPLES,
    cache: bool = True,
    progress: bool = False,
    dashboard_address: str | None = None,
    map_tiles: str | None = None,
) -> FleetRun:
    """Estimate every drive as a task on ``dask.distributed``, align, fuse, write OUTDIR.

    Parameters
    ----------
    paths : sequence of str or path-like
        The drives: hcobs recording CSVs or phone exports (zip, folder or file).
    vehicle : VehicleModel or str
        The car (a preset name or a vehicle TOML file is loaded).
    location_m : float
        The phone location, m behind the front axle.
    outdir : str or path-like
        Created if absent; gets the outputs (:func:`hcobs.fleet.outputs.write_outputs`)
        and the cache (``.cache``).
    segment_m : float
        Length of the fused IRI segments, m (default 100).
    client : distributed.Client, optional
        Run on it (not closed here). Else ``scheduler`` (an address, ``tcp://…``), else
        a local cluster of ``workers`` processes (default: the usable cores, at most
        one per drive to compute).
    route : optional
        The reference route for :func:`hcobs.fleet.align.align_drives`.
    options : EstimateOptions, optional
        The estimate's options (``location_m`` is replaced by ``location_m``).
    app, columns, mount, speed_kmh
        How phone exports are read (as ``hcobs import``).
    posterior_samples : int
        Sample profiles drawn per drive (default :data:`DEFAULT_POSTERIOR_SAMPLES`).
    cache : bool
        Reuse and fill ``OUTDIR/.cache`` (default True).
    progress : bool
        A progress bar of the drives on stderr (:class:`hcobs._progress.ProgressBar`).
    dashboard_address : str, optional
        The local cluster's dashboard (default off).
    map_tiles : str, optional
        A tile URL template for ``map.html`` (default none: the page works offline).

    Returns
    -------
    FleetRun
        Outputs are written only when at least one drive was fused; otherwise nothing
        in OUTDIR changes except the cache.
    """
    from hcobs.fleet.outputs import write_outputs

    folder = _outdir(outdir)
    drive_options = _drive_options(
        vehicle,
        location_m,
        options,
        {"app": app, "columns": columns, "mount": mount, "speed_kmh": speed_kmh},
        posterior_samples,
    )
    started_s = time.monotonic()
    engine_args = {
        "client": client,
        "scheduler": scheduler,
        "workers": workers,
        "dashboard": dashboard_address,
    }
    phase = _drive_phase(
        [str(p) for p in paths],
        drive_options,
        folder / ".cache" if cache else None,
        engine_args,
        progress,
    )
    drives_s = time.monotonic() - started_s - phase.setup_s - phase.close_s
    started_s = time.monotonic()
    alignments, result = _fuse(phase, segment_m, route)
    fusion_s = time.monotonic() - started_s
    run = FleetRun(
        outcomes=tuple(phase.outcomes),
        alignments=alignments,
        result=result,
        timing={
            "setup_s": phase.setup_s,
            "drives_s": drives_s,
            "fusion_s": fusion_s,
            "close_s": phase.close_s,
        },
        cache_hits=phase.hits,
        cache_misses=phase.misses,
        engine=phase.engine,
    )
    if result is None:
        return dataclasses.replace(run, timing={**run.timing, "write_s": 0.0})
    started_s = time.monotonic()
    written = write_outputs(folder, run, map_tiles=map_tiles)
    timing = {**run.timing, "write_s": time.monotonic() - started_s}
    return dataclasses.replace(run, timing=timing, outputs=tuple(written))
