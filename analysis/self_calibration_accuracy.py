"""Self-calibration of the car from ordinary drives: the IRI it buys, measured (issue #17).

Run from a source checkout::

    python -m analysis.self_calibration_accuracy -o analysis/out/self_calibration
    python -m analysis.self_calibration_accuracy --quick          # one fit, < 1 minute
    python -m analysis.self_calibration_accuracy --part main -o DIR   # one part ...
    python -m analysis.self_calibration_accuracy --part summary -o DIR  # ... then the summary

The set-up is the paper's Case 2 (``analysis/estimation_cases.py``): the true car is the
``table3`` preset, the model the ``table6`` preset, 10 % noise on acc and gyro (Eq. 55),
the phone 2.0 m behind the front axle, an ISO 8608 class C road of 1000 m at 0.05 m
(:func:`hcobs.roads.iso8608.generate_iso8608`, road seed ``s``), the drive simulated by
:func:`hcobs.simulation.drive.simulate_drive` (noise seed ``1000 s + speed in km/h``).
Each fit is :func:`hcobs.pipeline.self_calibration.self_calibrate` with its defaults
(the parameters it adapts, its prior, its identifiability test, its criterion: the
cross-relation; ``--criterion difference`` for the earlier one, ``--adapt`` and
``--band`` for the others), given the estimate's options of the drive (phone
location, noise level, road class). The IRI error is
estimation_cases's: :func:`hcobs.roads.accuracy.compare_profiles` (Eq. 60, windows of
200 m every 10 m) of the smoothed profile of each tyre and of the track against the
true road, for three cars: the nominal (*before*), the self-calibrated one (*after*)
and the true car (*true*).

Parts (each writes ``DIR/<part>.json``; ``summary`` reads them all and writes
``DIR/self_calibration_accuracy.json`` with the acceptance lines of the issue):

- ``main``: 30 and 50 km/h, road seeds 1-3, from ``table6``; errors on the fitted drive
  and on two validation drives (another road, seed ``s + 10``, at the same and at the
  other speed); the adapted parameters against the truth with their reported std.
- ``speeds``: 70, 100, 130 km/h, road seeds 1-2: the error after against the true
  model's own error on the same drive (target: within 1 point).
- ``truth``: from ``table3`` itself, 30 and 50 km/h, road seeds 1-2 (target: <= 2 %;
  the summary pairs each drive's true-model error with the error after).
- ``combined``: two drives of one road at 50 and 70, 100 or 130 km/h, road seeds 1-2,
  from ``table6``: the gap to the true model on each (where one fast drive leaves an
  axle mass to its prior, a second speed determines it; try ``--adapt ...,mf,mr``).
- the robustness parts, road seed 1: ``noise``: 5 % noise at 30 and 50 km/h, and a GPS
  speed bias of +-1 % (the recording's speeds scaled, as a phone would report them; the
  truth is compared on the estimate's own distance grid, so the bias's 1 % stretch of
  the distance counts as error); ``nominal``: a nominal off by +-30 % (every adapted
  parameter of ``table6`` or ``table3`` scaled by 1.3 or 0.7); ``conditions``: a speed
  profile (30-50 km/h), road classes B and D (at class C's sensor noise in physical
  units, see :class:`Drive`), two and three drives of one road at different speeds
  combined. Each is validated on another road (seed ``s + 10``) of the same class at
  the fit's speeds, 10 % noise, constant speed, no bias.

Timing: the self-calibration's wall time per fit on this machine (shared, so only
indicative: the CPU time is kept too); ``--quick`` runs one fit at 50 km/h on a 400 m
road, capped at :data:`QUICK_EVALUATIONS` evaluations (a smoke test, not a result).
"""

from __future__ import annotations

import argparse
import functools
import json
import math
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from hcobs.pipeline.estimate import estimate_profile
from hcobs.pipeline.options import EstimateOptions
from hcobs.recordings.recording import Recording
from hcobs.roads.accuracy import compare_profiles
from hcobs.roads.iso8608 import generate_iso8608
from hcobs.roads.profile import Profile
from hcobs.simulation.drive import simulate_drive
from hcobs.simulation.speed import SpeedProfile
from hcobs.vehicles import preset
from hcobs.vehicles.base import VehicleModel

__all__ = ["PARTS", "Drive", "iri_errors", "main", "run_case", "scaled_nominal"]

