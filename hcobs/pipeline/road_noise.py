"""The road model's noise from the drive: sensor noise and road roughness by structured ALS.

:func:`tune_noise` estimates, from one recording, the three intensities the pipeline
otherwise assumes (:mod:`hcobs.estimation.noise`): the white noise of the acc and the
gyro sensor per sample (``acc_noise_mps2``, ``gyro_noise_radps``) and the road's
roughness, reported as the ISO 8608 ``Gd(n0)`` (m³) and its class. It runs a stable
one-step predictor on the prepared channels and fits the autocovariances of its
innovations by the generic autocovariance least squares of
:func:`hcobs.estimation.als.als` (Odelson, Rajamani & Rawlings 2006), with ``Q`` and
``R`` given by three basis matrices (``docs/method.md`` §14).

The ALS model (:func:`road_noise_model`)
----------------------------------------
The filter's augmented model (§3) treats the front and rear profiles as independent.
On a real drive the rear tyre runs the front tyre's road a wheelbase later, and the
innovations of any predictor show it: fitted with independent roads, the ALS puts the
unexplained correlation into the wrong intensities (on a simulated drive it made the
acc noise 8 times too small and the gyro noise 0). The ALS model therefore carries the
delay, and the road's content between the samples at both tyres.

**The road a tyre feels.** A tyre does not follow the road below a length ``b``: a
car tyre's contact patch envelopes it over ≈ 0.1–0.2 m, and the simulated roads are
linear between samples :data:`hcobs.constants.ROAD_DX_M` apart. The model: the ISO
8608 road (waviness 2) is a random walk ``W`` in distance, ``E[dW²] = q_x dx`` with
``q_x = 2π² n0² Gd(n0)``, and the tyre feels its mean over the ``b`` metres before
it, ``ȳ(x) = (1/b) ∫_{x−b}^{x} W``. In second order (all the ALS uses) this is the
random walk's knots ``b`` apart joined by straight lines, at a random phase: the
slope is piecewise constant over ``b``, the PSD ``Gd(n) sinc²(n b)``. At speed ``V``
the window lasts ``τ = b / V`` and the road's rate ``u = dȳ/dt = (W(t) − W(t − τ)) / τ``
(``W`` now in time, ``q_w = q_x V``, :func:`hcobs.estimation.noise.iso8608_rate_intensity`)
has the triangular autocorrelation ``(q_w / τ) max(0, 1 − |r| / τ)``: white as ``τ → 0``
(a road rough at every scale), smooth below ``τ``.

**Front tyre, exact.** With ``s = [x; y_f]`` (the plant :func:`hcobs.models.statespace.plant`,
8 states for the half-car, and the front road ``y_f = ȳ`` at the front tyre),
``ds/dt = Ā s + ē u`` (``Ā = [[A, b_f], [0, 0]]``, ``ē = [0; 1]``) and over a step
``h = dt``::

    s[k+1] = e^{Ā h} s[k] + v[k],     v[k] = ∫ K(t − k h) dW(t),
    K(σ) = (1/τ) ∫_{[0, h] ∩ [σ, σ + τ]} e^{Ā (h − ρ)} ē dρ,    σ ∈ [−τ, h]

(``τ = 0``: ``K(σ) = e^{Ā (h − σ)} ē`` on ``[0, h]``, Van Loan's white-noise
discretisation). ``v[k]`` depends on ``W`` over the step and the ``τ`` before it, so
consecutive ``v`` are correlated over ``m = ⌈(h + τ) / h⌉ − 1`` steps (1 when
``τ ≤ h``, a knot's slope straddling a sample; more at low speed). Each step's ``dW``
is expanded on its pieces (the step cut where the window's edge crosses it, at
``(−τ) mod h``, so that ``K`` is smooth on each) in :data:`ROAD_LEGENDRE_TERMS`
orthonormal Legendre polynomials: ``e[j]``, white, ``E[e eᵀ] = q_w I``, and
``v[k] = Σ_{i=0}^{m} Θ_i e[k − i]`` (:func:`_legendre_terms`), exact but for the
truncation (99.9 % of what the channels see of a step's road noise is kept);
``e[k−1] … e[k−m]`` are states. The road's sample sequence ``y_f[k]`` is thereby
exact too: its increments have the variance ``q_w (h − τ/3)`` (``τ ≤ h``) and the
lag-one correlation ``τ / (6h − 2τ)``, where the road linear between *time* samples
had ``q_w h`` and none.

**Rear tyre, exact** (``rear="exact"``, the default). A tyre ``p`` metres behind runs
``ȳ(t − d)``, ``d = p / V = (D + α) h`` (``D`` whole, ``0 ≤ α < 1``; ``D ≥ 1``: the
tyre at least one sample behind). The plant is linear, so its state is ``x = x_F +
x_R``, the responses to the front and to the rear road; and ``x_R(t) = x_S(t − d)``
where the *shadow plant* ``x_S`` (the plant driven through the rear tyre's input
column ``b_r`` by the front road, undelayed) is sampled ``α h`` early,
``x_S[k] = x_S(k h − α h)``. Over a step, with the front road's sample ``y_f[k]``::

    x_S[k+1] = e^{A h} x_S[k] + F_r y_f[k] + Σ_i Θ^S_i e[k − i],
    F_r = ∫_0^h e^{A (h − ρ)} b_r dρ,
    K_S(σ) = R(σ + α h) − k(−σ) F_r,   R(c) = ∫_0^h e^{A (h − ρ)} b_r k(ρ − c) dρ

(:func:`_shadow_kernel`, ``k(r) = clip(r / τ, 0, 1)``, ``R`` in closed form by
:func:`_ramp_response`): the shadow runs ``ȳ(k h + ρ − α h) = y_f[k] + ∫ (k(ρ − α h −
σ) − k(−σ)) dW``. The same ``e`` drive the front and the shadow, so the steps are cut
at every kink of every kernel: ``(−τ)``, ``(−α h)`` and ``(−α h − τ)`` mod ``h``
(up to 4 pieces, 12 noise terms a step). The rear tyre's effect on the channels at
sample ``k`` is ``s[k − D]``, ``s = C_1 x_S``: a delay line of ``D`` past outputs
(``p`` states each) carries it, and ``y[k] = C_1 x_F[k] + s[k − D] + v[k]``. Exact but
for the Legendre truncation (tested against the windowed Brownian road delayed, in
closed form, to rounding where the kernels are polynomial); ``8 + 1 + 8 + 12 m +
p D`` states (table3, four channels at 100 Hz: 97, 177, 325 at 60, 30, 15 km/h).

**Rear tyre, white** (``rear="white"``). The rear road piecewise linear through the
delayed samples ``(1 − α) d_D + α d_{D+1}``, ``d_D`` and ``(1 − α) d_{D−1} + α d_D``
(kink at ``α h``; two first-order holds, :func:`_rear_columns`) from a delay line of
the front road's samples, ``d_j[k] = y_f[k − j]``, ``j = 1 … D + 1``, **plus** what
the windowed road adds between those samples as a white process noise of the exact
covariance (:func:`_rear_detail_covariance`), without its correlation with the front
road ``D + α`` steps earlier. That omission costs: acc +3…+5 %, ``Gd(n0)`` +2…+6 %,
gyro −8…−13 %, the truth outside the reported intervals and the portmanteau failed
(seeds 31–33, 5 min, *Standard errors*).

**Which model, which b.** :func:`road_noise_model` and :func:`tune_noise` take
``road_window_m`` (``b``, default :data:`DEFAULT_ROAD_WINDOW_M`) and ``rear``.
``road_window_m=None`` is the earlier default, the road linear between *time* samples
at both tyres, ``y_f[k+1] = y_f[k] + w[k]``, ``E[w²] = q_w h``, the plant driven by
first-order holds (:func:`_time_sample_road`): in effect a window ``V h`` locked to the
samples, right at 30 km/h (``V h`` = 8.3 cm, near the simulated road's 7.1 cm below)
and off at other speeds: acc −2.5 / +24 %, gyro +13 / −15 %, ``Gd(n0)`` −12 / +8 % at
15 / 60 km/h (seeds 31–36, 5 min).
For the simulated roads the right window is :data:`DEFAULT_ROAD_WINDOW_M` ``= √2 ·``
:data:`hcobs.constants.ROAD_DX_M`.
The simulated road is linear between samples ``dx`` apart, but those samples are not a
random walk's: they are the ISO harmonic sum up to the Nyquist wavenumber ``1/(2 dx)``,
with up to ``(π/2)²`` less power near it than a random walk sampled at ``dx``. Linear
interpolation is a triangular kernel of variance ``dx²/6``; the window ``b`` a
rectangular one of variance ``b²/12``; they agree, and the two PSDs to second order in
``n``, at ``b = √2 dx``. The estimate is sensitive to ``b`` (the content the model puts
between the samples is what is not sensor noise): on the quarter-car at 30 km/h
(seed 31, 5 min) the acc noise came out −20 %, 0 %, +25 % at ``b`` = 0.05, 0.0707,
0.10 m. For a real road and tyre ``b`` is the tyre's enveloping length, unknown to
±50 %; it should then be calibrated, e.g. from drives at two speeds (the sensor
noise does not change with the speed, the road's content between the samples does).

``V`` is the segment's mean GPS speed. The exact rear's delay line makes the model large
at low speed (325 states at 15 km/h, about 600 at 8 km/h); the rate is never reduced.
Its cost is kept down by three choices: the kernels' exponentials are one batched
call on the distinct times; the Kalman predictor comes from the doubling algorithm
(:func:`_riccati_doubling`) instead of the QZ decomposition that
:func:`hcobs.estimation.kalman.steady_state` uses, and without the RTS smoother's
Lyapunov equation it also solves (whose smoother gain ``P Aᵀ (P⁻)⁻¹`` is
ill-conditioned on this model: the front and the shadow plant are the same plant
driven by one road, so ``P⁻`` is singular to rounding, and scipy warned that the
solution was perturbed); and the predictor's innovations run in blocks
(:func:`hcobs.estimation.als.predictor_innovations`). A 5-minute drive's
``tune_noise`` took 19 s at 15 km/h (325 states) with one BLAS thread on a two-core
machine at load 8, 97 s at load 10–13; ``analysis/als_road_accuracy.py --timing``
measures it against the other models and the generic solvers in one process (at
15 km/h the QZ predictor 187 s against 5 s, the Schur-form recursion 136 s against
2.5 s). A first prototype of the exact rear with the generic solvers took 23 minutes
at 60 km/h.

Parameters, all linear in the innovation autocovariances:

``Q = Gd(n0) · Q_road``
    windowed ``Q_road = q_w I`` on the Legendre coefficients ``e[k]`` of the step's
    road noise (noise input ``G``: ``Θ_0`` into the plant and front road, ``Θ^S_0``
    into each shadow plant, the identity into the buffer); ``rear="white"`` adds the
    rear tyres' road between the samples, ``Q_road = q_w · blockdiag(I, Λ_rear)`` (the
    identity into the plant); the road linear between time samples ``Q_road = q_w h g
    gᵀ`` per m³, ``g = [Γ1; 1]`` (the increment ``w`` into the front road and, through
    the hold, the car; ``G`` the identity on them) (:attr:`RoadNoiseModel.Q_road`);
``R = σ²_acc · R_acc + σ²_gyro · R_gyro``
    each sensor's white noise carried through each prepared channel's chain
    (high-pass; integrations) as :func:`hcobs.estimation.noise.measurement_noise`
    does: ``R_acc`` has :func:`hcobs.estimation.noise.noise_variances` for 1 m/s² on
    ``acc`` and ``disp``, ``R_gyro`` for 1 rad/s on ``gyro`` and ``angle``.

The vehicle's own process noise is left at 0, as the pipeline sets it by default (the
model is trusted).

The procedure
-------------
1. The pipeline's preparation (:func:`hcobs.pipeline.estimate.estimate_profile`): the
   sample rate checked, the drive split into moving segments, each prepared
   (resampled, high-passed, integrated). The **longest usable segment** is fitted:
   the sensor noise is the phone's, the same in every segment, so the longest gives it
   with the smallest spread; the road and the speed (hence the model) change from one
   segment to the next.
2. A predictor with the Kalman gain of the *nominal* noise (``noise_percent`` of the
   signals or the given levels, the ``road_class``) on that model, its innovations
   cut by ``1 / highpass_hz`` (≈ 7 s) at each end, where the preparation settles
   (§9), fitted at ``lags`` lags, by default past the rear tyre's delay
   (:data:`MIN_LAGS`; the ``before`` whiteness).
3. :data:`PASSES` − 1 more passes, each with the gain of the previous estimate: the
   ALS is unbiased for any stable gain, but its spread is smallest near the optimal
   one (Rajamani & Rawlings 2009).

4. The model check (:func:`_model_check`), with the final estimate's gain: the fit
   again at twice the lags (where the record holds ten times as many samples), and on
   the raw channels alone (:func:`raw_channel_model`).

Standard errors
---------------
``std_errors`` is ``hypot(sampling, model)`` per parameter (in ``Gd(n0)`` and in the
noise *variances*; a variance's error becomes the level's by ``δσ = δ(σ²) / (2σ)``):

* *sampling*: the ALS's batch standard error (:mod:`hcobs.estimation.als`), the spread
  over consecutive blocks of the record. A bias of the model is the same in every
  block, so this part cannot see it: on 20-minute drives the gyro noise came out
  +2.6 % ± 2.0 % high with a sampling error of ≈ 2.5 %, and the truth was outside two
  of them in 1 of 6 seeds (seeds 31–36; more often on longer drives).
* *model*: the largest change of the estimate among the alternative fits of step 4,
  taken as a one-sigma bias. A right model gives every alternative the same
  expectation; where the model errs they differ. Fitting the raw channels is the
  telling one: there the integrated channels' noise, which the white, independent
  ``R`` of the all-channel model misdescribes (below), plays no part; the gyro noise
  came out ≈ 3.5 % lower in its level than on all four channels (5-minute drives, 30
  km/h, five seeds), the size of its bias.

A parameter is *identifiable* when the stacked map determines it
(:attr:`hcobs.estimation.als.AlsResult.identifiable`) and its estimate lies more than
two of these standard errors above zero; otherwise it is reported as not identifiable
(None). It is flagged *model-sensitive* (``solver.model_sensitive``) when the model
part exceeds the sampling part: a longer drive will then not make it more accurate.
The model part does not see what every alternative shares (the road model, the
high-pass). With the default model (the window ``b`` = :data:`DEFAULT_ROAD_WINDOW_M`,
the exact rear; ``analysis/als_road_accuracy.py --seeds 31 32 33 --speeds-kmh 15 30 60
--no-lengths --no-iri``, then ``--seeds 34 35 36``), 5-minute drives, mean ± spread
over three seeds, percent:

=========  ===========  ==========  ===========  ==========  =========================
speed      seeds        acc         gyro         Gd(n0)      truth within 2 s.e. (of 3)
=========  ===========  ==========  ===========  ==========  =========================
15 km/h    31–33        +1.0 ± 0.5  +3.7 ± 5.4   −0.2 ± 1.2  acc 2, gyro 3, Gd 3
15 km/h    34–36        +1.1 ± 0.6  +8.6 ± 8.3   −1.1 ± 0.4  acc 2, gyro 2, Gd 3
30 km/h    31–33        +0.4 ± 0.9  +0.8 ± 4.9   −0.7 ± 0.1  acc 3, gyro 3, Gd 3
30 km/h    34–36        +0.6 ± 1.0  +5.3 ± 1.7   −1.1 ± 0.7  acc 3, gyro 3, Gd 3
60 km/h    31–33        +0.3 ± 0.4  +0.4 ± 2.5   −0.6 ± 0.5  acc 3, gyro 3, Gd 3
60 km/h    34–36        −0.1 ± 1.0  −0.1 ± 3.7   −0.4 ± 0.5  acc 3, gyro 3, Gd 3
=========  ===========  ==========  ===========  ==========  =========================

(one gyro flagged model-sensitive, at 15 km/h). Against the drive's length (30 km/h):
acc −0.7 ± 0.6, gyro −5.8 ± 3.7, ``Gd(n0)`` −0.3 ± 3.5 from 60 s and +0.3 ± 0.5,
+2.8 ± 2.0, −0.6 ± 0.1 from 1200 s (seeds 31–33, the truth within 2 standard errors
in all); −1.0 ± 1.5, +5.2 ± 10.9, +0.1 ± 0.5 from 60 s and +1.0 ± 0.3, +3.2 ± 2.2,
−0.7 ± 0.3 from 1200 s (seeds 34–36; at 1200 s the acc within 2 standard errors in 1
of 3, ``Gd(n0)`` in 2 of 3, the gyro in 3 of 3); the gyro is flagged model-sensitive
in all six 1200 s drives: a bias of a few percent, and of about 1 % in the acc, that
every alternative fit shares (the window ``b`` against the simulated road). The earlier models,
same drives: the road linear between time samples gave −2.5 / +24 % acc and −12 / +8 %
``Gd(n0)`` at 15 / 60 km/h (within 2 % at 30 km/h, where ``V h`` = 8.3 cm happens to
be near the simulated road's window of 7.1 cm); the white rear acc +3.1 / +5.2 /
+4.4 %, gyro −7.5 / −13 % / not identifiable, ``Gd(n0)`` +6.1 / +5.7 / +2.3 % at
15 / 30 / 60 km/h (seeds 31–33), the truth outside the intervals. On the quarter-car,
which has no rear tyre, acc +4.0 / +2.6 / +3.1 % and ``Gd(n0)`` −1.2 / −0.9 / −1.0 %
(seeds 31–33; 34–36: +4.4 / +2.9 / +5.6 % and −1.0 / −1.0 / −1.2 %): what remains
there is the window ``b`` against the simulated road's harmonics (*Which model,
which b*).

Whiteness
---------
``whiteness`` tests the innovations of the predictor on the **raw channels** (acc,
gyro; :func:`raw_channel_model`) with the nominal noise (``before``) and with the
estimate (``after``), not those of the all-channel model the ALS fits. The integrated
channels are functions of the acc and gyro records (high-pass, spectral integration,
high-pass): their noise is the integral of the acc or gyro noise, slow (lag-1
autocorrelation 0.999) and correlated with it, while the all-channel model's ``R``
holds it white and independent. Its innovations can therefore never be white, whatever
the noise levels (kept for the record in ``solver.whiteness_all_channels``), and a model
that described that noise exactly would have a singular innovation covariance (four
channels driven by three white noises: road, acc, gyro). The raw channels carry
everything the integrated ones do, and on them the ALS model is right but for the
high-pass and what the road model approximates.

The raw channels are high-passed, and the predictor, linear and time-invariant,
commutes with the high-pass: a right model's innovations are white ones high-passed,
with the high-pass's autocorrelation ``ρ_j ≈ −0.0042`` at lags 1–10, not white. The
portmanteau is therefore taken against that null
(:func:`hcobs.estimation.whiteness.highpass_autocorrelation`; ``docs/method.md`` §14,
*High-passed channels*). Against a white null a right model failed in 31 / 39 / 30 %
of records simulated from this model itself (exact model, 100 records each at 30 / 60 /
15 km/h, ``analysis/whiteness_calibration.py``); against the high-pass's in 5 / 4 /
2 %. From noise 5 times too small or too large (seeds 31–36, 5 minutes, the default
model), both tests failed before in all 36 drives of the table3 car; after, NIS passed
in 10, 12 and 12 of the 12 drives at 15, 30 and 60 km/h, the portmanteau over
:data:`WHITENESS_LAGS` lags in 10, 12 and 12 (against a white null 10, 10 and 8,
``analysis/whiteness_failures.py``). The two failures are one drive, seed 35 at
15 km/h from either assumed noise (p ≈ 1e-14), where the ALS put the gyro noise +19 %
high: the gyro channel alone fails (its lag-1 autocorrelation 7 standard errors above
the null: a too large ``R`` lets the predictor follow too little), and with the true
noise the same drive passes (p = 0.53), as all 36 do. The road linear between time
samples (white null): NIS 12 of 12 and the portmanteau 10 of 12 at 30 km/h, the
portmanteau in none of the 24 at 15 and 60 km/h. On the quarter-car both tests passed
in all 36 (white null). Each channel alone (``channels``) is tested in the raw
channels' predictor where it is raw (against the high-pass's null), in the all-channel
one where it is integrated (its ``"filter"`` says which; white null).

NIS ``after`` compares the innovations with a covariance built from an estimate, whose
few-percent standard error is far larger than the χ² band's ±1.2 % on 30 000 samples:
its band is widened by the standard deviation of the mean NIS that the estimate's
standard errors cause (each parameter moved by its standard error, the predictor
rerun; :func:`hcobs.estimation.whiteness.nis_test`), and ``chi2_band`` keeps the band
of a known covariance.

What it cannot see: noise that is not white per sample (a phone's low-pass, vibration
of a cradle), a model error of the car (it shows up as sensor noise), the road below
the high-pass (0.15 Hz, i.e. waves longer than ``V / 0.15 Hz``), and a speed that
varies much within the segment (the delay then varies).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from hcobs._validation import InputError, check_choice, check_int, check_positive
from hcobs.constants import ROAD_DX_M

if TYPE_CHECKING:
    from hcobs.models.sensors import SensorSet
    from hcobs.pipeline.options import EstimateOptions
    from hcobs.recordings.recording import Recording
    from hcobs.vehicles.base import VehicleModel

__all__ = [
    "DEFAULT_ROAD_WINDOW_M",
    "LAGS_PAST_DELAY",
    "MIN_LAGS",
    "PASSES",
    "REAR_MODELS",
    "RESULT_KEYS",
    "ROAD_LEGENDRE_TERMS",
    "WHITENESS_LAGS",
    "RoadNoise",
    "RoadNoiseModel",
    "raw_channel_model",
    "road_noise_model",
    "tune_noise",
]

#: The road window ``b`` of the simulated roads, m, linear between samples
#: :data:`hcobs.constants.ROAD_DX_M` apart (module docstring, *Which model, which b*):
#: the value to give ``road_window_m`` on them.
DEFAULT_ROAD_WINDOW_M = float(np.sqrt(2.0) * ROAD_DX_M)

#: The fewest lags of the innovation autocovariances fitted by default (0.6 s at
#: 100 Hz); the default is the larger of this and the rear tyre's delay plus
#: :data:`LAGS_PAST_DELAY`, so that the fit sees the rear tyre's echo of the front
#: road, which sets the road apart from the gyro noise. Measured on 5-minute drives
#: (30 km/h, delay 34 samples, three seeds): 15 and 30 lags left the gyro noise
#: +16…+30 % high, 60 and 100 lags +1…+6 % (acc and ``Gd(n0)`` within 2 % in all).
MIN_LAGS = 60

#: Lags beyond the rear tyre's delay (in samples) that the default fits.
LAGS_PAST_DELAY = 30

#: ALS passes: the first with the nominal noise's gain, each next with the previous
#: estimate's.
PASSES = 3

#: Lags of the portmanteau test of the whiteness (0.1 s at 100 Hz: the sensor noise
#: and the wheel hop). On 5-minute drives (30 km/h, seeds 31–35) the raw channels'
#: innovations with the *true* noise pass against the high-pass's null at 10, 65 and
#: 150 lags in all 5 (p ≥ 0.41); against a white null, whose non-centrality grows with
#: the lags (module docstring, *Whiteness*), p fell to 0.014 at 10 lags and 0.031 at 65.
WHITENESS_LAGS = 10

#: The rear tyre's road in the windowed model (``rear``): ``"exact"``, the front's
#: windowed road delayed (a shadow plant and a delay line of its outputs), or
#: ``"white"``, linear between the delayed samples plus an independent white noise of
#: the exact variance (module docstring, *Rear tyre*).
REAR_MODELS = ("exact", "white")

#: The estimated quantities, as the JSON names them.
RESULT_KEYS = ("acc_noise_mps2", "gyro_noise_radps", "road_gd_n0_m3", "road_class")


@dataclass(frozen=True)
class RoadNoiseModel:
    """The discrete model the road's ALS fits (:func:`road_noise_model`).

    Attributes
    ----------
    A : ndarray of shape (n, n)
        Transition: plant, front road, the buffered road noise, the tyres behind (module
        docstring, *The ALS model*).
    C : ndarray of shape (p, n)
        The channels.
    G : ndarray of shape (n, g)
        Noise input (``g``: the road model's noise terms, :attr:`Q_road`).
    Q_road : ndarray of shape (g, g)
        Process covariance for ``Gd(n0) = 1`` m³ (m² and SI units per m³).
    R_sensor : dict of str to ndarray of shape (p, p)
        ``"acc"`` and/or ``"gyro"``: the prepared channels' noise covariance for a
        sensor noise of 1 (m/s² or rad/s) per sample.
    channels : tuple of str
    speed_mps, dt_s : float
    delays_samples : tuple of float
        Each tyre's delay behind the front one, in samples (0 for the front tyre).
    road_window_m : float or None
        The road window ``b`` (None: the road linear between time samples).
    rear : str or None
        The windowed road at the tyres behind (None with no window).
    """

    A: np.ndarray = field(repr=False)
    C: np.ndarray = field(repr=False)
    G: np.ndarray = field(repr=False)
    Q_road: np.ndarray = field(repr=False)
    R_sensor: dict[str, np.ndarray] = field(repr=False)
    channels: tuple[str, ...]
    speed_mps: float
    dt_s: float
    delays_samples: tuple[float, ...]
    road_window_m: float | None = None
    rear: str | None = None

    @property
    def n_states(self) -> int:
        return int(self.A.shape[0])

    def process_covariance(self, gd_n0_m3: float) -> np.ndarray:
        """``G Q Gᵀ`` of a road ``Gd(n0)`` (m³), the full (n, n) covariance."""
        return self.G @ (gd_n0_m3 * self.Q_road) @ self.G.T

    def measurement_covariance(self, sigma: dict[str, float]) -> np.ndarray:
        """``R = Σ σ² R_sensor`` for the sensor noise levels ``sigma`` (per sensor)."""
        return sum(
            (sigma[name] ** 2 * basis for name, basis in self.R_sensor.items()),
            start=np.zeros((len(self.channels),) * 2),
        )


def _expm(M: np.ndarray) -> np.ndarray:
    import scipy.linalg

    return scipy.linalg.expm(M)


def _foh_terms(Az: np.ndarray, Bu: np.ndarray, dt: float) -> tuple:
    """``(Φ, Γ0, Γ1)``: ``z(dt) = Φ z(0) + Γ0 u(0) + Γ1 u(dt)`` for ``u`` linear in time."""
    import scipy.linalg

    n, m = Bu.shape
    if dt <= 0.0:
        return np.eye(n), np.zeros((n, m)), np.zeros((n, m))
    M = np.zeros((n + 2 * m, n + 2 * m))
    M[:n, :n], M[:n, n : n + m] = Az, Bu
    M[n : n + m, n + m :] = np.eye(m)
    E = scipy.linalg.expm(M * dt)
    Phi, Gamma1, Gamma2 = E[:n, :n], E[:n, n : n + m], E[:n, n + m :] / dt
    return Phi, Gamma1 - Gamma2, Gamma2


def _batch_expm(M: np.ndarray, times) -> np.ndarray:
    """``e^{M t}`` for each ``t`` (shape ``(len(times), n, n)``): one batched call on the
    distinct times (the kernels' clipped times repeat: most are 0 or a whole step)."""
    import scipy.linalg

    distinct, where = np.unique(np.atleast_1d(np.asarray(times, float)), return_inverse=True)
    return scipy.linalg.expm(np.multiply.outer(distinct, M))[where]


def _input_integrals(Az: np.ndarray, b: np.ndarray, r) -> tuple[np.ndarray, np.ndarray]:
    """``(F(r), F₂(r))`` (one row per ``r``): ``F(r) = ∫_0^r e^{A σ} b dσ``, ``F₂(r) = ∫_0^r F``,
    the last two columns of ``exp`` of ``[[A, b, 0], [0, 0, 1], [0, 0, 0]] r``."""
    n = Az.shape[0]
    M = np.zeros((n + 2, n + 2))
    M[:n, :n], M[:n, n], M[n, n + 1] = Az, b, 1.0
    E = _batch_expm(M, r)
    return E[:, :n, n], E[:, :n, n + 1]


#: Legendre polynomials per piece of a step that carry the road's white noise
#: (:func:`_legendre_terms`). The plant's response to a piece is smooth over it
#: (the fastest mode of the table3 car, ≈ 70 rad/s, turns 0.7 rad in 10 ms), so few
#: suffice: 3 keep 99.9 % of what the channels see of a step's road noise (the test).
ROAD_LEGENDRE_TERMS = 3


def _window_kernel(Abar, ebar, s: np.ndarray, dt: float, window_s: float) -> np.ndarray:
    """``K(s)`` (rows): the effect on ``[x; y_f]`` at the step's end of the road's white
    noise ``dW`` at ``s`` (s from the step's start), the road being ``dW`` integrated
    (a random walk) and averaged over the ``window_s`` before (module docstring):
    ``(F(dt − clip(s)) − F(dt − clip(s + τ))) / τ`` with ``F`` of ``(Ā, ē)``."""
    start = np.clip(s, 0.0, dt)
    if window_s == 0.0:
        inside = (s >= 0.0) & (s <= dt)
        return (_batch_expm(Abar, dt - start) @ ebar) * inside[:, None]
    end = np.clip(s + window_s, 0.0, dt)
    F = _input_integrals(Abar, ebar, np.concatenate([dt - start, dt - end]))[0]
    return (F[: s.size] - F[s.size :]) / window_s


def _ramp(r: np.ndarray, window_s: float) -> np.ndarray:
    """``k(r)``: how much of a road increment ``r`` seconds old the windowed road holds,
    ``r / τ`` clipped to [0, 1] (a step at ``τ = 0``)."""
    if window_s == 0.0:
        return (r >= 0.0).astype(float)
    return np.clip(r / window_s, 0.0, 1.0)


def _ramp_response(Az, b, c: np.ndarray, dt: float, window_s: float) -> np.ndarray:
    """``R(c) = ∫_0^dt e^{A (dt − ρ)} b k(ρ − c) dρ`` for each ``c`` (rows): the plant's
    response over a step to the windowed road of a unit increment ``c`` seconds after the
    step's start. With ``k(r) = (1/τ) ∫_0^τ H(r − x) dx`` it is ``(1/τ) ∫_c^{c+τ} F(dt −
    clip(u, 0, dt)) du``, in closed form by ``F₂`` (:func:`_input_integrals`)."""
    start = np.clip(c, 0.0, dt)
    if window_s == 0.0:
        return _input_integrals(Az, b, dt - start)[0]
    end = np.clip(c + window_s, 0.0, dt)
    before = np.clip(-c, 0.0, window_s)  # the part of the window before the step
    F, F2 = _input_integrals(Az, b, np.concatenate([[dt], dt - start, dt - end]))
    inner = F2[1 : 1 + c.size] - F2[1 + c.size :]
    return (before[:, None] * F[0] + inner) / window_s


def _shadow_kernel(Az, b, s: np.ndarray, frac: float, dt: float, window_s: float):
    """``K_S(s)`` (rows): the effect of the road's ``dW`` at ``s`` (from step ``k``'s start)
    on the *shadow* plant (module docstring, *Rear tyre*) over its step, beyond the front
    road's sample ``y_f[k]``: the shadow runs ``ȳ(k dt + ρ − frac·dt) = y_f[k] +
    ∫ (k(ρ − frac·dt − s) − k(−s)) dW(s)``, so ``K_S(s) = R(s + frac·dt) − k(−s) R(−∞)``."""
    full = _input_integrals(Az, b, [dt])[0][0]
    return _ramp_response(Az, b, s + frac * dt, dt, window_s) - np.outer(_ramp(-s, window_s), full)


def _legendre_terms(kernel, dt: float, cuts, steps: int, terms: int) -> list[np.ndarray]:
    """``Θ_i`` (i = 0 … steps − 1): ``∫ kernel(s) dW(s) = Σ_i Θ_i e[k − i]``, ``kernel``
    given relative to step ``k``'s start (rows of ``kernel(s)``).

    ``e[j]`` holds the Legendre coefficients (``terms`` per piece, orthonormal, so
    ``E[e eᵀ] = q_w I``) of ``dW`` over the pieces of step ``j``: the step split at
    ``cuts`` (in ``[0, dt)``, where a kernel has a kink), so that the kernels are smooth
    on each piece and a few polynomials carry them (Gauss–Legendre quadrature, ``4 ×
    terms`` nodes a piece).
    """
    inner = sorted({float(c) for c in cuts if 1e-9 * dt < c < (1 - 1e-9) * dt})
    edges = np.array([0.0, *inner, dt])
    nodes, weights = np.polynomial.legendre.leggauss(4 * terms)
    basis = np.array([np.polynomial.legendre.Legendre.basis(o)(nodes) for o in range(terms)])
    lengths = np.diff(edges)
    points = edges[:-1, None] + lengths[:, None] * (nodes + 1.0) / 2.0  # (pieces, nodes)
    # each piece's orthonormal polynomials times the quadrature weights: (pieces, terms, nodes)
    projector = (
        np.sqrt((2 * np.arange(terms) + 1)[None, :, None] / lengths[:, None, None])
        * basis[None]
        * (weights * lengths[:, None] / 2.0)[:, None, :]
    )
    s = points.ravel()[None, :] - dt * np.arange(steps)[:, None]  # (steps, pieces·nodes)
    K = kernel(s.ravel()).reshape(steps, *points.shape, -1)  # (steps, pieces, nodes, rows)
    theta = np.einsum("ipqr,ptq->irpt", K, projector)  # (steps, rows, pieces, terms)
    return list(theta.reshape(steps, K.shape[-1], -1))


def _rear_columns(Az: np.ndarray, b: np.ndarray, delay: float, dt: float) -> dict[int, np.ndarray]:
    """A tyre ``delay`` samples behind the front one: its effect on ``z[k+1]`` per tap ``j``
    (the front road's sample ``y_f[k − j]``).

    Over the step the tyre runs the front road between the times ``k − delay`` and
    ``k + 1 − delay``, which hold the sample ``k − D`` (``D = floor(delay)``) at the
    fraction ``1 − frac`` of the step: its road is taken piecewise linear through the
    front road's samples ``k − D − 1``, ``k − D``, ``k − D + 1`` (the conditional mean of
    a random walk given them), each piece a first-order hold.
    """
    taps = int(np.floor(delay))
    frac = delay - taps
    _, start_a, end_a = _foh_terms(Az, b, frac * dt)
    Phi_b, start_b, end_b = _foh_terms(Az, b, (1.0 - frac) * dt)
    start, kink, end = Phi_b @ start_a, Phi_b @ end_a + start_b, end_b
    return {
        taps + 1: frac * start[:, 0],
        taps: ((1.0 - frac) * start + kink + frac * end)[:, 0],
        taps - 1: (1.0 - frac) * end[:, 0],
    }


def _rear_detail_covariance(Az, b, delay: float, dt: float, window_s: float) -> np.ndarray:
    """Covariance (per unit ``q_w``) of what the road between the samples adds to the
    plant over a step at a tyre ``delay`` samples behind the front one, beyond the
    piecewise-linear road through the samples (:func:`_rear_columns`).

    The tyre runs the windowed road ``ȳ(t) = ∫ k(t − s) dW(s)`` (``k`` the
    :func:`_ramp`) at ``t = σ − delay·dt`` over the step (``σ`` in ``[0, dt]``); the
    linear road through the samples is ``(1 − θ) ȳ(j dt) + θ ȳ(j dt + dt)``. Their
    difference is ``∫ κ(σ, s) dW(s)``, ``κ`` nonzero only within a sample interval and
    the window before it, and its effect on the plant ``∫ K(s) dW(s)`` with ``K(s) =
    ∫ e^{A(dt − σ)} b κ(σ, s) dσ``: the covariance is ``∫ K Kᵀ ds`` (quadrature).
    """
    import scipy.linalg

    taps = int(np.floor(delay))
    frac = delay - taps
    nodes, weights = np.polynomial.legendre.leggauss(64)
    sigma, w_sigma = [], []
    for a, c in ((0.0, frac * dt), (frac * dt, dt)):
        if c > a:
            sigma.append(a + (c - a) * (nodes + 1) / 2)
            w_sigma.append(weights * (c - a) / 2)
    sig, w = np.concatenate(sigma), np.concatenate(w_sigma)
    response = np.array([scipy.linalg.expm(Az * (dt - x)) @ b[:, 0] for x in sig])  # (Nσ, nv)
    t = sig - delay * dt  # the road time the tyre runs, from the front's sample k
    left = np.floor(t / dt - 1e-12) * dt
    theta = (t - left) / dt
    s = np.linspace((-taps - 1) * dt - window_s, (-taps + 1) * dt, 4001)
    kappa = (
        _ramp(t[:, None] - s, window_s)
        - (1 - theta)[:, None] * _ramp(left[:, None] - s, window_s)
        - theta[:, None] * _ramp(left[:, None] + dt - s, window_s)
    )
    K = (response * w[:, None]).T @ kappa  # (nv, Ns)
    return np.trapezoid(K[:, None, :] * K[None, :, :], s, axis=2)


def _sensor_bases(kinds, sample_rate_hz: float, highpass_hz: float) -> dict[str, np.ndarray]:
    """Each sensor's noise through each channel's chain, for a level of 1 (as ``R``)."""
    from hcobs.estimation.noise import noise_variances
    from hcobs.signals.channels import CHANNEL_SOURCES

    unit = noise_variances(
        kinds,
        acc_noise_mps2=1.0,
        gyro_noise_radps=1.0,
        sample_rate_hz=sample_rate_hz,
        highpass_hz=highpass_hz,
    )
    sources = [CHANNEL_SOURCES[kind][0] for kind in kinds]
    return {
        sensor: np.diag([v if s == sensor else 0.0 for v, s in zip(unit, sources)])
        for sensor in ("acc", "gyro")
        if sensor in sources
    }


@dataclass(frozen=True)
class _Road:
    """The plant and its road inputs: ``inputs[0]`` the front tyre's column of ``B``, the
    others' behind it ``delays`` samples (one each)."""

    Ac: np.ndarray
    B: np.ndarray
    inputs: list[int]
    delays: list[float]


def _time_sample_road(road: _Road, dt_s: float, q_w: float, n_taps: int):
    """``(A, G, Q_road)`` with the road linear between time samples at both tyres (the
    option ``road_window_m=None``): ``y_f[k+1] = y_f[k] + w[k]``, ``E[w²] = q_w h``, the
    plant driven by first-order holds of the samples (module docstring)."""
    nv = road.Ac.shape[0]
    n = nv + 1 + n_taps
    A = np.zeros((n, n))
    Phi, start, end = _foh_terms(road.Ac, road.B[:, [road.inputs[0]]], dt_s)
    A[:nv, :nv], A[:nv, nv], A[nv, nv] = Phi, (start + end)[:, 0], 1.0
    # w enters the front road and, through the hold, the car
    noise = np.append(end[:, 0], 1.0)
    for column, delay in zip(road.inputs[1:], road.delays):
        for lag, effect in _rear_columns(road.Ac, road.B[:, [column]], delay, dt_s).items():
            A[:nv, nv + lag] += effect
    for lag in range(1, n_taps + 1):
        A[nv + lag, nv + lag - 1] = 1.0  # y_f[k − lag] one step on
    G = np.zeros((n, nv + 1))
    G[: nv + 1] = np.eye(nv + 1)
    return A, G, q_w * dt_s * np.outer(noise, noise)


def _windowed_road(road: _Road, dt_s: float, q_w: float, n_taps: int, window_s: float):
    """``(A, G, Q_road)`` with the road averaged over the window ``window_s`` (module
    docstring): the front exact, the rear tyres linear between the samples plus their
    road between the samples as a white noise."""
    import scipy.linalg

    nv = road.Ac.shape[0]
    Abar = np.zeros((nv + 1, nv + 1))
    Abar[:nv, :nv], Abar[:nv, nv] = road.Ac, road.B[:, road.inputs[0]]
    ebar = np.eye(nv + 1)[nv]
    thetas = _legendre_terms(
        lambda s: _window_kernel(Abar, ebar, s, dt_s, window_s),
        dt_s,
        [(-window_s) % dt_s],
        int(np.ceil((dt_s + window_s) / dt_s - 1e-9)),
        ROAD_LEGENDRE_TERMS,
    )
    width = thetas[0].shape[1]
    buffer = nv + 1 + n_taps  # first state of e_{k-1}, …, e_{k-m}
    n = buffer + width * (len(thetas) - 1)
    A = np.zeros((n, n))
    A[: nv + 1, : nv + 1] = _expm(Abar * dt_s)
    for i, theta in enumerate(thetas[1:]):
        A[: nv + 1, buffer + i * width : buffer + (i + 1) * width] = theta
        if i:
            block = slice(buffer + i * width, buffer + (i + 1) * width)
            A[block, buffer + (i - 1) * width : buffer + i * width] = np.eye(width)
    detail = np.zeros((nv, nv))
    for column, delay in zip(road.inputs[1:], road.delays):
        b = road.B[:, [column]]
        for lag, effect in _rear_columns(road.Ac, b, delay, dt_s).items():
            A[:nv, nv + lag] += effect
        detail += _rear_detail_covariance(road.Ac, b, delay, dt_s, window_s)
    Q_road = q_w * scipy.linalg.block_diag(np.eye(width), detail)
    for lag in range(1, n_taps + 1):
        A[nv + lag, nv + lag - 1] = 1.0  # y_f[k − lag] one step on
    G = np.zeros((n, width + nv))
    G[: nv + 1, :width] = thetas[0]
    G[:nv, width:] = np.eye(nv)  # the rear tyres' road between the samples
    if len(thetas) > 1:
        G[buffer : buffer + width, :width] = np.eye(width)
    return A, G, Q_road


def _front_kernel(Abar, ebar, dt: float, window_s: float, s: np.ndarray) -> np.ndarray:
    """:func:`_window_kernel` with ``s`` last (for :func:`functools.partial`)."""
    return _window_kernel(Abar, ebar, s, dt, window_s)


def _shadow_step_kernel(Az, b, frac: float, dt: float, window_s: float, s: np.ndarray):
    """:func:`_shadow_kernel` with ``s`` last (for :func:`functools.partial`)."""
    return _shadow_kernel(Az, b, s, frac, dt, window_s)


def _exact_rear_road(road: _Road, dt_s: float, q_w: float, window_s: float, C1: np.ndarray):
    """``(A, G, Q_road, delay_lines)`` with the road averaged over the window ``window_s``
    at every tyre, exactly (module docstring, *Rear tyre*): the front plant and road as
    :func:`_windowed_road`, a shadow plant per tyre behind on the front's road shifted by
    the fraction of its delay, and a delay line of that shadow's outputs.

    State order: ``[x_F, y_f, x_S (one plant per tyre behind), e[k−1] … e[k−m]]`` (the
    small part), then each tyre's line ``[s[k−1], …, s[k−D]]`` (``s = C1 x_S``, ``p``
    states each).
    """
    nv, p = road.Ac.shape[0], C1.shape[0]
    Abar = np.zeros((nv + 1, nv + 1))
    Abar[:nv, :nv], Abar[:nv, nv] = road.Ac, road.B[:, road.inputs[0]]
    ebar = np.eye(nv + 1)[nv]
    whole = [int(np.floor(delay)) for delay in road.delays]
    fracs = [delay - D for delay, D in zip(road.delays, whole)]
    # every kernel's kinks: the window's edge at the front, and shifted by each fraction
    cuts = [(-window_s) % dt_s]
    cuts += [c % dt_s for f in fracs for c in (-f * dt_s, -f * dt_s - window_s)]
    front_steps = int(np.ceil((dt_s + window_s) / dt_s - 1e-9))
    kernels = [functools.partial(_front_kernel, Abar, ebar, dt_s, window_s)]
    steps = [front_steps]
    for column, frac in zip(road.inputs[1:], fracs):
        b = road.B[:, column]
        kernels.append(functools.partial(_shadow_step_kernel, road.Ac, b, frac, dt_s, window_s))
        steps.append(1 + int(np.ceil((frac * dt_s + window_s) / dt_s - 1e-9)))
    terms = [
        _legendre_terms(kernel, dt_s, cuts, count, ROAD_LEGENDRE_TERMS)
        for kernel, count in zip(kernels, steps)
    ]
    width = terms[0][0].shape[1]
    rows = [slice(0, nv + 1)] + [
        slice(nv + 1 + i * nv, nv + 1 + (i + 1) * nv) for i in range(len(fracs))
    ]
    buffer = rows[-1].stop
    blocks = max(steps) - 1
    small = buffer + width * blocks
    n = small + p * sum(whole)
    A, G = np.zeros((n, n)), np.zeros((n, width))

    def block(j: int) -> slice:  # the states of e[k − 1 − j]
        return slice(buffer + j * width, buffer + (j + 1) * width)

    A[rows[0], rows[0]] = _batch_expm(Abar, [dt_s])[0]
    step_exp = _batch_expm(road.Ac, [dt_s])[0]
    for i, column in enumerate(road.inputs[1:]):
        A[rows[i + 1], rows[i + 1]] = step_exp
        A[rows[i + 1], nv] = _input_integrals(road.Ac, road.B[:, column], [dt_s])[0][0]
    for r, theta in zip(rows, terms):
        G[r] = theta[0]
        for j, later in enumerate(theta[1:]):
            A[r, block(j)] += later
    if blocks:
        G[block(0)] = np.eye(width)  # e[k] buffered
    for j in range(1, blocks):
        A[block(j), block(j - 1)] = np.eye(width)  # e[k − j] one step on
    lines, start = [], small
    for r, D in zip(rows[1:], whole):
        A[start : start + p, r] = C1  # s[k] into the line
        for i in range(1, D):
            A[start + i * p : start + (i + 1) * p, start + (i - 1) * p : start + i * p] = np.eye(p)
        lines.append((start, D))
        start += p * D
    return A, G, q_w * np.eye(width), tuple(lines)


def road_noise_model(
    vehicle: VehicleModel,
    sensor_set: SensorSet,
    *,
    speed_mps: float,
    dt_s: float,
    highpass_hz: float,
    road_window_m: float | None = DEFAULT_ROAD_WINDOW_M,
    rear: str = "exact",
) -> RoadNoiseModel:
    """The discrete ALS model of a drive: plant, front road, the other tyres delayed.

    See the module docstring for the equations.

    Parameters
    ----------
    vehicle : VehicleModel
    sensor_set : SensorSet
        The channels (at the phone), e.g. from :func:`hcobs.pipeline.estimate.phone_sensors`.
    speed_mps, dt_s, highpass_hz : float, keyword-only
        Mean speed, m/s; sampling interval, s; the preparation's high-pass, Hz.
    road_window_m : float or None, keyword-only
        The road window ``b``, m (≥ 0; module docstring, *Which model, which b*; default
        :data:`DEFAULT_ROAD_WINDOW_M`, the simulated roads'); None: the road linear
        between time samples (``rear`` then unused).
    rear : {"exact", "white"}, keyword-only
        The windowed road at the tyres behind (:data:`REAR_MODELS`): the front's
        delayed, exactly (default), or linear between the delayed samples plus white
        noise.

    Returns
    -------
    RoadNoiseModel

    Raises
    ------
    InputError
        A tyre less than one sample behind the front one (too fast for the rate); a
        ``rear`` not in :data:`REAR_MODELS`.

    Examples
    --------
    >>> from hcobs.models.sensors import parse_sensors
    >>> from hcobs.vehicles import preset
    >>> car = preset("table3")
    >>> m = road_noise_model(car, parse_sensors("acc,gyro,disp,angle", location_m=1.8,
    ...     vehicle=car), speed_mps=30 / 3.6, dt_s=0.01, highpass_hz=0.15)
    >>> m.n_states, round(m.delays_samples[1], 2)
    (177, 34.44)
    """

    from hcobs.estimation.noise import iso8608_rate_intensity
    from hcobs.models.statespace import plant

    rear = check_choice("rear", rear, REAR_MODELS)
    sys = plant(vehicle, sensor_set)
    Ac, B, C1 = (np.asarray(M, dtype=float) for M in (sys.A, sys.B, sys.C))
    inputs = [sys.find_input(name) for name in vehicle.road_inputs]
    delays = [p / (speed_mps * dt_s) for p in vehicle.tyre_positions_m]
    front = int(np.argmin(delays))
    behind = [i for i in range(len(inputs)) if i != front]
    if any(delays[i] < 1.0 for i in behind):
        raise InputError(
            f"speed {speed_mps * 3.6:.4g} km/h is too fast for the ALS model at {1 / dt_s:g} Hz: "
            "the rear tyre must be at least one sample behind the front one"
        )
    nv = Ac.shape[0]
    n_taps = max((int(np.floor(delays[i])) + 1 for i in behind), default=0)
    road = _Road(Ac, B, [inputs[front]] + [inputs[i] for i in behind], [delays[i] for i in behind])
    q_w = iso8608_rate_intensity(speed_mps, gd_n0_m3=1.0)
    lines: tuple[tuple[int, int], ...] = ()
    if road_window_m is None:
        A, G, Q_road = _time_sample_road(road, dt_s, q_w, n_taps)
    elif rear == "white":
        A, G, Q_road = _windowed_road(road, dt_s, q_w, n_taps, float(road_window_m) / speed_mps)
    else:
        window_s = float(road_window_m) / speed_mps
        A, G, Q_road, lines = _exact_rear_road(road, dt_s, q_w, window_s, C1)
    n = A.shape[0]
    C = np.hstack([C1, np.zeros((C1.shape[0], n - nv))])
    for start, length in lines:
        C[:, start + (length - 1) * C1.shape[0] : start + length * C1.shape[0]] += np.eye(
            C1.shape[0]
        )  # the tyre behind: its shadow's outputs D steps ago
    return RoadNoiseModel(
        A=A,
        C=C,
        G=G,
        Q_road=Q_road,
        R_sensor=_sensor_bases(sensor_set.kinds, 1.0 / dt_s, highpass_hz),
        channels=tuple(sensor_set.kinds),
        speed_mps=float(speed_mps),
        dt_s=float(dt_s),
        delays_samples=tuple(float(d) for d in delays),
        road_window_m=None if road_window_m is None else float(road_window_m),
        rear=None if road_window_m is None else rear,
    )


def _observable_part(model: RoadNoiseModel) -> RoadNoiseModel:
    """The model without its unobservable modes at eigenvalue 1 (same innovations).

    On the raw channels alone (acc, gyro) the whole car and its road lifted by a
    constant is a mode of ``A`` at 1 that no channel sees: no predictor makes it stable
    (:func:`hcobs.estimation.als.als` needs ``A - L C`` Schur stable). Those modes span
    ``V``, the null space of ``[A - I; C]``, which ``A`` leaves invariant; on an
    orthonormal basis ``T`` of its complement ``(Tᵀ A T, C T, Tᵀ G)`` is exact: the
    removed coordinates never reach the outputs nor the kept states.
    """
    import scipy.linalg

    n = model.n_states
    stacked = np.vstack([model.A - np.eye(n), model.C])
    unseen = scipy.linalg.null_space(stacked, rcond=1e-9)
    if unseen.shape[1] == 0:
        return model
    kept = scipy.linalg.null_space(unseen.T)
    return replace(model, A=kept.T @ model.A @ kept, C=model.C @ kept, G=kept.T @ model.G)


def raw_channel_model(
    vehicle: VehicleModel,
    sensor_set: SensorSet,
    *,
    speed_mps: float,
    dt_s: float,
    highpass_hz: float,
    road_window_m: float | None = DEFAULT_ROAD_WINDOW_M,
    rear: str = "exact",
) -> tuple[RoadNoiseModel | None, tuple[int, ...]]:
    """The ALS model on the raw channels of ``sensor_set`` (acc, gyro), observable part.

    The integrated channels (disp, vel, angle) are functions of the acc and gyro
    records (:func:`hcobs.signals.channels.prepare_channels`): their noise is the
    integral of the acc or gyro noise, coloured and correlated with it, which the white,
    independent ``R`` of :func:`road_noise_model` does not describe. On the raw
    channels the model leaves out only the high-pass (0.15 Hz, a fraction ``≈ 0.3 %`` of
    the band) and what the road model approximates (module docstring, *Which model,
    which b*). :func:`tune_noise` tests the whiteness
    of this model's innovations and fits it as a check of the model (module docstring).

    Returns
    -------
    (RoadNoiseModel or None, tuple of int)
        The model (:func:`_observable_part` of :func:`road_noise_model`; None when the
        set has no raw channel) and the raw channels' columns in ``sensor_set``.
    """
    from hcobs.models.sensors import SensorSet
    from hcobs.signals.channels import CHANNEL_SOURCES

    columns = tuple(i for i, c in enumerate(sensor_set) if CHANNEL_SOURCES[c.kind][1] == 0)
    if not columns:
        return None, columns
    raw = SensorSet(tuple(sensor_set.channels[i] for i in columns))
    model = road_noise_model(
        vehicle,
        raw,
        speed_mps=speed_mps,
        dt_s=dt_s,
        highpass_hz=highpass_hz,
        road_window_m=road_window_m,
        rear=rear,
    )
    return _observable_part(model), columns


@dataclass(frozen=True)
class RoadNoise:
    """What :func:`tune_noise` found; :meth:`to_dict` is ``hcobs tune-noise``'s JSON.

    Attributes
    ----------
    acc_noise_mps2, gyro_noise_radps : float or None
        Standard deviation of each sensor's white noise per sample (m/s², rad/s); None
        where the sensor is not used or the record does not determine it.
    road_gd_n0_m3 : float or None
        The front road's ISO 8608 ``Gd(n0)``, m³ (n0 = 0.1 cycle/m).
    road_class : str or None
        Its ISO 8608 class (:func:`hcobs.roads.iso8608.classify`).
    identifiable : dict of str to bool
        For each of :data:`RESULT_KEYS`.
    std_errors : dict of str to float or None
        1σ of the three estimates, same units: ``hypot(sampling, model)`` (module
        docstring, *Standard errors*).
    whiteness : dict
        ``{"before": {"nis": ..., "portmanteau": ..., "channels": {...}}, "after": ...}``,
        each test's ``to_dict()``: the raw channels' predictor
        (:func:`raw_channel_model`) with the nominal noise and with the estimate (module
        docstring, *Whiteness*); ``channels`` each channel alone, its ``"filter"``
        saying which predictor (``"raw channels"`` or ``"all channels"``).
    solver : str
        The ALS's solver (``"nnls"`` for these structured intensities).
    status : str
    lags, passes, n_samples : int
        Lags fitted, ALS passes, innovation samples used.
    residual_norm : float
        Of the last pass's autocovariance fit.
    segment : dict
        The fitted segment (:meth:`hcobs.recordings.segments.MovingSegment.as_dict`).
    model : RoadNoiseModel
    diagnostics : dict
        Added to ``to_dict()["solver"]``: ``sampling_std_errors``, ``model_std_errors``,
        ``model_sensitive`` (by key), ``model_check`` (each alternative fit's values),
        ``whiteness_filter`` and ``whiteness_all_channels`` (the ALS model's own
        predictor on all channels, before and after).
    """

    acc_noise_mps2: float | None
    gyro_noise_radps: float | None
    road_gd_n0_m3: float | None
    road_class: str | None
    identifiable: dict[str, bool]
    std_errors: dict[str, float | None]
    whiteness: dict
    solver: str
    status: str
    lags: int
    passes: int
    n_samples: int
    residual_norm: float
    segment: dict
    model: RoadNoiseModel = field(repr=False)
    diagnostics: dict = field(default_factory=dict, repr=False)

    def estimate_options(self) -> dict[str, float]:
        """The :class:`~hcobs.pipeline.options.EstimateOptions` changes that filter with
        this noise: ``acc_noise_mps2``, ``gyro_noise_radps``, ``road_gd_n0_m3``, each
        only where identifiable (the others keep the assumed noise)."""
        names = ("acc_noise_mps2", "gyro_noise_radps", "road_gd_n0_m3")
        values = {name: getattr(self, name) for name in names}
        return {name: value for name, value in values.items() if value is not None}

    def to_dict(self) -> dict:
        """JSON-ready: :data:`RESULT_KEYS`, ``identifiable``, ``whiteness``, ``solver``.

        ``solver`` holds the solver's name and what the fit used and gave: status, lags,
        passes, samples, residual norm, the standard errors, the segment and the model's
        speed and delay.
        """
        return {
            "acc_noise_mps2": self.acc_noise_mps2,
            "gyro_noise_radps": self.gyro_noise_radps,
            "road_gd_n0_m3": self.road_gd_n0_m3,
            "road_class": self.road_class,
            "identifiable": dict(self.identifiable),
            "whiteness": self.whiteness,
            "solver": {
                "name": self.solver,
                "status": self.status,
                "lags": self.lags,
                "passes": self.passes,
                "n_samples": self.n_samples,
                "residual_norm": self.residual_norm,
                "std_errors": dict(self.std_errors),
                "segment": self.segment,
                "speed_kmh": self.model.speed_mps * 3.6,
                "rear_delay_samples": max(self.model.delays_samples),
                "n_states": self.model.n_states,
                "road_window_m": self.model.road_window_m,
                "rear": self.model.rear,
                **self.diagnostics,
            },
        }


@dataclass(frozen=True)
class _Pass:
    """One predictor run and its ALS fit: the parameters ``[Gd, σ²_acc, σ²_gyro …]``."""

    innovations: np.ndarray
    innovation_covariance: np.ndarray
    fit: Any
    sensors: tuple[str, ...]

    def levels(self) -> tuple[float, dict[str, float]]:
        """``(Gd(n0), {sensor: σ})`` of the fit."""
        theta = np.asarray(self.fit.parameters, dtype=float)
        return float(theta[0]), {s: float(np.sqrt(t)) for s, t in zip(self.sensors, theta[1:])}


#: Models above this many states get their Kalman predictor from
#: :func:`_riccati_doubling`, the others from :func:`hcobs.estimation.kalman.steady_state`.
DENSE_RICCATI_MAX_STATES = 32

#: Iterations of :func:`_riccati_doubling` before it gives up (each squares the horizon
#: of the Riccati recursion: 11 sufficed on the 15 km/h model, 2¹¹ ≈ 2 000 steps).
DOUBLING_MAX_ITERATIONS = 60


def _riccati_doubling(A, C, Q, R) -> np.ndarray:
    """``P̄⁻`` of the filter's DARE ``P = A P Aᵀ − A P Cᵀ (C P Cᵀ + R)⁻¹ C P Aᵀ + Q`` by the
    structure-preserving doubling algorithm (Chu, Fan & Lin, Linear Algebra Appl. 396
    (2005) 55–80), for the large models with delay lines.

    With ``Φ₀ = Aᵀ``, ``G₀ = Cᵀ R⁻¹ C``, ``H₀ = Q`` and ``W = I + G_k H_k``::

        Φ_{k+1} = Φ_k W⁻¹ Φ_k,   G_{k+1} = G_k + Φ_k W⁻¹ G_k Φ_kᵀ,
        H_{k+1} = H_k + Φ_kᵀ H_k W⁻¹ Φ_k

    ``H_k`` is the Riccati recursion's ``P`` after ``2^k`` steps from 0, so it converges
    quadratically to the stabilising solution. A few dense products per iteration
    instead of the QZ decomposition of the ``2n`` pencil
    (:func:`scipy.linalg.solve_discrete_are`): at 325 states 1.3 s against 12 s, the
    same ``P`` to 2e-12 of each entry's scale (the tests).
    """
    import scipy.linalg

    n = A.shape[0]
    phi, G, H = A.T.copy(), C.T @ np.linalg.solve(R, C), np.array(Q, dtype=float)
    identity = np.eye(n)
    for _ in range(DOUBLING_MAX_ITERATIONS):
        factor = scipy.linalg.lu_factor(identity + G @ H)
        # C order: a product with lu_solve's Fortran-ordered result ran 25x slower
        W_phi, W_G = (np.ascontiguousarray(scipy.linalg.lu_solve(factor, M)) for M in (phi, G))
        H_next = H + phi.T @ H @ W_phi
        G = G + phi @ W_G @ phi.T
        phi = phi @ W_phi
        H_next, G = 0.5 * (H_next + H_next.T), 0.5 * (G + G.T)
        change = float(np.abs(H_next - H).max())
        H = H_next
        if change <= 1e-14 * float(np.abs(H).max()):
            return H
    raise InputError(
        f"the road model's Riccati equation did not converge in {DOUBLING_MAX_ITERATIONS} "
        "doubling steps (is the pair (A, C) detectable?)"
    )


def _doubling_predictor(model: RoadNoiseModel, Q: np.ndarray, R: np.ndarray):
    """``(L, S)``: the Kalman predictor's gain ``A P̄⁻ Cᵀ S⁻¹`` and innovation covariance
    ``S = C P̄⁻ Cᵀ + R`` from :func:`_riccati_doubling`."""
    P = _riccati_doubling(model.A, model.C, Q, R)
    S = model.C @ P @ model.C.T + R
    S = 0.5 * (S + S.T)
    # A − L C is checked Schur stable where the gain is used
    # (hcobs.estimation.als.predictor_innovations and als)
    return model.A @ np.linalg.solve(S, model.C @ P).T, S


def _settling_samples(highpass_hz: float, dt_s: float) -> int:
    """Samples cut at each end of the innovations: ``1 / highpass_hz`` seconds, where the
    high-pass and the predictor settle."""
    return int(np.ceil(1.0 / (highpass_hz * dt_s)))


def _predict(model: RoadNoiseModel, Y, gd_n0_m3: float, R: np.ndarray, ends: int):
    """Gain, innovations (ends cut) and prior innovation covariance of the Kalman predictor."""
    from hcobs.estimation.als import predictor_innovations
    from hcobs.estimation.kalman import steady_state

    Q = model.process_covariance(gd_n0_m3)
    if model.n_states > DENSE_RICCATI_MAX_STATES:
        L, S = _doubling_predictor(model, Q, R)
        e = predictor_innovations(model.A, model.C, L, Y)
        return L, e[ends : e.shape[0] - ends], S
    solution = steady_state(model.A, model.C, Q, R)
    L = solution.predictor_gain
    e = predictor_innovations(model.A, model.C, L, Y)
    return L, e[ends : e.shape[0] - ends], solution.innovation_covariance


def _als_pass(model: RoadNoiseModel, Y, gd_n0_m3, R, ends: int, lags: int, solver) -> _Pass:
    """The predictor of ``(Gd(n0), R)`` on ``Y`` and the ALS fit of its innovations."""
    from hcobs.estimation.als import als

    L, e, S = _predict(model, Y, gd_n0_m3, R, ends)
    sensors = tuple(model.R_sensor)
    fit = als(
        model.A,
        model.C,
        L,
        e,
        lags=lags,
        G=model.G,
        Q_basis=[model.Q_road],
        R_basis=[model.R_sensor[s] for s in sensors],
        solver=solver,
        # unweighted: the channel weighting (als's default) fits correlations, and the
        # integrated channels' strongly coloured noise then pulls the acc noise ~70 %
        # high on a simulated 5-minute drive; unweighted it is within 2 % (the tests)
        weighting="none",
    )
    return _Pass(innovations=e, innovation_covariance=S, fit=fit, sensors=sensors)


def _tests(e: np.ndarray, S: np.ndarray, statistic_std: float = 0.0, null=None) -> dict:
    """NIS (against the prior innovation covariance ``S``) and portmanteau of ``e``
    (against the null autocorrelation ``null``; None: white)."""
    from hcobs.estimation.whiteness import nis_test, portmanteau_test

    return {
        "nis": nis_test(e, S, statistic_std=statistic_std).to_dict(),
        "portmanteau": portmanteau_test(
            e, lags=WHITENESS_LAGS, null_autocorrelation=null
        ).to_dict(),
    }


def _mean_nis(e: np.ndarray, S: np.ndarray) -> np.ndarray:
    """Mean NIS of all columns together, then of each column alone."""
    from hcobs.estimation.whiteness import nis_test

    columns = [list(range(e.shape[1]))] + [[i] for i in range(e.shape[1])]
    return np.array([nis_test(e[:, c], S[np.ix_(c, c)]).statistic for c in columns])


@dataclass(frozen=True)
class _Prepared:
    """The fitted segment: its prepared channels, model and nominal noise."""

    Y: np.ndarray
    model: RoadNoiseModel
    R_nominal: np.ndarray
    gd_nominal_m3: float
    ends: int
    segment: dict
    lags: int
    raw: RoadNoiseModel | None
    raw_columns: tuple[int, ...]
    highpass_hz: float


def _check_options(options: EstimateOptions) -> float:
    if options.highpass_hz is None or options.integration == "exact":
        raise InputError(
            "noise estimation needs the phone's preparation (a high-pass and integration "
            f"'spectral' or 'trapezoid'); got highpass_hz={options.highpass_hz}, "
            f"integration={options.integration!r}"
        )
    return float(options.highpass_hz)


def _prepare(
    recording, vehicle, options: EstimateOptions, lags: int | None, road: dict
) -> _Prepared:
    """Step 1 of the module docstring: the longest usable segment, prepared as the pipeline does."""
    from hcobs.estimation.noise import measurement_noise
    from hcobs.pipeline.estimate import (
        _mean_speed_mps,
        _observable_model,
        _usable_segments,
        check_sample_rate,
        phone_sensors,
    )
    from hcobs.recordings.segments import moving_segments, segment_recording
    from hcobs.roads.iso8608 import iso8608_gd_n0
    from hcobs.signals.channels import prepare_channels
    from hcobs.signals.resample import uniform_recording

    highpass_hz = _check_options(options)
    check_sample_rate(recording, vehicle)
    segment = max(
        _usable_segments(moving_segments(recording), recording), key=lambda s: s.n_samples
    )
    piece = uniform_recording(segment_recording(recording, segment))
    dt = float(np.median(np.diff(piece.t_s)))
    sensor_set = phone_sensors(vehicle, options.sensors, options.location_m)
    _observable_model(vehicle, sensor_set, dt)
    kinds = sensor_set.kinds
    Y = prepare_channels(piece, kinds, highpass_hz=highpass_hz, integration=options.integration)
    ends = _settling_samples(highpass_hz, dt)
    timing: dict[str, Any] = {
        "speed_mps": _mean_speed_mps(piece),
        "dt_s": dt,
        "highpass_hz": highpass_hz,
    }
    model = road_noise_model(vehicle, sensor_set, **timing, **road)
    raw, raw_columns = raw_channel_model(vehicle, sensor_set, **timing, **road)
    if lags is None:
        lags = max(MIN_LAGS, int(np.ceil(max(model.delays_samples))) + LAGS_PAST_DELAY)
    if Y.shape[0] - 2 * ends < 10 * lags:
        raise InputError(
            f"recording's longest moving segment is too short for {lags} lags: "
            f"{segment.duration_s:.3g} s, of which {2 * ends * dt:.3g} s settle the high-pass; "
            f"need {(10 * lags + 2 * ends) * dt:.3g} s (ALS needs minutes: see docs)"
        )
    R = measurement_noise(
        piece,
        kinds,
        noise_percent=options.noise_percent,
        acc_noise_mps2=options.acc_noise_mps2,
        gyro_noise_radps=options.gyro_noise_radps,
        highpass_hz=highpass_hz,
        prepared=Y,
    )
    gd = float(iso8608_gd_n0(options.road_class))
    return _Prepared(Y, model, R, gd, ends, segment.as_dict(), lags, raw, raw_columns, highpass_hz)


def _kept(levels: tuple[float, dict[str, float]], previous: tuple[float, dict[str, float]]):
    """The levels of a pass, each one driven to 0 by the bound replaced by the previous one
    (a zero noise has no Kalman gain)."""
    gd, sigma = levels
    gd = gd if gd > 0 else previous[0]
    return gd, {s: v if v > 0 else previous[1][s] for s, v in sigma.items()}


def _nominal_levels(prepared: _Prepared) -> tuple[float, dict[str, float]]:
    """The nominal ``(Gd, σ per sensor)`` behind ``R_nominal`` (its diagonal over the bases)."""
    sigma = {}
    for sensor, basis in prepared.model.R_sensor.items():
        i = int(np.argmax(np.diag(basis)))
        sigma[sensor] = float(np.sqrt(prepared.R_nominal[i, i] / basis[i, i]))
    return prepared.gd_nominal_m3, sigma


def _parameter_keys(sensors: tuple[str, ...]) -> list[str]:
    """The JSON names of an ALS fit's parameters ``[Gd, σ² of each sensor]``."""
    names = {"acc": "acc_noise_mps2", "gyro": "gyro_noise_radps"}
    return ["road_gd_n0_m3", *(names[s] for s in sensors)]


def _by_key(run: _Pass) -> dict[str, float]:
    return dict(zip(_parameter_keys(run.sensors), np.asarray(run.fit.parameters, dtype=float)))


def _levels_by_key(run: _Pass) -> dict[str, float]:
    """An ALS fit's levels by JSON name: ``Gd(n0)`` (m³) and each sensor's std."""
    return {
        key: _level(value, 0.0, i > 0)[0] for i, (key, value) in enumerate(_by_key(run).items())
    }


def _model_spread(final: _Pass, alternatives: list[_Pass]) -> np.ndarray:
    """The model component of each parameter's standard error: the largest change of the
    estimate among the alternative fits (module docstring, *Standard errors*)."""
    theta = _by_key(final)
    spread = dict.fromkeys(theta, 0.0)
    for run in alternatives:
        for key, value in _by_key(run).items():
            if key in spread:
                spread[key] = max(spread[key], abs(value - theta[key]))
    return np.array(list(spread.values()))


def _level(theta: float, error: float, is_variance: bool) -> tuple[float, float]:
    """``(level, its 1σ)``: a variance's becomes the std's by ``δσ = δ(σ²) / (2σ)``."""
    if not is_variance:
        return float(theta), float(error)
    level = float(np.sqrt(max(theta, 0.0)))
    return level, float(error / (2.0 * level)) if level > 0 else float("inf")


def _reported(final: _Pass, model_std: np.ndarray) -> tuple[dict, dict, dict, dict]:
    """``(values, identifiable, std_errors, diagnostics)`` by :data:`RESULT_KEYS`.

    The standard error is ``hypot(sampling, model)`` (the ALS's batch standard error,
    :func:`_model_spread`). A parameter is identifiable when the map determines it and
    its estimate lies at least two of those standard errors above zero
    (:data:`hcobs.estimation.als.DETERMINED_RELATIVE_ERROR`); it is *model-sensitive*
    when its model component exceeds its sampling one.
    """
    from hcobs.estimation.als import DETERMINED_RELATIVE_ERROR
    from hcobs.roads.iso8608 import classify

    fit = final.fit
    theta = np.asarray(fit.parameters, dtype=float)
    sampling = np.asarray(fit.std_errors, dtype=float)
    total = np.hypot(sampling, model_std)
    with np.errstate(invalid="ignore"):
        precise = total <= DETERMINED_RELATIVE_ERROR * np.abs(theta)
    determined = np.asarray(fit.identifiable, dtype=bool) & precise & (theta > 0)
    values: dict = dict.fromkeys(RESULT_KEYS)
    ident = dict.fromkeys(RESULT_KEYS, False)
    errors: dict = dict.fromkeys(RESULT_KEYS[:3])
    parts: dict = {name: dict.fromkeys(RESULT_KEYS[:3]) for name in ("sampling", "model")}
    sensitive: dict = dict.fromkeys(RESULT_KEYS[:3], False)
    for i, key in enumerate(_parameter_keys(final.sensors)):
        level, error = _level(theta[i], total[i], i > 0)
        ident[key] = bool(determined[i])
        values[key] = level if determined[i] else None
        errors[key] = error if np.isfinite(error) else None
        for name, part in (("sampling", sampling[i]), ("model", model_std[i])):
            value = _level(theta[i], part, i > 0)[1]
            parts[name][key] = value if np.isfinite(value) else None
        sensitive[key] = bool(model_std[i] > sampling[i])
    ident["road_class"] = ident["road_gd_n0_m3"]
    if values["road_gd_n0_m3"] is not None:
        values["road_class"] = classify(values["road_gd_n0_m3"])
    diagnostics = {
        "sampling_std_errors": parts["sampling"],
        "model_std_errors": parts["model"],
        "model_sensitive": sensitive,
    }
    return values, ident, errors, diagnostics


@dataclass(frozen=True)
class _Check:
    """The fits after the passes, with the final estimate's gain (module docstring)."""

    all_channels: _Pass
    raw: _Pass | None
    alternatives: dict[str, _Pass]


def _model_check(prepared: _Prepared, levels, lags: int, solver) -> _Check:
    """The final estimate's predictor on all channels (fitted at twice the lags where the
    record allows) and on the raw channels (fitted at ``lags``): the alternative fits."""
    model, Y, ends = prepared.model, prepared.Y, prepared.ends
    longer = 2 * lags
    enough = Y.shape[0] - 2 * ends >= 10 * longer
    R = model.measurement_covariance(levels[1])
    everything = _als_pass(model, Y, levels[0], R, ends, longer if enough else lags, solver)
    alternatives = {f"all_channels_{longer}_lags": everything} if enough else {}
    raw = None
    if prepared.raw is not None:
        R_raw = prepared.raw.measurement_covariance(levels[1])
        Y_raw = Y[:, list(prepared.raw_columns)]
        raw = _als_pass(prepared.raw, Y_raw, levels[0], R_raw, ends, lags, solver)
        alternatives[f"raw_channels_{lags}_lags"] = raw
    return _Check(everything, raw, alternatives)


def _nis_spread(prepared: _Prepared, levels, final: _Pass, total_std: np.ndarray, base):
    """Std of the mean NIS (joint, then per column) that the estimate's standard errors
    cause: each parameter moved by its standard error, the predictor rerun."""
    raw = prepared.raw
    Y_raw = prepared.Y[:, list(prepared.raw_columns)]
    reference = _mean_nis(*base)
    squares = np.zeros_like(reference)
    if raw is None:
        return squares
    theta = np.asarray(final.fit.parameters, dtype=float)
    for i in range(theta.size):
        if not np.isfinite(total_std[i]):
            continue
        gd, sigma = levels[0], dict(levels[1])
        if i == 0:
            gd = theta[0] + total_std[0]
        else:
            sigma[final.sensors[i - 1]] = float(np.sqrt(theta[i] + total_std[i]))
        _, e, S = _predict(raw, Y_raw, gd, raw.measurement_covariance(sigma), prepared.ends)
        squares += (_mean_nis(e, S) - reference) ** 2
    return np.sqrt(squares)


def _channel_tests(kinds, raw_columns, raw_pair, all_pair, spread=None, null=None) -> dict:
    """Each channel alone: a raw one in the raw channels' predictor (its portmanteau
    against the high-pass's ``null``), an integrated one in the all-channel predictor
    (its noise is only modelled there)."""
    out = {}
    for i, kind in enumerate(kinds):
        if i in raw_columns:
            j = raw_columns.index(i)
            e, S = raw_pair
            std = 0.0 if spread is None else float(spread[1 + j])
            tests = _tests(e[:, [j]], S[np.ix_([j], [j])], std, null)
            out[kind] = {**tests, "filter": "raw channels"}
        else:
            e, S = all_pair
            out[kind] = {**_tests(e[:, [i]], S[np.ix_([i], [i])]), "filter": "all channels"}
    return out


def _whiteness_report(prepared: _Prepared, first: _Pass, check: _Check, levels, spread_of):
    """``(whiteness, whiteness of the all-channel predictor)`` before and after."""
    kinds = prepared.model.channels
    all_before = (first.innovations, first.innovation_covariance)
    all_after = (check.all_channels.innovations, check.all_channels.innovation_covariance)
    everything = {"before": _tests(*all_before), "after": _tests(*all_after)}
    raw = prepared.raw
    if check.raw is None or raw is None:
        # no raw channel: the all-channel predictor is the only one there is
        return {
            "before": {
                **everything["before"],
                "channels": _channel_tests(kinds, (), None, all_before),
            },
            "after": {
                **everything["after"],
                "channels": _channel_tests(kinds, (), None, all_after),
            },
        }, everything
    from hcobs.estimation.whiteness import highpass_autocorrelation

    # the raw channels are high-passed, and so (the predictor being linear and
    # time-invariant) are a right model's innovations: the portmanteau's null is the
    # high-pass's autocorrelation, not white (docs/method.md §14, *Whiteness*)
    null = highpass_autocorrelation(
        WHITENESS_LAGS, sample_rate_hz=1.0 / raw.dt_s, highpass_hz=prepared.highpass_hz
    )
    nominal = _nominal_levels(prepared)
    Y_raw = prepared.Y[:, list(prepared.raw_columns)]
    R_nominal = raw.measurement_covariance(nominal[1])
    _, e0, S0 = _predict(raw, Y_raw, nominal[0], R_nominal, prepared.ends)
    raw_after = (check.raw.innovations, check.raw.innovation_covariance)
    spread = spread_of(raw_after)
    columns = prepared.raw_columns
    whiteness = {
        "before": {
            **_tests(e0, S0, null=null),
            "channels": _channel_tests(kinds, columns, (e0, S0), all_before, null=null),
        },
        "after": {
            **_tests(*raw_after, float(spread[0]), null),
            "channels": _channel_tests(kinds, columns, raw_after, all_after, spread, null),
        },
    }
    return whiteness, everything


def tune_noise(
    recording: Recording,
    vehicle: VehicleModel,
    options: EstimateOptions | None = None,
    /,
    *,
    lags: int | None = None,
    passes: int = PASSES,
    solver: str = "CLARABEL",
    road_window_m: float | None = DEFAULT_ROAD_WINDOW_M,
    rear: str = "exact",
    **changes,
) -> RoadNoise:
    """Estimate the acc and gyro sensor noise and the road's ``Gd(n0)`` from a drive.

    The structured ALS of the module docstring on the recording's longest usable moving
    segment, prepared as :func:`hcobs.pipeline.estimate.estimate_profile` prepares it.

    Parameters
    ----------
    recording : Recording
    vehicle : VehicleModel
    options : EstimateOptions, optional
        The estimate's options: ``location_m``, ``sensors``, ``highpass_hz`` and
        ``integration`` as the estimate uses them; the nominal noise of the first pass
        (``noise_percent`` or ``acc_noise_mps2``/``gyro_noise_radps``, ``road_class``).
    lags : int, keyword-only, optional
        Lags of the fitted autocovariances; default the larger of :data:`MIN_LAGS` and
        the rear tyre's delay in samples plus :data:`LAGS_PAST_DELAY` (65 at 30 km/h and
        100 Hz).
    passes : int, keyword-only
        ALS passes (default :data:`PASSES`).
    solver : str, keyword-only
        Passed to :func:`hcobs.estimation.als.als`.
    road_window_m : float or None, keyword-only
        The ALS model's road window, m (:func:`road_noise_model`; default
        :data:`DEFAULT_ROAD_WINDOW_M`, the simulated roads'); None: the road linear
        between time samples.
    rear : {"exact", "white"}, keyword-only
        The windowed road at the tyres behind (:func:`road_noise_model`).
    **changes
        Options to change from ``options`` by name.

    Returns
    -------
    RoadNoise

    Raises
    ------
    InputError
        As :func:`~hcobs.pipeline.estimate.estimate_profile` does; no high-pass or
        ``integration="exact"``; a longest segment too short for ``lags``.
    """
    from hcobs.pipeline.options import EstimateOptions

    options = (options or EstimateOptions()).replace(**changes)
    if lags is not None:
        lags = check_int("lags", lags, minimum=2)
    passes = check_int("passes", passes, minimum=1)
    if road_window_m is not None:
        road_window_m = check_positive("road_window_m", road_window_m, allow_zero=True)
    rear = check_choice("rear", rear, REAR_MODELS)
    road: dict[str, Any] = {"road_window_m": road_window_m, "rear": rear}
    prepared = _prepare(recording, vehicle, options, lags, road)
    lags = prepared.lags
    model = prepared.model
    levels = _nominal_levels(prepared)
    R = prepared.R_nominal
    runs = []
    for _ in range(passes):
        runs.append(_als_pass(model, prepared.Y, levels[0], R, prepared.ends, lags, solver))
        levels = _kept(runs[-1].levels(), levels)
        R = model.measurement_covariance(levels[1])
    final = runs[-1]
    check = _model_check(prepared, levels, lags, solver)
    model_std = _model_spread(final, list(check.alternatives.values()))
    values, identifiable, errors, diagnostics = _reported(final, model_std)
    total_std = np.hypot(np.asarray(final.fit.std_errors, dtype=float), model_std)
    whiteness, everything = _whiteness_report(
        prepared,
        runs[0],
        check,
        levels,
        lambda base: _nis_spread(prepared, levels, final, total_std, base),
    )
    diagnostics["model_check"] = {
        name: _levels_by_key(run) for name, run in check.alternatives.items()
    }
    diagnostics["whiteness_filter"] = _whiteness_filter(prepared)
    diagnostics["whiteness_all_channels"] = everything
    return RoadNoise(
        **values,
        identifiable=identifiable,
        std_errors=errors,
        whiteness=whiteness,
        solver=str(final.fit.solver),
        status=str(final.fit.status),
        lags=lags,
        passes=passes,
        n_samples=int(check.all_channels.innovations.shape[0]),
        residual_norm=float(final.fit.residual_norm),
        segment=prepared.segment,
        model=model,
        diagnostics=diagnostics,
    )


def _whiteness_filter(prepared: _Prepared) -> dict:
    """Which predictor's innovations ``whiteness`` tests (its channels and states)."""
    tested = prepared.raw if prepared.raw is not None else prepared.model
    return {
        "channels": list(tested.channels),
        "n_states": tested.n_states,
        "portmanteau_lags": WHITENESS_LAGS,
    }
