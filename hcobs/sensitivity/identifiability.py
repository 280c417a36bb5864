"""Identifiability from a hump drive: Fisher information, Cramér–Rao bounds, correlations.

The information is built from the relative sensitivities of
:func:`hcobs.sensitivity.hump_sensitivity` under white Gaussian measurement
noise (see :func:`identifiability`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hcobs._validation import InputError, check_finite, check_positive
from hcobs.constants import DEFAULT_LOCATION_M
from hcobs.models.sensors import TYPICAL_NOISE_STD, parse_sensors
from hcobs.sensitivity.hump import DEFAULT_HUMP_SPEED_MPS, HumpSensitivity, hump_sensitivity
from hcobs.sensitivity.systems import SENSITIVITY_PARAMETERS, _check_parameters
from hcobs.vehicles.halfcar import HalfCar

__all__ = ["DEFAULT_NOISE_STD", "Identifiability", "identifiability"]

#: Default white measurement noise per 100 Hz sample (for :func:`identifiability`):
#: :data:`hcobs.models.sensors.TYPICAL_NOISE_STD`.
DEFAULT_NOISE_STD = TYPICAL_NOISE_STD


@dataclass(frozen=True, eq=False)
class Identifiability:
    """Fisher information of a hump drive and the Cramér–Rao bounds (:func:`identifiability`).

    Attributes
    ----------
    parameters : tuple of str
        All parameters reported (``mr`` included when it follows from the total mass).
    estimated : tuple of str
        The free parameters of the Fisher information (without ``mr`` if the total
        mass is known).
    fisher : ndarray of shape (n_estimated, n_estimated)
        Fisher information in relative coordinates ``θ_i = Δp_i / p_i`` (dimensionless).
    crb_relative : ndarray of shape (n_parameters,)
        Cramér–Rao bound of the standard deviation of each parameter, as a fraction
        of its value (``inf`` if the information is singular).
    correlation : ndarray of shape (n_parameters, n_parameters)
        Correlations of the parameter estimates at the bound.
    channels : tuple of str
    noise_std : tuple of float
        White noise standard deviation per sample of each channel (its unit).
    location_m : float
    speed_mps : float
    total_mass_known : bool
    condition_number : float
        Of the Fisher information after scaling to unit diagonal.
    n_samples : int
    """

    parameters: tuple
    estimated: tuple
    fisher: np.ndarray
    crb_relative: np.ndarray
    correlation: np.ndarray
    channels: tuple
    noise_std: tuple
    location_m: float
    speed_mps: float
    total_mass_known: bool
    condition_number: float
    n_samples: int

    def strongest_correlations(self, count: int = 3) -> list[tuple[str, str, float]]:
        """The ``count`` largest ``|correlation|`` pairs, as (p_i, p_j, value)."""
        n = len(self.parameters)
        pairs = [
            (self.parameters[i], self.parameters[j], float(self.correlation[i, j]))
            for i in range(n)
            for j in range(i + 1, n)
        ]
        pairs.sort(key=lambda t: -abs(t[2]))
        return pairs[:count]


def _noise_for(channels, noise_std):
    if noise_std is None:
        noise_std = DEFAULT_NOISE_STD
    out = []
    for ch in channels:
        if ch.label in noise_std:
            value = noise_std[ch.label]
        elif ch.kind in noise_std:
            value = noise_std[ch.kind]
        else:
            raise InputError(
                f"noise_std must give a level for channel {ch.label} "
                f"(keys: channel kinds or labels), got keys {sorted(noise_std)}"
            )
        out.append(check_positive(f"noise_std of {ch.label}", value))
    return np.array(out)


def identifiability(
    vehicle: HalfCar,
    *,
    location_m: float = DEFAULT_LOCATION_M,
    speed_mps: float = DEFAULT_HUMP_SPEED_MPS,
    sensors=None,
    noise_std=None,
    total_mass_known: bool = True,
    parameters=SENSITIVITY_PARAMETERS,
    sensitivity: HumpSensitivity | None = None,
    max_condition: float = 1e14,
    **drive,
) -> Identifiability:
    """Fisher information of a hump drive, Cramér–Rao bounds and parameter correlations.

    With white Gaussian noise of standard deviation ``σ_c`` on channel ``c`` at every
    sample ``k``, the Fisher information of the relative parameter changes
    ``θ_i = Δp_i / p_i`` is::

        F_ij = Σ_k Σ_c (p_i ∂y_c(k)/∂p_i) (p_j ∂y_c(k)/∂p_j) / σ_c²

    and ``sqrt((F⁻¹)_ii)`` bounds the standard deviation of an unbiased estimate of
    ``p_i`` as a fraction of ``p_i``. The response from the profile does not change
    when every mass, inertia, damping and stiffness is scaled by the same factor, so
    without further knowledge ``F`` is singular; the paper's calibration (Eq. 8)
    fixes the total mass, ``mr = m_total − mH − mf``, which is the default here: the
    free parameters then exclude ``mr``, whose bound and correlations follow from
    ``Δmr = −ΔmH − Δmf``.

    Parameters
    ----------
    vehicle : HalfCar
    location_m : float
        Phone location, m behind the front axle (the channels: acc there and gyro).
    speed_mps : float
        Drive speed, m/s (default 10 km/h).
    sensors : str or SensorSet, optional
        Measured channels; default ``acc`` at ``location_m`` and ``gyro``.
    noise_std : mapping, optional
        Noise standard deviation per sample by channel kind or label, in the channel's
        unit; default :data:`DEFAULT_NOISE_STD`.
    total_mass_known : bool
        Fix the total mass (default True). If False, the information of all parameters.
    parameters : sequence of str
        Default all of :data:`SENSITIVITY_PARAMETERS` (must contain mH, mf, mr when the
        total mass is known).
    sensitivity : HumpSensitivity, optional
        Precomputed sensitivities for these parameters and channels (else simulated).
    max_condition : float
        The information counts as singular (bounds ``inf``, correlations NaN) when its
        condition number after scaling to unit diagonal exceeds this (default 1e14;
        reported as ``condition_number``).
    **drive
        Further options of :func:`hump_sensitivity` (hump shape and size, dt, ...).

    Returns
    -------
    Identifiability

    Examples
    --------
    >>> from hcobs.vehicles import preset
    >>> ident = identifiability(preset("table3"), location_m=2.87)
    >>> bool(ident.crb_relative[ident.parameters.index("ktr")]
    ...      < ident.crb_relative[ident.parameters.index("ktf")])
    True
    """
    params = _check_parameters(parameters)
    loc = check_finite("location_m", location_m)
    sensor_set = parse_sensors("acc,gyro" if sensors is None else sensors, location_m=loc)
    if total_mass_known and not {"mH", "mf", "mr"} <= set(params):
        raise InputError("parameters must include mH, mf and mr when the total mass is known")
    sigma = _noise_for(list(sensor_set), noise_std)
    if sensitivity is None:
        sensitivity = hump_sensitivity(
            vehicle, parameters=params, sensors=sensor_set, speed_mps=speed_mps, **drive
        )
    elif sensitivity.parameters != params or sensitivity.channels != sensor_set.labels:
        raise InputError("sensitivity must be computed for the same parameters and channels")
    S = sensitivity.relative / sigma[None, None, :]  # (n_steps, n_par, n_ch)
    G, free = _relative_coordinates(vehicle, params, total_mass_known=total_mass_known)
    J = np.einsum("kpc,pf->kcf", S, G).reshape(-1, len(free))
    fisher = J.T @ J
    crb, corr, cond = _cramer_rao(fisher, G, check_positive("max_condition", max_condition))
    for array in (fisher, crb, corr):
        array.flags.writeable = False
    return Identifiability(
        parameters=params,
        estimated=tuple(params[i] for i in free),
        fisher=fisher,
        crb_relative=crb,
        correlation=corr,
        channels=sensor_set.labels,
        noise_std=tuple(float(s) for s in sigma),
        location_m=loc,
        speed_mps=float(sensitivity.speed_mps),
        total_mass_known=bool(total_mass_known),
        condition_number=cond,
        n_samples=int(sensitivity.time_s.size),
    )


def _relative_coordinates(
    vehicle: HalfCar, params: tuple[str, ...], *, total_mass_known: bool
) -> tuple[np.ndarray, list[int]]:
    """``G`` (n_par, n_free) mapping the free relative changes to all of them, and the free ones.

    With the total mass known, ``mr`` is not free: ``Δmr/mr = −(mH/mr) ΔmH/mH − (mf/mr) Δmf/mf``.
    """
    n = len(params)
    if not total_mass_known:
        return np.eye(n), list(range(n))
    G = np.eye(n)
    imr = params.index("mr")
    for name in ("mH", "mf"):
        G[imr, params.index(name)] = -getattr(vehicle, name) / vehicle.mr
    free = [i for i in range(n) if i != imr]
    return G[:, free], free


def _cramer_rao(
    fisher: np.ndarray, G: np.ndarray, max_condition: float
) -> tuple[np.ndarray, np.ndarray, float]:
    """Bounds (fraction of each value), correlations and the condition number of ``fisher``.

    The information is scaled to unit diagonal before it is inverted; beyond
    ``max_condition`` it counts as singular (bounds ``inf``, correlations NaN).
    """
    d = np.sqrt(np.diag(fisher))
    scaled = fisher / np.outer(d, d)
    sv = np.linalg.svd(scaled, compute_uv=False)
    cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else math.inf
    n = G.shape[0]
    if cond > max_condition:
        return np.full(n, math.inf), np.full((n, n), np.nan), cond
    inv = np.linalg.solve(scaled, np.eye(fisher.shape[0])) / np.outer(d, d)
    cov = G @ inv @ G.T
    crb = np.sqrt(np.maximum(np.diag(cov), 0.0))
    return crb, cov / np.outer(crb, crb), cond