#: The true car, the nominal model and the phone of Case 2.
TRUE_CAR, NOMINAL = "table3", "table6"
LOCATION_M = 2.0
#: Road length and sample spacing, m.
LENGTH_M, QUICK_LENGTH_M, DX_M = 1000.0, 400.0, 0.05
#: ``--quick``'s cap of criterion evaluations (a smoke test of the pipeline, not a result).
QUICK_EVALUATIONS = 40
#: The profiles whose IRI error is measured.
SIDES = ("front", "rear", "track")
#: The drives of a case: the fitted ones and the validation ones.
ROLES = ("fit", "validation")
#: The speed profile of the robustness case: a knot every 10 s, each within +-25 % of the mean.
SPEED_KNOT_S, SPEED_WANDER = 10.0, 0.25
#: Targets of the issue's "What must be shown" lines, IRI error in %.
TARGET_PERCENT = {"front": 3.0, "rear": 3.0, "track": 2.5}
TRUTH_TARGET_PERCENT = 2.0
HIGH_SPEED_MARGIN_POINTS = 1.0
#: How the fits choose each drive's band (``self_calibrate``'s ``band``; ``--band``).
BAND = "speed"
#: How the fits compare front and rear (``self_calibrate``'s ``criterion``; ``--criterion``):
#: None, its default.
CRITERION: str | None = None
#: The parameters the fits adapt (``self_calibrate``'s ``adapt``; ``--adapt``): None, its
#: default.
ADAPT: str | None = None
#: "A 1000 m drive in well under a minute": the longest single-drive fit must stay below.
FIT_SECONDS_TARGET = 60.0


@dataclass(frozen=True)
class Drive:
    """One simulated drive of Case 2 (the true car), by what differs from the standard one.

    Attributes
    ----------
    speed_kmh : float
        Constant speed, km/h (the mean of the speed profile where ``varying``).
    road_seed : int
        Seed of the ISO 8608 road; the sensor noise's seed is ``1000 road_seed + speed_kmh``.
    road_class : str
    noise_percent : float
        Eq. 55 level on acc and gyro (also what the estimate is told).
    gps_bias : float
        Relative bias of the recorded GPS speeds (0.01: the phone reports 1 % too fast).
    varying : bool
        A speed profile (:data:`SPEED_KNOT_S`, :data:`SPEED_WANDER`) instead of a constant.
    noise_floor : bool
        The sensor noise in physical units instead of ``noise_percent``: the standard
        deviations that ``noise_percent`` gives on the class C road of the same seed
        and speed (what the estimate is then told). Relative noise on a road of another
        class would give the same relative errors (the estimate is linear and IRI
        homogeneous in the profile's scale); a fixed floor makes class B noisier and
        class D cleaner.
    """

    speed_kmh: float
    road_seed: int
    road_class: str = "C"
    noise_percent: float = 10.0
    gps_bias: float = 0.0
    varying: bool = False
    noise_floor: bool = False

    @property
    def label(self) -> str:
        """Short text: ``50 km/h road C1`` plus what is not standard."""
        text = f"{self.speed_kmh:g} km/h{' varying' if self.varying else ''}"
        text += f" road {self.road_class}{self.road_seed}"
        if self.noise_percent != 10.0:
            text += f" noise {self.noise_percent:g}%"
        if self.gps_bias:
            text += f" gps {100 * self.gps_bias:+g}%"
        return text + (" C floor" if self.noise_floor else "")

    def options(self) -> EstimateOptions:
        """What the estimate (and the self-calibration) is told about this drive."""
        floor: dict[str, Any] = _noise_floor(self) if self.noise_floor else {}
        return EstimateOptions(
            location_m=LOCATION_M,
            noise_percent=self.noise_percent,
            road_class=self.road_class,
            **floor,
        )


def _noise_floor(drive: Drive) -> dict[str, float]:
    """acc and gyro noise std of ``drive`` on the class C road of its seed (the fixed floor)."""
    reference = replace(drive, road_class="C", noise_floor=False)
    meta = _recording(reference, LENGTH_M).metadata
    return {
        "acc_noise_mps2": float(meta["acc_noise_std_mps2"]),
        "gyro_noise_radps": float(meta["gyro_noise_std_radps"]),
    }


@functools.lru_cache(maxsize=64)
def _road(road_class: str, seed: int, length_m: float) -> Profile:
    return generate_iso8608(length_m=length_m, dx_m=DX_M, road_class=road_class, seed=seed).profile


