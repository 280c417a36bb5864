"""The search: one drive's problem on unit coordinates, the GA (Table 5), DE, the polish.

Genetic algorithm (Table 5)
---------------------------
Binary coding, 20 bits per unknown (a 220-bit chromosome of 11 unsigned
integers mapped linearly onto the ranges); binary tournament selection; one-point
crossover on the whole chromosome with probability 0.9; bit-flip mutation with
probability 0.01 per bit; elitism: the 2 best individuals pass unchanged.
Offspring that fail the screening (:mod:`hcobs.calibration.screening`) are bred
again (new parents) up to 20 times, then replaced by a copy of a tournament
winner: every generation holds 200 feasible individuals. 150 generations; 3 runs
per drive with independent seeds; the smallest J over all drives and runs is kept
(:func:`hcobs.calibration.orchestration.calibrate`); a drive's runs are stepped
together (:func:`run_gas`: one objective call per generation for all runs, each
run exactly as if alone). A gradient-based refinement in the normalised
coordinates (``u`` in [0, 1] per unknown) polishes the best individual of each
drive (:func:`refine_gauss_newton`; on by default, ``refine=False`` for the
paper's GA alone); :func:`refine_nelder_mead` is the derivative-free polish it
replaced (the same J to 5 digits, ~20 times the objective calls).
``optimizer="de"`` runs ``scipy.optimize.differential_evolution`` on the same
coordinates, objective and screening instead (:func:`run_de`).

Measured (``python -m analysis.calibration_table6 --drives 5 --de``; Table 3 car,
10 km/h, nominal = truth, 5 drives x 3 runs, seed 0; paper's Table 6 in brackets).
The GA alone, noise-free: 11 of 12 errors below 10 % (paper 11), mH 0.6 (0.8),
mf 7.9 (6.9), mr 2.2 (0.6), cf 3.8 (8.1), cr 1.5 (2.2), kf 6.3 (9.5), kr 2.6 (8.3),
ktf 10.5 (13.3), ktr 2.0 (4.0), Iz 0.6 (6.2), Lf 1.1 (5.9), V 0.11 (0.33) %, J 0.27.
Over seeds 0–3 (``--seed``) the GA alone has 11, 12, 11, 10 of 12 errors below
10 % (largest 10.5, 9.7, 10.2, 20.5 %); with ``norm="l2"`` 3, 11, 12, 10 (largest
29.4, 15.4, 2.3, 13.8 %; at seed 0 it stops in a long valley where the axle masses,
springs and tyres trade off, J 0.078); the speed is within 0.7 % in all. Differential
evolution on the same budget: every error below 1.6 %. The refinement takes every
parameter within 0.12 % noise-free (0.51, 0.54, 0.17 % at seeds 1–3; 0.12 % also
from a ±30 % nominal guess, where the GA
alone has 4 of 12 below 10 %), within 3.4 % with 5 % noise and 6.6 % with 10 %
noise. The objective of a generation of the three runs (600 individuals,
alias_terms 1) is 20 times as fast as the plain batched 4×4 solve and equal to it
to 3e-11 (``python -m analysis.bench_calibration``, load average 9–11 on a shared
2-core machine); against the code of its ``BASELINE_COMMIT`` in the same process the
objective takes 0.79 of the CPU time and the whole calibration (150 x 200 x 3 runs +
refinement) 0.78 of the CPU time and 0.65 of the wall time, the GA runs' best
individuals identical and the refined J within 1e-9.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from hcobs._validation import InputError, check_choice, check_finite, check_int, seed_sequence
from hcobs.calibration.hump import Hump
from hcobs.calibration.objective import objective, spectral_residuals
from hcobs.calibration.parameters import UNKNOWNS, parameter_dict
from hcobs.calibration.space import SearchSpace
from hcobs.calibration.spectra import MeasuredSpectra

__all__ = [
    "GAOptions",
    "HumpProblem",
    "RunResult",
    "refine_gauss_newton",
    "refine_nelder_mead",
    "run_de",
    "run_ga",
    "run_gas",
]


def _generator(rng) -> np.random.Generator:
    """A Generator as it is; any other seed through the one seed policy."""
    if isinstance(rng, np.random.Generator):
        return rng
    return np.random.default_rng(seed_sequence(rng)[0])


@dataclass(frozen=True)
class GAOptions:
    """Genetic algorithm configuration (Table 5 defaults).

    Parameters
    ----------
    generations, population : int
        150 and 200.
    crossover : float
        One-point crossover probability per pair (0.9).
    mutation : float
        Bit-flip probability per bit (0.01).
    bits : int
        Bits per unknown (20).
    elite : int
        Best individuals copied unchanged into the next generation (2).
    tournament : int
        Tournament size of the selection (2).
    repair_rounds : int
        Times infeasible offspring are bred again before falling back to a copy of
        a selected parent (20).
    crossover_kind : {"one-point", "uniform"}
        One-point crossover on the whole chromosome, or uniform crossover (each bit
        from either parent with probability 1/2).
    mutation_unit : {"bit", "gene"}
        ``"bit"``: every bit flips with probability ``mutation``; ``"gene"``: every
        unknown is mutated with probability ``mutation`` by flipping one of its bits
        (uniformly chosen).
    coding : {"binary", "gray"}
        How the bits of an unknown map to its value: plain binary or reflected Gray
        code (neighbouring values differ by one bit).
    """

    generations: int = 150
    population: int = 200
    crossover: float = 0.9
    mutation: float = 0.01
    bits: int = 20
    elite: int = 2
    tournament: int = 2
    repair_rounds: int = 20
    coding: str = "binary"
    crossover_kind: str = "one-point"
    mutation_unit: str = "bit"

    def __post_init__(self):
        check_choice("mutation_unit", self.mutation_unit, ("bit", "gene"))
        check_choice("crossover_kind", self.crossover_kind, ("one-point", "uniform"))
        check_choice("coding", self.coding, ("binary", "gray"))
        for name, low in (
            ("generations", 1),
            ("population", 4),
            ("bits", 2),
            ("elite", 0),
            ("tournament", 1),
            ("repair_rounds", 0),
        ):
            check_int(name, getattr(self, name), minimum=low)
        if self.bits > 30:
            raise InputError(f"bits must be at most 30, got {self.bits!r}")
        if self.elite >= self.population:
            raise InputError(
                f"elite must be smaller than population ({self.population}), got {self.elite}"
            )
        for name in ("crossover", "mutation"):
            value = check_finite(name, getattr(self, name))
            if not 0 <= value <= 1:
                raise InputError(f"{name} must be a probability in [0, 1], got {value!r}")


@dataclass(frozen=True, eq=False)
class RunResult:
    """One optimizer run on one drive.

    Attributes
    ----------
    drive : int
        Index of the drive (record) in the input list.
    source : str
    run : int
    optimizer : str
        ``"ga"`` or ``"de"``.
    params : ndarray of shape (11,)
        Best individual found (physical unknowns,
        :data:`~hcobs.calibration.parameters.UNKNOWNS`).
    objective : float
        Its J.
    history : ndarray of shape (n_generations + 1,)
        Best J after initialisation and after each generation.
    evaluations : int
        Objective evaluations (individuals).
    feasible_fraction : float
        Share of uniform draws that passed the screening at initialisation.
    seconds : float
    """

    drive: int
    source: str
    run: int
    optimizer: str
    params: np.ndarray
    objective: float
    history: np.ndarray
    evaluations: int
    feasible_fraction: float
    seconds: float

    def to_dict(self) -> dict:
        """Plain data for JSON."""
        return {
            "drive": self.drive,
            "source": self.source,
            "run": self.run,
            "optimizer": self.optimizer,
            "objective": float(self.objective),
            "parameters": parameter_dict(self.params),
            "evaluations": int(self.evaluations),
            "feasible_fraction": float(self.feasible_fraction),
            "seconds": float(self.seconds),
        }


class HumpProblem:
    """One drive's calibration problem on coordinates ``u`` in [0, 1]^11.

    Calling it with ``u`` of shape (n, 11) returns J of shape (n,): Eq. 9 for the
    feasible rows (evaluated at once) and ``inf`` for the others, which are not
    evaluated. ``evaluations`` counts the evaluated individuals.

    Parameters
    ----------
    space : SearchSpace
    measured : MeasuredSpectra
    hump : Hump

    Examples
    --------
    >>> from hcobs.calibration.hump import Hump
    >>> from hcobs.calibration.space import search_space
    >>> from hcobs.calibration.spectra import measure_record
    >>> from hcobs.simulation import simulate_hump_drive
    >>> from hcobs.vehicles import preset
    >>> car = preset("table3")
    >>> space = search_space(car, total_mass_kg=1098, location_m=1.8)
    >>> problem = HumpProblem(space, measure_record(simulate_hump_drive(car, seed=1).recording),
    ...                       Hump())
    >>> u_ga, J_ga, history, share = run_ga(problem, options=GAOptions(generations=3,
    ...                                     population=20), rng=0)
    >>> bool(J_ga == history[-1] <= history[0]), problem.evaluations
    (True, 74)
    """

    def __init__(self, space: SearchSpace, measured: MeasuredSpectra, hump: Hump):
        self.space, self.measured, self.hump = space, measured, hump
        self.evaluations = 0

    def feasible(self, u):
        return self.space.feasible_unit(u)

    def residuals(self, u) -> np.ndarray:
        """:func:`~hcobs.calibration.objective.spectral_residuals` at coordinates of shape
        (n, 11), for any point of the box (no screening); counted as evaluations."""
        u = np.atleast_2d(u)
        self.evaluations += u.shape[0]
        return spectral_residuals(
            self.space.to_physical(u),
            self.measured,
            total_mass_kg=self.space.total_mass_kg,
            wheelbase_m=self.space.wheelbase_m,
            location_m=self.space.location_m,
            hump=self.hump,
        )

    def __call__(self, u) -> np.ndarray:
        """J for coordinates of shape (n, 11); inf where infeasible (not evaluated)."""
        u = np.atleast_2d(u)
        out = np.full(u.shape[0], np.inf)
        ok = self.feasible(u)
        if np.any(ok):
            self.evaluations += int(np.count_nonzero(ok))
            out[ok] = objective(
                self.space.to_physical(u[ok]),
                self.measured,
                total_mass_kg=self.space.total_mass_kg,
                wheelbase_m=self.space.wheelbase_m,
                location_m=self.space.location_m,
                hump=self.hump,
            )
        return out


#: Uniform draws tried before concluding that the ranges hold no feasible individual.
_MAX_DRAWS = 200_000


def _feasible_draws(problem: HumpProblem, count: int, rng, bits: int | None):
    """``count`` feasible uniform draws (on the bits-lattice if given) and the feasible share."""
    top = (1 << bits) - 1 if bits else None
    found, drawn, n_ok = [], 0, 0
    need = count
    batch = max(4 * count, 2000)
    while need > 0 and drawn < _MAX_DRAWS:
        if top is None:
            g = rng.random((batch, len(UNKNOWNS)))
            u = g
        else:
            g = rng.integers(0, top + 1, size=(batch, len(UNKNOWNS)), dtype=np.int64)
            u = g / top
        ok = problem.feasible(u)
        drawn += batch
        n_ok += int(np.count_nonzero(ok))
        if np.any(ok):
            found.append(g[ok][:need])
            need -= found[-1].shape[0]
    share = n_ok / drawn
    if not found:
        raise InputError(
            f"the search ranges exclude every feasible individual: none of {drawn} uniform draws "
            "passes the screening (natural frequencies, positive rear axle mass); check the "
            "nominal vehicle, the total mass and the ranges"
        )
    out = np.concatenate(found)
    if out.shape[0] < count:  # very rare feasible set: repeat what was found
        out = out[np.arange(count) % out.shape[0]]
    return out, share


def _tournament(J: np.ndarray, count: int, size: int, rng) -> np.ndarray:
    picks = rng.integers(0, J.size, size=(count, size))
    return picks[np.arange(count), np.argmin(J[picks], axis=1)]


def _breed(genome, J, count, opts: GAOptions, rng):
    """``count`` children by tournament selection, one-point crossover, bit-flip mutation."""
    n_par = genome.shape[1]
    bits = opts.bits
    n_pairs = (count + 1) // 2
    a = genome[_tournament(J, n_pairs, opts.tournament, rng)]
    b = genome[_tournament(J, n_pairs, opts.tournament, rng)]
    cross = rng.random(n_pairs) < opts.crossover
    cut = rng.integers(1, n_par * bits, size=n_pairs)  # cut after bit `cut` of 220
    param = cut // bits
    within = cut % bits  # high bits of param from the first
    low_mask = (np.int64(1) << (bits - within)) - 1
    idx = np.arange(n_par)[None, :]
    first = idx < param[:, None]
    at = idx == param[:, None]
    mixed_ab = (a & ~low_mask[:, None]) | (b & low_mask[:, None])
    mixed_ba = (b & ~low_mask[:, None]) | (a & low_mask[:, None])
    c1 = np.where(first, a, np.where(at, mixed_ab, b))
    c2 = np.where(first, b, np.where(at, mixed_ba, a))
    if opts.crossover_kind == "uniform":
        mask = rng.integers(0, np.int64(1) << bits, size=a.shape, dtype=np.int64)
        c1 = (a & mask) | (b & ~mask)
        c2 = (b & mask) | (a & ~mask)
    c1 = np.where(cross[:, None], c1, a)
    c2 = np.where(cross[:, None], c2, b)
    children = np.concatenate([c1, c2])[:count]
    if opts.mutation_unit == "bit":
        flips = rng.random((count, n_par, bits)) < opts.mutation
        return children ^ _bits_to_integers(flips)
    hit = rng.random((count, n_par)) < opts.mutation
    which = np.int64(1) << rng.integers(0, bits, size=(count, n_par), dtype=np.int64)
    return children ^ np.where(hit, which, 0)


def _bits_to_integers(flags: np.ndarray) -> np.ndarray:
    """``Σ_b flags[..., b] 2^b`` as int64: the bits packed eight to a byte, bytes joined.

    The same integers as ``flags.astype(np.int64) @ 2 ** arange(bits)`` (an integer
    matrix product has no BLAS, and was a third of the breeding time).
    """
    packed = np.packbits(flags, axis=-1, bitorder="little").astype(np.int64)
    out = packed[..., 0].copy()
    for byte in range(1, packed.shape[-1]):
        out |= packed[..., byte] << (8 * byte)
    return out


def _decode(genome: np.ndarray, opts: GAOptions) -> np.ndarray:
    """Chromosomes (integers of ``bits`` bits) to coordinates in [0, 1]."""
    g = genome
    if opts.coding == "gray":
        g = g.copy()
        shift = 1
        while shift < opts.bits:
            g ^= g >> shift
            shift *= 2
    return g / ((1 << opts.bits) - 1)


def _encode(u: np.ndarray, opts: GAOptions) -> np.ndarray:
    """Inverse of :func:`_decode` (to the nearest lattice point)."""
    g = np.rint(np.clip(u, 0, 1) * ((1 << opts.bits) - 1)).astype(np.int64)
    return g ^ (g >> 1) if opts.coding == "gray" else g


class _GARun:
    """One GA run's state (its generator, population, J, history), stepped by :func:`run_gas`."""

    def __init__(self, problem: HumpProblem, opts: GAOptions, rng):
        self.problem, self.opts, self.rng = problem, opts, _generator(rng)
        genome, self.share = _feasible_draws(problem, opts.population, self.rng, opts.bits)
        self.genome = _encode(genome / ((1 << opts.bits) - 1), opts)
        self.J = np.empty(0)
        self.history: list[float] = []
        self.evaluations = 0

    def first(self) -> np.ndarray:
        """The coordinates to evaluate for the initial population."""
        return _decode(self.genome, self.opts)

    def breed(self) -> np.ndarray:
        """The next generation's children (screened, repaired); their coordinates."""
        opts, rng, genome, J = self.opts, self.rng, self.genome, self.J
        need = opts.population - opts.elite
        children = _breed(genome, J, need, opts, rng)
        ok = self.problem.feasible(_decode(children, opts))
        for _ in range(opts.repair_rounds):
            if ok.all():
                break
            bad = np.flatnonzero(~ok)
            children[bad] = _breed(genome, J, bad.size, opts, rng)
            ok[bad] = self.problem.feasible(_decode(children[bad], opts))
        if not ok.all():
            bad = np.flatnonzero(~ok)
            children[bad] = genome[_tournament(J, bad.size, opts.tournament, rng)]
        self.children = children
        return _decode(children, opts)

    def accept(self, J_new: np.ndarray) -> None:
        """J of the individuals last handed out; elite and children become the population."""
        self.evaluations += J_new.size
        if self.J.size == 0:
            self.J = J_new
        else:
            order = np.argsort(self.J, kind="stable")[: self.opts.elite]
            self.genome = np.concatenate([self.genome[order], self.children])
            self.J = np.concatenate([self.J[order], J_new])
        self.history.append(float(self.J.min()))

    def result(self) -> tuple:
        best = int(np.argmin(self.J))
        u = _decode(self.genome[best], self.opts)
        return u, float(self.J[best]), np.array(self.history), self.share


