"""Phone recordings: the :class:`Recording` type and its CSV file (measurements only).

A recording holds what a phone in the car gives: time stamps, the vertical
acceleration and the pitch rate of the body at the phone, and the GPS speed.

CSV format (one file per drive, UTF-8)::

    # hcobs recording v1
    # speed_mps: GPS fixes only; empty field = no fix on this row (NaN)
    # vehicle: table3
    # location_m: 1.8
    t_s,acc_mps2,gyro_radps,speed_mps
    0,0.01234,-0.00021,8.3333
    0.01,0.01301,-0.00019,
    ...

- ``t_s``: time stamp, s, strictly increasing (uniform or jittered).
- ``acc_mps2``: vertical acceleration at the phone, m/s² (gravity removed).
- ``gyro_radps``: pitch angular velocity dθ/dt, rad/s, with the model's sign (θ > 0
  lifts the rear: a body point d behind the front axle rises by x + (d − Lf) θ).
- ``speed_mps``: **GPS speed carried as fixes**: a row holds a value only at the
  time stamp of a GPS fix (1 Hz: one row in a hundred at 100 Hz) and is empty
  (read as NaN) on every other row. Nothing is held or interpolated in the
  file, so the time of each fix is never blurred; :meth:`Recording.speed_at_samples`
  interpolates the fixes linearly (held constant before the first and after the
  last fix) and :meth:`Recording.distance_m` integrates that. A file whose
  speed column is full on every row (e.g. sample-and-hold from a phone app) is
  read the same way: every row is then a fix.
- Optional columns ``latitude_deg`` and ``longitude_deg``: the GPS position (WGS 84,
  degrees) carried like the speed, on the rows of a fix only (empty elsewhere); a
  row holds both or neither. Written when the recording has positions, read when
  the header has both columns.
- Optional columns ``disp_m`` and ``angle_rad`` (a displacement and a pitch
  angle measured directly, e.g. the exact, noise-free values a simulation can
  give: the reference variant of the paper's Case 1) are written when present and
  read when the header has them. Other extra columns are ignored.
- ``# key: value`` comment lines before the header are metadata (strings).
  Keys starting with ``truth_`` are simulation truth for validation only (e.g.
  where a hump lies); an estimator or calibrator must not use them.

Every writer is atomic (:func:`hcobs._files.atomic_write`) and streams the rows in
blocks; the reader parses a plain table with numpy in blocks. Readers raise
:class:`hcobs.InputError` with the file, line and column for missing columns,
non-numeric or NaN values in ``t_s``/``acc_mps2``/``gyro_radps``, and
non-monotonic or duplicated time stamps.
"""

from __future__ import annotations

import io
import math
import re
import types
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from hcobs._files import number_rows, write_chunks_atomic
from hcobs._plain_table import plain_rows
from hcobs._validation import InputError

__all__ = [
    "POSITION_COLUMNS",
    "RECORDING_COLUMNS",
    "Recording",
    "format_recording",
    "read_recording",
    "write_recording",
]

#: Required columns of a recording CSV, in the order they are written.
RECORDING_COLUMNS = ("t_s", "acc_mps2", "gyro_radps", "speed_mps")
_OPTIONAL_COLUMNS = ("disp_m", "angle_rad")
#: Optional position columns, on GPS-fix rows only (NaN elsewhere), like ``speed_mps``.
POSITION_COLUMNS = ("latitude_deg", "longitude_deg")
_POSITION_LIMITS_DEG = {"latitude_deg": 90.0, "longitude_deg": 180.0}
_KEY = re.compile(r"^[A-Za-z_][A-Za-z0-9_.]*$")
_DIGITS = 10  # significant digits written: %.10g


def _vector(name, value, n=None):
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(
            f"{name} must be an array of numbers, got {type(value).__name__}"
        ) from None
    if array.ndim != 1:
        raise InputError(f"{name} must have 1 dimension (n_samples,), got shape {array.shape}")
    if n is not None and array.size != n:
        raise InputError(f"{name} must have {n} samples (one per time stamp), got {array.size}")
    array.flags.writeable = False
    return array


