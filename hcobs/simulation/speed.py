"""Speed against time for a simulated drive: :class:`SpeedProfile` and its CSV file.

A speed profile is a simulation input (the true speed of the car), not a
measurement: a recording carries only the GPS fixes
(:class:`hcobs.recordings.recording.Recording`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hcobs._validation import InputError, check_positive
from hcobs.recordings.recording import _check_finite, _check_times, _read_table, _vector

__all__ = ["SpeedProfile", "read_speed_profile"]


@dataclass(frozen=True, eq=False)
class SpeedProfile:
    """Vehicle speed against time, linear between the knots, held after the last.

    The distance travelled is the exact integral of this piecewise-linear speed
    (piecewise quadratic in time), so a simulated drive along it places each
    tyre on the road exactly.

    Parameters
    ----------
    time_s : array_like of shape (n_knots,)
        Knot times, s, strictly increasing, the first one 0 (the start of the drive).
    speed_mps : array_like of shape (n_knots,)
        Speed at the knots, m/s, positive.

    Examples
    --------
    >>> sp = SpeedProfile([0.0, 10.0], [5.0, 15.0])
    >>> sp.speed_at([0.0, 5.0, 20.0])
    array([ 5., 10., 15.])
    >>> sp.distance_at([10.0, 12.0])
    array([100., 130.])
    >>> float(sp.time_at_distance(130.0))
    12.0
    """

    time_s: np.ndarray
    speed_mps: np.ndarray

    def __post_init__(self):
        t = _vector("time_s", self.time_s)
        v = _vector("speed_mps", self.speed_mps, t.size)
        if t.size < 1:
            raise InputError("a speed profile needs at least 1 knot, got 0")
        _check_finite("time_s", t, t, False)
        _check_finite("speed_mps", v, t, False)
        if t[0] != 0.0:
            raise InputError(f"a speed profile must start at time_s = 0, got {float(t[0])!r} s")
        if t.size > 1:
            try:
                _check_times(t)
            except InputError as exc:
                raise InputError(str(exc).replace("t_s", "time_s")) from None
        if np.any(v <= 0):
            i = int(np.argmax(v <= 0))
            raise InputError(f"speed_mps must be positive, got {v[i]!r} at {float(t[i])!r} s")
        object.__setattr__(self, "time_s", t)
        object.__setattr__(self, "speed_mps", v)

    @property
    def _knot_distance(self) -> np.ndarray:
        t, v = self.time_s, self.speed_mps
        return np.concatenate(([0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t))))

    def speed_at(self, time_s) -> np.ndarray:
        """Speed at the given times, m/s (held at the last knot)."""
        return np.interp(np.asarray(time_s, dtype=float), self.time_s, self.speed_mps)

    def distance_at(self, time_s) -> np.ndarray:
        """Exact distance travelled since t = 0, m: ``∫ v dt`` of the piecewise-linear speed."""
        t = np.asarray(time_s, dtype=float)
        knots, v = self.time_s, self.speed_mps
        s = self._knot_distance
        i = np.clip(np.searchsorted(knots, t, side="right") - 1, 0, knots.size - 1)
        tau = t - knots[i]
        slope = np.zeros_like(v)
        slope[:-1] = np.diff(v) / np.diff(knots)
        return s[i] + v[i] * tau + 0.5 * slope[i] * tau**2

    def time_at_distance(self, distance_m: float) -> float:
        """Time at which the distance travelled reaches ``distance_m``, s (inverts distance_at)."""
        d = check_positive("distance_m", distance_m, allow_zero=True)
        knots, v = self.time_s, self.speed_mps
        s = self._knot_distance
        i = int(np.clip(np.searchsorted(s, d, side="right") - 1, 0, knots.size - 1))
        rest = d - s[i]
        a = (v[i + 1] - v[i]) / (knots[i + 1] - knots[i]) if i + 1 < knots.size else 0.0
        if abs(a) * rest <= 1e-12 * v[i] ** 2:
            return float(knots[i] + rest / v[i])
        # 0.5 a tau^2 + v tau - rest = 0, the root with tau >= 0 (numerically stable form)
        return float(knots[i] + 2.0 * rest / (v[i] + math.sqrt(v[i] ** 2 + 2.0 * a * rest)))


def read_speed_profile(path) -> SpeedProfile:
    """Read a speed profile CSV: header ``t_s,speed_mps`` or ``t_s,speed_kmh``; ``#`` comments.

    Raises
    ------
    InputError
        Missing columns, non-numeric values, a first time other than 0, times not
        strictly increasing, non-positive speeds.
    """
    path = Path(path)
    text = path.read_text(encoding="utf-8")
    header = next(
        (ln.strip() for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")),
        "",
    )
    names = [h.strip() for h in header.split(",")]
    unit = "speed_kmh" if "speed_kmh" in names and "speed_mps" not in names else "speed_mps"
    _, columns, lines = _read_table(path, ("t_s", unit))
    for name in ("t_s", unit):
        bad = ~np.isfinite(columns[name])
        if np.any(bad):
            i = int(np.argmax(bad))
            raise InputError(f"{path}: line {int(lines[i])}, column {name}: expected a number")
    factor = 1 / 3.6 if unit == "speed_kmh" else 1.0
    try:
        return SpeedProfile(columns["t_s"], columns[unit] * factor)
    except InputError as exc:
        raise InputError(f"{path}: {exc}") from None