def _speed_profile(mean_mps: float, length_m: float, seed: int) -> SpeedProfile:
    """Knots every :data:`SPEED_KNOT_S`, speeds uniform within :data:`SPEED_WANDER` of the mean."""
    rng = np.random.default_rng(seed)
    slowest_mps = mean_mps * (1.0 - SPEED_WANDER)
    n = math.ceil(length_m / slowest_mps / SPEED_KNOT_S) + 2
    speed = mean_mps * rng.uniform(1.0 - SPEED_WANDER, 1.0 + SPEED_WANDER, n)
    return SpeedProfile(np.arange(n) * SPEED_KNOT_S, speed)


@functools.lru_cache(maxsize=64)
def _recording(drive: Drive, length_m: float) -> Recording:
    road = _road(drive.road_class, drive.road_seed, length_m)
    mean_mps = drive.speed_kmh / 3.6
    speed: dict[str, Any] = (
        {"speed_profile": _speed_profile(mean_mps, length_m, drive.road_seed)}
        if drive.varying
        else {"speed_mps": mean_mps}
    )
    noise: dict[str, Any] = (
        {"noise_percent": 0.0, **_noise_floor(drive)}
        if drive.noise_floor
        else {"noise_percent": drive.noise_percent}
    )
    sim = simulate_drive(
        preset(TRUE_CAR),
        road,
        location_m=LOCATION_M,
        seed=1000 * drive.road_seed + int(drive.speed_kmh),
        **speed,
        **noise,
    )
    recording = sim.recording
    if drive.gps_bias:
        recording = replace(recording, speed_mps=recording.speed_mps * (1.0 + drive.gps_bias))
    return recording


def iri_errors(drive: Drive, vehicle: VehicleModel, length_m: float) -> dict[str, float]:
    """IRI error (Eq. 60, %) of the front, rear and track profiles estimated with ``vehicle``.

    The estimate is :func:`hcobs.pipeline.estimate.estimate_profile` with the drive's
    options; the comparison is analysis/estimation_cases.py's (``compare_profiles``,
    its default IRI windows of 200 m every 10 m, the truth on the estimate's grid).
    """
    estimate = estimate_profile(_recording(drive, length_m), vehicle, drive.options())
    road = _road(drive.road_class, drive.road_seed, length_m)
    speed_mps = drive.speed_kmh / 3.6  # only the RMS band of compare_profiles uses it
    return {
        side: round(
            float(
                compare_profiles(
                    estimate.profile(side), road, speed_mps=speed_mps
                ).iri_error_percent
            ),
            3,
        )
        for side in SIDES
    }


def scaled_nominal(name: str, factor: float, adapt: Sequence[str]) -> VehicleModel:
    """The preset ``name`` with every parameter of ``adapt`` multiplied by ``factor``."""
    car = preset(name)
    changes = {key: getattr(car, key) * factor for key in adapt}
    # a name without "." (python-control refuses it in a system name)
    return car.replace(name=f"{name}x{round(100 * factor)}pct", **changes)


def _parameters(result, truth: VehicleModel) -> dict[str, dict]:
    """Each adapted parameter: truth, before, after, std and whether the truth is within 2 std."""
    rows = {}
    for name, fit in result.parameters.items():
        true = float(getattr(truth, name))
        std = None if fit.std is None else float(fit.std)
        noise_std = None if fit.noise_std is None else float(fit.noise_std)
        z = None if not std else (float(fit.after) - true) / std
        z_noise = None if not noise_std else (float(fit.after) - true) / noise_std
        rows[name] = {
            "truth": true,
            "before": float(fit.before),
            "after": float(fit.after),
            "std": std,
            "identifiable": bool(fit.identifiable),
            "before_error_percent": round(100 * (float(fit.before) / true - 1), 2),
            "after_error_percent": round(100 * (float(fit.after) / true - 1), 2),
            "z": None if z is None else round(z, 2),
            "within_2_std": None if z is None else abs(z) <= 2.0,
            "noise_std": noise_std,
            "z_noise": None if z_noise is None else round(z_noise, 2),
            "within_2_noise_std": None if z_noise is None else abs(z_noise) <= 2.0,
        }
    return rows


def _identifiability(result) -> dict[str, dict[str, float]]:
    """Each asked parameter's posterior relative std, %, from the Fisher information at the
    adapted car with every asked parameter free and its prior (``posterior``), the same
    without its own prior (``drives``: what the drives alone say), and the posterior's
    ratio to the prior's std (identifiable alone below 1/3; the test is on every direction,
    :func:`hcobs.pipeline.self_calibration.identifiable_parameters`)."""
    prior = np.asarray(result.prior_std, dtype=float)
    covariance = np.linalg.inv(result.fisher + np.diag(1.0 / prior**2))
    out = {}
    for i, name in enumerate(result.parameters):
        inverse_prior = 1.0 / prior**2
        inverse_prior[i] = 0.0  # this parameter's own prior left out
        without = np.linalg.inv(result.fisher + np.diag(inverse_prior))
        posterior = math.sqrt(covariance[i, i])
        out[name] = {
            "posterior_std_percent": round(100 * posterior, 2),
            "drives_std_percent": round(100 * math.sqrt(without[i, i]), 2),
            "ratio_to_prior": round(posterior / prior[i], 3),
        }
    return out