def _evaluate_together(problem: HumpProblem, runs: list[_GARun], coordinates: list) -> None:
    """One objective call for the individuals of every run (rows are independent)."""
    J = problem(np.concatenate(coordinates))
    for run, part in zip(runs, np.split(J, np.cumsum([u.shape[0] for u in coordinates])[:-1])):
        run.accept(part)


def run_gas(
    problem: HumpProblem,
    *,
    options: GAOptions | None = None,
    rngs: Sequence,
    progress: Callable[[str], None] | None = None,
    label: str = "",
) -> list[tuple]:
    """Independent GA runs on one problem, stepped together: one objective call per generation.

    Every run is exactly :func:`run_ga` with its own generator (the same draws in the
    same order; the objective of a row does not depend on the others evaluated with
    it), so ``run_gas(p, rngs=[a, b])`` equals ``[run_ga(p, rng=a), run_ga(p, rng=b)]``;
    the runs' generations are evaluated as one population (``len(rngs) × population``
    individuals per call).

    Parameters
    ----------
    problem : HumpProblem
    options : GAOptions, optional
    rngs : sequence of seeds
        One per run (see :func:`run_ga`).
    progress : callable, optional
        Receives one line every 25 generations (and at the last): the runs step
        together, so one line gives every run's best J, in order.
    label : str, optional
        Prefix of the progress lines.

    Returns
    -------
    list of (u_best, J_best, history, feasible_fraction)
        One per run, as :func:`run_ga`.
    """
    opts = GAOptions() if options is None else options
    runs = [_GARun(problem, opts, rng) for rng in rngs]
    _evaluate_together(problem, runs, [run.first() for run in runs])
    for gen in range(opts.generations):
        _evaluate_together(problem, runs, [run.breed() for run in runs])
        if progress is not None and ((gen + 1) % 25 == 0 or gen + 1 == opts.generations):
            best = ", ".join(f"{run.J.min():.5g}" for run in runs)
            progress(f"{label}generation {gen + 1}/{opts.generations}: best J {best}")
    return [run.result() for run in runs]


