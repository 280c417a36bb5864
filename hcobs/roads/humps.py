"""Humps: single bumps on a flat road or on an existing profile (the calibration hump).

Distances and elevations in metres. The shapes are closed forms of the distance
from the start of the hump (see :func:`hump_elevation`).
"""

from __future__ import annotations

import math

import numpy as np

from hcobs._validation import (
    InputError,
    as_finite_array,
    check_choice,
    check_finite,
    check_positive,
)
from hcobs.constants import HUMP_HEIGHT_M, HUMP_LENGTH_M
from hcobs.roads.profile import Profile

__all__ = ["HUMP_SHAPES", "add_hump", "hump", "hump_elevation"]

#: Hump shapes of :func:`hump_elevation`.
HUMP_SHAPES = ("half-sine", "trapezoid", "circular")


def hump_elevation(
    distance_m,
    *,
    shape: str = "half-sine",
    length_m: float = HUMP_LENGTH_M,
    height_m: float = HUMP_HEIGHT_M,
    start_m: float = 0.0,
    ramp_length_m: float | None = None,
) -> np.ndarray:
    """Elevation of a single hump at the given distances (zero outside it), m.

    With ``s = x - start_m`` in [0, ℓ] (ℓ = ``length_m``, h = ``height_m``):

    - ``"half-sine"``: ``h sin(π s / ℓ)``;
    - ``"trapezoid"``: ``h min(1, s / r, (ℓ - s) / r)``, ramps of length r
      (``ramp_length_m``, default ℓ / 4);
    - ``"circular"``: circular segment of chord ℓ and height h (needs h ≤ ℓ/2),
      radius ``R = (ℓ²/4 + h²) / (2h)``: ``sqrt(R² - (s - ℓ/2)²) - (R - h)``.

    Examples
    --------
    >>> hump_elevation([0.0, 0.075, 0.15, 0.3], length_m=0.3, height_m=0.05).round(6)
    array([0.      , 0.035355, 0.05    , 0.      ])
    """
    x = as_finite_array("distance_m", distance_m)
    check_choice("shape", shape, HUMP_SHAPES)
    ell = check_positive("length_m", length_m)
    h = check_finite("height_m", height_m)
    start = check_finite("start_m", start_m)
    s = x - start
    inside = (s >= 0) & (s <= ell)
    out = np.zeros_like(x)
    si = s[inside]
    if shape == "half-sine":
        out[inside] = h * np.sin(np.pi * si / ell)
    elif shape == "trapezoid":
        r = ell / 4 if ramp_length_m is None else check_positive("ramp_length_m", ramp_length_m)
        if r > ell / 2:
            raise InputError(f"ramp_length_m must be at most length_m / 2 = {ell / 2:g}, got {r:g}")
        out[inside] = h * np.minimum(1.0, np.minimum(si / r, (ell - si) / r))
    else:
        if h == 0:
            return out
        a = abs(h)
        if a > ell / 2:
            raise InputError(
                f"a circular hump needs |height_m| <= length_m / 2 = {ell / 2:g}, got {h:g}"
            )
        radius = (ell**2 / 4 + a**2) / (2 * a)
        rise = np.sqrt(np.maximum(radius**2 - (si - ell / 2) ** 2, 0.0)) - (radius - a)
        out[inside] = np.sign(h) * np.maximum(rise, 0.0)
    return out


def hump(
    *,
    shape: str = "half-sine",
    length_m: float = HUMP_LENGTH_M,
    height_m: float = HUMP_HEIGHT_M,
    start_m: float = 5.0,
    road_length_m: float | None = None,
    dx_m: float = 0.01,
    ramp_length_m: float | None = None,
) -> Profile:
    """A flat road from 0 with one hump starting at ``start_m`` (see :func:`hump_elevation`).

    The defaults are the paper's calibration hump: 0.30 m long, 0.05 m high,
    half-sine (its shape is only drawn in the paper), sampled every 1 cm.

    Parameters
    ----------
    road_length_m : float, optional
        Total length; default ``2 start_m + length_m`` (as much flat road after as before).

    Examples
    --------
    >>> p = hump()
    >>> p.length_m, float(p.elevation_m.max())
    (10.3, 0.05)
    """
    dx = check_positive("dx_m", dx_m)
    start = check_positive("start_m", start_m, allow_zero=True)
    ell = check_positive("length_m", length_m)
    total = (
        2 * start + ell if road_length_m is None else check_positive("road_length_m", road_length_m)
    )
    if total < start + ell:
        raise InputError(
            f"road_length_m must reach the end of the hump ({start + ell:g} m), got {total:g}"
        )
    count = math.floor(total / dx + 1e-9) + 1
    x = dx * np.arange(count)
    y = hump_elevation(
        x, shape=shape, length_m=ell, height_m=height_m, start_m=start, ramp_length_m=ramp_length_m
    )
    return Profile(x, y)


def add_hump(
    profile: Profile,
    *,
    start_m: float,
    shape: str = "half-sine",
    length_m: float = HUMP_LENGTH_M,
    height_m: float = HUMP_HEIGHT_M,
    ramp_length_m: float | None = None,
) -> Profile:
    """Place a hump on an existing (e.g. rough) profile, starting at ``start_m``.

    Examples
    --------
    >>> base = Profile.from_uniform([0.001] * 101, dx_m=0.01)
    >>> round(float(add_hump(base, start_m=0.2).elevation_m.max()), 6)
    0.051
    """
    if not isinstance(profile, Profile):
        raise InputError(f"profile must be a Profile, got {type(profile).__name__}")
    start = check_finite("start_m", start_m)
    ell = check_positive("length_m", length_m)
    x = profile.distance_m
    if start < x[0] or start + ell > x[-1]:
        raise InputError(
            f"the hump {start:g}..{start + ell:g} m must lie inside the profile "
            f"{x[0]:g}..{x[-1]:g} m"
        )
    bump = hump_elevation(
        x, shape=shape, length_m=ell, height_m=height_m, start_m=start, ramp_length_m=ramp_length_m
    )
    return Profile(x, profile.elevation_m + bump)