def _check_times(t, where=lambda i: f"sample {i}"):
    steps = np.diff(t)
    if np.any(steps <= 0):
        i = int(np.argmax(steps <= 0))
        if steps[i] == 0:
            raise InputError(
                "t_s must be strictly increasing, got the duplicated time stamp "
                f"{float(t[i])!r} s at {where(i)} and {where(i + 1)}"
            )
        raise InputError(
            f"t_s must be strictly increasing, got {float(t[i + 1])!r} s at {where(i + 1)} after "
            f"{float(t[i])!r} s at {where(i)}"
        )


def _check_finite(name, values, t, allow_nan: bool, where=lambda i: f"sample {i}"):
    bad = ~np.isfinite(values)
    if allow_nan:
        bad &= ~np.isnan(values)
    if np.any(bad):
        i = int(np.argmax(bad))
        raise InputError(
            f"{name} must be finite, got {float(values[i])!r} at {where(i)} (t = {float(t[i])!r} s)"
            + ("" if allow_nan else f"; {int(bad.sum())} non-finite value(s) in all")
        )


@dataclass(frozen=True, eq=False)
class Recording:
    """A phone recording: acc and gyro at the phone rate, GPS speed fixes on their rows.

    Sample k is taken at ``t_s[k]`` (for a simulated drive ``t_s[k] = k dt``).
    The arrays are stored as read-only float copies.

    Parameters
    ----------
    t_s : array_like of shape (n_samples,)
        Time stamps, s, finite and strictly increasing (at least 2).
    acc_mps2 : array_like of shape (n_samples,)
        Vertical acceleration at the phone, m/s².
    gyro_radps : array_like of shape (n_samples,)
        Pitch angular velocity, rad/s.
    speed_mps : array_like of shape (n_samples,)
        GPS speed, m/s, non-negative at the rows of a fix and NaN elsewhere (at
        least one fix).
    metadata : mapping of str to str, optional
        Free-form description (vehicle, phone location, seed, ...); keys are
        identifiers, values one-line strings. Stored read-only.
    disp_m, angle_rad : array_like of shape (n_samples,), optional
        Exact (noise-free) displacement at the phone, m, and pitch angle, rad, of a
        simulation (Case 1 reference variant); None for a real recording.
    allow_missing : bool, default False
        Accept NaN in ``acc_mps2`` and ``gyro_radps`` (missing samples, for an
        estimator that predicts through them). By default a NaN is an error.
    latitude_deg, longitude_deg : array_like of shape (n_samples,), optional
        GPS position, degrees (WGS 84), on the rows of a fix and NaN elsewhere; both
        or neither, and on each row both or neither. None: no positions.

    Raises
    ------
    InputError
        Mismatched lengths, NaN or infinite values, non-monotonic or duplicated
        time stamps, negative speeds, no GPS fix, malformed metadata, a position
        out of range or with only one of its two coordinates.

    Examples
    --------
    >>> rec = Recording(t_s=[0.0, 0.01, 0.02], acc_mps2=[0.0, 0.1, 0.0],
    ...                 gyro_radps=[0.0, 0.0, 0.01], speed_mps=[8.0, np.nan, np.nan])
    >>> rec.n_samples, rec.sample_rate_hz
    (3, 100.0)
    >>> rec.gps_time_s, rec.gps_speed_mps
    (array([0.]), array([8.]))
    >>> rec.distance_m()
    array([0.  , 0.08, 0.16])
    """

    t_s: np.ndarray
    acc_mps2: np.ndarray
    gyro_radps: np.ndarray
    speed_mps: np.ndarray
    metadata: Mapping[str, str] = field(default_factory=dict)
    disp_m: np.ndarray | None = None
    angle_rad: np.ndarray | None = None
    allow_missing: bool = False
    latitude_deg: np.ndarray | None = None
    longitude_deg: np.ndarray | None = None

    def __post_init__(self):
        t = _vector("t_s", self.t_s)
        if t.size < 2:
            raise InputError(f"a recording needs at least 2 samples, got {t.size}")
        _check_finite("t_s", t, t, False)
        _check_times(t)
        n = t.size
        arrays = {"t_s": t}
        for name in ("acc_mps2", "gyro_radps", "speed_mps"):
            arrays[name] = _vector(name, getattr(self, name), n)
        for name in ("acc_mps2", "gyro_radps"):
            _check_finite(name, arrays[name], t, bool(self.allow_missing))
        v = arrays["speed_mps"]
        _check_finite("speed_mps", v, t, True)
        fixes = ~np.isnan(v)
        if not np.any(fixes):
            raise InputError("speed_mps must hold at least one GPS fix, got NaN on every row")
        if np.any(v[fixes] < 0):
            i = int(np.flatnonzero(fixes & (np.nan_to_num(v) < 0))[0])
            raise InputError(f"speed_mps must be non-negative, got {float(v[i])!r} at sample {i}")
        for name in _OPTIONAL_COLUMNS:
            value = getattr(self, name)
            if value is not None:
                arrays[name] = _vector(name, value, n)
                _check_finite(name, arrays[name], t, False)
        arrays.update(self._checked_positions(t))
        for name, array in arrays.items():
            object.__setattr__(self, name, array)
        self._check_metadata()
        object.__setattr__(self, "allow_missing", bool(self.allow_missing))

    def _checked_positions(self, t: np.ndarray) -> dict[str, np.ndarray]:
        """The position columns, checked: both or neither, in range, paired on each row."""
        given = [getattr(self, name) is not None for name in POSITION_COLUMNS]
        if not any(given):
            return {}
        if not all(given):
            raise InputError(
                "latitude_deg and longitude_deg must be given together, got only "
                + POSITION_COLUMNS[given.index(True)]
            )
        out = {}
        for name in POSITION_COLUMNS:
            out[name] = _vector(name, getattr(self, name), t.size)
            _check_finite(name, out[name], t, True)
            limit = _POSITION_LIMITS_DEG[name]
            outside = np.abs(np.nan_to_num(out[name])) > limit
            if np.any(outside):
                i = int(np.argmax(outside))
                raise InputError(
                    f"{name} must be within ±{limit:g} degrees, got {float(out[name][i])!r} "
                    f"at sample {i}"
                )
        unpaired = np.isnan(out["latitude_deg"]) != np.isnan(out["longitude_deg"])
        if np.any(unpaired):
            i = int(np.argmax(unpaired))
            raise InputError(
                "latitude_deg and longitude_deg must both hold a value or both be NaN on each "
                f"row, got only one at sample {i} (t = {float(t[i])!r} s)"
            )
        return out

    def _check_metadata(self) -> None:
        meta = {}
        if not isinstance(self.metadata, Mapping):
            raise InputError(
                f"metadata must be a mapping of str to str, got {type(self.metadata).__name__}"
            )
        for key, value in self.metadata.items():
            if not isinstance(key, str) or not _KEY.match(key):
                raise InputError(f"metadata keys must be identifiers, got {key!r}")
            text = str(value)
            if "\n" in text or "\r" in text:
                raise InputError(f"metadata value of {key!r} must be one line, got {text!r}")
            meta[key] = text
        object.__setattr__(self, "metadata", types.MappingProxyType(meta))

    # ------------------------------------------------------------------ properties

    @property
    def n_samples(self) -> int:
        """Number of samples (rows)."""
        return int(self.t_s.size)

    @property
    def duration_s(self) -> float:
        """Time from the first to the last sample, s."""
        return float(self.t_s[-1] - self.t_s[0])

    @cached_property
    def dt_s(self) -> float:
        """Median sampling interval, s (found once: the time stamps are read-only)."""
        return float(np.median(np.diff(self.t_s)))

    @property
    def sample_rate_hz(self) -> float:
        """Median sampling rate, Hz (rounded to 1e-9 Hz)."""
        return round(1.0 / self.dt_s, 9)

    @property
    def is_uniform(self) -> bool:
        """True if every interval is within 1e-6 of the median (no jitter)."""
        steps = np.diff(self.t_s)
        return bool(np.max(np.abs(steps - self.dt_s)) <= 1e-6 * self.dt_s)

    @property
    def gps_time_s(self) -> np.ndarray:
        """Time stamps of the GPS fixes (the rows with a speed), s; shape (n_fixes,)."""
        return self.t_s[~np.isnan(self.speed_mps)]

    @property
    def gps_speed_mps(self) -> np.ndarray:
        """The GPS fixes, m/s; shape (n_fixes,)."""
        return self.speed_mps[~np.isnan(self.speed_mps)]

    @property
    def has_positions(self) -> bool:
        """True if the recording carries GPS positions (``latitude_deg``, ``longitude_deg``)."""
        return self.latitude_deg is not None

    @property
    def position_rows(self) -> np.ndarray:
        """Indices of the rows with a GPS position; empty without positions."""
        if self.latitude_deg is None:
            return np.zeros(0, dtype=int)
        return np.flatnonzero(~np.isnan(self.latitude_deg))

    @property
    def n_missing(self) -> int:
        """Number of rows where acc or gyro is NaN (only with ``allow_missing``)."""
        return int(np.count_nonzero(np.isnan(self.acc_mps2) | np.isnan(self.gyro_radps)))

    def speed_at_samples(self) -> np.ndarray:
        """Speed at every sample: the fixes interpolated linearly, held at both ends, m/s.

        Returns
        -------
        ndarray of shape (n_samples,)
            A new array each call (interpolated once, copied).
        """
        return self._speed_at_samples.copy()

    @cached_property
    def _speed_at_samples(self) -> np.ndarray:
        speed = np.interp(self.t_s, self.gps_time_s, self.gps_speed_mps)
        speed.flags.writeable = False
        return speed

    def distance_m(self, *, start_m: float = 0.0) -> np.ndarray:
        """Distance travelled at each sample: trapezoid integral of :meth:`speed_at_samples`, m.

        Exact when the true speed is linear between fixes (and constant outside them).

        Returns
        -------
        ndarray of shape (n_samples,)
        """
        v = self.speed_at_samples()
        steps = 0.5 * (v[1:] + v[:-1]) * np.diff(self.t_s)
        return float(start_m) + np.concatenate(([0.0], np.cumsum(steps)))

    def describe(self) -> str:
        """One line: samples, rate, duration, GPS fixes."""
        rate = f"{self.sample_rate_hz:g} Hz" + ("" if self.is_uniform else " (median, jittered)")
        return (
            f"{self.n_samples} samples at {rate}, {self.duration_s:g} s, "
            f"{self.gps_time_s.size} GPS fixes, mean GPS speed "
            f"{float(np.mean(self.gps_speed_mps)) * 3.6:.4g} km/h"
        )