def run_ga(
    problem: HumpProblem,
    *,
    options: GAOptions | None = None,
    rng=None,
    progress: Callable[[str], None] | None = None,
    label: str = "",
) -> tuple:
    """One GA run (module docstring: Table 5 configuration, screening, repair).

    The initial population is drawn uniformly on the ``bits`` lattice of the box
    and kept only where feasible (rejection sampling, in batches, until the
    population is full). Each generation: the ``elite`` best pass unchanged; the
    rest are bred by tournament selection, crossover and mutation; children that
    fail the screening are bred again (``repair_rounds``), then replaced by copies
    of tournament winners. Only feasible individuals are ever evaluated.
    Several runs at once: :func:`run_gas`.

    Parameters
    ----------
    problem : HumpProblem
    options : GAOptions, optional
    rng : int, numpy.random.SeedSequence, numpy.random.Generator or None
        A Generator is used as it is; anything else seeds one by
        :func:`hcobs._validation.seed_sequence`.
    progress : callable, optional
        Receives a line every 25 generations.
    label : str
        Prefix of the progress lines.

    Returns
    -------
    (u_best, J_best, history, feasible_fraction)
        Best coordinates in [0, 1]^11, its J, best J per generation, share of
        feasible uniform draws at initialisation.
    """
    return run_gas(problem, options=options, rngs=[rng], progress=progress, label=label)[0]


