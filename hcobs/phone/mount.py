"""The phone's mount: the rotation from the phone's axes to the car's.

A :class:`Mount` holds ``R`` (``phone_to_vehicle``) with ``v_vehicle = R v_phone``,
the vehicle axes those of ISO 8855 (x forward, y left, z up; with hcobs's sign the
pitch rate is ``θ̇ = +ω_y``: docs/method.md §11, pitch positive when the rear
rises). :func:`estimate_mount` finds it from the export;
:func:`manual_mount` and :func:`parse_mount` take it from a user who knows it.

Angles
------
``roll_deg, pitch_deg, yaw_deg`` describe ``R`` as
``Rotation.from_euler("xyz", [roll, pitch, yaw], degrees=True)`` (scipy): rotations
about the vehicle's fixed x, then y, then z axes, i.e. ``R = R_z(yaw) R_y(pitch)
R_x(roll)`` (the same matrix as the aerospace intrinsic Z-Y-X sequence). The identity
is a phone lying flat, screen up, its right edge forward; flat with its top forward
is ``0,0,-90``; upright in a dashboard cradle, screen to the driver, ``90,0,-90``.

Method (two vectors; Wang et al., MobiSys 2013)
-----------------------------------------------
1. **Vertical**: the mean specific force of the still bins (1 s bins where every
   acc axis varies by less than :data:`STILL_ACC_STD_MPS2`, ``| |f| − g |`` is below
   :data:`STILL_GRAVITY_TOL_MPS2`, the gyro's rms is below :data:`STILL_GYRO_RMS_RADPS`
   and the GPS speed, where there is one, below :data:`STILL_SPEED_MPS`; and both
   neighbours pass too: the first second of a start from rest looks still), when
   they add up to :data:`STILL_MIN_S`; otherwise the low-passed specific force on straight
   GPS intervals: the intercept of the fit below.
2. **Forward**: on every GPS fix with a neighbour on each side (at most
   :data:`GPS_GAP_MAX_S` apart, no hole in the acc or gyro samples between them)
   the mean specific force over the two intervals is fitted against the GPS speed's
   central difference (the mean ``dv/dt`` of the same span) on the straight ones
   (``|v ψ̇| <`` :data:`LATERAL_MAX_MPS2`, ψ̇ the gyro, less its still-bin bias,
   about the vertical): ``f = c + (dv/dt) d``, the lateral acceleration ``v ψ̇``
   taken out of ``f`` on a second pass. The slope ``d`` is the forward axis, its
   sign the sign of the correlation with ``dv/dt`` (an accelerating car pushes the
   phone back: ``f_x = +dv/dt``). It needs :data:`ACCEL_MIN_FIXES` fixes with
   ``|dv/dt| ≥`` :data:`ACCEL_MIN_MPS2` (a straight acceleration or braking).
3. ``Rotation.align_vectors([z, x], [up, forward], weights=[inf, 1])``: the vertical
   exactly, the forward axis optimally about it (its horizontal part).

Uncertainty (``uncertainty_deg``, 1 σ): small rotations of the vehicle frame about
its x (roll), y (pitch) and z (yaw) axes, from a finite-weight fit of the same two
vectors (``align_vectors(..., weights=1/σ², return_sensitivity=True)``, the
sensitivity scaled by the harmonic mean of the variances), σ of each direction from
its fit (white-noise standard errors), combined (root sum of squares) with the
spread of the 30 s windows' estimates over the span, and the vertical's σ with a
typical accelerometer bias (:data:`ACC_BIAS_MPS2`: its part across gravity tilts the
vertical by ``|b_⊥| / g``, which no averaging removes). Not included: a road grade
or a body pitch averaged into the vertical (a still start on a slope tilts it by the
slope).

Windows and changes: the estimate is repeated on consecutive windows of
:data:`MOUNT_WINDOW_S`; a window whose vertical differs from the span so far by more than
``max(`` :data:`CHANGE_DEG` ``, 3 σ)`` (or, where both have a forward axis, whose whole
rotation does) starts a new span at the change point of the 1 s mean directions of
the unaccelerated bins around it; ``mount-changed`` says when and by how much.

No forward axis in a span (no GPS speed, or no straight acceleration): the vertical
is still known, which is what the vertical specific force needs; the yaw is not, and
the pitch axis depends on it. The estimate then takes as forward the horizontal part
of the phone's −z axis (into the screen: a phone upright facing the driver) or, if
longer, of its +y axis (the phone's top: a phone lying flat), reports the yaw
uncertainty as 180°, and warns ``mount-uncertain``. No vertical at all (no still bin
and no straight GPS interval) is an :class:`~hcobs.InputError`.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, replace

import numpy as np
from scipy.spatial.transform import Rotation

from hcobs._validation import InputError, check_positive
from hcobs.phone.export import PhoneExport
from hcobs.recordings.quality import QualityWarning

__all__ = [
    "ACCEL_MIN_FIXES",
    "ACCEL_MIN_MPS2",
    "ACC_BIAS_MPS2",
    "CHANGE_DEG",
    "GPS_GAP_MAX_S",
    "LATERAL_MAX_MPS2",
    "MOUNT_WINDOW_S",
    "STILL_ACC_STD_MPS2",
    "STILL_GRAVITY_TOL_MPS2",
    "STILL_GYRO_RMS_RADPS",
    "STILL_MIN_S",
    "STILL_SPEED_MPS",
    "Mount",
    "MountEstimate",
    "estimate_mount",
    "manual_mount",
    "parse_mount",
]

#: Standard gravity, m/s².
GRAVITY_MPS2 = 9.80665
#: Length of the still-detection bins, s.
STILL_BIN_S = 1.0
#: A still bin: every acc axis's standard deviation in it below this, m/s² (a phone in
#: a standing car with the engine running; a moving car's road vibration is larger).
STILL_ACC_STD_MPS2 = 0.1
#: ... the magnitude of its mean specific force within this of g, m/s² (room for a
#: phone's scale and bias errors, not for a sustained acceleration of 3 m/s²).
STILL_GRAVITY_TOL_MPS2 = 0.5
#: ... the gyro's rms below this, rad/s (bias included).
STILL_GYRO_RMS_RADPS = 0.05
#: ... and the GPS speed below this, m/s, where the export has one (a car cruising on
#: a smooth road can pass the sensor tests; GPS tells it moves).
STILL_SPEED_MPS = 0.5
#: Still time needed for a vertical from still bins, s.
STILL_MIN_S = 2.0
#: Fixes farther apart than this do not form a GPS interval, s.
GPS_GAP_MAX_S = 2.5
#: A straight GPS interval: lateral acceleration ``|v ψ̇|`` below this, m/s².
LATERAL_MAX_MPS2 = 0.15
#: A straight acceleration or braking: ``|dv/dt|`` at least this, m/s² ...
ACCEL_MIN_MPS2 = 0.5
#: ... on at least this many fixes for a forward axis.
ACCEL_MIN_FIXES = 3
#: Straight GPS intervals needed for a vertical without still bins.
GRAVITY_MIN_FIXES = 5
#: The window of the re-estimation, s.
MOUNT_WINDOW_S = 30.0
#: Smallest change of the mount reported, degrees (above the windows' scatter).
CHANGE_DEG = 3.0
#: A calibrated phone accelerometer's bias, m/s²: its part across gravity tilts the
#: vertical by ``b / g`` (0.29°) whatever the averaging; added to the vertical's σ.
ACC_BIAS_MPS2 = 0.05
#: Yaw uncertainty reported when the yaw is unknown, degrees.
UNKNOWN_YAW_DEG = 180.0

_Z, _X = np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0])


# ------------------------------------------------------------------- the types


def _euler_deg(matrix: np.ndarray) -> np.ndarray:
    return Rotation.from_matrix(matrix).as_euler("xyz", degrees=True)


@dataclass(frozen=True, eq=False)
class Mount:
    """The phone's mount over a span of the drive.

    Parameters
    ----------
    phone_to_vehicle : array_like of shape (3, 3)
        ``R`` with ``v_vehicle = R v_phone`` (ISO 8855 vehicle axes).
    uncertainty_deg : (float, float, float) or None
        1 σ of small rotations about the vehicle x, y, z axes (roll, pitch, yaw),
        degrees (180 for an unknown yaw); None for a manual mount.
    source : {"estimated", "manual"}
    start_s, end_s : float or None
        The span, s on the export's clock (None: the whole drive).

    Examples
    --------
    >>> m = manual_mount(0.0, 0.0, -90.0)  # flat, screen up, top forward
    >>> m.phone_to_vehicle.round(6) @ [0.0, 1.0, 0.0]  # the phone's y is forward
    array([1., 0., 0.])
    """

    phone_to_vehicle: np.ndarray
    uncertainty_deg: tuple[float, float, float] | None = None
    source: str = "estimated"
    start_s: float | None = None
    end_s: float | None = None

    def __post_init__(self):
        matrix = np.array(self.phone_to_vehicle, dtype=float)
        if matrix.shape != (3, 3) or not np.allclose(matrix @ matrix.T, np.eye(3), atol=1e-6):
            raise InputError("phone_to_vehicle must be a 3x3 rotation matrix")
        if np.linalg.det(matrix) < 0:
            raise InputError("phone_to_vehicle must be a rotation (det +1), got a reflection")
        if self.source not in ("estimated", "manual"):
            raise InputError(f"source must be estimated or manual, got {self.source!r}")
        matrix.flags.writeable = False
        object.__setattr__(self, "phone_to_vehicle", matrix)
        if self.uncertainty_deg is not None:
            object.__setattr__(self, "uncertainty_deg", tuple(map(float, self.uncertainty_deg)))

    @property
    def roll_deg(self) -> float:
        return float(_euler_deg(self.phone_to_vehicle)[0])

    @property
    def pitch_deg(self) -> float:
        return float(_euler_deg(self.phone_to_vehicle)[1])

    @property
    def yaw_deg(self) -> float:
        return float(_euler_deg(self.phone_to_vehicle)[2])

    def to_vehicle(self, xyz_phone) -> np.ndarray:
        """Phone-frame vectors of shape (n, 3) (or (3,)) in the vehicle frame."""
        return np.asarray(xyz_phone, dtype=float) @ self.phone_to_vehicle.T

    def as_dict(self) -> dict:
        """JSON-ready: the matrix (rows), the angles, their uncertainty, source, span."""
        unc = self.uncertainty_deg
        return {
            "phone_to_vehicle": self.phone_to_vehicle.tolist(),
            "roll_deg": self.roll_deg,
            "pitch_deg": self.pitch_deg,
            "yaw_deg": self.yaw_deg,
            "uncertainty_deg": None if unc is None else dict(zip(("roll", "pitch", "yaw"), unc)),
            "source": self.source,
            "start_s": self.start_s,
            "end_s": self.end_s,
        }


@dataclass(frozen=True, eq=False)
class MountEstimate:
    """The mount over a drive: consecutive pieces, more than one where it changed.

    Attributes
    ----------
    pieces : tuple of Mount
        In time order; each piece's ``end_s`` is the next one's ``start_s``.
    changes_s : tuple of float
        The times the mount changed, s (the inner piece boundaries).
    warnings : tuple of QualityWarning
        ``mount-changed``, ``mount-uncertain``.
    """

    pieces: tuple[Mount, ...]
    changes_s: tuple[float, ...] = ()
    warnings: tuple[QualityWarning, ...] = ()

    def piece_index(self, time_s) -> np.ndarray:
        """The index of the piece of each time (before the first: 0; after the last: last)."""
        return np.searchsorted(np.asarray(self.changes_s, dtype=float), time_s, side="right")

    def as_dict(self) -> dict:
        return {
            "pieces": [p.as_dict() for p in self.pieces],
            "changes_s": list(self.changes_s),
            "warnings": [w.as_dict() for w in self.warnings],
        }


def manual_mount(roll_deg: float, pitch_deg: float, yaw_deg: float) -> Mount:
    """The mount from its angles (the convention of the module docstring), degrees.

    Examples
    --------
    >>> m = manual_mount(90.0, 0.0, -90.0)  # upright, screen facing the driver
    >>> (m.phone_to_vehicle.round(6) @ [0.0, 0.0, 1.0]).tolist()  # out of the screen
    [-1.0, 0.0, 0.0]
    """
    angles = []
    for name, value in (("roll_deg", roll_deg), ("pitch_deg", pitch_deg), ("yaw_deg", yaw_deg)):
        if isinstance(value, bool) or not isinstance(value, (int, float, np.number)):
            raise InputError(f"{name} must be a number of degrees, got {value!r}")
        if not math.isfinite(value):
            raise InputError(f"{name} must be finite, got {value!r}")
        angles.append(float(value))
    matrix = Rotation.from_euler("xyz", angles, degrees=True).as_matrix()
    return Mount(matrix, source="manual")


def parse_mount(text: str) -> Mount:
    """``"roll,pitch,yaw"`` in degrees (the ``--mount`` option) -> a manual :class:`Mount`.

    Examples
    --------
    >>> parse_mount("0, 0, -90").yaw_deg
    -90.0
    >>> parse_mount("0,90")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    hcobs._validation.InputError: --mount must be roll,pitch,yaw in degrees ..., got '0,90'
    """
    expected = f"--mount must be roll,pitch,yaw in degrees (e.g. 90,0,-90), got {text!r}"
    if not isinstance(text, str):
        raise InputError(expected)
    parts = text.split(",")
    if len(parts) != 3:
        raise InputError(expected)
    try:
        angles = [float(part) for part in parts]
    except ValueError:
        raise InputError(expected) from None
    if not all(math.isfinite(a) for a in angles):
        raise InputError(expected)
    return manual_mount(*angles)


# ------------------------------------------------------------- the measurements


@dataclass(frozen=True, eq=False)
class _Bins:
    """1 s bins of the acc samples: centre (s), sample count, mean and variance per axis."""

    centre_s: np.ndarray
    count: np.ndarray
    mean_mps2: np.ndarray
    var_mps2: np.ndarray
    gyro_sum_radps: np.ndarray
    gyro_count: np.ndarray
    still: np.ndarray


@dataclass(frozen=True, eq=False)
class _Intervals:
    """GPS fixes with a neighbour each side: the mean dv/dt, force, gyro, speed over them."""

    time_s: np.ndarray
    accel_mps2: np.ndarray
    force_mps2: np.ndarray
    omega_radps: np.ndarray
    speed_mps: np.ndarray


def _binned(index: np.ndarray, values: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Per-bin sample count and sums of each column (``numpy.bincount``)."""
    count = np.bincount(index, minlength=n)[:n]
    sums = np.column_stack([np.bincount(index, v, minlength=n)[:n] for v in values.T])
    return count, sums


