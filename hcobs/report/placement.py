"""Sensor placement: which K channels, or which phone locations, estimate the profile best.

The objective is the stationary smoothed variance of the profile under the tyres,
``J = σ²(front) + σ²(rear)`` (``σ²(track)`` for a one-tyre model), averaged over the
speeds: exactly the ``smoother_<tyre>_std_m`` squared of
:func:`hcobs.report.design.estimation_accuracy` (the same discrete model, sensor-noise
covariance ``R``, ISO 8608 process covariance and :func:`hcobs.estimation.kalman.steady_state`).
A set must make the augmented model observable (:func:`hcobs.lti.observability`, the
exact test of ``hcobs design``): an unobservable set is infeasible, whatever a Riccati
solver returns for it.

Search
------
Where the number of K-subsets is at most :data:`EXHAUSTIVE_LIMIT` every one is
evaluated (the model, ``R`` and the process covariances are built once for all the
candidates; a subset takes rows of them). Beyond that, a convex relaxation gives
weights ``z`` in ``[0, 1]`` (sum ``K``) and a lower bound on ``J``; the ``K`` largest
weights are rounded to a set, and a local exchange (swap one chosen for one left-out
channel while it helps, unobservable sets ranked below observable ones by rank) finishes.

The relaxation
--------------
With ``A`` invertible (true after discretisation), the stationary smoothed information
is ``Yf + Yb - M`` (two-filter form), with ``M = Σ z_i c_iᵀ c_i / r_i`` the channels'
information, ``Yf`` the forward filter's (updated) information and ``Yb`` the backward
likelihood's; each is the largest solution of ``Y ⪯ f(Y)``, ``f`` the information
Riccati map, a linear matrix inequality in ``(Y, z)`` by a Schur complement. The
relaxation minimises ``Σ e_tᵀ (Yf + Yb - M)⁻¹ e_t`` over the tyres' profile states: at
integer ``z`` of an observable set its value is that set's ``J``, so its minimum is a
lower bound on the optimum. On the half-car it is weak: fractions of channels that are
each unobservable combine into an information matrix no integer set has, so the bound
can sit orders of magnitude below the optimum, and the certified gap is reported as it is.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import warnings

import numpy as np

from hcobs._validation import InputError, check_positive
from hcobs.constants import (
    DEFAULT_DT_S,
    DEFAULT_LOCATION_M,
    DEFAULT_SPEEDS_KMH,
    HIGHPASS_CUTOFF_HZ,
)
from hcobs.models.sensors import TYPICAL_NOISE_STD, Channel, SensorSet, parse_sensors
from hcobs.report.design import _accuracy_model, _accuracy_process_covariance, _analyse
from hcobs.vehicles.base import VehicleModel

__all__ = [
    "BODY_OVERHANG_M",
    "EXHAUSTIVE_LIMIT",
    "PHONE_CHANNELS",
    "parse_locations",
    "place_phones",
    "place_sensors",
    "placement_objective",
    "render_placement",
]

#: Largest number of K-subsets searched exhaustively (``method="auto"``). On the 12-state
#: half-car an observability test takes ~25 ms and a stationary smoother ~10 ms per speed
#: (``analysis/placement_timing.py``, quiet machine), and most tests are inferred by
#: inclusion, so the limit is about a minute at one speed.
EXHAUSTIVE_LIMIT = 2000

#: How far the body reaches ahead of the front axle and behind the rear one, m (a
#: passenger car's overhangs are about 0.8–1.1 m): candidate locations must lie within.
BODY_OVERHANG_M = 1.0

#: The channels of one phone: the pitch ones (``gyro``, ``angle``) are one channel of
#: the rigid body however many phones there are, so a set of phones holds them once.
PHONE_CHANNELS = ("acc", "gyro", "disp", "angle")

#: Clarabel's relative gap tolerances for the relaxation, tried in turn until its status
#: is "optimal": its LMIs are tight at the optimum and the default 1e-8 stalls at ~3e-7.
#: The bound is the primal value less the gap allowed.
_GAP_TOLERANCES = (1e-6, 1e-5, 1e-4)

#: How many sets the ranking lists.
_RANKING = 10


@dataclasses.dataclass(frozen=True)
class _Unit:
    """One candidate: a channel, or a phone (its located channels), as rows of the full set."""

    label: str
    rows: tuple[int, ...]


class _Problem:
    """The model of all the candidates once; a subset of units takes its rows."""

    def __init__(self, vehicle, channels, units, fixed_rows, speeds_kmh, options):
        self.vehicle, self.units, self.fixed_rows = vehicle, tuple(units), tuple(fixed_rows)
        self.channels = tuple(channels)
        self.dt_s = options["dt_s"]
        model, self.A, self.C, self.R = _accuracy_model(
            vehicle,
            SensorSet(self.channels),
            acc_noise_mps2=options["acc_noise_mps2"],
            gyro_noise_radps=options["gyro_noise_radps"],
            dt_s=self.dt_s,
            highpass_hz=options["highpass_hz"],
        )
        self.profile_rows = [model.find_state(y) for y in vehicle.road_inputs]
        self.Qs = [
            _accuracy_process_covariance(
                model, vehicle, v / 3.6, dt_s=self.dt_s, road_class=options["road_class"]
            )
            for v in speeds_kmh
        ]
        self._ranks: dict[tuple[int, ...], int] = {}  # by the observability test
        self._verdicts: dict[tuple[int, ...], bool] = {}  # tested or inferred
        self._cores: list[frozenset[int]] = []  # observable: so is every superset
        self._hulls: list[frozenset[int]] = []  # unobservable: so is every subset
        self._objectives: dict[tuple[int, ...], float] = {}

    @property
    def n_states(self) -> int:
        return self.A.shape[0]

    @property
    def n_tests(self) -> int:
        """How many times the observability test ran."""
        return len(self._ranks)

    def rows(self, subset) -> list[int]:
        """The channel rows of a subset of units (with the fixed rows), in candidate order."""
        return sorted({*self.fixed_rows, *(r for u in subset for r in self.units[u].rows)})

    def sensors(self, subset) -> list[str]:
        return [self.channels[r].label for r in self.rows(subset)]

    def labels(self) -> list[str]:
        return [unit.label for unit in self.units]

    def evaluated(self, k: int) -> tuple[list[tuple[float, tuple[int, ...]]], int, int]:
        """The observable K-subsets judged so far with their J, best first; how many judged."""
        judged = [key for key in self._verdicts if len(key) == k]
        scored = sorted((self.objective(key), key) for key in judged if self._verdicts[key])
        return scored, len(judged), len(scored)

    def rank(self, subset) -> int:
        """Dimension of the observable subspace of the subset (the exact test of design)."""
        key = tuple(sorted(subset))
        if key not in self._ranks:
            chosen = [self.channels[r] for r in self.rows(key)]
            self._ranks[key] = _analyse(self.vehicle, chosen, None, 1e-8).rank
            self._verdicts[key] = self._ranks[key] == self.n_states
        return self._ranks[key]

    def observable(self, subset) -> bool:
        """Whether the subset makes the model observable, tested or inferred by inclusion.

        Rows added to an observable set keep it observable, rows taken from an
        unobservable one keep it unobservable (its unobservable subspace can only grow).
        A tested set is therefore shrunk to an observable core, or grown to an
        unobservable hull, and the subsets within one are judged without a test.
        """
        key = tuple(sorted(subset))
        if key in self._verdicts:
            return self._verdicts[key]
        members = frozenset(key)
        if any(core <= members for core in self._cores):
            verdict = True
        elif any(members <= hull for hull in self._hulls):
            verdict = False
        else:
            verdict = self.rank(key) == self.n_states
            (self._cores if verdict else self._hulls).append(self._extreme(members, verdict))
        self._verdicts[key] = verdict
        return verdict

    def _extreme(self, members: frozenset[int], observable: bool) -> frozenset[int]:
        """A minimal observable subset of ``members``, or a maximal unobservable superset."""
        if observable:
            for unit in sorted(members):
                smaller = members - {unit}
                if smaller and self.rank(smaller) == self.n_states:
                    members = smaller
            return members
        for unit in range(len(self.units)):
            larger = members | {unit}
            if unit not in members and self.rank(larger) < self.n_states:
                members = larger
        return members

    def objective(self, subset) -> float:
        """J of an observable subset, m²: mean over the speeds of Σ smoothed profile σ²."""
        from hcobs.estimation.kalman import steady_state

        key = tuple(sorted(subset))
        if key not in self._objectives:
            rows = self.rows(key)
            C, R = self.C[rows], self.R[np.ix_(rows, rows)]
            total = 0.0
            for Q in self.Qs:
                cov = steady_state(self.A, C, Q, R).smoothed_covariance
                total += sum(float(cov[s, s]) for s in self.profile_rows)
            self._objectives[key] = total / len(self.Qs)
        return self._objectives[key]

    def score(self, subset) -> tuple[int, float]:
        """(unobservable dimension, J): observable sets first, then by J (inf if unobservable)."""
        if self.observable(subset):
            return 0, self.objective(subset)
        return self.n_states - self.rank(subset), math.inf


def _options(speeds_kmh, road_class, acc_noise_mps2, gyro_noise_radps, dt_s, highpass_hz):
    speeds = [check_positive("speed (km/h)", v) for v in speeds_kmh]
    if not speeds:
        raise InputError("speeds_kmh must hold at least one speed, got none")
    options = {
        "road_class": road_class,
        "acc_noise_mps2": TYPICAL_NOISE_STD["acc"] if acc_noise_mps2 is None else acc_noise_mps2,
        "gyro_noise_radps": (
            TYPICAL_NOISE_STD["gyro"] if gyro_noise_radps is None else gyro_noise_radps
        ),
        "dt_s": check_positive("dt (s)", dt_s),
        "highpass_hz": highpass_hz,
    }
    return speeds, options


def _check_on_body(vehicle: VehicleModel, location_m: float | None, what: str) -> None:
    """A location within the body (:data:`BODY_OVERHANG_M` beyond each axle), else InputError."""
    if location_m is None:
        return
    low, high = -BODY_OVERHANG_M, vehicle.wheelbase_m + BODY_OVERHANG_M
    if not low <= location_m <= high:
        raise InputError(
            f"{what} must lie on the body, {low:g} to {high:g} m behind the front axle "
            f"({BODY_OVERHANG_M:g} m beyond each axle), got {location_m:g} m"
        )


def _check_count(name: str, count, available: int, what: str) -> int:
    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 1:
        raise InputError(f"{name} must be a whole number >= 1, got {count!r}")
    if count > available:
        raise InputError(f"{name} must be at most the {available} {what}, got {count}")
    return int(count)


def placement_objective(
    vehicle: VehicleModel,
    sensors,
    *,
    location_m: float = DEFAULT_LOCATION_M,
    speeds_kmh=DEFAULT_SPEEDS_KMH,
    road_class: str = "C",
    acc_noise_mps2: float | None = None,
    gyro_noise_radps: float | None = None,
    dt_s: float = DEFAULT_DT_S,
    highpass_hz: float = HIGHPASS_CUTOFF_HZ,
) -> float:
    """The placement objective ``J`` of one sensor set, m² (InputError if unobservable).

    The mean over ``speeds_kmh`` of the stationary smoothed variance of the profile
    summed over the tyres: the ``smoother_<tyre>_std_m`` of
    :func:`hcobs.report.design.estimation_accuracy`, squared and summed.

    Examples
    --------
    >>> from hcobs.vehicles import preset
    >>> j = placement_objective(preset("table3"), "acc,gyro,disp,angle", speeds_kmh=[30])
    >>> f"{j:.3e}"
    '7.087e-07'
    """
    sensor_set = parse_sensors(sensors, location_m=location_m, vehicle=vehicle)
    speeds, options = _options(
        speeds_kmh, road_class, acc_noise_mps2, gyro_noise_radps, dt_s, highpass_hz
    )
    units = [_Unit(c.label, (i,)) for i, c in enumerate(sensor_set)]
    problem = _Problem(vehicle, sensor_set.channels, units, (), speeds, options)
    every = tuple(range(len(units)))
    if not problem.observable(every):
        raise InputError(f"sensors {sensor_set.to_text()} do not make the profile observable")
    return problem.objective(every)


def _exhaustive(problem: _Problem, k: int) -> None:
    """Evaluate every K-subset: the rank of each, J of the observable ones (kept by ``problem``)."""
    for subset in itertools.combinations(range(len(problem.units)), k):
        if problem.observable(subset):
            problem.objective(subset)


def _information(C_scaled: np.ndarray, R: np.ndarray, rows) -> np.ndarray:
    """Σ cᵀ c / r over the given rows (R diagonal): their information about the state."""
    rows = list(rows)
    if not rows:
        return np.zeros((C_scaled.shape[1], C_scaled.shape[1]))
    c = C_scaled[rows]
    return c.T @ (c / np.diag(R)[rows, None])


def _symmetric_psd(cp, blocks):
    """The constraint ``[[...]] ⪰ 0`` of a block matrix that is symmetric by construction."""
    matrix = cp.bmat(blocks)
    return 0.5 * (matrix + matrix.T) >> 0


def _speed_term(cp, problem: _Problem, Q: np.ndarray, z, constraints: list):
    """One speed's smoothed profile variance as a convex function of the weights ``z``, m².

    States are scaled by the smoothed standard deviations of the set of every candidate
    (conditioning); ``Q = G diag(q) Gᵀ`` on its range.
    """
    from hcobs.estimation.kalman import steady_state

    every = problem.rows(range(len(problem.units)))
    solution = steady_state(problem.A, problem.C[every], Q, problem.R[np.ix_(every, every)])
    d = np.sqrt(np.diag(solution.smoothed_covariance))
    A = problem.A * d[None, :] / d[:, None]
    C = problem.C * d[None, :]
    q, U = np.linalg.eigh(Q / np.outer(d, d))
    keep = q > 1e-12 * q.max()
    G, q_inverse = U[:, keep], np.diag(1.0 / q[keep])
    M = _information(C, problem.R, problem.fixed_rows) + sum(
        z[i] * _information(C, problem.R, unit.rows) for i, unit in enumerate(problem.units)
    )
    n = problem.n_states
    forward = cp.Variable((n, n), symmetric=True)  # filtered information
    backward = cp.Variable((n, n), symmetric=True)  # likelihood of the present and future
    for Y, F, H in ((forward, np.linalg.inv(A), np.linalg.solve(A, G)), (backward, A, G)):
        # Y ⪯ M + Fᵀ (Y − Y H (q⁻¹ + Hᵀ Y H)⁻¹ Hᵀ Y) F, by a Schur complement
        constraints.append(
            _symmetric_psd(
                cp, [[M + F.T @ Y @ F - Y, F.T @ Y @ H], [H.T @ Y @ F, q_inverse + H.T @ Y @ H]]
            )
        )
        constraints.append(Y >> 0)
    E = np.zeros((n, len(problem.profile_rows)))
    E[problem.profile_rows, range(len(problem.profile_rows))] = 1.0
    T = cp.Variable((E.shape[1], E.shape[1]), symmetric=True)
    constraints.append(_symmetric_psd(cp, [[forward + backward - M, E], [E.T, T]]))
    variances = d[problem.profile_rows] ** 2  # of every candidate: J ≥ their sum
    return cp.sum(cp.multiply(cp.diag(T), variances / variances.sum())), variances.sum()


def _relaxation(problem: _Problem, k: int) -> dict:
    """The convex relaxation: weights in [0, 1] summing to K, and its lower bound on J (m²)."""
    import cvxpy as cp

    m = len(problem.units)
    z = cp.Variable(m)
    constraints = [z >= 0, z <= 1, cp.sum(z) == k]
    terms, scales = zip(*(_speed_term(cp, problem, Q, z, constraints) for Q in problem.Qs))
    # Each speed's term is relative to the J of every candidate (>= 1 at an integer z):
    # the objective is of order 1, far above the solver's absolute tolerances.
    objective = sum(term * (scale / sum(scales)) for term, scale in zip(terms, scales))
    relaxed = cp.Problem(cp.Minimize(objective), constraints)
    for gap_rel in _GAP_TOLERANCES:
        with warnings.catch_warnings():
            # "Solution may be inaccurate": the status says so, and a looser gap is tried
            warnings.simplefilter("ignore", UserWarning)
            relaxed.solve(solver="CLARABEL", tol_gap_rel=gap_rel, tol_gap_abs=1e-9, tol_feas=1e-7)
        if relaxed.status == "optimal":
            break
    optimal = relaxed.status == "optimal"
    # The primal value less the duality gap the solver allows: at most the dual value,
    # a lower bound on the relaxation's optimum (up to the dual residual, < tol_feas).
    value = float(relaxed.value) if optimal else math.nan
    slack = 1e-9 + gap_rel * abs(value)
    return {
        "status": relaxed.status,
        "tol_gap_rel": gap_rel,
        "bound_m2": (value - slack) * sum(scales) / len(scales) if optimal else None,
        "weights": np.clip(np.asarray(z.value, dtype=float), 0.0, 1.0) if optimal else None,
    }


def _swap_search(problem: _Problem, start: tuple[int, ...]) -> tuple[int, ...]:
    """Local exchange from ``start``: the best single swap while it improves the score."""
    m = len(problem.units)
    current, best = tuple(sorted(start)), problem.score(start)
    while True:
        neighbours = [
            tuple(sorted((set(current) - {out}) | {into}))
            for out in current
            for into in range(m)
            if into not in current
        ]
        if not neighbours:
            return current
        candidate = min(neighbours, key=problem.score)
        if problem.score(candidate) >= best:
            return current
        current, best = candidate, problem.score(candidate)


def _ranking(problem: _Problem, scored) -> list[dict]:
    return [
        {"sensors": problem.sensors(subset), "objective_m2": objective}
        for objective, subset in scored[:_RANKING]
    ]


def _relaxed_search(problem: _Problem, k: int) -> dict:
    """Relaxation, rounding to the K largest weights, then swap search; the relaxation's data."""
    relaxation = _relaxation(problem, k)
    weights = relaxation["weights"]
    start = np.argsort(-weights, kind="stable")[:k] if weights is not None else np.arange(k)
    _swap_search(problem, tuple(int(i) for i in start))
    return {
        "status": relaxation["status"],
        "tol_gap_rel": relaxation["tol_gap_rel"],
        "bound_m2": relaxation["bound_m2"],
        "weights": None if weights is None else dict(zip(problem.labels(), weights.tolist())),
        "rounded": [problem.units[i].label for i in sorted(start)],
    }