def run_de(
    problem: HumpProblem,
    *,
    generations: int = 150,
    population: int = 200,
    rng=None,
    progress: Callable[[str], None] | None = None,
    label: str = "",
) -> tuple:
    """One ``scipy.optimize.differential_evolution`` run on the same coordinates and objective.

    The initial population is the same feasible rejection sample as the GA's;
    infeasible trial vectors get a penalty (1e6, far above any J) and are never
    accepted; ``popsize = ceil(population / 11)``, ``maxiter = generations``,
    deferred updating with the whole population evaluated at once, no polish.

    Parameters
    ----------
    problem : HumpProblem
    generations, population : int
    rng : int, numpy.random.SeedSequence, numpy.random.Generator or None
        A Generator is used as it is; anything else seeds one by
        :func:`hcobs._validation.seed_sequence`.
    progress : callable, optional
    label : str

    Returns
    -------
    (u_best, J_best, history, feasible_fraction)
    """
    from scipy.optimize import differential_evolution

    rng = _generator(rng)
    n = len(UNKNOWNS)
    popsize = max(1, math.ceil(population / n))
    init, share = _feasible_draws(problem, popsize * n, rng, None)
    history = []

    def func(x):  # x: (11, S)
        J = problem(np.asarray(x).T)
        return np.where(np.isfinite(J), J, 1e6)

    def callback(intermediate_result):
        history.append(float(intermediate_result.fun))
        if progress is not None and (len(history) % 25 == 0):
            progress(
                f"{label}DE generation {len(history)}/{generations}: "
                f"best J {intermediate_result.fun:.5g}"
            )

    import inspect

    # scipy >= 1.15 takes rng=, older versions seed= (same meaning for a Generator)
    key = "rng" if "rng" in inspect.signature(differential_evolution).parameters else "seed"
    res = differential_evolution(
        func,
        [(0.0, 1.0)] * n,
        maxiter=generations,
        popsize=popsize,
        init=init,
        tol=0.0,
        atol=0.0,
        polish=False,
        updating="deferred",
        vectorized=True,
        callback=callback,
        **{key: rng},
    )
    return np.asarray(res.x), float(res.fun), np.array(history), share