def _weakest_direction(result) -> float:
    """The drives' information along the weakest direction in prior units (the smallest
    eigenvalue of ``S I S``, ``S`` the prior's std): the asked set is identifiable at 8 and
    above (:func:`hcobs.pipeline.self_calibration.identifiable_parameters`)."""
    prior = np.asarray(result.prior_std, dtype=float)
    return round(float(np.linalg.eigvalsh(result.fisher * np.outer(prior, prior))[0]), 3)


def _errors_on(drive: Drive, cars: dict[str, VehicleModel], length_m: float) -> dict:
    row: dict = {"drive": drive.label, **asdict(drive)}
    row.update({label: iri_errors(drive, car, length_m) for label, car in cars.items()})
    return row


def run_case(
    label: str,
    fit_drives: Sequence[Drive],
    nominal: VehicleModel,
    validation: Sequence[Drive] = (),
    *,
    length_m: float = LENGTH_M,
    max_evaluations: int | None = None,
) -> dict:
    """Self-calibrate ``nominal`` on ``fit_drives`` and measure before / after / true errors.

    Returns a JSON-ready row: the errors on every fitted and validation drive, the
    adapted parameters against the truth (:func:`_parameters`), the criterion before and
    after, the Fisher information's eigenvalues (log-parameters) and the fit's time.
    """
    from hcobs.pipeline.self_calibration import self_calibrate

    recordings = [_recording(d, length_m) for d in fit_drives]
    _say(f"{label}: self-calibrating {nominal.name} on {', '.join(d.label for d in fit_drives)}")
    start, cpu_start = time.perf_counter(), time.process_time()
    result = self_calibrate(
        recordings if len(recordings) > 1 else recordings[0],
        nominal,
        location_m=LOCATION_M,
        options=fit_drives[0].options(),
        max_evaluations=max_evaluations,
        band=BAND,
        adapt=ADAPT,
        criterion=_criterion(),
    )
    seconds, cpu_seconds = time.perf_counter() - start, time.process_time() - cpu_start
    cars = {"before": nominal, "after": result.vehicle, "true": preset(TRUE_CAR)}
    row = {
        "case": label,
        "nominal": nominal.name,
        "fit": [_errors_on(d, cars, length_m) for d in fit_drives],
        "validation": [_errors_on(d, cars, length_m) for d in validation],
        "parameters": _parameters(result, cars["true"]),
        "criterion_before": float(result.criterion_before),
        "criterion_after": float(result.criterion_after),
        "bands_cycle_per_m": [list(d.band_cycle_per_m) for d in result.drives],
        "fisher_eigenvalues": [float(e) for e in np.linalg.eigvalsh(result.fisher)],
        "identifiability": _identifiability(result),
        "weakest_direction_information": _weakest_direction(result),
        "evaluations": int(result.evaluations),
        "seconds": round(seconds, 2),
        "cpu_seconds": round(cpu_seconds, 2),
        "seconds_per_km": round(seconds / (len(fit_drives) * length_m / 1000.0), 2),
    }
    _say(f"{label}: {seconds:.1f} s ({cpu_seconds:.1f} s CPU), {result.evaluations} evaluations")
    return row


def _say(text: str) -> None:
    print(f"[self_calibration_accuracy] {text}", file=sys.stderr, flush=True)


# ------------------------------------------------------------------------------- parts


def _main_part(seeds: Sequence[int], length_m: float) -> list[dict]:
    rows = []
    for speed in (30.0, 50.0):
        other = 80.0 - speed  # the other of 30 and 50 km/h
        for seed in seeds:
            validation = (Drive(speed, seed + 10), Drive(other, seed + 10))
            rows.append(
                run_case(
                    f"table6 {speed:g} km/h seed {seed}",
                    [Drive(speed, seed)],
                    preset(NOMINAL),
                    validation,
                    length_m=length_m,
                )
            )
    return rows


