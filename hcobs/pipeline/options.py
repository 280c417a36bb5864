"""The options of :func:`hcobs.pipeline.estimate.estimate_profile`, each default stated once.

:class:`EstimateOptions` is shared by the library and the command line: ``hcobs
estimate`` takes its argparse defaults from ``EstimateOptions()``, so a default
changed here changes both.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from hcobs._validation import (
    InputError,
    check_choice,
    check_finite,
    check_int,
    check_positive,
)
from hcobs.constants import (
    DEFAULT_LOCATION_M,
    DEFAULT_NOISE_PERCENT,
    HIGHPASS_CUTOFF_HZ,
    ISO8608_CLASSES,
)

__all__ = ["FILTERS", "INTERVAL_DRAWS", "PROFILE_MODELS", "EstimateOptions"]

#: The filters :func:`hcobs.pipeline.estimate.estimate_profile` can run.
FILTERS = ("time-varying", "steady-state")

#: Posterior draws for IRI intervals unless told otherwise (``hcobs estimate --iri-intervals``):
#: the interval's ends from mean ± 1.96 sd of the draws' IRIs are within ~13 % of its
#: half-width at 30 draws (the standard error of a standard deviation, 1/sqrt(2 (M - 1))).
INTERVAL_DRAWS = 30

#: How the profile noise matches the ISO road (:func:`hcobs.estimation.noise.profile_noise`).
PROFILE_MODELS = ("mixed", "double-integrator", "random-walk")


@dataclass(frozen=True)
class EstimateOptions:
    """How a recording is turned into a profile (validated on construction).

    Attributes
    ----------
    location_m : float
        Phone location, m behind the front axle (default the paper's 1.8 m,
        :data:`hcobs.constants.DEFAULT_LOCATION_M`). It applies where the body
        pitches: every point of a body that does not pitch moves alike.
    sensors : str or None
        Channels fed to the filter, among ``acc, gyro, vel, disp, angle``; they must
        make the profile observable. Default (None): the paper's four channels that the
        vehicle has (:func:`hcobs.models.sensors.default_sensors`: ``acc,gyro,disp,angle``
        for the half-car, ``acc,disp`` for a body that does not pitch).
    filter : {"time-varying", "steady-state"}
        Time-varying (default, with its converged fast path) or steady-state gain.
    smoother : bool
        Apply RTS smoothing (default True).
    highpass_hz : float or None
        High-pass cut-off, Hz (default 0.15, the paper's); None: no high-pass (only
        with ``integration="exact"``).
    integration : {"spectral", "trapezoid", "exact"}
        How disp, vel and angle are obtained
        (:func:`hcobs.signals.channels.prepare_channels`).
    noise_percent : float
        Sensor noise of acc and gyro as a percent of the recorded signal's standard
        deviation (Eq. 55 convention; default 10, the paper's Case 2 level).
    acc_noise_mps2, gyro_noise_radps : float or None
        The sensor noise in physical units instead (white, per sample).
    road_class : str
        ISO 8608 class for the profile noise ``S`` (default C).
    profile_model : {"mixed", "double-integrator", "random-walk"}
        How ``S`` matches the ISO road.
    model_error_percent : float
        Scale of ``Q`` on the vehicle states (default 0: the model is trusted; see
        :func:`hcobs.estimation.noise.default_process_noise`).
    dx_m : float
        Spacing of the output distance grid, m (default 0.05).
    posterior_samples : int
        Draws of the profiles from the smoother's joint posterior (default 0: none;
        :meth:`hcobs.pipeline.estimate.ProfileEstimate.samples`), e.g. for IRI
        intervals. Needs the smoother.
    seed : int or None
        Seed of those draws (the project's seed policy,
        :func:`hcobs._validation.seed_sequence`: None draws fresh entropy and the
        estimate records it).

    Examples
    --------
    >>> EstimateOptions(sensors="acc,disp").filter
    'time-varying'
    >>> EstimateOptions(dx_m=0)
    Traceback (most recent call last):
    ...
    hcobs._validation.InputError: dx_m must be positive, got 0.0
    """

    location_m: float = DEFAULT_LOCATION_M
    sensors: str | None = None
    filter: str = "time-varying"
    smoother: bool = True
    highpass_hz: float | None = HIGHPASS_CUTOFF_HZ
    integration: str = "spectral"
    noise_percent: float = DEFAULT_NOISE_PERCENT
    acc_noise_mps2: float | None = None
    gyro_noise_radps: float | None = None
    road_class: str = "C"
    profile_model: str = "mixed"
    model_error_percent: float = 0.0
    dx_m: float = 0.05
    posterior_samples: int = 0
    seed: int | None = None

    def __post_init__(self):
        from hcobs.signals.channels import INTEGRATIONS

        check_choice("filter", self.filter, FILTERS)
        check_choice("integration", self.integration, INTEGRATIONS)
        check_choice("profile_model", self.profile_model, PROFILE_MODELS)
        check_choice("road_class", str(self.road_class).upper(), ISO8608_CLASSES)
        checked = {
            "dx_m": check_positive("dx_m", self.dx_m),
            "noise_percent": check_positive("noise_percent", self.noise_percent),
            "model_error_percent": check_positive(
                "model_error_percent", self.model_error_percent, allow_zero=True
            ),
        }
        checked["location_m"] = check_finite("location_m", self.location_m)
        for name in ("highpass_hz", "acc_noise_mps2", "gyro_noise_radps"):
            value = getattr(self, name)
            if value is not None:
                checked[name] = check_positive(name, value)
        if not isinstance(self.smoother, bool):
            raise InputError(f"smoother must be True or False, got {self.smoother!r}")
        checked["posterior_samples"] = check_int(
            "posterior_samples", self.posterior_samples, minimum=0
        )
        if checked["posterior_samples"] and not self.smoother:
            raise InputError("posterior_samples need the smoother's posterior; got smoother=False")
        if self.seed is not None:
            checked["seed"] = check_int("seed", self.seed, minimum=0)
        for name, value in checked.items():
            object.__setattr__(self, name, value)

    def replace(self, **changes) -> EstimateOptions:
        """A copy with some options changed (validated again); unknown names are an error."""
        unknown = sorted(set(changes) - {f.name for f in dataclasses.fields(self)})
        if unknown:
            raise InputError(f"estimate options have no {', '.join(unknown)}")
        return dataclasses.replace(self, **changes)