#: Step lengths tried together along each Gauss–Newton direction (one objective call).
_LINE_STEPS = 0.5 ** np.arange(8)


def _linearisation(problem: HumpProblem, u: np.ndarray, step: float):
    """Residuals at ``u`` and their central-difference Jacobian, in one call of 23 points."""
    eye = np.eye(u.size) * step
    rows = problem.residuals(np.clip(np.vstack([u, u + eye, u - eye]), 0.0, 1.0))
    return rows[0], (rows[1 : u.size + 1] - rows[u.size + 1 :]).T / (2 * step)


def _irls_direction(problem: HumpProblem, linearisation, damping: float):
    """The damped Gauss–Newton direction of the reweighted Eq. 9 from :func:`_linearisation`.

    Each channel's misfit ``sqrt(m_c)`` is replaced by its tangent ``m_c / (2 sqrt(m_c0))``
    and, for ``norm="l1"``, each ``|r_i|`` by ``r_i² / |r_i0|`` (iteratively reweighted
    least squares, floor 1e-3 of the median |r|): the quadratic model's minimiser.
    """
    r, jacobian = linearisation
    n = jacobian.shape[1]
    half = r.size // 2
    l1 = problem.measured.options.norm == "l1"
    weights = np.abs(r) if l1 else r * r
    channel = [1.0 / math.sqrt(max(float(np.sum(part)), 1e-300)) for part in np.split(weights, 2)]
    w = np.repeat(channel, half)
    if l1:
        w = w / np.maximum(np.abs(r), 1e-3 * float(np.median(np.abs(r))))
    H = jacobian.T @ (w[:, None] * jacobian)
    g = jacobian.T @ (w * r)
    return -np.linalg.solve(H + damping * np.diag(np.diag(H)) + 1e-300 * np.eye(n), g)