# ---------------------------------------------------------------------------- CSV


def _column_names(recording: Recording) -> list[str]:
    """The columns written for ``recording``: the required ones, then those it carries."""
    return list(RECORDING_COLUMNS) + [
        n for n in (*POSITION_COLUMNS, *_OPTIONAL_COLUMNS) if getattr(recording, n) is not None
    ]


def _recording_chunks(recording: Recording) -> Iterator[str]:
    """The CSV text of a recording in pieces: the header, then blocks of rows."""
    names = _column_names(recording)
    lines = [
        "# hcobs recording v1",
        "# speed_mps: GPS fixes only; empty field = no fix on this row (NaN)",
    ]
    lines += [f"# {key}: {value}" for key, value in recording.metadata.items()]
    lines.append(",".join(names))
    yield "\n".join(lines) + "\n"
    yield from number_rows([getattr(recording, n) for n in names], digits=_DIGITS)


def _checked_recording(recording) -> Recording:
    if not isinstance(recording, Recording):
        raise InputError(f"recording must be a Recording, got {type(recording).__name__}")
    return recording


def format_recording(recording: Recording) -> str:
    """The CSV text of a recording (see the module docstring for the format).

    Numbers are written with 10 significant digits (``%.10g``); NaN (no GPS fix, or
    a missing sample) as an empty field. :func:`write_recording` streams the same
    text to a file without holding it whole.

    Examples
    --------
    >>> rec = Recording([0.0, 0.01], [0.5, 0.25], [0.0, 1e-3], [8.0, np.nan],
    ...                 metadata={"vehicle": "table3"})
    >>> print(format_recording(rec), end="")
    # hcobs recording v1
    # speed_mps: GPS fixes only; empty field = no fix on this row (NaN)
    # vehicle: table3
    t_s,acc_mps2,gyro_radps,speed_mps
    0,0.5,0,8
    0.01,0.25,0.001,
    """
    return "".join(_recording_chunks(_checked_recording(recording)))