def _speeds_part(seeds: Sequence[int], length_m: float) -> list[dict]:
    return [
        run_case(
            f"table6 {speed:g} km/h seed {seed}",
            [Drive(speed, seed)],
            preset(NOMINAL),
            length_m=length_m,
        )
        for speed in (70.0, 100.0, 130.0)
        for seed in seeds
    ]


def _truth_part(seeds: Sequence[int], length_m: float) -> list[dict]:
    return [
        run_case(
            f"table3 {speed:g} km/h seed {seed}",
            [Drive(speed, seed)],
            preset(TRUE_CAR),
            [Drive(speed, seed + 10)],
            length_m=length_m,
        )
        for speed in (30.0, 50.0)
        for seed in seeds
    ]


def _combined_part(seeds: Sequence[int], length_m: float) -> list[dict]:
    """Two drives of one road at a low and a high speed, from table6: the remedy where one
    drive at 100-130 km/h leaves an axle mass to its prior (the gap on each fitted drive)."""
    return [
        run_case(
            f"table6 {low:g}+{high:g} km/h seed {seed}",
            [Drive(low, seed), Drive(high, seed)],
            preset(NOMINAL),
            length_m=length_m,
        )
        for low, high in COMBINED_SPEEDS_KMH
        for seed in seeds
    ]


#: The ``combined`` part's pairs of speeds, km/h.
COMBINED_SPEEDS_KMH = ((50.0, 70.0), (50.0, 100.0), (50.0, 130.0))


#: One robustness case: label, fitted drives, nominal, validation drives.
Case = tuple[str, list[Drive], VehicleModel, list[Drive]]


def _noise_cases(seed: int) -> list[Case]:
    """5 % noise at 30 and 50 km/h; a GPS speed bias of +-1 % at 50 km/h."""
    cases = [
        (f"noise 5 % {v:g} km/h", [Drive(v, seed, noise_percent=5.0)], preset(NOMINAL),
         [Drive(v, seed + 10)])
        for v in (30.0, 50.0)
    ]  # fmt: skip
    for bias in (0.01, -0.01):
        cases.append(
            (f"GPS bias {100 * bias:+g} %", [Drive(50.0, seed, gps_bias=bias)], preset(NOMINAL),
             [Drive(50.0, seed + 10)])
        )  # fmt: skip
    return cases


def _nominal_cases(seed: int) -> list[Case]:
    """Every adapted parameter of table6 or table3 scaled by 1.3 or 0.7; table6 with true masses."""
    from hcobs.pipeline.self_calibration import DEFAULT_ADAPT

    nominals = [
        scaled_nominal(name, f, DEFAULT_ADAPT) for name in (NOMINAL, TRUE_CAR) for f in (1.3, 0.7)
    ]
    # table6 with the true masses: what the fixed (wrong) masses do to the adapted values
    masses = {k: getattr(preset(TRUE_CAR), k) for k in ("mH", "mf", "mr")}
    nominals.append(preset(NOMINAL).replace(name=f"{NOMINAL}-true-masses", **masses))
    return [
        (f"nominal {nominal.name}", [Drive(50.0, seed)], nominal, [Drive(50.0, seed + 10)])
        for nominal in nominals
    ]


def _condition_cases(seed: int) -> list[Case]:
    """A speed profile; road classes B and D; two and three drives of one road combined."""
    cases: list[Case] = [
        ("speed profile 30-50 km/h", [Drive(40.0, seed, varying=True)], preset(NOMINAL),
         [Drive(40.0, seed + 10)])
    ]  # fmt: skip
    for road_class in ("B", "D"):
        fit, val = (Drive(50.0, s, road_class, noise_floor=True) for s in (seed, seed + 10))
        cases.append((f"class {road_class}, class C noise floor", [fit], preset(NOMINAL), [val]))
    for speeds in ((30.0, 50.0), (30.0, 50.0, 70.0)):
        cases.append(
            (f"{len(speeds)} drives {'+'.join(f'{v:g}' for v in speeds)} km/h",
             [Drive(v, seed) for v in speeds], preset(NOMINAL),
             [Drive(v, seed + 10) for v in speeds])
        )  # fmt: skip
    return cases


def _robust(make: Callable[[int], list[Case]]) -> Callable[[Sequence[int], float], list[dict]]:
    """A part that runs ``make(seed)``'s cases for each seed."""

    def part(seeds: Sequence[int], length_m: float) -> list[dict]:
        return [
            run_case(f"{label} seed {seed}", fit, nominal, validation, length_m=length_m)
            for seed in seeds
            for label, fit, nominal, validation in make(seed)
        ]

    return part