def refine_gauss_newton(
    problem: HumpProblem,
    u0: np.ndarray,
    J0: float,
    *,
    max_iterations: int = 500,
    step: float = 1e-6,
):
    """Gradient-based polish of Eq. 9 from u0 in [0, 1]^11, batched: two objective calls per step.

    Iteratively reweighted Gauss–Newton (:func:`_irls_direction`: the analytic
    spectra's residuals, a central-difference Jacobian of 22 points in one call,
    :func:`_linearisation`, reused after a failed search as ``u`` has not moved)
    with Levenberg–Marquardt damping, and a line search of
    :data:`_LINE_STEPS` along the direction evaluated as one population through the
    screening (a step is taken only if it lowers J and stays feasible). The damping
    falls by 3 after a step and rises by 10 after a failed search; it stops when
    the damping passes 1e3 or after ``max_iterations``. On the Table 3 hump drives
    it reaches the J of the Nelder–Mead restarts (:func:`refine_nelder_mead`, to 5
    digits, noise-free and 5 % noise) with ~250–350 objective calls instead of
    ~5000 single evaluations.

    Returns
    -------
    (u, J)
        The refined coordinates and their J (``u0, J0`` if nothing improved).
    """
    u, J = np.asarray(u0, dtype=float), float(J0)
    damping = 1e-6
    linearisation = None
    for _ in range(max_iterations):
        if linearisation is None:  # after a failed search u is unchanged: so is its Jacobian
            linearisation = _linearisation(problem, u, step)
        direction = _irls_direction(problem, linearisation, damping)
        trial = np.clip(u[None, :] + _LINE_STEPS[:, None] * direction[None, :], 0.0, 1.0)
        J_trial = problem(trial)
        best = int(np.argmin(J_trial))
        if J_trial[best] < J * (1 - 1e-12):
            u, J = trial[best], float(J_trial[best])
            damping = max(damping / 3, 1e-9)
            linearisation = None
        else:
            damping *= 10
            if damping > 1e3:
                break
    return u, J