def write_recording(path, recording: Recording) -> None:
    """Write a recording CSV atomically (temporary file, then rename), streamed in blocks.

    The text is that of :func:`format_recording`; memory stays bounded whatever the
    length (the rows are formatted and written a block at a time).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "drive.csv"
    >>> rec = Recording([0.0, 0.01], [0.5, 0.25], [0.0, 1e-3], [8.0, np.nan])
    >>> write_recording(path, rec)
    >>> read_recording(path).acc_mps2
    array([0.5 , 0.25])
    """
    recording = _checked_recording(recording)
    path = Path(path)
    if path.is_dir():
        raise InputError(f"path must be a file, got the folder {str(path)!r}")
    write_chunks_atomic(path, _recording_chunks(recording))


def _parse_float(text: str, path, line_no: int, column: str) -> float:
    text = text.strip()
    if not text:
        return math.nan
    try:
        return float(text)
    except ValueError:
        raise InputError(
            f"{path}: line {line_no}, column {column}: expected a number, got {text!r}"
        ) from None


def _metadata_entry(line: str) -> tuple[str, str] | None:
    """The ``(key, value)`` of a ``# key: value`` line before the header, or None."""
    key, sep, value = line[1:].partition(":")
    key = key.strip()
    if sep and _KEY.match(key) and key not in RECORDING_COLUMNS:
        return key, value.strip()
    return None