def _quick_part(seeds: Sequence[int], length_m: float) -> list[dict]:
    return [
        run_case(
            "table6 50 km/h seed 1 (quick)",
            [Drive(50.0, 1)],
            preset(NOMINAL),
            [Drive(30.0, 11)],
            length_m=length_m,
            max_evaluations=QUICK_EVALUATIONS,
        )
    ]


#: Each part: what it runs (seeds, road length) -> rows; and its default road seeds.
PARTS: dict[str, tuple[Callable[[Sequence[int], float], list[dict]], tuple[int, ...]]] = {
    "main": (_main_part, (1, 2, 3)),
    "speeds": (_speeds_part, (1, 2)),
    "truth": (_truth_part, (1, 2)),
    "combined": (_combined_part, (1, 2)),
    "noise": (_robust(_noise_cases), (1,)),
    "nominal": (_robust(_nominal_cases), (1,)),
    "conditions": (_robust(_condition_cases), (1,)),
}
#: The parts whose cases are robustness cases.
ROBUST_PARTS = ("noise", "nominal", "conditions")


# ----------------------------------------------------------------------- the summary


def _worst(rows: Sequence[dict], role: str, label: str = "after") -> dict[str, float]:
    """The largest error per side over the ``role`` drives (``fit`` or ``validation``) of rows."""
    drives = [d for row in rows for d in row[role]]
    return {side: max((d[label][side] for d in drives), default=math.nan) for side in SIDES}


def _within(errors: dict[str, float], targets: dict[str, float]) -> bool:
    return all(errors[side] <= targets[side] for side in SIDES)


def _high_speed_gap(rows: Sequence[dict]) -> dict[str, dict[str, float]]:
    """The largest (after - true) per side over the fitted drives, and the largest |after - true|.

    In IRI-error points. The target is read as "not worse than the true model by more
    than a point" (the signed gap); the absolute gap is kept to show where the adapted
    car does better than the true one (a compensation, not an accuracy).
    """
    drives = [d for row in rows for d in row["fit"]]
    gaps = {s: [d["after"][s] - d["true"][s] for d in drives] for s in SIDES}
    return {
        "largest_gap_points": {s: round(max(gaps[s]), 3) for s in SIDES},
        "largest_abs_gap_points": {s: round(max(map(abs, gaps[s])), 3) for s in SIDES},
    }


def _parameter_coverage(rows: Sequence[dict]) -> dict:
    """How often the truth lies within 2 reported std, per parameter, over the rows."""
    names = sorted({name for row in rows for name in row["parameters"]})
    out = {}
    for name in names:
        fits = [row["parameters"][name] for row in rows if name in row["parameters"]]
        judged = [f for f in fits if f["within_2_std"] is not None]
        out[name] = {
            "within_2_std": sum(bool(f["within_2_std"]) for f in judged),
            "judged": len(judged),
            "not_identifiable": sum(not f["identifiable"] for f in fits),
            "largest_abs_z": max((abs(f["z"]) for f in judged), default=None),
            "within_2_noise_std": sum(bool(f.get("within_2_noise_std")) for f in judged),
        }
    return out


def _target_line(text: str, rows: Sequence[dict], role: str, targets: dict) -> dict:
    """One "IRI error within the targets" line over the ``role`` drives of ``rows``."""
    worst = _worst(rows, role)
    return {
        "line": f"{text}, {role} drives",
        "worst_after": worst,
        "worst_before": _worst(rows, role, "before"),
        "worst_true": _worst(rows, role, "true"),
        "met": _within(worst, targets),
    }


def _truth_pairs(rows: Sequence[dict]) -> dict:
    """From the truth itself, per fitted drive: the true model's own error against the
    error after self-calibration. Where the true model alone exceeds
    :data:`TRUTH_TARGET_PERCENT` the 2 % line cannot be met by any fit; what can be judged
    is "not worse": after <= max(2 %, the true model's error) on every side."""
    pairs = []
    for row in rows:
        for d in row["fit"]:
            bar = {s: max(TRUTH_TARGET_PERCENT, d["true"][s]) for s in SIDES}
            pairs.append(
                {
                    "case": row["case"],
                    "true": _errors_text(d["true"]),
                    "after": _errors_text(d["after"]),
                    "true_within_2_percent": all(
                        d["true"][s] <= TRUTH_TARGET_PERCENT for s in SIDES
                    ),
                    "not_worse": _within(d["after"], bar),
                }
            )
    return {"per_drive": pairs, "met": all(p["not_worse"] for p in pairs)}