def _search(problem: _Problem, k: int, method: str, exhaustive_limit: int) -> dict:
    """The best observable K-subset of units, by enumeration or relaxation + swap search."""
    if method not in ("auto", "exhaustive", "relaxation"):
        raise InputError(f"method must be auto, exhaustive or relaxation, got {method!r}")
    m = len(problem.units)
    n_subsets = math.comb(m, k)
    if problem.rank(tuple(range(m))) < problem.n_states:  # tested alone: no core or hull
        raise InputError(
            f"no set of the candidates makes the profile observable (not even all {m} together)"
        )
    exhaustive = method == "exhaustive" or (method == "auto" and n_subsets <= exhaustive_limit)
    relaxation = None
    if exhaustive:
        _exhaustive(problem, k)
    else:
        relaxation = _relaxed_search(problem, k)
    scored, n_evaluated, n_observable = problem.evaluated(k)
    if not scored:
        how = "none of" if exhaustive else "the relaxation and swap search found none of"
        raise InputError(
            f"{how} the {n_subsets} sets of {k} among the candidates makes the profile observable"
        )
    objective, best = scored[0]
    # The enumeration certifies the optimum: there the bound is J itself.
    bound = objective if relaxation is None else relaxation["bound_m2"]
    return {
        "chosen": problem.sensors(best),
        "objective_m2": objective,
        "bound_m2": bound,
        "gap_m2": None if bound is None else objective - bound,
        "relative_gap": None if bound is None else (objective - bound) / objective,
        "method": "exhaustive" if exhaustive else "relaxation+swap",
        "exhaustive": exhaustive,
        "n_subsets": n_subsets,
        "n_evaluated": n_evaluated,
        "n_observable": n_observable,
        "n_observability_tests": problem.n_tests,
        "exhaustive_limit": exhaustive_limit,
        "relaxation": relaxation,
        "ranking": _ranking(problem, scored),
        "_best": best,
    }