def _parse_header(line: str, path, required) -> list[str]:
    header = [h.strip() for h in line.split(",")]
    missing = [c for c in required if c not in header]
    if missing:
        raise InputError(
            f"{path}: the header must have the columns {','.join(required)}; missing "
            f"{', '.join(missing)} (got {line!r})"
        )
    dupes = sorted({h for h in header if header.count(h) > 1 and h})
    if dupes:
        raise InputError(f"{path}: the header names {', '.join(dupes)} twice")
    return header


def _read_table(path, required, optional=()):
    """Read a '#'-commented CSV with a header; return (metadata, columns, line numbers).

    A plain table (after the header: one row per line, fields numbers or empty) is
    streamed from the file and parsed by numpy in blocks (the file's text is never
    held whole); anything else (blank or comment lines among the rows, control
    characters, a bad field or row) goes through the line-by-line reader, which gives
    the same columns and names the line and column of a bad field.
    """
    path = Path(path)
    with path.open("rb") as handle:
        if b"\r" in handle.read(1 << 16):  # "\r\n" line breaks: read as text mode does
            handle = io.BytesIO(path.read_bytes().replace(b"\r\n", b"\n"))
        handle.seek(0)
        table = _read_plain_table(handle, path, required, optional)
    if table is None:
        table = _read_table_by_line(path.read_text(encoding="utf-8"), path, required, optional)
    return table


def _plain_head(handle, path, required):
    """(metadata, header, line number of the header) from the lines of ``handle`` up to
    the header, or None.

    None when the head needs the line-by-line reader: no header, a line that is not
    UTF-8, or a line break other than ``\\n`` (``str.splitlines`` would count lines
    differently).
    """
    metadata: dict[str, str] = {}
    line_no = 0
    for line_bytes in iter(handle.readline, b""):
        try:
            raw = line_bytes.decode("utf-8").removesuffix("\n")
        except UnicodeDecodeError:
            return None
        line_no += 1
        if raw and raw.splitlines() != [raw]:
            return None
        line = raw.strip()
        if not line:
            continue
        if line.startswith("#"):
            entry = _metadata_entry(line)
            if entry is not None:
                metadata[entry[0]] = entry[1]
            continue
        return metadata, _parse_header(line, path, required), line_no
    return None