def acceptance(parts: dict[str, list[dict]]) -> list[dict]:
    """The issue's "What must be shown" lines, each with the measured figures and met or not."""
    lines = []
    if parts.get("main"):
        text = "30-50 km/h from table6: front, rear <= 3 %, track <= 2.5 %"
        lines += [_target_line(text, parts["main"], r, TARGET_PERCENT) for r in ROLES]
        lines.append(
            {
                "line": "adapted parameters: truth within 2 reported std (main fits)",
                "coverage": _parameter_coverage(parts["main"]),
                "met": None,
            }
        )
    if parts.get("speeds"):
        gap = _high_speed_gap(parts["speeds"])
        worse = gap["largest_gap_points"]
        lines.append(
            {
                "line": "70-130 km/h: after within 1 point of the true model's error, same drive",
                **gap,
                "met": all(g <= HIGH_SPEED_MARGIN_POINTS for g in worse.values()),
            }
        )
    if parts.get("truth"):
        text, uniform = (
            "from table3 (the truth): <= 2 %",
            dict.fromkeys(SIDES, TRUTH_TARGET_PERCENT),
        )
        lines += [_target_line(text, parts["truth"], r, uniform) for r in ROLES]
        lines.append(
            {
                "line": "from table3: per fitted drive, the true model's own error and after "
                "(not worse: after <= max(2 %, true))",
                **_truth_pairs(parts["truth"]),
            }
        )
    if parts.get("combined"):
        gap = _high_speed_gap(parts["combined"])
        lines.append(
            {
                "line": "two speeds combined: after within 1 point of the true model's error "
                "on every fitted drive",
                **gap,
                "met": all(
                    g <= HIGH_SPEED_MARGIN_POINTS for g in gap["largest_gap_points"].values()
                ),
            }
        )
    for row in (row for part in ROBUST_PARTS for row in parts.get(part, [])):
        text = f"robustness, {row['case']}: front, rear <= 3 %, track <= 2.5 %"
        lines += [_target_line(text, [row], r, TARGET_PERCENT) for r in ROLES]
    single = [row for rows in parts.values() for row in rows if len(row["fit"]) == 1]
    if single:
        cpu = [row["cpu_seconds"] for row in single]
        lines.append(
            {
                "line": "one 1000 m drive self-calibrated well under a minute (CPU time: "
                "the machine is shared, its wall time only indicative)",
                "fits": len(single),
                "median_cpu_seconds": float(np.median(cpu)),
                "largest_cpu_seconds": max(cpu),
                "median_wall_seconds": float(np.median([row["seconds"] for row in single])),
                "met": max(cpu) < FIT_SECONDS_TARGET,
            }
        )
    return lines


def _errors_text(errors: dict[str, float]) -> str:
    return "/".join(f"{errors[s]:.2f}" for s in SIDES)


def print_rows(part: str, rows: Sequence[dict]) -> None:
    """The IRI errors of a part (front/rear/track, %), one line per drive, then the parameters."""
    print(f"\n== {part}: IRI error front/rear/track, %")
    print(f"{'case':<38}{'drive':<28}{'role':<5}{'before':>19}{'after':>19}{'true':>19}{'s':>7}")
    for row in rows:
        for role, drives in (("fit", row["fit"]), ("val", row["validation"])):
            for d in drives:
                seconds = f"{row['seconds']:7.1f}" if role == "fit" and d is row["fit"][0] else ""
                print(
                    f"{row['case']:<38}{d['drive']:<28}{role:<5}{_errors_text(d['before']):>19}"
                    f"{_errors_text(d['after']):>19}{_errors_text(d['true']):>19}{seconds}"
                )
    names = list(rows[0]["parameters"]) if rows else []
    print(f"-- {part}: adapted parameter, error against the truth % (z = error / reported std)")
    print(f"{'case':<38}" + "".join(f"{n:>15}" for n in names))
    for row in rows:
        cells = []
        for name in names:
            p = row["parameters"][name]
            z = "n.i." if p["z"] is None else f"{p['z']:+.1f}"
            cells.append(f"{p['after_error_percent']:+7.2f} ({z})")
        print(f"{row['case']:<38}" + "".join(f"{c:>15}" for c in cells))
    if rows and all("identifiability" in row for row in rows):
        print(f"-- {part}: posterior std, % (its ratio to the prior's), all asked parameters free")
        print(f"{'case':<38}" + "".join(f"{n:>15}" for n in names))
        for row in rows:
            ident = row["identifiability"]
            cells = [
                f"{ident[n]['posterior_std_percent']:5.2f} ({ident[n]['ratio_to_prior']:.2f})"
                for n in names
            ]
            weakest = row.get("weakest_direction_information")
            tail = "" if weakest is None else f"   weakest direction {weakest:.2f} (8 needed)"
            print(f"{row['case']:<38}" + "".join(f"{c:>15}" for c in cells) + tail)