def place_sensors(
    vehicle: VehicleModel,
    k: int,
    candidates,
    *,
    location_m: float = DEFAULT_LOCATION_M,
    speeds_kmh=DEFAULT_SPEEDS_KMH,
    road_class: str = "C",
    acc_noise_mps2: float | None = None,
    gyro_noise_radps: float | None = None,
    method: str = "auto",
    exhaustive_limit: int = EXHAUSTIVE_LIMIT,
    dt_s: float = DEFAULT_DT_S,
    highpass_hz: float = HIGHPASS_CUTOFF_HZ,
) -> dict:
    """The K candidate channels that minimise the smoothed profile variance ``J``.

    Parameters
    ----------
    vehicle : VehicleModel
    k : int
        How many channels to choose (1 to the number of candidates).
    candidates : str or iterable
        Channels as :func:`hcobs.models.sensors.parse_sensors` reads them, e.g.
        ``"acc@0.4,acc@1.8,gyro,disp@2.6,angle"``; a located channel must lie on the
        body (within :data:`BODY_OVERHANG_M` of the axles).
    location_m : float, keyword-only
        Location of the candidates given without one, m behind the front axle.
    speeds_kmh : sequence of float, keyword-only
        ``J`` is the mean over these speeds.
    road_class, acc_noise_mps2, gyro_noise_radps, dt_s, highpass_hz : keyword-only
        As for :func:`hcobs.report.design.estimation_accuracy`.
    method : {"auto", "exhaustive", "relaxation"}, keyword-only
        ``auto``: every K-subset when there are at most ``exhaustive_limit`` of them,
        otherwise the relaxation with rounding and swap search.

    Returns
    -------
    dict
        JSON-ready: ``chosen`` (channel labels, candidate order), ``objective_m2``
        (``J``), ``bound_m2`` (a lower bound on the optimum: ``J`` itself when
        exhaustive, the relaxation's value otherwise, None if its solver did not reach
        an optimal status), ``gap_m2`` and ``relative_gap`` (certified), ``method``,
        ``exhaustive``, ``n_subsets``, ``n_evaluated`` and ``n_observable`` (K-subsets),
        ``exhaustive_limit``, ``relaxation`` (None, or ``status``, ``bound_m2``,
        ``weights`` per candidate and the ``rounded`` set), ``ranking`` (the best
        evaluated sets, ``{"sensors", "objective_m2"}``), with the inputs ``vehicle``,
        ``k``, ``candidates``, ``speeds_kmh``, ``road_class``, ``noise_std``.

    Raises
    ------
    InputError
        Unknown or duplicate channel, a location off the body, ``k`` out of range, or
        no observable K-subset.

    Examples
    --------
    >>> from hcobs.vehicles import preset
    >>> result = place_sensors(preset("table3"), 2, "acc,gyro,disp,angle", speeds_kmh=[30])
    >>> result["chosen"], result["method"]
    (['disp@1.80', 'angle'], 'exhaustive')
    """
    sensor_set = parse_sensors(candidates, location_m=location_m, vehicle=vehicle)
    for channel in sensor_set:
        _check_on_body(vehicle, channel.location_m, f"candidate {channel.label}")
    k = _check_count("k (channels to place)", k, len(sensor_set), "candidates")
    speeds, options = _options(
        speeds_kmh, road_class, acc_noise_mps2, gyro_noise_radps, dt_s, highpass_hz
    )
    units = [_Unit(c.label, (i,)) for i, c in enumerate(sensor_set)]
    problem = _Problem(vehicle, sensor_set.channels, units, (), speeds, options)
    result = _search(problem, k, method, exhaustive_limit)
    result.pop("_best")
    return {
        **_inputs(vehicle, speeds, options),
        "k": k,
        "candidates": list(sensor_set.labels),
        **result,
    }


