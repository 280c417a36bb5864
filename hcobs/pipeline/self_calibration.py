"""Self-calibration: adapt a car's model to ordinary drives by making its front and rear agree.

Both tyres run on one wheel path, so the rear tyre's profile estimate should be the
front's, a wheelbase later; a wrong model makes them disagree
(:mod:`hcobs.pipeline.agreement`). :func:`self_calibrate` adapts a chosen set of
parameters (default :data:`DEFAULT_ADAPT`) of a nominal model to minimise that
disagreement over one or more drives, with the nominal as a prior.

The evaluator
-------------
Each drive is prepared once exactly as :func:`hcobs.pipeline.estimate.estimate_profile`
prepares it (moving segments, uniform resampling, the prepared channels, ``R`` and
the profile noise ``S``: none of these depends on the car). Per estimator (with the
default difference: per parameter vector; with the cross-relation: the reference, once
per pass) only the car's part is rebuilt: the augmented model discretised at each segment's
rate (ZOH, ``expm``), the process covariance, the steady-state gains (one DARE),
then the means of the steady-state filter and RTS smoother (their constant-gain
recursions in compiled code, :class:`hcobs.lti.iir.LinearRecursion`) and the tyres
on the distance grid (:func:`hcobs.pipeline.tyres.segments_on_grid`). The front and
rear profiles are those of ``estimate_profile(..., filter="steady-state")`` to 1e-8
of their size (tested); the default time-varying filter differs only while it
converges from its wide prior (the first seconds of each segment). Per parameter
vector the cross-relation then needs only the car's responses through the reference
estimator (:func:`hcobs.pipeline.estimator_response.estimator_responses`).

The criterion as a pseudo likelihood
------------------------------------
Parameters are adapted in log coordinates ``u_i = ln(θ_i / θ0_i)`` (0 at the nominal).
For drive ``d`` the criterion's residual vector ``ρ_d(u)`` (``M_d`` real components,
``‖ρ_d‖² = J_d``, :func:`hcobs.pipeline.agreement.band_residuals`) is treated as
Gaussian with one variance ``τ_d² = J_d(u_ref) / M_d`` per drive (the Fourier bins of
a long stationary record are nearly independent), and the prior as Gaussian in
``u`` with standard deviation ``s_i`` = the parameter's relative standard deviation.
The minimised objective is the negative log posterior::

    Φ(u) = Σ_d J_d(u) / (2 τ_d²) + ½ Σ_i (u_i / s_i)²

with the criterion as a pseudo log-likelihood and the prior as a Gaussian on the
log-parameters, ``s_i`` 30 % by default and :data:`MASS_PRIOR_RELATIVE_STD` for a mass
asked to adapt (the prior's weight is thus its stated std against the drives'
``M_d`` residuals, two per Fourier bin of the band, about 1 900 per km: a drive
outweighs a 30 % prior on every parameter it sees, and leaves the others to it).
``u_ref`` is the nominal in the first pass and the first pass's fit in the second,
so ``τ_d²`` is that of the fitted model (the nominal's is inflated by its own bias).
``Φ`` is a sum of squares, ``½ ‖[ρ_d / τ_d; u / s]‖²``, minimised by Gauss-Newton
steps in a trust region within ``±ln(BOUND_FACTOR)`` of the nominal (``Lf`` also
within 5-95 % of the wheelbase; :func:`scipy.optimize.least_squares`, ``"trf"``). Its
Jacobian, and the Fisher
information ``Gᵀ G / τ²``, come from one batch of forward differences of ``ρ``
(``G = ∂ρ/∂u``, step :data:`DIFFERENCE_STEP`, one evaluation per parameter). On a
1 km drive at 30 km/h from Table 6 with the eight parameters of :data:`DEFAULT_ADAPT`
that took 6 Jacobians (54 evaluations), where L-BFGS-B on the same ``Φ`` with the
same gradients took 43 (387 evaluations) to the same optimum (``u`` within 0.001).

The rear shift
--------------
Each drive also has a nuisance ``s_d`` in ``u``: its rear profile is compared moved
back by ``s_d`` metres (:func:`hcobs.pipeline.agreement.band_residuals`,
``rear_shift_m``), prior std :data:`REAR_SHIFT_STD_FRACTION` of the wheelbase. A GPS
speed biased by ``b`` stretches the distance grid while the front is placed the true
wheelbase ahead, so the rear appears ``b L`` late; without ``s_d`` the model would
bend to explain that delay. Measured (1 km of class C at 40 km/h, Table 6 model,
GPS speed +1 %): track IRI error 5.6 % without, 1.8 % with (true model 1.6 %). The
Fisher information reported, and the identifiability, are those of the physical
parameters with the shifts unknown (the Schur complement); each drive's fitted shift
is in :class:`DriveFit`.

Identifiability
---------------
The posterior covariance in ``u`` is ``(Σ_d G_dᵀ G_d / τ_d² + diag(1/s²))⁻¹``. The
adapted set is identifiable by the drives when along every direction of it the
posterior standard deviation is below :data:`IDENTIFIABLE_STD_RATIO` of the prior's
(the drives' information at least 8 times the prior's); otherwise the parameter
that weighs most in the weakest direction is held, and the rest tested again
(:func:`identifiable_parameters`). Held parameters are set back to the nominal and
the identifiable ones refitted without them; a held parameter's std is None. The axle
masses, where asked to adapt, are held together (one freed beside a held one took up
the held one's error: single drives got worse). A
scale of all masses, stiffnesses and dampings together leaves every transfer
function, so the criterion, unchanged; the masses (:data:`DEFAULT_ADAPT` leaves
them out) stay at their (spec-sheet) values.

The reported uncertainty
------------------------
The posterior std (``ParameterFit.noise_std``) counts the drives' noise only, as if
the criterion's minimum were the true car. It is not, and ``ParameterFit.std`` adds
two terms, evaluated with one more Jacobian at the fit:

- *the misfit between bands* (a sandwich clustered by band): with ``H`` the
  posterior's information (drives and prior) and ``g_{d,b} = G_{d,b}ᵀ ρ_{d,b} / τ_d²``
  the score of band ``b`` of drive ``d``, ``V = H⁻¹ (Σ_{d,b} g g ᵀ + Π) H⁻¹`` (``Π``
  the prior's information). Where the model fits, each band's score is noise and
  ``V ≈ H⁻¹``; where bands pull the parameters to different places, ``V`` grows. Per
  parameter the larger of ``V`` and ``H⁻¹`` is kept (rows and columns together);
- *the held parameters* (a consider covariance): the axle masses (prior
  :data:`MASS_PRIOR_RELATIVE_STD`, or ``<mass>_std`` in the nominal's meta; the body
  mass :data:`SCALE_MASS` only with a ``mH_std``, as it sets the scale the criterion
  cannot see: without one, the stds are given it) and any adapted parameter held as not
  identifiable. A held ``u_h`` off by ``δ`` moves the fit by ``−H⁻¹ I_{ah} δ``, so
  ``S Σ_h Sᵀ`` is added, ``S = H⁻¹ I_{ah}``, ``Σ_h`` the held parameters' prior
  covariance. This is what makes ``ktf`` honest: one drive sees ``ktf / mf``, so a
  10 % unsure ``mf`` gives ``ktf`` about a 10 % std.

The cross-relation (an option)
------------------------------
The difference ``F − R`` of a correct model's estimates is not zero: the smoother
renders the two tyres a little differently (``h_f ≠ h_r``,
:mod:`hcobs.pipeline.estimator_response`), and the sensor noise, through the integrated
channels strongly coloured, fills the rest (on drives of the true car, Table 3, 1 km
of class C, 10 % noise, 30 and 50 km/h: the noise's predicted disagreement matched the
observed band by band, e.g. 0.020 against 0.023 in the lowest band at 30 km/h, where a
white noise of the filter's ``R`` predicts 0.001). Its minimum lay off the true car:
from the truth, ``Iz`` 0.6-1.5 % high and ``cf`` 3-4 % off on noisy drives, ``Iz``
+0.9 % and ``kf`` −1.5 % even on noise-free ones. So :attr:`PreparedDrive.criterion`
``"cross-relation"`` compares instead, per Fourier bin ``k``::

    D_k(θ) = h_r(θ) F_k − h_f(θ) R_k,       ρ_k = D_k / sqrt(N ν_k(θ))

``F, R`` the profiles of a *reference* estimator (run once; the nominal, then each
pass's fit), ``h(θ)`` the responses that car ``θ`` predicts for the road through that
estimator, and ``ν_k(θ) = E|D_k|²`` of the sensor noise alone (each raw sensor's white
noise of the level behind ``R``, through the preparation and the estimator; ``N`` bins
in all). At the car that made the drive ``D_k`` holds no road at all, whatever the
road, and ``E|ρ_k|²`` is ``1/N`` for every ``θ``: the minimum of ``J`` in expectation
is the true car (on noise-free drives the fit stays within 0.2 % of it, against the
difference's 1-2 %). ``J`` is about 1 where the noise explains the disagreement. The
weighting is the noise's, bin by bin (Gauss-Markov), and invariant to a common scaling
of the two estimates (so the broadband trap of the module's first section does not
return). Each evaluation needs the responses only (a few thousand small complex solves):
the filter runs once per pass. ``criterion="difference"`` keeps the earlier criterion
(``F − R`` of each candidate's own estimator, per-band normalised).

Measured from the truth (seeds 1-3 at 30 and 50 km/h): worst IRI error 1.95 / 2.49 /
2.05 % against the difference's 2.55 / 2.52 / 2.29 %; ``Iz`` within −0.2 … +0.4 %
(the difference: +0.6 … +1.5 %). What is left is the noise's scatter: over 12 noise
draws of one road (50 km/h) a single Gauss-Newton step from the truth moved ``cf`` by
a std of 0.9 % (posterior std 1.5 %) with a mean of −0.3 %, but one draw of the
analysis's seeds moved it by −5 %. Starting from Table 6, whose masses differ from
the truth's (``mf`` 114 against 106 kg), the fit compensates through the stiffness of
that axle's tyre (``ktf`` 7-12 % high) and ``Iz`` (−0.7 … −1.5 %): an adapted
parameter is the best value given the held ones, not necessarily the true one. At 70-130
km/h that compensation costs the cross-relation more than the difference (largest gap of
the IRI error to the true model's, road seeds 1-2: +2.53 / +3.12 / +2.90 points against
+1.32 / +1.95 / +1.92). Asked to adapt ``mf, mr`` (prior 10 %), the identifiability
leaves one axle mass to its prior on every single class C drive: the Fisher information
at the true car gives ``mf`` a posterior std of 6.0 / 2.6 / 3.1 / 6.4 / 7.8 % at 30 / 50
/ 70 / 100 / 130 km/h and the weakest direction 0.9 / 7.1 / 5.9 / 0.6 / 0.3 of the 8
needed (the compared band misses the axle hop at 30 km/h and the body's modes at 100-130
km/h); the other mass, freed, compensated the held one and single drives got worse
(30/50 km/h worst 2.57 / 2.50 / 2.27 %), so the axle masses are held together (then
within 0.02 points of the default set on every single class C drive at a constant speed;
a class D drive determines both and gained). A 30-50 km/h speed profile determines both,
but the difference moved them by -7.8 / -5.3 % (rear 3.09 % against 2.17), so
:data:`DEFAULT_ADAPT` keeps them out. Two drives at different speeds determine both
(``mf`` to 2.1 % with 50 and 100 km/h): with the masses and the cross-relation, the
pairs 50/70 and 50/130 km/h came within 1.1 and 1.5 points of the true model
(docs/method.md §16).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Collection, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from hcobs._validation import InputError
from hcobs.pipeline.agreement import (
    BandResiduals,
    agreement_band,
    band_residuals,
    signal_to_noise_band,
)
from hcobs.pipeline.estimator_response import SteadyStateEstimator, estimator_responses
from hcobs.pipeline.options import EstimateOptions
from hcobs.recordings.recording import Recording
from hcobs.vehicles.base import VehicleModel

__all__ = [
    "BOUND_FACTOR",
    "CRITERIA",
    "DEFAULT_ADAPT",
    "DEFAULT_CRITERION",
    "DEFAULT_PRIOR_RELATIVE_STD",
    "DIFFERENCE_STEP",
    "IDENTIFIABLE_STD_RATIO",
    "MASS_PREFERENCE",
    "MASS_PRIOR_RELATIVE_STD",
    "NOISE_SEED",
    "REAR_SHIFT_STD_FRACTION",
    "SCALE_MASS",
    "STD_META_SUFFIX",
    "STEADY_SPEED_SPREAD",
    "DriveFit",
    "ParameterFit",
    "PreparedDrive",
    "SelfCalibrationResult",
    "criterion_information",
    "identifiable_parameters",
    "prepare_drive",
    "self_calibrate",
]

#: The half-car's parameters adapted unless told otherwise: dampings, stiffnesses, the
#: pitch inertia and the centre of gravity. The masses (``mH mf mr``) stay: scaled with
#: the stiffnesses and dampings they leave the criterion unchanged. ``L`` is measured.
DEFAULT_ADAPT: tuple[str, ...] = ("cf", "cr", "kf", "kr", "ktf", "ktr", "Iz", "Lf")

#: The nominal's relative standard deviation where neither ``prior`` nor the nominal's
#: meta says (a spec sheet or a preset of a similar car: ±30 %).
DEFAULT_PRIOR_RELATIVE_STD = 0.3

#: Bounds of the search: a factor of 10 either side of the nominal (±1 decade).
BOUND_FACTOR = 10.0

#: Identifiable when the posterior std is below this fraction of the prior std.
IDENTIFIABLE_STD_RATIO = 1.0 / 3.0

#: A mass is held first when its weight in a weak direction is at least this fraction
#: of the largest (:func:`identifiable_parameters`).
MASS_PREFERENCE = 0.5

#: Each drive's rear shift (module docstring) has a prior std of this fraction of the
#: wheelbase (a 2 % speed bias) and stays within 5 times it.
REAR_SHIFT_STD_FRACTION = 0.02

#: Relative std of an axle mass the self-calibration holds (not adapted) where the
#: nominal's meta gives no ``<mass>_std``: a spec sheet's axle masses are rarely better
#: than ±10 % (Table 6's front axle is 7.5 % off Table 3's). The reported stds use it for
#: a held mass, and the search as the prior of a mass asked to adapt (``adapt`` with
#: ``mf``, ``mr``; with the 30 % of the other parameters one drive moved ``mf`` by up to
#: −5.6 % and the 70-130 km/h gap grew: docs/method.md §16). The body mass ``mH`` sets the
#: scale the criterion cannot see: the stds are given it, unless the meta gives ``mH_std``.
MASS_PRIOR_RELATIVE_STD = 0.1

#: The mass that sets the scale (considered only with a std in the nominal's meta).
SCALE_MASS = "mH"

#: Seed of the sensor noise on which a drive's band is judged (:meth:`PreparedDrive.select_band`).
NOISE_SEED = 0

#: How a drive's front and rear estimates are compared (:attr:`PreparedDrive.criterion`):
#: ``"cross-relation"``, each tyre's estimate times the response the model predicts for
#: the other tyre (:mod:`hcobs.pipeline.estimator_response`: no road is left at the model
#: that produced the drive), or ``"difference"``, the estimates themselves (the earlier
#: criterion, whose minimum lies off the true car: module docstring). The difference stays
#: the default: measured (Case 2, road seeds 1-5 at 30/50 km/h, 1-3 from the true car, 1-2
#: at 70-130 km/h), the cross-relation is better from the true car (1.95 / 2.49 / 2.05 %
#: against 2.55 / 2.52 / 2.29) and at 30/50 km/h, but worse at 70-130 km/h (largest gap to
#: the true model +2.53 / +3.12 / +2.90 points against +1.32 / +1.95 / +1.92), its ``Iz``
#: within 2 reported std in 3 of 10 fits only, and it needs a steady speed.
CRITERIA = ("cross-relation", "difference")
DEFAULT_CRITERION = "difference"

#: The cross-relation's responses hold at a constant speed (the estimator is
#: time-invariant, the road a function of distance): a drive with a segment whose GPS
#: speed's std exceeds this fraction of its mean is compared by the difference instead
#: (:attr:`PreparedDrive.steady`). Measured (Table 6 nominal, 1 km of class C, 10 % noise,
#: speeds within ±25 % of 40 km/h, road seed 1): the cross-relation at the mean speed
#: gave 2.28 / 3.05 / 2.57 % (front / rear / track), averaged over the speed's deciles
#: 3.36 / 4.24 / 3.74 %, the difference 1.71 / 2.17 / 1.79 %.
STEADY_SPEED_SPREAD = 0.02

#: Forward-difference step in the log-parameters (0.1 %).
DIFFERENCE_STEP = 1e-3

#: A parameter's standard deviation (its own unit) is kept in a vehicle's meta under
#: ``<name>_std`` (e.g. ``cf_std``); :func:`self_calibrate` reads it as the prior.
STD_META_SUFFIX = "_std"

#: The search stops when a step improves ``Φ`` (nats, of order ``M/2`` ~ 10³ per km) by
#: less than this fraction of it (~0.001 nat per km: far below the posterior's scale of
#: 0.5 nat) ...
_FTOL = 1e-6
#: ... or moves ``u`` by less than this (relative; the posterior std is 0.004-0.02).
_XTOL = 1e-4

#: ``Lf`` stays within this fraction of the wheelbase from either axle.
_LF_MARGIN = 0.05


@dataclass(frozen=True)
class ParameterFit:
    """One adapted parameter, in its own unit (``vehicle.parameter_units``).

    ``std`` is the reported standard deviation (None where not identifiable: then
    ``after == before``): the criterion's misfit between bands and the held parameters'
    uncertainty included (module docstring, "The reported uncertainty");
    ``noise_std`` the posterior's from the drives' noise alone.
    """

    before: float
    after: float
    std: float | None
    identifiable: bool
    noise_std: float | None = None


@dataclass(frozen=True)
class DriveFit:
    """One drive's criterion before (nominal) and after (adapted car), its band
    (cycle/m, :func:`hcobs.pipeline.agreement.agreement_band`) and its fitted rear
    shift, m (``b L`` for a GPS speed biased by ``b``); how it was compared
    (:data:`CRITERIA`: the difference where its speed was not steady)."""

    name: str
    n_samples: int
    mean_speed_mps: float
    criterion_before: float
    criterion_after: float
    band_cycle_per_m: tuple[float, float] = (0.05, 1.0)
    rear_shift_m: float = 0.0
    criterion: str = DEFAULT_CRITERION


@dataclass(frozen=True)
class SelfCalibrationResult:
    """What :func:`self_calibrate` found.

    Attributes
    ----------
    vehicle : VehicleModel
        The adapted car, named ``<nominal>-self-calibrated``; its meta holds the
        nominal's, the method, drives and criterion, and ``<name>_std`` (own unit) of
        each identifiable adapted parameter (a later self-calibration's prior).
    nominal : VehicleModel
    parameters : Mapping[str, ParameterFit]
        Every parameter asked to adapt, in that order.
    criterion_before, criterion_after : float
        The criterion over all drives (each drive's weighted by its residual count).
    identifiable : Mapping[str, bool]
    drives : tuple of DriveFit
    fisher : ndarray of shape (p, p)
        Fisher information of the drives' criterion in the log-parameters, at the
        adapted car (without the prior), ``parameters`` order.
    prior_std : ndarray of shape (p,)
        The prior's standard deviation in the log-parameters (relative std).
    evaluations : int
        Criterion evaluations (one per drive and parameter vector).
    seconds : float
    """

    vehicle: VehicleModel
    nominal: VehicleModel
    parameters: Mapping[str, ParameterFit]
    criterion_before: float
    criterion_after: float
    identifiable: Mapping[str, bool]
    drives: tuple[DriveFit, ...]
    fisher: np.ndarray = field(repr=False)
    prior_std: np.ndarray = field(repr=False)
    evaluations: int = 0
    seconds: float = 0.0

    def to_dict(self) -> dict:
        """JSON-ready: parameters (before, after, std), criteria, identifiable, drives, ..."""
        return {
            "method": METHOD,
            "parameters": {
                name: {"before": fit.before, "after": fit.after, "std": fit.std}
                for name, fit in self.parameters.items()
            },
            "criterion_before": self.criterion_before,
            "criterion_after": self.criterion_after,
            "identifiable": dict(self.identifiable),
            "drives": [
                {
                    "name": d.name,
                    "n_samples": d.n_samples,
                    "mean_speed_mps": d.mean_speed_mps,
                    "criterion_before": d.criterion_before,
                    "criterion_after": d.criterion_after,
                    "band_cycle_per_m": list(d.band_cycle_per_m),
                    "rear_shift_m": d.rear_shift_m,
                    "criterion": d.criterion,
                }
                for d in self.drives
            ],
            "evaluations": self.evaluations,
            "seconds": self.seconds,
        }


#: The method's name in results and vehicle meta.
METHOD = "front-rear agreement"


@dataclass(frozen=True)
class _Segment:
    """One moving segment's car-independent inputs of the filter."""

    measurements: np.ndarray
    dt_s: float
    R: np.ndarray
    profile: object
    speed_mps: float
    travel_m: np.ndarray
    #: each raw sensor's white-noise std behind ``R`` (empty without a high-pass)
    sensor_std: Mapping[str, float] = field(default_factory=dict)
    #: the GPS speed's std at the samples over its mean
    speed_spread: float = 0.0


class PreparedDrive:
    """One drive prepared once; :meth:`residuals` evaluates the criterion for any car.

    Made by :func:`prepare_drive`. The car must be of the nominal's kind (same states
    and inputs) and the same wheelbase (the grid is the nominal's).
    """

    def __init__(self, name: str, segments: list[_Segment], nominal: VehicleModel, options):
        from hcobs.pipeline.estimate import phone_sensors

        self.name, self.segments, self.options = name, segments, options
        self.sensor_set = phone_sensors(nominal, options.sensors, options.location_m)
        self.n_samples = int(sum(s.measurements.shape[0] for s in segments))
        weights = [s.measurements.shape[0] for s in segments]
        self.mean_speed_mps = float(np.average([s.speed_mps for s in segments], weights=weights))
        #: The compared band, cycle/m (:func:`hcobs.pipeline.agreement.agreement_band`).
        self.band_cycle_per_m = agreement_band(self.mean_speed_mps)
        #: Filter and smoother runs so far (one per car evaluated).
        self.runs = 0
        #: How front and rear are compared: ``"cross-relation"`` (each tyre's estimate
        #: times the other's predicted response) or ``"difference"`` (the default;
        #: :data:`CRITERIA`).
        self.criterion = DEFAULT_CRITERION
        self.wheelbase_m = float(nominal.wheelbase_m)
        self._last: tuple | None = None
        self._reference: tuple | None = None
        #: Criterion evaluations so far.
        self.evaluations = 0

    @property
    def steady(self) -> bool:
        """Every segment at a steady speed (:data:`STEADY_SPEED_SPREAD`): the cross-relation
        applies."""
        return all(s.speed_spread <= STEADY_SPEED_SPREAD for s in self.segments)

    def profiles(
        self, vehicle: VehicleModel, segments: Sequence[_Segment] | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(distance_m, front_m, rear_m)`` of ``vehicle`` on the drive's grid (NaN unknown),
        estimated from ``segments`` (default the drive's own)."""
        grid, front, rear, _ = self._estimates(vehicle, segments)
        return grid, front, rear

    def _estimates(self, vehicle: VehicleModel, segments: Sequence[_Segment] | None = None):
        """:meth:`profiles` and each segment's :class:`SteadyStateEstimator`."""
        from hcobs.pipeline.tyres import segments_on_grid, tyre_names

        segments = self.segments if segments is None else segments
        estimators = [
            _segment_estimator(vehicle, self.sensor_set, segment, self.options)
            for segment in segments
        ]
        means = [_segment_tyres(e, segment) for e, segment in zip(estimators, segments)]
        ahead = [vehicle.wheelbase_m - p for p in vehicle.tyre_positions_m]
        grid, tyres = segments_on_grid(
            tyre_names(vehicle),
            vehicle.road_inputs,
            ahead,
            [s.travel_m for s in segments],
            means,
            means,  # the criterion needs no standard deviations
            self.options.dx_m,
        )
        by_name = {t.name: t.profile_m for t in tyres}
        return grid, by_name["front"], by_name["rear"], estimators

    def _segment_of(self, start: int, stop: int) -> int:
        """The segment whose road seen by both tyres lies nearest grid rows ``[start, stop)``."""
        wheelbase = self.wheelbase_m
        both = np.array([(s.travel_m[0] + wheelbase, s.travel_m[-1]) for s in self.segments])
        middle_m = 0.5 * (start + stop - 1) * self.options.dx_m
        off = np.maximum(both[:, 0] - middle_m, 0.0) + np.maximum(middle_m - both[:, 1], 0.0)
        return int(np.argmin(off))

    def run_responses(self, vehicle: VehicleModel, estimators: Sequence[SteadyStateEstimator]):
        """``(start, stop, wavenumber) -> (h, r)`` of the run of grid rows ``[start, stop)``:
        :func:`hcobs.pipeline.estimator_response.estimator_responses` of its segment, the
        noise's ``r`` times ``sqrt(M V dt / dx)`` (``M = stop − start``: the grid DFT's
        scale) or None where the segments know no sensor noise. The last run's is kept
        (the cross-relation and the noise ask for the same run)."""
        with_noise = all(s.sensor_std for s in self.segments)
        last: dict = {}

        def run_responses(start: int, stop: int, wavenumber: np.ndarray):
            if last.get("run") != (start, stop):
                k = self._segment_of(start, stop)
                segment = self.segments[k]
                h, r = estimator_responses(
                    vehicle,
                    self.sensor_set,
                    estimators[k],
                    wavenumber,
                    speed_mps=segment.speed_mps,
                    highpass_hz=self.options.highpass_hz,
                    integration=self.options.integration,
                    sensor_std=dict(segment.sensor_std) if with_noise else None,
                )
                if r is not None:
                    rows = (stop - start) * segment.speed_mps * segment.dt_s / self.options.dx_m
                    r = r * np.sqrt(rows)
                last.update(run=(start, stop), value=(h, r))
            return last["value"]

        return run_responses

    def noise_profiles(self, vehicle: VehicleModel, seed: int = NOISE_SEED):
        """``(front_m, rear_m)`` of ``vehicle`` run on sensor noise alone: each segment's
        measurements replaced by white noise of the covariance ``R`` the filter assumes
        (seeded, so a drive's band is reproducible)."""
        import dataclasses

        rng = np.random.default_rng(seed)
        noise = [
            dataclasses.replace(
                s,
                measurements=rng.standard_normal(s.measurements.shape) @ np.linalg.cholesky(s.R).T,
            )
            for s in self.segments
        ]
        _, front, rear = self.profiles(vehicle, noise)
        return front, rear

    def select_band(self, vehicle: VehicleModel) -> tuple[float, float]:
        """Set (and return) the compared band by the signal-to-noise ratio of ``vehicle``'s
        estimates (:func:`hcobs.pipeline.agreement.signal_to_noise_band`; two filter runs)."""
        _, front, rear = self.profiles(vehicle)
        noise_front, noise_rear = self.noise_profiles(vehicle)
        self.runs += 2
        self.band_cycle_per_m = signal_to_noise_band(
            front, rear, noise_front, noise_rear, self.options.dx_m, self.mean_speed_mps
        )
        self._last = None
        return self.band_cycle_per_m

    def residuals(self, vehicle: VehicleModel, rear_shift_m: float = 0.0) -> BandResiduals:
        """The criterion's residuals for ``vehicle``, the rear moved back by ``rear_shift_m``
        (:func:`hcobs.pipeline.agreement.band_residuals`).

        The cross-relation (:attr:`criterion` ``"cross-relation"``) compares the reference
        estimator's profiles (:meth:`set_reference`; the first car asked for unless set)
        through ``vehicle``'s responses, each bin weighted by its expected sensor noise:
        no filter run. ``"difference"`` runs ``vehicle``'s own estimator and compares its
        profiles; the last car's are kept (another shift of the same car costs two FFTs).
        """
        self.evaluations += 1
        if self.criterion != "difference":
            return self._cross_relation(vehicle, rear_shift_m)
        key = tuple(vehicle.parameters().values())
        if self._last is None or self._last[0] != key:
            _, front, rear, _ = self._estimates(vehicle)
            self.runs += 1
            self._last = (key, front, rear)
        _, front, rear = self._last
        return self._band_residuals(front, rear, rear_shift_m)

    def _band_residuals(self, front, rear, rear_shift_m: float, **compare) -> BandResiduals:
        """:func:`hcobs.pipeline.agreement.band_residuals` of this drive's grid and band
        (``compare``: the cross-relation's ``responses`` and ``noise``)."""
        return band_residuals(
            front,
            rear,
            self.options.dx_m,
            band_cycle_per_m=self.band_cycle_per_m,
            rear_shift_m=rear_shift_m,
            **compare,
        )

    def set_reference(self, vehicle: VehicleModel) -> None:
        """Run ``vehicle``'s estimator once: the cross-relation's reference (one filter run)."""
        _, front, rear, estimators = self._estimates(vehicle)
        self.runs += 1
        self._reference = (front, rear, estimators)

    def _cross_relation(self, vehicle: VehicleModel, rear_shift_m: float) -> BandResiduals:
        """``h_r(θ) F − h_f(θ) R`` of the reference's profiles, ``h`` through the reference
        estimator (module docstring)."""
        if self._reference is None:
            self.set_reference(vehicle)
        front, rear, estimators = self._reference  # type: ignore[misc]
        run_responses = self.run_responses(vehicle, estimators)

        def responses(start, stop, wavenumber):
            h, _ = run_responses(start, stop, wavenumber)
            return h[:, 0], h[:, 1]

        def noise(start, stop, wavenumber):
            return run_responses(start, stop, wavenumber)[1]

        with_noise = all(s.sensor_std for s in self.segments)
        return self._band_residuals(
            front, rear, rear_shift_m, responses=responses, noise=noise if with_noise else None
        )


def _discrete_model(vehicle: VehicleModel, sensor_set, dt_s: float):
    """``(A, C, state_labels)`` of the augmented model (Eq. 40-44), ZOH at ``dt_s`` (Eq. 25).

    The matrices of :func:`hcobs.models.statespace.augmented` built without its
    ``control.StateSpace`` (a tenth of a second of bookkeeping per call on a loaded
    machine, for a 12-state model evaluated hundreds of times).
    """
    import scipy.linalg

    from hcobs.models.statespace import _road_blocks, augmented_state_names, first_order

    Ac, Bc = first_order(vehicle)
    drive, T, _ = _road_blocks(vehicle, Bc, True)
    n_plant, n_road = Ac.shape[0], T.shape[0]
    A = np.block([[Ac, drive], [np.zeros((n_road, n_plant)), T]])
    C1 = sensor_set.output_matrix(vehicle, Ac)
    C = np.hstack([C1, np.zeros((C1.shape[0], n_road))])
    return scipy.linalg.expm(A * dt_s), C, augmented_state_names(vehicle, A.shape[0])


def _stationary_gains(A, C, Q, R) -> tuple[np.ndarray, np.ndarray]:
    """The steady-state filter gain ``K`` and RTS gain ``F = P̄ Aᵀ (P̄⁻)⁻¹`` (one DARE).

    As :func:`hcobs.estimation.kalman.steady_state` without its second, rescaled
    solve and the smoothed covariance (the criterion needs the means only).
    """
    import scipy.linalg

    try:
        Pp = scipy.linalg.solve_discrete_are(A.T, C.T, Q, R)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise InputError(
            f"self-calibration reached a car without a stabilising steady-state filter "
            f"({exc}); give a tighter prior or adapt fewer parameters"
        ) from None
    Pp = 0.5 * (Pp + Pp.T)
    S = C @ Pp @ C.T + R
    K = np.linalg.solve(S, C @ Pp).T
    IKC = np.eye(A.shape[0]) - K @ C
    P = IKC @ Pp @ IKC.T + K @ R @ K.T
    F = np.linalg.solve(Pp, A @ P).T
    return K, F


def _smoothed_means(A, C, K, F, Y, rows, smoother: bool) -> np.ndarray:
    """The steady-state filter's (and RTS smoother's) means of ``rows``, shape (n, len(rows)).

    Filter from ``x(-1|-1) = 0`` with the stationary prior (as the steady-state filter
    of :mod:`hcobs.estimation.kalman`): ``x(k|k) = (I − K C) A x(k−1|k−1) + K y(k)``;
    smoother ``x̂(k) = F x̂(k+1) + (I − F A) x(k|k)`` from ``x̂(N−1) = x(N−1|N−1)``.
    """
    from hcobs.lti.iir import LinearRecursion

    n = A.shape[0]
    filtered = LinearRecursion((np.eye(n) - K @ C) @ A, K).run(Y)
    if not smoother:
        return filtered[:, rows]
    smoothed = np.empty_like(filtered)
    smoothed[-1] = filtered[-1]
    LinearRecursion(F, np.eye(n) - F @ A).run(
        filtered[:-1], filtered[-1], out=smoothed[:-1], reverse=True
    )
    return smoothed[:, rows]


def _segment_estimator(
    vehicle, sensor_set, segment: _Segment, options: EstimateOptions
) -> SteadyStateEstimator:
    """The steady-state filter and smoother of ``vehicle`` on one segment (one DARE)."""
    from hcobs.estimation.noise import augmented_process_covariance, default_process_noise

    A, C, labels = _discrete_model(vehicle, sensor_set, segment.dt_s)
    Qv = default_process_noise(
        vehicle,
        speed_mps=segment.speed_mps,
        dt_s=segment.dt_s,
        road_class=options.road_class,
        model_error_percent=options.model_error_percent,
    )
    Q = augmented_process_covariance(
        labels,
        vehicle,
        profile=segment.profile,  # type: ignore[arg-type]
        vehicle_covariance=Qv,
    )
    K, F = _stationary_gains(A, C, Q, segment.R)
    rows = tuple(labels.index(y) for y in vehicle.road_inputs)
    return SteadyStateEstimator(A, C, K, F, rows, segment.dt_s, options.smoother)


def _segment_tyres(estimator: SteadyStateEstimator, segment: _Segment) -> np.ndarray:
    """Each tyre's smoothed (or filtered) mean in time, shape (n_steps, n_tyres)."""
    e = estimator
    return _smoothed_means(e.A, e.C, e.K, e.F, segment.measurements, list(e.rows), e.smoother)


def _prepare_segment(recording, vehicle, sensor_set, options, start_m) -> _Segment:
    from hcobs.pipeline.estimate import _mean_speed_mps
    from hcobs.pipeline.estimate import _prepare_segment as prepare_as_the_estimate

    prepared = prepare_as_the_estimate(recording, vehicle, sensor_set, options)
    return _Segment(
        measurements=prepared.measurements,
        dt_s=prepared.dt_s,
        R=prepared.R,
        profile=prepared.profile,
        speed_mps=_mean_speed_mps(prepared.recording),
        travel_m=prepared.recording.distance_m(start_m=start_m),
        sensor_std=_sensor_std(sensor_set.kinds, prepared.R, prepared.dt_s, options.highpass_hz),
        speed_spread=_speed_spread(prepared.recording),
    )


def _speed_spread(recording: Recording) -> float:
    """The speed's std at the samples over the segment's mean speed."""
    from hcobs.pipeline.estimate import _mean_speed_mps

    return float(np.std(recording.speed_at_samples())) / _mean_speed_mps(recording)


def _sensor_std(kinds, R: np.ndarray, dt_s: float, highpass_hz) -> dict[str, float]:
    """Each raw sensor's white-noise std that the filter's ``R`` stands for: ``R_ii`` is
    ``σ²`` times the channel's noise gain (:func:`hcobs.estimation.noise.noise_variances`);
    none without a high-pass (``R`` then holds a share of each channel's own spread)."""
    from hcobs.estimation.noise import noise_variances
    from hcobs.signals.channels import CHANNEL_SOURCES

    if highpass_hz is None:
        return {}
    unit = noise_variances(
        kinds, acc_noise_mps2=1.0, gyro_noise_radps=1.0, sample_rate_hz=1.0 / dt_s,
        highpass_hz=highpass_hz,
    )  # fmt: skip
    out: dict[str, float] = {}
    for i, kind in enumerate(kinds):
        out.setdefault(CHANNEL_SOURCES[kind][0], float(np.sqrt(R[i, i] / unit[i])))
    return out


def prepare_drive(
    recording: Recording,
    nominal: VehicleModel,
    options: EstimateOptions | None = None,
    *,
    name: str = "drive",
) -> PreparedDrive:
    """Prepare a drive once for the criterion, as the estimate prepares it.

    The checks of :func:`hcobs.pipeline.estimate.estimate_profile` apply (sample
    rate, moving segments, an observable sensor set); the model must have two axles.

    Raises
    ------
    InputError
        A model without two axles (nothing to compare), and the estimate's errors.
    """
    from hcobs.pipeline.estimate import _usable_segments, check_sample_rate, phone_sensors
    from hcobs.recordings.segments import moving_segments, segment_recording

    options = options or EstimateOptions()
    _check_two_axles(nominal)
    check_sample_rate(recording, nominal)
    usable = _usable_segments(moving_segments(recording), recording)
    sensor_set = phone_sensors(nominal, options.sensors, options.location_m)
    distance = recording.distance_m()
    segments = [
        _prepare_segment(
            segment_recording(recording, s),
            nominal,
            sensor_set,
            options,
            float(distance[s.start_index]),
        )
        for s in usable
    ]
    return PreparedDrive(name, segments, nominal, options)


def _check_two_axles(nominal: VehicleModel) -> None:
    """Self-calibration compares the front and rear estimates: a one-tyre model has none."""
    if len(nominal.road_inputs) != 2:
        raise InputError(
            f"vehicle {nominal.name!r} must have two axles for self-calibration (front and "
            f"rear estimates to compare), got {len(nominal.road_inputs)} tyre(s)"
        )


def _adapted_names(adapt, nominal: VehicleModel) -> tuple[str, ...]:
    """The parameters to adapt, checked: known, not the wheelbase, no repeats."""
    if adapt is None:
        adapt = DEFAULT_ADAPT
    elif isinstance(adapt, str):
        adapt = [a.strip() for a in adapt.split(",") if a.strip()]
    names = tuple(adapt)
    known = [n for n in nominal.parameter_names if n != "L"]
    unknown = [n for n in names if n not in known]
    if unknown or not names or len(set(names)) != len(names):
        got = ", ".join(map(str, unknown)) if unknown else ", ".join(map(str, names)) or "none"
        raise InputError(
            f"adapt must name distinct parameters of {nominal.name} among {', '.join(known)} "
            f"(the wheelbase L is measured, not adapted); got {got}"
        )
    return names


def _prior_relative_std(prior, names: tuple[str, ...], nominal: VehicleModel) -> np.ndarray:
    """Each adapted parameter's prior relative std: ``prior`` (a number or a mapping), else
    the nominal's meta ``<name>_std`` (own unit), else :data:`MASS_PRIOR_RELATIVE_STD` for
    a mass and :data:`DEFAULT_PRIOR_RELATIVE_STD` for the others."""
    given = prior if isinstance(prior, Mapping) else {}
    if prior is not None and not isinstance(prior, Mapping):
        given = dict.fromkeys(names, prior)
    unknown = sorted(set(given) - set(names))
    if unknown:
        raise InputError(
            f"prior must give relative stds of adapted parameters ({', '.join(names)}); "
            f"got {', '.join(map(str, unknown))}"
        )
    out = []
    for name in names:
        value = given.get(name)
        meta_std = nominal.meta.get(name + STD_META_SUFFIX)
        if value is None and isinstance(meta_std, (int, float)) and not isinstance(meta_std, bool):
            value = float(meta_std) / float(getattr(nominal, name))
        if value is None:
            # an axle mass is a spec sheet's (±10 %), the rest a similar car's (±30 %)
            masses = nominal.mass_parameters
            value = MASS_PRIOR_RELATIVE_STD if name in masses else DEFAULT_PRIOR_RELATIVE_STD
        try:
            value = float(value)
        except (TypeError, ValueError):
            value = float("nan")
        if not (np.isfinite(value) and value > 0):
            raise InputError(
                f"prior of {name} must be a positive relative standard deviation (e.g. 0.3 "
                f"for 30 %), got {given.get(name, meta_std)!r}"
            )
        out.append(value)
    return np.array(out)


def _log_bounds(names, nominal: VehicleModel) -> list[tuple[float, float]]:
    """``u`` bounds: ±ln(BOUND_FACTOR); ``Lf`` also within the wheelbase's margins."""
    width = float(np.log(BOUND_FACTOR))
    bounds = []
    for name in names:
        low, high = -width, width
        if name == "Lf":
            L, Lf = nominal.L, nominal.Lf  # type: ignore[attr-defined]
            low = max(low, float(np.log(_LF_MARGIN * L / Lf)))
            high = min(high, float(np.log((1.0 - _LF_MARGIN) * L / Lf)))
        bounds.append((low, high))
    return bounds


class _Problem:
    """The drives' criterion as a function of ``u``: the log-parameters of ``names``, then
    each drive's rear shift, m (a nuisance: module docstring)."""

    def __init__(self, drives, nominal, names, prior_std, progress):
        self.drives, self.nominal, self.names = drives, nominal, names
        self.theta0 = np.array([float(getattr(nominal, n)) for n in names])
        shift_std = REAR_SHIFT_STD_FRACTION * nominal.wheelbase_m
        #: the prior std of every entry of ``u``: relative, then metres
        self.prior_std = np.concatenate([prior_std, np.full(len(drives), shift_std)])
        self.shifts = list(range(len(names), len(names) + len(drives)))
        self.say = progress if progress is not None else (lambda _text: None)
        self.best_criterion = float("inf")
        # every point and difference column evaluated, by u's bytes: the search, the
        # identifiability and the final Fisher ask again for points it already has
        self._known: dict[bytes, list[BandResiduals]] = {}
        self._columns: dict[tuple[bytes, int], list[np.ndarray]] = {}

    @property
    def evaluations(self) -> int:
        """Criterion evaluations so far, over all drives."""
        return sum(drive.evaluations for drive in self.drives)

    def rereference(self, u) -> None:
        """Re-centre each drive's reference estimator at ``u`` (the cross-relation of a
        fixed estimator, :meth:`PreparedDrive.set_reference`); forget the points known."""
        if any(drive.criterion != "difference" for drive in self.drives):
            car = self.vehicle(u)
            for drive in self.drives:
                drive.set_reference(car)
            self._known.clear()
            self._columns.clear()

    def vehicle(self, u) -> VehicleModel:
        values = self.theta0 * np.exp(np.asarray(u, dtype=float)[: len(self.names)])
        return self.nominal.replace(**{n: float(v) for n, v in zip(self.names, values)})

    def residuals(self, u) -> list[BandResiduals]:
        """Each drive's residuals at ``u`` (evaluated once per point)."""
        u = np.asarray(u, dtype=float)
        key = u.tobytes()
        if key not in self._known:
            car = self.vehicle(u)
            self._known[key] = [
                drive.residuals(car, float(u[i])) for drive, i in zip(self.drives, self.shifts)
            ]
        return self._known[key]

    def jacobian(self, u, free) -> tuple[list[BandResiduals], list[np.ndarray]]:
        """The residuals at ``u`` and their forward-difference Jacobians in ``u[free]``."""
        u = np.asarray(u, dtype=float)
        base = self.residuals(u)
        # the shifts first: the drives still hold the base car's profiles
        for i in sorted(free, key=lambda i: i not in self.shifts):
            if (u.tobytes(), i) not in self._columns:
                step = u.copy()
                step[i] += DIFFERENCE_STEP
                self._columns[u.tobytes(), i] = [
                    (moved.residuals - r.residuals) / DIFFERENCE_STEP
                    for moved, r in zip(self.residuals(step), base)
                ]
        columns = [self._columns[u.tobytes(), i] for i in free]
        return base, [np.column_stack([c[d] for c in columns]) for d in range(len(base))]

    def fisher(self, jacobians, variances) -> np.ndarray:
        """Gauss-Newton information ``Σ_d G_dᵀ G_d / τ_d²`` (no prior)."""
        return sum(G.T @ G / v for G, v in zip(jacobians, variances))


def _variances(results: list[BandResiduals]) -> np.ndarray:
    """``τ_d² = J_d / M_d``: each drive's residual variance at the given fit."""
    return np.array([r.criterion / r.residuals.size for r in results])


def _pooled(results: list[BandResiduals]) -> float:
    """The criterion over all drives, each weighted by its residual count."""
    sizes = np.array([r.residuals.size for r in results], dtype=float)
    return float(np.dot(sizes, [r.criterion for r in results]) / sizes.sum())


def _fit(problem: _Problem, u_start, free, variances, bounds, max_calls: int):
    """Minimise ``Φ = ½ ‖[ρ_d / τ_d; u / s]‖²`` over ``u[free]`` (the others held at
    ``u_start``) by :func:`scipy.optimize.least_squares` (trust-region reflective within
    the bounds, the Jacobian by :meth:`_Problem.jacobian`); the best ``u``."""
    import scipy.optimize

    u_start = np.array(u_start, dtype=float)
    scale = np.sqrt(variances)
    inverse_prior = 1.0 / problem.prior_std[free]

    def full(x):
        u = u_start.copy()
        u[free] = x
        return u

    def stacked(x):
        base = problem.residuals(full(x))
        # the best so far: a trust-region probe far off the path would read as a setback
        problem.best_criterion = min(problem.best_criterion, _pooled(base))
        problem.say(
            f"self-calibration: {problem.evaluations} evaluations, "
            f"best criterion {problem.best_criterion:.5g}"
        )
        return np.concatenate([r.residuals / t for r, t in zip(base, scale)] + [x * inverse_prior])

    def jacobian(x):
        _, jacobians = problem.jacobian(full(x), free)
        return np.vstack([G / t for G, t in zip(jacobians, scale)] + [np.diag(inverse_prior)])

    result = scipy.optimize.least_squares(
        stacked,
        u_start[free],
        jac=jacobian,
        bounds=np.array([bounds[i] for i in free]).T,
        method="trf",
        ftol=_FTOL,
        xtol=_XTOL,
        max_nfev=max_calls,
    )
    return full(result.x)


def _shift_bounds(problem: _Problem) -> list[tuple[float, float]]:
    width = 5.0 * float(problem.prior_std[problem.shifts[0]])
    return [(-width, width)] * len(problem.shifts)


def _physical(problem: _Problem, fisher: np.ndarray) -> np.ndarray:
    """The information on the physical parameters with the drives' shifts unknown: the
    Schur complement ``I_pp − I_ps (I_ss + diag(1/σ_s²))⁻¹ I_sp`` (their prior included)."""
    p, s = len(problem.names), problem.shifts
    shift_block = fisher[np.ix_(s, s)] + np.diag(1.0 / problem.prior_std[s] ** 2)
    coupling = fisher[:p, s]
    return fisher[:p, :p] - coupling @ np.linalg.solve(shift_block, coupling.T)


def _posterior(fisher: np.ndarray, prior_std: np.ndarray) -> np.ndarray:
    """Posterior covariance in ``u``: ``(I + diag(1/s²))⁻¹``."""
    return np.linalg.inv(fisher + np.diag(1.0 / prior_std**2))


def _drive_names(records, names) -> list[str]:
    if names is None:
        return [f"drive {k + 1}" for k in range(len(records))]
    names = [str(n) for n in names]
    if len(names) != len(records):
        raise InputError(f"names must give one name per drive ({len(records)}), got {len(names)}")
    return names


def _calls_per_pass(max_evaluations, n_drives: int, n_free: int) -> int:
    """Residual calls of the search per pass (each step costs about ``n_drives (n_free + 1)``
    evaluations with its Jacobian); Gauss-Newton needs 4-10."""
    if max_evaluations is None:
        return 30
    from hcobs._validation import check_int

    total = check_int("max_evaluations", max_evaluations, minimum=1)
    return max(2, total // (2 * n_drives * (n_free + 1)))


def _adapted_vehicle(problem: _Problem, u, std_u, flags, criteria, drive_names) -> VehicleModel:
    """The adapted car, named and with its provenance and stds in meta."""
    car = problem.vehicle(u)
    meta = dict(problem.nominal.meta)
    meta.update(
        {
            "self_calibration_method": METHOD,
            "self_calibration_nominal": problem.nominal.name,
            "self_calibration_drives": list(drive_names),
            "self_calibration_criterion_before": criteria[0],
            "self_calibration_criterion_after": criteria[1],
            "self_calibration_adapted": [n for n, ok in zip(problem.names, flags) if ok],
        }
    )
    for name, ok, s in zip(problem.names, flags, std_u):
        if ok:
            meta[name + STD_META_SUFFIX] = float(getattr(car, name) * s)
    return car.replace(name=f"{problem.nominal.name}-self-calibrated", meta=meta)


def _free_std(fisher: np.ndarray, prior_std: np.ndarray, flags: np.ndarray) -> np.ndarray:
    """Posterior std in ``u`` of the adapted parameters given the held ones (NaN for those)."""
    free = np.flatnonzero(flags)
    std = np.full(prior_std.size, np.nan)
    if free.size:
        covariance = _posterior(fisher[np.ix_(free, free)], prior_std[free])
        std[free] = np.sqrt(np.diag(covariance))
    return std


def _held_mass_prior_std(nominal: VehicleModel, masses: Sequence[str]) -> np.ndarray:
    """Each held mass's relative std: the nominal's meta ``<mass>_std``, else
    :data:`MASS_PRIOR_RELATIVE_STD`."""
    out = []
    for name in masses:
        given = nominal.meta.get(name + STD_META_SUFFIX)
        relative = MASS_PRIOR_RELATIVE_STD
        if isinstance(given, (int, float)) and not isinstance(given, bool) and given > 0:
            relative = float(given) / float(getattr(nominal, name))
        out.append(relative)
    return np.array(out, dtype=float)


def _band_scores(results: list[BandResiduals], jacobians, variances) -> np.ndarray:
    """Each drive's and band's score ``G_bᵀ ρ_b / τ²``, one row per (drive, band)."""
    rows = []
    for r, G, v in zip(results, jacobians, variances):
        for b in np.unique(r.band):
            mine = r.band == b
            rows.append(G[mine].T @ r.residuals[mine] / v)
    return np.array(rows)


def _robust_covariance(results, jacobians, variances, prior_std, free, held) -> np.ndarray:
    """Covariance in ``u[free]``: the band-clustered sandwich (never below the noise's
    posterior) plus the held parameters' (module docstring, "The reported uncertainty")."""
    information = sum(G.T @ G / v for G, v in zip(jacobians, variances))
    prior = np.diag(1.0 / prior_std[free] ** 2)
    posterior = np.linalg.inv(information[np.ix_(free, free)] + prior)
    scores = _band_scores(results, [G[:, free] for G in jacobians], variances)
    sandwich = posterior @ (scores.T @ scores + prior) @ posterior
    # rows and columns of whichever is larger on the diagonal, kept symmetric
    larger = np.diag(sandwich) >= np.diag(posterior)
    covariance = np.where(np.outer(larger, larger), sandwich, posterior)
    sensitivity = posterior @ information[np.ix_(free, held)]
    return covariance + sensitivity @ np.diag(prior_std[held] ** 2) @ sensitivity.T


def _reported_std(problem: _Problem, u, flags) -> np.ndarray:
    """The reported std in ``u`` of the adapted parameters (NaN where held), at ``u``.

    One more Jacobian, with the held masses as further columns (their prior
    :func:`_held_mass_prior_std`): the masses and the unidentifiable parameters stay
    at the nominal, and their uncertainty moves the fitted ones (consider covariance).
    """
    p, nominal = len(problem.names), problem.nominal
    masses = tuple(
        m
        for m in nominal.mass_parameters
        if m not in problem.names
        and (m != SCALE_MASS or SCALE_MASS + STD_META_SUFFIX in nominal.meta)
    )
    prior = np.concatenate([problem.prior_std[:p], _held_mass_prior_std(nominal, masses)])
    wide = _Problem(problem.drives, nominal, problem.names + masses, prior, None)
    u_wide = np.concatenate([u[:p], np.zeros(len(masses)), u[p:]])
    base, jacobians = wide.jacobian(u_wide, list(range(u_wide.size)))
    kept = np.concatenate([flags, np.zeros(len(masses), bool), np.ones(len(wide.shifts), bool)])
    free, held = np.flatnonzero(kept), np.flatnonzero(~kept)
    covariance = _robust_covariance(base, jacobians, _variances(base), wide.prior_std, free, held)
    std = np.full(u_wide.size, np.nan)
    std[free] = np.sqrt(np.diag(covariance))
    return std[:p]


def _result(
    problem, drives, u, fisher, flags, before, after, started_s, reported
) -> SelfCalibrationResult:
    kept = np.concatenate([flags, np.ones(len(drives), dtype=bool)])
    noise_u = _free_std(fisher, problem.prior_std, kept)[: len(problem.names)]
    criteria = (_pooled(before), _pooled(after))
    car = _adapted_vehicle(problem, u, reported, flags, criteria, [d.name for d in drives])
    parameters = {
        name: ParameterFit(
            before=float(theta0),
            after=float(getattr(car, name)),
            std=float(getattr(car, name) * s) if ok else None,
            identifiable=bool(ok),
            noise_std=float(getattr(car, name) * n) if ok else None,
        )
        for name, theta0, s, n, ok in zip(problem.names, problem.theta0, reported, noise_u, flags)
    }
    fits = tuple(
        DriveFit(
            name=d.name,
            n_samples=d.n_samples,
            mean_speed_mps=d.mean_speed_mps,
            criterion_before=b.criterion,
            criterion_after=a.criterion,
            band_cycle_per_m=d.band_cycle_per_m,
            rear_shift_m=float(u[i]),
            criterion=d.criterion,
        )
        for d, b, a, i in zip(drives, before, after, problem.shifts)
    )
    return SelfCalibrationResult(
        vehicle=car,
        nominal=problem.nominal,
        parameters=parameters,
        criterion_before=criteria[0],
        criterion_after=criteria[1],
        identifiable={n: bool(ok) for n, ok in zip(problem.names, flags)},
        drives=fits,
        fisher=_physical(problem, fisher),
        prior_std=problem.prior_std[: len(problem.names)],
        evaluations=problem.evaluations,
        seconds=time.perf_counter() - started_s,
    )


def identifiable_parameters(
    fisher: np.ndarray,
    prior_std: np.ndarray,
    names: Sequence[str] | None = None,
    masses: Collection[str] = (),
) -> np.ndarray:
    """Which parameters the drives determine, from the Fisher information of the criterion.

    In the prior-scaled log-parameters ``v_i = u_i / s_i`` the drives' information is
    ``Ĩ = S I S`` (``S = diag(s)``) and the posterior variance along an eigenvector of
    ``Ĩ`` with eigenvalue ``λ`` is ``1 / (1 + λ)`` of the prior's. The free set is
    identifiable when every direction's posterior std is below
    :data:`IDENTIFIABLE_STD_RATIO` of the prior's (``λ ≥ 1/r² − 1 = 8``). Otherwise
    one parameter of the weakest direction is held and the rest tested again: a mass
    whose weight in it is at least :data:`MASS_PREFERENCE` of the largest (the scale
    the criterion cannot see is anchored at the spec-sheet mass: holding a stiffness
    instead makes the mass and the others follow that stiffness's error), else the
    parameter of the largest weight. An axle mass (a mass other than
    :data:`SCALE_MASS`) is held with the other axle masses: freed beside a held one, a
    mass compensates the held one's error (measured: single drives from Table 6 got worse,
    docs/method.md §16). A direction spread over many parameters (a scale
    of all masses, stiffnesses and dampings) is caught although each parameter's
    marginal std may shrink by ``1/sqrt(p)``.

    Parameters
    ----------
    fisher : ndarray of shape (p, p)
        Information in the log-parameters (no prior).
    prior_std : ndarray of shape (p,)
        The prior's std in the log-parameters (relative std).
    names : sequence of str, optional
        The parameters' names (needed with ``masses``).
    masses : collection of str
        Names of the masses (e.g. ``vehicle.mass_parameters``): held first.

    Returns
    -------
    ndarray of shape (p,) of bool
    """
    s = np.asarray(prior_std, dtype=float)
    scaled = np.asarray(fisher, dtype=float) * np.outer(s, s)
    bar = 1.0 / IDENTIFIABLE_STD_RATIO**2 - 1.0
    labels = list(names or [""] * s.size)
    is_mass = np.array([n in masses for n in labels])
    is_axle = is_mass & np.array([n != SCALE_MASS for n in labels])
    free = list(range(s.size))
    while free:
        eigenvalues, vectors = np.linalg.eigh(scaled[np.ix_(free, free)])
        if eigenvalues[0] >= bar:
            break
        weight = np.abs(vectors[:, 0])
        anchors = np.where(is_mass[free] & (weight >= MASS_PREFERENCE * weight.max()), weight, 0)
        held = free[int(np.argmax(anchors if anchors.any() else weight))]
        # the axle masses are held together: one freed beside a held one takes up the
        # held one's error (docs/method.md §16, "The axle masses, drive by drive")
        free = [i for i in free if i != held and not (is_axle[held] and is_axle[i])]
    flags = np.zeros(s.size, dtype=bool)
    flags[free] = True
    return flags


def criterion_information(drives, vehicle: VehicleModel, names: Sequence[str]) -> np.ndarray:
    """The Fisher information of the drives' criterion in ``ln θ`` of ``names`` at ``vehicle``.

    ``Σ_d G_dᵀ G_d / τ_d²`` (module docstring), ``τ_d² = J_d / M_d`` at ``vehicle``,
    ``G_d`` by forward differences (``len(names) + 1`` filter runs per drive), with
    each drive's rear shift unknown (its prior included, the Schur complement).

    Parameters
    ----------
    drives : PreparedDrive or sequence of PreparedDrive
        From :func:`prepare_drive`.
    vehicle : VehicleModel
        Where to evaluate (e.g. the nominal or an adapted car).
    names : sequence of str
        The parameters, e.g. :data:`DEFAULT_ADAPT`.

    Returns
    -------
    ndarray of shape (p, p)
    """
    drives = [drives] if isinstance(drives, PreparedDrive) else list(drives)
    adapt = _adapted_names(names, vehicle)
    problem = _Problem(drives, vehicle, adapt, np.ones(len(adapt)), None)
    every = range(problem.prior_std.size)
    problem.rereference(np.zeros(len(every)))
    base, jacobians = problem.jacobian(np.zeros(len(every)), every)
    return _physical(problem, problem.fisher(jacobians, _variances(base)))


def self_calibrate(
    recordings,
    nominal: VehicleModel,
    *,
    location_m: float,
    adapt=None,
    options: EstimateOptions | None = None,
    prior=None,
    names: Sequence[str] | None = None,
    progress: Callable[[str], None] | None = None,
    max_evaluations: int | None = None,
    band: str = "speed",
    criterion: str = DEFAULT_CRITERION,
) -> SelfCalibrationResult:
    """Adapt ``nominal``'s parameters to one or more ordinary drives (module docstring).

    Parameters
    ----------
    recordings : Recording or sequence of Recording
        The drives (several are combined: one car, one criterion).
    nominal : VehicleModel
        The starting model and the prior's centre; two axles.
    location_m : float, keyword-only
        Phone location, m behind the front axle (replaces ``options.location_m``).
    adapt : sequence of str or comma-separated str, optional
        The parameters to adapt (default :data:`DEFAULT_ADAPT`).
    options : EstimateOptions, optional
        As the estimate would use them (sensors, noise, road class, grid); the
        evaluator always runs the steady-state filter.
    prior : float or mapping of str to float, optional
        Relative standard deviation of the nominal's parameters (one for all, or per
        name); default each parameter's ``<name>_std`` in ``nominal.meta``, else
        :data:`MASS_PRIOR_RELATIVE_STD` for a mass and :data:`DEFAULT_PRIOR_RELATIVE_STD`
        for the others.
    names : sequence of str, optional
        A name per drive (default ``drive 1``, ...).
    progress : callable, optional
        Called with one-line progress messages.
    max_evaluations : int, optional
        Rough cap of criterion evaluations of the two searches (default: 30 steps
        each); the final Jacobian comes on top.
    criterion : {"cross-relation", "difference"}
        How front and rear are compared: the difference of each candidate's own
        estimates (:data:`DEFAULT_CRITERION`), or the cross-relation (module docstring,
        "The cross-relation"; unbiased at the true car, worse at 70-130 km/h).
    band : {"noise", "speed"}
        How each drive's compared band is chosen: by the drive's speed alone
        (:func:`hcobs.pipeline.agreement.agreement_band`, the default), or by the
        signal-to-noise ratio of the nominal's estimates
        (:meth:`PreparedDrive.select_band`). Measured (Table 6 nominal, 1 km of class C,
        10 % noise, road seeds 1-2 at 70, 100, 130 km/h, 1-3 at 30, 50 km/h): the two
        give the same band, so the same fit, at 30 and 50 km/h; at 70-130 km/h the
        noise cut is lower (0.61, 0.47, 0.37 against 0.72, 0.50, 0.39 cycle/m) and the
        track's IRI error after the fit was not better (largest gap to the true model
        +2.27 against +1.92 points), so it is not the default.

    Returns
    -------
    SelfCalibrationResult

    Raises
    ------
    InputError
        Unknown or repeated parameter names, a model without two axles, a drive too
        short for the criterion's bands, a bad prior, and the estimate's input errors.
    """
    started_s = time.perf_counter()
    options = (options or EstimateOptions()).replace(location_m=location_m)
    records = [recordings] if isinstance(recordings, Recording) else list(recordings)
    if not records:
        raise InputError("recordings must hold at least one drive, got none")
    _check_two_axles(nominal)
    adapt_names = _adapted_names(adapt, nominal)
    prior_std = _prior_relative_std(prior, adapt_names, nominal)
    drive_names = _drive_names(records, names)
    if criterion not in CRITERIA:
        raise InputError(f"criterion must be one of {', '.join(CRITERIA)}, got {criterion!r}")
    drives = [prepare_drive(r, nominal, options, name=n) for r, n in zip(records, drive_names)]
    for drive in drives:
        drive.criterion = criterion if drive.steady else "difference"
    if band == "noise":
        for drive in drives:
            drive.select_band(nominal)
    elif band != "speed":
        raise InputError(f"band must be 'noise' or 'speed', got {band!r}")
    problem = _Problem(drives, nominal, adapt_names, prior_std, progress)
    bounds = _log_bounds(adapt_names, nominal) + _shift_bounds(problem)
    every = list(range(problem.prior_std.size))
    calls = _calls_per_pass(max_evaluations, len(drives), len(every))
    u0 = np.zeros(len(every))
    before = problem.residuals(u0)
    u1 = _fit(problem, u0, every, _variances(before), bounds, calls)
    problem.rereference(u1)
    base, jacobians = problem.jacobian(u1, every)
    information = _physical(problem, problem.fisher(jacobians, _variances(base)))
    flags = identifiable_parameters(information, prior_std, adapt_names, nominal.mass_parameters)
    kept = np.concatenate([flags, np.ones(len(drives), dtype=bool)])
    u2 = np.where(kept, u1, 0.0)
    u2 = _fit(problem, u2, list(np.flatnonzero(kept)), _variances(base), bounds, calls)
    problem.rereference(u2)
    after, jacobians = problem.jacobian(u2, every)
    fisher = problem.fisher(jacobians, _variances(after))
    reported = _reported_std(problem, u2, flags)
    return _result(problem, drives, u2, fisher, flags, before, after, started_s, reported)