def print_acceptance(lines: Sequence[dict]) -> None:
    print("\n== acceptance (issue #17)")
    for line in lines:
        met = {True: "MET", False: "NOT MET", None: "see figures"}[line["met"]]
        print(f"[{met}] {line['line']}")
        for key, value in line.items():
            if key in ("line", "met"):
                continue
            sides = isinstance(value, dict) and set(value) == set(SIDES)
            if key == "per_drive":
                for pair in value:
                    print(f"    {pair['case']:<28} true {pair['true']}  after {pair['after']}"
                          f"  {'not worse' if pair['not_worse'] else 'WORSE'}")  # fmt: skip
                continue
            print(f"    {key}: {_errors_text(value) if sides else json.dumps(value)}")


def _setup(length_m: float) -> dict:
    return {
        "true_car": TRUE_CAR, "nominal": NOMINAL, "location_m": LOCATION_M,
        "road_length_m": length_m, "dx_m": DX_M, "noise_seed": "1000 road_seed + speed_kmh",
        "iri_error": "compare_profiles: Eq. 60 over windows of 200 m every 10 m",
        "targets_percent": TARGET_PERCENT, "truth_target_percent": TRUTH_TARGET_PERCENT,
        "band": BAND, "adapt": ADAPT, "criterion": _criterion(),
    }  # fmt: skip


def _criterion() -> str:
    """The criterion the fits use (``--criterion``, else self_calibrate's default)."""
    from hcobs.pipeline.self_calibration import DEFAULT_CRITERION

    return DEFAULT_CRITERION if CRITERION is None else CRITERION


def summarise(out: Path, parts: Sequence[str]) -> dict:
    """Read ``out/<part>.json`` of each part present, print them and the acceptance; write all."""
    found = {
        p: json.loads((out / f"{p}.json").read_text())
        for p in parts
        if (out / f"{p}.json").exists()
    }
    rows = {p: data["rows"] for p, data in found.items()}
    for part, part_rows in rows.items():
        print_rows(part, part_rows)
    lines = acceptance(rows)
    print_acceptance(lines)
    setup = next(iter(found.values()))["setup"] if found else {}
    summary = {"setup": setup, "parts": rows, "acceptance": lines}
    (out / "self_calibration_accuracy.json").write_text(json.dumps(summary, indent=1))
    print(f"\nsummary in {out / 'self_calibration_accuracy.json'}")
    return summary


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--output", default="analysis/out/self_calibration")
    parser.add_argument(
        "--part", default="all", choices=["all", "summary", *PARTS], help="run one part"
    )
    parser.add_argument("--seeds", help="road seeds, e.g. 1,2,3 (default: each part's own)")
    parser.add_argument("--quick", action="store_true", help="one capped fit on a 400 m road")
    parser.add_argument(
        "--band", default=BAND, choices=["noise", "speed"], help="how a drive's band is chosen"
    )
    parser.add_argument("--adapt", help="parameters to adapt, e.g. cf,cr,kf,kr,ktf,ktr,Iz,Lf,mf,mr")
    parser.add_argument(
        "--criterion",
        choices=["cross-relation", "difference"],
        help="how front and rear are compared (default: self_calibrate's)",
    )
    args = parser.parse_args(argv)
    globals()["BAND"], globals()["ADAPT"] = args.band, args.adapt
    globals()["CRITERION"] = args.criterion
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    length_m = QUICK_LENGTH_M if args.quick else LENGTH_M
    todo: dict = {"quick": (_quick_part, (1,))}
    if not args.quick:
        todo = {p: PARTS[p] for p in (PARTS if args.part == "all" else [args.part]) if p in PARTS}
    for part, (run, default_seeds) in todo.items():
        seeds = tuple(int(s) for s in args.seeds.split(",")) if args.seeds else default_seeds
        start = time.perf_counter()
        rows = run(seeds, length_m)
        data = {"setup": _setup(length_m), "seeds": list(seeds), "rows": rows,
                "seconds": round(time.perf_counter() - start, 1)}  # fmt: skip
        (out / f"{part}.json").write_text(json.dumps(data, indent=1))
        _say(f"part {part}: {data['seconds']} s, written to {out / f'{part}.json'}")
    return summarise(out, ["quick"] if args.quick else list(PARTS))


if __name__ == "__main__":
    main()