def _inputs(vehicle: VehicleModel, speeds, options) -> dict:
    return {
        "vehicle": vehicle.name,
        "speeds_kmh": [float(v) for v in speeds],
        "road_class": options["road_class"],
        "noise_std": {"acc": options["acc_noise_mps2"], "gyro": options["gyro_noise_radps"]},
    }


def parse_locations(text: str, option: str = "--locations") -> list[float]:
    """The locations of ``A:B:STEP``, m: ``A, A + STEP, ...`` up to ``B`` (included).

    Examples
    --------
    >>> parse_locations("0.4:1.2:0.4")
    [0.4, 0.8, 1.2]
    """
    parts = str(text).split(":")
    try:
        start, stop, step = (float(part) for part in parts)
    except ValueError:
        raise InputError(
            f"{option} must be A:B:STEP in metres (e.g. 0:2.8:0.2), got {text!r}"
        ) from None
    if not all(map(math.isfinite, (start, stop, step))) or step < 0.01 or stop < start:
        raise InputError(
            f"{option} must be A:B:STEP with A <= B and STEP >= 0.01 m, finite, got {text!r}"
        )
    count = math.floor((stop - start) / step + 1e-9) + 1
    if count > 500:
        raise InputError(f"{option} must give at most 500 locations, got {count} from {text!r}")
    return [round(start + i * step, 9) for i in range(count)]