def refine_nelder_mead(
    problem: HumpProblem,
    u0: np.ndarray,
    J0: float,
    *,
    max_evaluations: int = 20000,
    restart_evaluations: int = 3000,
    min_gain: float = 1e-4,
):
    """Nelder–Mead polish in [0, 1]^11 from u0.

    Nelder–Mead stalls on a collapsed simplex, so it is restarted from its own
    result with a fresh simplex (at most ``restart_evaluations`` each) until a
    restart lowers J by less than ``min_gain`` relative, or ``max_evaluations``
    are spent. Noise-free, from a coarse global search (10 generations of 50), the
    L1 objective needed 4 restarts (12 000 evaluations) to reach 0.2 % errors, where
    one restart stopped at 2 %.

    Returns
    -------
    (u, J)
        The refined coordinates and their J (``u0, J0`` if nothing improved).
    """
    from scipy.optimize import minimize

    def f(u):
        return float(problem(u[None, :])[0])

    u, J = np.asarray(u0, dtype=float), float(J0)
    used = 0
    while used < max_evaluations:
        res = minimize(
            f,
            u,
            method="Nelder-Mead",
            bounds=[(0.0, 1.0)] * u.size,
            options={
                "maxfev": min(restart_evaluations, max_evaluations - used),
                "xatol": 1e-9,
                "fatol": 1e-12,
                "adaptive": True,
            },
        )
        used += int(res.nfev)
        gain = J - float(res.fun)
        if gain > 0:
            u, J = np.asarray(res.x), float(res.fun)
        if gain <= min_gain * abs(J):
            break
    return u, J