def _gps_speed(export: PhoneExport) -> tuple[np.ndarray, np.ndarray]:
    """The fixes with a speed: times and speeds (empty without)."""
    if export.gps is None:
        return np.zeros(0), np.zeros(0)
    known = ~np.isnan(export.gps.speed_mps)
    return export.gps.time_s[known], export.gps.speed_mps[known]


def _still_bins(export: PhoneExport, start_s: float) -> _Bins:
    """The acc samples in 1 s bins from ``start_s``, each marked still or not (thresholds
    in the module docstring)."""
    t, f = export.acc.time_s, export.acc.xyz
    index = ((t - start_s) // STILL_BIN_S).astype(int)
    n = int(index[-1]) + 1
    count, sums = _binned(index, f, n)
    _, squares = _binned(index, f**2, n)
    safe = np.maximum(count, 1)[:, None]
    mean = sums / safe
    var = np.maximum(squares / safe - mean**2, 0.0)
    g_index = np.clip(((export.gyro.time_s - start_s) // STILL_BIN_S).astype(int), 0, n - 1)
    g_count, g_squares = _binned(g_index, export.gyro.xyz**2, n)
    _, g_sums = _binned(g_index, export.gyro.xyz, n)
    gyro_rms = np.sqrt(g_squares.sum(axis=1) / np.maximum(g_count, 1))
    centre = start_s + (np.arange(n) + 0.5) * STILL_BIN_S
    still = (
        (count >= 5)
        & (g_count >= 5)
        & (np.sqrt(var.max(axis=1)) < STILL_ACC_STD_MPS2)
        & (np.abs(np.linalg.norm(mean, axis=1) - GRAVITY_MPS2) < STILL_GRAVITY_TOL_MPS2)
        & (gyro_rms < STILL_GYRO_RMS_RADPS)
    )
    fix_t, fix_v = _gps_speed(export)
    if fix_t.size:
        half = 0.5 * STILL_BIN_S
        speed = np.maximum(
            np.interp(centre - half, fix_t, fix_v), np.interp(centre + half, fix_t, fix_v)
        )
        still &= speed < STILL_SPEED_MPS
    # a start from rest looks still for its first second (low speed, little vibration, a
    # steady force): a still bin needs still neighbours (the ends of the record count)
    padded = np.concatenate(([True], still, [True]))
    still &= padded[:-2] & padded[2:]
    return _Bins(centre, count, mean, var, g_sums, g_count, still)


def _without_gyro_bias(bins: _Bins, iv: _Intervals) -> _Intervals:
    """The intervals' gyro less its bias, the mean of the still bins (if any): a bias
    about the vertical reads as a yaw rate, hence a lateral acceleration."""
    n = int(bins.gyro_count[bins.still].sum())
    if bins.still.sum() * STILL_BIN_S < STILL_MIN_S or n == 0:
        return iv
    bias = bins.gyro_sum_radps[bins.still].sum(axis=0) / n
    return replace(iv, omega_radps=iv.omega_radps - bias)


def _covered(stream, t0: np.ndarray, t1: np.ndarray) -> np.ndarray:
    """Spans holding at least 90 % of the samples the stream's rate promises (no hole)."""
    inside = np.searchsorted(stream.time_s, t1) - np.searchsorted(stream.time_s, t0)
    return inside >= 0.9 * (t1 - t0) * stream.rate_hz


def _span_means(stream, t0: np.ndarray, t1: np.ndarray) -> np.ndarray:
    """Mean of a stream over each span [t0, t1] (trapezoidal integral, linear between samples)."""
    # scipy.integrate.cumulative_trapezoid's arithmetic, written out: importing
    # scipy.integrate cost ~0.1 s of every `hcobs import` start for this one sum.
    steps = np.diff(stream.time_s)[:, None] * (stream.xyz[1:] + stream.xyz[:-1]) / 2.0
    integral = np.concatenate([np.zeros((1, 3)), np.cumsum(steps, axis=0)])
    at = [np.column_stack([np.interp(x, stream.time_s, c) for c in integral.T]) for x in (t0, t1)]
    return (at[1] - at[0]) / (t1 - t0)[:, None]


def _gps_intervals(export: PhoneExport) -> _Intervals:
    """Central differences of the GPS speed and the sensors' means over the same spans."""
    t, v = _gps_speed(export)
    if t.size < 3:
        empty = np.zeros((0, 3))
        return _Intervals(np.zeros(0), np.zeros(0), empty, empty, np.zeros(0))
    before, after = t[1:-1] - t[:-2], t[2:] - t[1:-1]
    start = max(export.acc.time_s[0], export.gyro.time_s[0])
    end = min(export.acc.time_s[-1], export.gyro.time_s[-1])
    keep = (before <= GPS_GAP_MAX_S) & (after <= GPS_GAP_MAX_S)
    keep &= (t[:-2] >= start) & (t[2:] <= end)
    keep &= _covered(export.acc, t[:-2], t[2:]) & _covered(export.gyro, t[:-2], t[2:])
    t0, t1 = t[:-2][keep], t[2:][keep]
    accel = (v[2:] - v[:-2])[keep] / (t1 - t0)
    force = _span_means(export.acc, t0, t1)
    omega = _span_means(export.gyro, t0, t1)
    return _Intervals(t[1:-1][keep], accel, force, omega, v[1:-1][keep])


# ------------------------------------------------------------------------ fits


@dataclass(frozen=True, eq=False)
class _Fit:
    """One span's estimate: the rotation, its 1 σ (deg), and what it rests on."""

    rotation: Rotation
    uncertainty_deg: tuple[float, float, float]
    up: np.ndarray
    up_sigma_rad: float
    has_forward: bool
    vertical_from: str


def _unit(vector: np.ndarray) -> np.ndarray:
    return vector / np.linalg.norm(vector)


def _still_vertical(bins: _Bins, rows: np.ndarray) -> tuple[np.ndarray, float]:
    """Up (phone frame) from still bins and its angular σ (rad, white-noise standard error)."""
    n = bins.count[rows]
    mean = (bins.mean_mps2[rows] * n[:, None]).sum(axis=0) / n.sum()
    var = (bins.var_mps2[rows] * n[:, None]).sum(axis=0) / n.sum()
    return _unit(mean), float(np.sqrt(var.mean() / n.sum()) / np.linalg.norm(mean))


def _regression(accel: np.ndarray, force: np.ndarray):
    """``force = c + accel d`` per axis: c, d and their standard errors (or None if singular)."""
    n = accel.size
    spread = float(np.sum((accel - accel.mean()) ** 2))
    if n < 3 or spread <= 1e-9:
        return None
    design = np.column_stack((np.ones(n), accel))
    coef, *_ = np.linalg.lstsq(design, force, rcond=None)
    residual_std = np.sqrt(np.sum((force - design @ coef) ** 2, axis=0) / (n - 2))
    c_se = residual_std * math.sqrt(1 / n + accel.mean() ** 2 / spread)
    return coef[0], coef[1], c_se, residual_std / math.sqrt(spread)


def _straight(iv: _Intervals, rows: np.ndarray, up: np.ndarray) -> np.ndarray:
    lateral = iv.speed_mps[rows] * (iv.omega_radps[rows] @ up)
    return rows[np.abs(lateral) < LATERAL_MAX_MPS2]


def _forward_fit(iv: _Intervals, rows: np.ndarray, up: np.ndarray, left=None):
    """The fit on the straight intervals: (intercept c, its se, forward d, its se) or None
    when there is no straight acceleration or braking. With ``left`` (the phone-frame
    lateral axis) the lateral acceleration ``v ψ̇`` is taken out of the force first: on a
    gentle curve it would otherwise lean the forward axis sideways."""
    straight = _straight(iv, rows, up)
    accel = iv.accel_mps2[straight]
    if np.sum(np.abs(accel) >= ACCEL_MIN_MPS2) < ACCEL_MIN_FIXES:
        return None
    force = iv.force_mps2[straight]
    if left is not None:
        lateral = iv.speed_mps[straight] * (iv.omega_radps[straight] @ up)
        force = force - lateral[:, None] * left
    return _regression(accel, force)


def _forward_axis(iv: _Intervals, rows: np.ndarray, up: np.ndarray):
    """The horizontal forward axis (phone frame) and its angular σ (rad), or None."""
    left, found = None, None
    for _ in range(2):  # the second pass without the lateral acceleration
        fit = _forward_fit(iv, rows, up, left)
        if fit is None:
            return found
        d, d_se = fit[1], fit[3]
        horizontal = d - (d @ up) * up
        if np.linalg.norm(horizontal) < 0.3:  # a true forward axis has a slope near 1
            return found
        left = np.cross(up, _unit(horizontal))
        found = horizontal, float(np.linalg.norm(left * d_se) / np.linalg.norm(horizontal))
    return found


def _gps_vertical(iv: _Intervals, rows: np.ndarray) -> tuple[np.ndarray, float] | None:
    """Up from the low-passed force on straight GPS intervals: the fit's intercept (the force
    at dv/dt = 0) or, without an acceleration, the mean over the steady ones."""
    if rows.size < GRAVITY_MIN_FIXES:
        return None
    up = _unit(iv.force_mps2[rows].mean(axis=0))
    for _ in range(2):  # the straight test needs the vertical: refine it twice
        fit = _forward_fit(iv, rows, up)
        if fit is not None:
            c, c_se = fit[0], fit[2]
            up, sigma = _unit(c), float(np.sqrt(np.mean(c_se**2)) / np.linalg.norm(c))
            continue
        steady = _straight(iv, rows, up)
        steady = steady[np.abs(iv.accel_mps2[steady]) < ACCEL_MIN_MPS2]
        if steady.size < GRAVITY_MIN_FIXES:
            return None
        force = iv.force_mps2[steady]
        up = _unit(force.mean(axis=0))
        sigma = float(np.sqrt(np.mean(force.var(axis=0)) / steady.size) / GRAVITY_MPS2)
    return up, sigma


def _fallback_forward(up: np.ndarray) -> np.ndarray:
    """The phone's −z (into the screen) or +y (its top), whichever is more horizontal."""
    candidates = (np.array([0.0, 0.0, -1.0]), np.array([0.0, 1.0, 0.0]))
    horizontal = [c - (c @ up) * up for c in candidates]
    return max(horizontal, key=np.linalg.norm)


def _rotation(up, up_sigma, forward, forward_sigma) -> tuple[Rotation, tuple]:
    """``align_vectors`` with the vertical exact; the uncertainty from the finite-weight fit."""
    vehicle, phone = np.array([_Z, _X]), np.array([up, _unit(forward)])
    rotation, _ = Rotation.align_vectors(vehicle, phone, weights=[np.inf, 1.0])
    if forward_sigma is None:
        tilt = math.degrees(up_sigma)
        return rotation, (tilt, tilt, UNKNOWN_YAW_DEG)
    weights = 1.0 / np.maximum([up_sigma, forward_sigma], 1e-9) ** 2
    _, _, sensitivity = Rotation.align_vectors(
        vehicle, phone, weights=weights, return_sensitivity=True
    )
    covariance = sensitivity * weights.size / weights.sum()  # scipy: times the harmonic mean
    return rotation, tuple(np.degrees(np.sqrt(np.diag(covariance))).tolist())


def _fit(bins: _Bins, iv: _Intervals, start_s: float, end_s: float) -> _Fit | None:
    """The mount from the data of [start, end) (None without a vertical)."""
    still_rows = np.flatnonzero(bins.still & (bins.centre_s >= start_s) & (bins.centre_s < end_s))
    rows = np.flatnonzero((iv.time_s >= start_s) & (iv.time_s < end_s))
    still_s = still_rows.size * STILL_BIN_S
    if still_s >= STILL_MIN_S:
        up, up_sigma = _still_vertical(bins, still_rows)
        vertical_from = "still"
    else:
        found = _gps_vertical(iv, rows)
        if found is None:
            return None
        (up, up_sigma), vertical_from = found, "low-passed"
    up_sigma = math.hypot(up_sigma, ACC_BIAS_MPS2 / GRAVITY_MPS2)
    axis = _forward_axis(iv, rows, up)
    forward, forward_sigma = (_fallback_forward(up), None) if axis is None else axis
    rotation, uncertainty = _rotation(up, up_sigma, forward, forward_sigma)
    return _Fit(
        rotation,
        uncertainty,
        up,
        up_sigma,
        forward_sigma is not None,
        vertical_from,
    )


# ------------------------------------------------------------------ changes


def _difference(piece: _Fit, window: _Fit) -> tuple[bool, bool, float]:
    """(changed, changed in the vertical, angle in degrees) between two fits."""
    vertical_deg = math.degrees(math.acos(float(np.clip(piece.up @ window.up, -1.0, 1.0))))
    sigma_deg = math.degrees(math.hypot(piece.up_sigma_rad, window.up_sigma_rad))
    if vertical_deg > max(CHANGE_DEG, 3 * sigma_deg):
        return True, True, vertical_deg
    if piece.has_forward and window.has_forward:
        angle_deg = math.degrees((window.rotation * piece.rotation.inv()).magnitude())
        sigma_deg = math.hypot(
            np.linalg.norm(piece.uncertainty_deg), np.linalg.norm(window.uncertainty_deg)
        )
        if angle_deg > max(CHANGE_DEG, 3 * sigma_deg):
            return True, False, angle_deg
    return False, False, vertical_deg


def _change_point(bins: _Bins, iv: _Intervals, start_s: float, end_s: float) -> float | None:
    """Where the unaccelerated bins' mean direction steps in [start, end) (None if too few):
    the split with the least scatter of the unit vectors about each side's mean."""
    rows = (bins.centre_s >= start_s) & (bins.centre_s < end_s) & (bins.count >= 5)
    if iv.time_s.size >= 2:
        rows &= np.abs(np.interp(bins.centre_s, iv.time_s, iv.accel_mps2)) < ACCEL_MIN_MPS2 / 2
    else:
        rows &= bins.still
    calm = np.flatnonzero(rows)
    if calm.size < 4:
        return None
    units = bins.mean_mps2[calm] / np.linalg.norm(bins.mean_mps2[calm], axis=1, keepdims=True)
    left = np.cumsum(units, axis=0)[:-1]
    right = units.sum(axis=0) - left
    k = np.arange(1, calm.size)
    # scatter = n - |sum_left|^2 / k - |sum_right|^2 / (n - k): maximise the last two terms
    score = np.sum(left**2, axis=1) / k + np.sum(right**2, axis=1) / (calm.size - k)
    best = int(np.argmax(score))
    return float(0.5 * (bins.centre_s[calm[best]] + bins.centre_s[calm[best + 1]]))


def _changes(bins, iv, edges: np.ndarray) -> list[tuple[float, float]]:
    """The mount's changes, (time s, angle deg), window by window."""
    changes: list[tuple[float, float]] = []
    piece_start = float(edges[0])
    for k in range(1, edges.size - 1):
        window = _fit(bins, iv, edges[k], edges[k + 1])
        piece = _fit(bins, iv, piece_start, edges[k])
        if window is None or piece is None:
            continue
        changed, vertical, angle_deg = _difference(piece, window)
        if not changed:
            continue
        found = _change_point(bins, iv, max(piece_start, edges[k - 1]), edges[k + 1])
        when = float(edges[k]) if found is None or not vertical else found
        if when <= piece_start:
            continue
        changes.append((when, angle_deg))
        piece_start = when
    return changes


# ------------------------------------------------------------------- pieces


def _window_edges(start_s: float, end_s: float, window_s: float) -> np.ndarray:
    """Consecutive windows of about ``window_s`` covering [start, end)."""
    return np.linspace(start_s, end_s, max(1, round((end_s - start_s) / window_s)) + 1)


def _piece_fits(bins, iv, bounds: list[float]) -> tuple[list[float], list[_Fit]]:
    """The fit of each piece; a piece without a vertical is merged into its neighbour."""
    while True:
        fits = [_fit(bins, iv, a, b) for a, b in itertools.pairwise(bounds)]
        missing = [i for i, fit in enumerate(fits) if fit is None]
        if not missing:
            return bounds, fits  # type: ignore[return-value]
        i = missing[0]
        del bounds[i if i > 0 else 1]  # drop the boundary to the previous (or next) piece


def _spread_deg(bins, iv, edges, piece: _Fit, start_s: float, end_s: float) -> np.ndarray:
    """Standard deviation of the windows' rotations within a piece about it, per vehicle axis."""
    rotvecs = []
    for a, b in itertools.pairwise(edges):
        if a >= start_s and b <= end_s:
            window = _fit(bins, iv, a, b)
            if window is not None and window.has_forward:
                rotvecs.append((window.rotation * piece.rotation.inv()).as_rotvec())
    if len(rotvecs) < 2:
        return np.zeros(3)
    return np.degrees(np.std(rotvecs, axis=0, ddof=1))


def _uncertain(fit: _Fit, start_s: float, end_s: float, has_speed: bool) -> QualityWarning:
    why = (
        f"no straight acceleration or braking (|dv/dt| >= {ACCEL_MIN_MPS2:g} m/s^2 on "
        f"{ACCEL_MIN_FIXES} GPS fixes)"
        if has_speed
        else "no GPS speed"
    )
    return QualityWarning(
        "mount-uncertain",
        f"{start_s:.1f}-{end_s:.1f} s: {why}: the mount's yaw, and with it the pitch axis, "
        f"is unknown (taken from the phone's axes); the vertical is known "
        f"({fit.vertical_from}, ±{math.degrees(fit.up_sigma_rad):.2g} deg); "
        "give the mount with --mount roll,pitch,yaw",
    )


def _changed(changes: list[tuple[float, float]]) -> QualityWarning:
    where = ", ".join(f"at {t:.1f} s by {a:.1f} deg" for t, a in changes)
    return QualityWarning(
        "mount-changed",
        f"the phone moved in its mount {len(changes)} time(s) ({where}): the drive is split "
        f"into {len(changes) + 1} pieces, each with its own mount",
    )


def estimate_mount(
    export: PhoneExport, *, mount: Mount | None = None, window_s: float = MOUNT_WINDOW_S
) -> MountEstimate:
    """The mount over the drive, piece by piece (method: the module docstring).

    Parameters
    ----------
    export : PhoneExport
    mount : Mount, optional
        A known mount (:func:`manual_mount`, :func:`parse_mount`): used for the whole
        drive, nothing estimated.
    window_s : float
        Length of the re-estimation windows, s (default :data:`MOUNT_WINDOW_S`).

    Returns
    -------
    MountEstimate

    Raises
    ------
    InputError
        No vertical: no still window and no straight GPS stretch, and no ``mount``.
    """
    if not isinstance(export, PhoneExport):
        raise InputError(f"export must be a PhoneExport, got {type(export).__name__}")
    start = float(min(export.acc.time_s[0], export.gyro.time_s[0]))
    end = float(max(export.acc.time_s[-1], export.gyro.time_s[-1]))
    if mount is not None:
        if not isinstance(mount, Mount):
            raise InputError(f"mount must be a Mount, got {type(mount).__name__}")
        return MountEstimate((replace(mount, start_s=start, end_s=end),))
    window = check_positive("window_s", window_s)
    bins = _still_bins(export, start)
    iv = _without_gyro_bias(bins, _gps_intervals(export))
    reach = end + STILL_BIN_S  # the ranges are half-open: take the last bin in
    if _fit(bins, iv, start, reach) is None:
        raise InputError(
            f"{export.source or 'the export'}: no still window (>= {STILL_MIN_S:g} s) and no "
            "straight GPS stretch to find the vertical: give the mount with --mount "
            "roll,pitch,yaw"
        )
    edges = _window_edges(start, reach, window)
    changes = _changes(bins, iv, edges)
    bounds, fits = _piece_fits(bins, iv, [start, *(t for t, _ in changes), reach])
    kept = [(t, a) for t, a in changes if t in bounds]
    pieces, warnings = [], [_changed(kept)] if kept else []
    has_speed = _gps_speed(export)[0].size > 0
    for a, b, fit in zip(bounds[:-1], bounds[1:], fits):
        b = min(b, end)
        spread = _spread_deg(bins, iv, edges, fit, a, b)
        uncertainty = np.hypot(fit.uncertainty_deg, spread)
        if not fit.has_forward:
            uncertainty[2] = UNKNOWN_YAW_DEG
            warnings.append(_uncertain(fit, a, b, has_speed))
        matrix = fit.rotation.as_matrix()
        pieces.append(Mount(matrix, tuple(uncertainty.tolist()), "estimated", a, b))
    return MountEstimate(tuple(pieces), tuple(t for t, _ in kept), tuple(warnings))