def place_phones(
    vehicle: VehicleModel,
    n: int,
    locations_m,
    *,
    speeds_kmh=DEFAULT_SPEEDS_KMH,
    road_class: str = "C",
    acc_noise_mps2: float | None = None,
    gyro_noise_radps: float | None = None,
    method: str = "auto",
    exhaustive_limit: int = EXHAUSTIVE_LIMIT,
    dt_s: float = DEFAULT_DT_S,
    highpass_hz: float = HIGHPASS_CUTOFF_HZ,
) -> dict:
    """The best locations along the body for ``n`` phones, each giving acc, gyro, disp, angle.

    A phone at ``d`` adds ``acc@d`` and ``disp@d``; the pitch channels ``gyro`` and
    ``angle`` belong to the rigid body and are held once (a second phone's pitch rate
    is the same signal: hcobs's sensor sets do not list a channel twice), so every
    set is one that ``hcobs design --sensors`` can judge, with the same ``J``.

    Returns
    -------
    dict
        As :func:`place_sensors`, with ``phones``, ``candidate_locations_m`` and the
        chosen ``locations_m`` (ascending); each ``ranking`` entry has its
        ``locations_m`` too.

    Examples
    --------
    >>> from hcobs.vehicles import preset
    >>> result = place_phones(preset("table3"), 1, [0.5, 1.5, 2.5], speeds_kmh=[30])
    >>> result["locations_m"], result["chosen"]
    ([1.5], ['acc@1.50', 'disp@1.50', 'gyro', 'angle'])
    """
    if not vehicle.has_pitch:
        raise InputError(
            f"phone placement needs a body that pitches: every point of {vehicle.name}'s "
            f"body moves alike, so a phone's location does not matter"
        )
    locations = [float(d) for d in locations_m]
    for d in locations:
        _check_on_body(vehicle, d, "a phone location")
    n = _check_count("n (phones)", n, len(locations), "candidate locations")
    speeds, options = _options(
        speeds_kmh, road_class, acc_noise_mps2, gyro_noise_radps, dt_s, highpass_hz
    )
    located = [Channel(kind, d) for d in locations for kind in ("acc", "disp")]
    channels = SensorSet((*located, Channel("gyro"), Channel("angle"))).channels
    units = [_Unit(f"phone@{d:.2f}", (2 * i, 2 * i + 1)) for i, d in enumerate(locations)]
    fixed = (len(located), len(located) + 1)
    problem = _Problem(vehicle, channels, units, fixed, speeds, options)
    result = _search(problem, n, method, exhaustive_limit)
    result["locations_m"] = [locations[i] for i in result.pop("_best")]
    for entry in result["ranking"]:
        entry["locations_m"] = [
            float(s.partition("@")[2]) for s in entry["sensors"] if s.startswith("acc@")
        ]
    return {
        **_inputs(vehicle, speeds, options),
        "phones": n,
        "candidate_locations_m": locations,
        **result,
    }