def _read_plain_table(handle, path, required, optional):
    head = _plain_head(handle, path, required)
    if head is None:
        return None
    metadata, header, header_line = head
    wanted = [c for c in (*required, *optional) if c in header]
    columns = plain_rows(handle, len(header), [header.index(c) for c in wanted])
    if columns is None:
        return None
    lines = header_line + 1 + np.arange(columns[0].size)
    return metadata, dict(zip(wanted, columns)), lines


def _read_table_by_line(text: str, path, required, optional):
    """The line-by-line reader: any layout the format allows, and the error messages."""
    metadata: dict[str, str] = {}
    header = None
    rows, line_numbers = [], []
    for line_no, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line:
            continue
        if line.startswith("#"):
            entry = _metadata_entry(line) if header is None else None
            if entry is not None:
                metadata[entry[0]] = entry[1]
            continue
        if header is None:
            header = _parse_header(line, path, required)
            continue
        fields = line.split(",")
        if len(fields) != len(header):
            raise InputError(
                f"{path}: line {line_no}: expected {len(header)} fields ({','.join(header)}), "
                f"got {len(fields)}"
            )
        rows.append(fields)
        line_numbers.append(line_no)
    if header is None:
        raise InputError(f"{path}: no header line (expected {','.join(required)})")
    wanted = [c for c in (*required, *optional) if c in header]
    columns = {
        name: _parse_column(rows, header.index(name), path, line_numbers, name) for name in wanted
    }
    return metadata, columns, np.array(line_numbers, dtype=int)


def _parse_column(rows, j: int, path, line_numbers, name: str) -> np.ndarray:
    """Column ``j`` as floats (empty = NaN), by numpy at once; a bad field named by line."""
    fields = [r[j].strip() or "nan" for r in rows]
    try:
        return np.array(fields, dtype=float)
    except ValueError:  # find the offending field for the message
        return np.array(
            [_parse_float(r[j], path, ln, name) for r, ln in zip(rows, line_numbers)], dtype=float
        )


def read_recording(path, *, allow_missing: bool = False) -> Recording:
    """Read a recording CSV (``t_s,acc_mps2,gyro_radps,speed_mps``; see the module docstring).

    Parameters
    ----------
    path : str or path-like
    allow_missing : bool, default False
        Keep empty/NaN ``acc_mps2`` and ``gyro_radps`` fields as NaN (missing
        samples) instead of raising.

    Returns
    -------
    Recording
        Metadata from the ``# key: value`` lines before the header.

    Raises
    ------
    InputError
        Missing columns, a non-numeric field, NaN in ``t_s`` (or in acc/gyro
        unless ``allow_missing``), non-monotonic or duplicated time stamps (naming
        the lines), no GPS fix, fewer than 2 rows. ``FileNotFoundError`` if the
        file does not exist.
    """
    metadata, columns, lines = _read_table(
        path, RECORDING_COLUMNS, (*POSITION_COLUMNS, *_OPTIONAL_COLUMNS)
    )
    t = columns["t_s"]
    if t.size < 2:
        raise InputError(f"{path}: a recording needs at least 2 rows, got {t.size}")

    def where(i):
        return f"line {int(lines[i])}"

    for name in ("t_s", "acc_mps2", "gyro_radps", *[c for c in _OPTIONAL_COLUMNS if c in columns]):
        allow = allow_missing and name in ("acc_mps2", "gyro_radps")
        try:
            _check_finite(name, columns[name], t, allow, where)
        except InputError as exc:
            hint = "" if name == "t_s" or allow else " (empty or NaN; see allow_missing)"
            raise InputError(f"{path}: {exc}{hint}") from None
    try:
        _check_times(t, where)
        return Recording(
            t_s=t,
            acc_mps2=columns["acc_mps2"],
            gyro_radps=columns["gyro_radps"],
            speed_mps=columns["speed_mps"],
            metadata=metadata,
            disp_m=columns.get("disp_m"),
            angle_rad=columns.get("angle_rad"),
            allow_missing=allow_missing,
            latitude_deg=columns.get("latitude_deg"),
            longitude_deg=columns.get("longitude_deg"),
        )
    except InputError as exc:
        raise InputError(f"{path}: {exc}") from None
