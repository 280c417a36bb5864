"""Synthetic drives of one road for the fleet tests: known offsets and scales, no estimation.

A drive is the true road read on its own distance grid ``d = k dx`` at the chainage
``c = start + d / (1 + b)`` (``b`` its GPS speed bias), plus white noise of a stated
standard deviation; its positions are the road's straight centre line at ``c`` plus a
slowly wandering (AR(1), 30 s at the drive's speed) error of a few metres. The truth
is thus exact arithmetic: the test knows ``c(d)`` of every row.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hcobs.fleet.profiles import DriveProfile
from hcobs.roads.iso8608 import generate_iso8608

EARTH_RADIUS_M = 6_371_008.8  # hcobs.phone.timeline's
LAT0_DEG, LON0_DEG, HEADING_DEG = 48.0, 11.0, 30.0


@dataclass
class Synthetic:
    """A synthetic drive and its truth."""

    profile: DriveProfile
    start_m: float
    bias: float
    chainage_of: object = None

    def chainage_m(self, distance_m):
        if self.chainage_of is not None:
            return self.chainage_of(np.asarray(distance_m))
        return self.start_m + np.asarray(distance_m) / (1.0 + self.bias)


def road(length_m: float = 700.0, seed: int = 1):
    return generate_iso8608(length_m=length_m, road_class="C", seed=seed).profile


def line_position(chainage_m, heading_deg: float = HEADING_DEG, lat0_deg: float = LAT0_DEG):
    """Latitude, longitude of a straight line from (lat0, LON0) at a compass heading."""
    h = math.radians(heading_deg)
    east, north = np.sin(h) * chainage_m, np.cos(h) * chainage_m
    lat = lat0_deg + np.degrees(north / EARTH_RADIUS_M)
    lon = LON0_DEG + np.degrees(east / (EARTH_RADIUS_M * math.cos(math.radians(lat0_deg))))
    return lat, lon


def _wander(n: int, sigma_m: float, rho: float, rng) -> np.ndarray:
    out = np.empty(n)
    out[0] = sigma_m * rng.standard_normal()
    shocks = sigma_m * math.sqrt(1 - rho**2) * rng.standard_normal(n)
    for k in range(1, n):
        out[k] = rho * out[k - 1] + shocks[k]
    return out


def synthetic_drive(
    profile,
    name: str,
    start_m: float,
    end_m: float,
    bias: float,
    rng,
    *,
    noise_m: float = 2e-4,
    gps_m: float = 3.0,
    speed_mps: float = 15.0,
    positions_road=None,
    samples: int = 0,
    chainage_of=None,
    lat0_deg: float = LAT0_DEG,
) -> Synthetic:
    """One drive of ``profile`` from ``start_m`` to ``end_m`` (positions of ``positions_road``
    chainage, default the same); ``chainage_of(d)`` overrides the linear truth."""
    dx = 0.05
    n = int((end_m - start_m) * (1 + bias) / dx)
    d = np.arange(n) * dx
    c = start_m + d / (1 + bias) if chainage_of is None else chainage_of(d)
    true = np.interp(c, profile.distance_m, profile.elevation_m)
    elevation = true + noise_m * rng.standard_normal(n)
    std = np.full(n, noise_m)
    draws = None
    if samples:
        draws = elevation + noise_m * rng.standard_normal((samples, n))  # flat-prior posterior
    step = max(1, round(speed_mps / dx))  # one fix a second
    rows = np.arange(0, n, step)
    rho = math.exp(-1.0 / 30.0)
    east = _wander(rows.size, gps_m / math.sqrt(2), rho, rng)
    north = _wander(rows.size, gps_m / math.sqrt(2), rho, rng)
    lat_r, lon_r = line_position(c[rows], lat0_deg=lat0_deg)
    lat_r = lat_r + np.degrees(north / EARTH_RADIUS_M)
    lon_r = lon_r + np.degrees(east / (EARTH_RADIUS_M * math.cos(math.radians(lat0_deg))))
    lat = np.interp(d, d[rows], lat_r)
    lon = np.interp(d, d[rows], lon_r)
    drive = DriveProfile(name, dx, d, elevation, std, draws, lat, lon, speed_mps)
    return Synthetic(drive, start_m, bias, chainage_of)


def synthetic_fleet(n_drives: int = 5, seed: int = 3, length_m: float = 700.0, **options):
    """``(road profile, drives)``: starts in 0..60 m, ends within 60 m of the end, |b| <= 1 %."""
    rng = np.random.default_rng(seed)
    profile = road(length_m, seed)
    drives = []
    for j in range(n_drives):
        start = rng.uniform(0, 60)
        end = length_m - rng.uniform(0, 60)
        bias = rng.uniform(-0.01, 0.01)
        drives.append(synthetic_drive(profile, f"d{j}", start, end, bias, rng, **options))
    return profile, drives


def residuals_m(drives: list[Synthetic], alignments) -> dict[str, np.ndarray]:
    """Each accepted drive's ``truth − (α + β c)`` on its fused rows, one line ``α + β c``
    fitted to all of them (the chainage frame is the fleet's own)."""
    rows = []
    for drive, alignment in zip(drives, alignments):
        if alignment.accepted:
            d = drive.profile.distance_m[alignment.usable(drive.profile.distance_m)]
            rows.append((drive.profile.name, alignment.chainage_m(d), drive.chainage_m(d)))
    c = np.concatenate([r[1] for r in rows])
    t = np.concatenate([r[2] for r in rows])
    beta, alpha = np.polyfit(c, t, 1)
    return {name: true - (alpha + beta * cc) for name, cc, true in rows}