def _number(value) -> str:
    return "—" if value is None else f"{value:.4g}"


def render_placement(result: dict) -> str:
    """The placement as text: the chosen set, J, bound and gap, and the ranking."""
    lines = [
        f"Sensor placement on {result['vehicle']} (road class {result['road_class']}, "
        f"speeds {', '.join(f'{v:g}' for v in result['speeds_kmh'])} km/h)"
    ]
    if "phones" in result:
        lines.append(
            f"  {result['phones']} phone(s) among {len(result['candidate_locations_m'])} locations"
        )
        lines.append(f"  locations:  {', '.join(f'{d:.2f}' for d in result['locations_m'])} m")
    else:
        lines.append(f"  {result['k']} of the candidates {', '.join(result['candidates'])}")
    lines += [
        f"  chosen:     {', '.join(result['chosen'])}",
        f"  J = σ²(front) + σ²(rear), mean over the speeds: {result['objective_m2']:.4g} m²",
        f"  method:     {result['method']} ({result['n_evaluated']} of {result['n_subsets']} "
        f"sets evaluated, {result['n_observable']} observable)",
        f"  lower bound {_number(result['bound_m2'])} m², "
        f"certified gap {_number(result['gap_m2'])} m²"
        + ("" if result["relative_gap"] is None else f" ({100 * result['relative_gap']:.3g} %)"),
        "  ranking:",
    ]
    for rank, entry in enumerate(result["ranking"], 1):
        lines.append(f"  {rank:4d}. {entry['objective_m2']:.4g} m²  {', '.join(entry['sensors'])}")
    return "\n".join(lines) + "\n"
