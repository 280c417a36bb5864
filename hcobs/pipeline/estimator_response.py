"""The steady-state estimator's frequency response from the road to each tyre's estimate.

A car's model predicts more than that its front and rear estimates of one wheel path
agree: through the steady-state Kalman filter and RTS smoother, which are linear and
time-invariant on a segment at constant speed, it predicts how each estimate renders
the road. With every tyre on one wheel path, tyre ``j`` (``p_j`` metres behind the
front one, ``τ_j = p_j / V``) meets the front's road ``τ_j`` later. At angular
frequency ``ω`` (temporal, ``ω = 2π n V`` for spatial frequency ``n`` in cycle/m)::

    h_j(ω) = e^{iωτ_j} e^{−iω dt/2} e_jᵀ T(ω) P(ω) G(iω) v(ω),   v_i(ω) = e^{−iωτ_i}

- ``G(s) = C₁ (s I − A_c)⁻¹ B_c``: the car, from each tyre's road to each channel
  (:func:`hcobs.models.statespace.first_order`, the sensors' output rows);
- ``P(ω)``: each prepared channel against the quantity it stands for, real and
  zero-phase (:func:`hcobs.estimation.noise.preparation_gain`, times the integrator's
  own gain :func:`hcobs.signals.preparation.integrator_response`: the trapezoid rule's
  ``(θ cot θ)^p``, ``θ = π f / fs``);
- ``T(ω)``: the filter ``x(k|k) = Φ x(k−1|k−1) + K y(k)``, ``Φ = (I − K C) A``, and the
  smoother ``x̂(k) = F x̂(k+1) + (I − F A) x(k|k)``, so with ``z = e^{iω dt}``
  ``T = (I − F z)⁻¹ (I − F A) (I − Φ z⁻¹)⁻¹ K``;
- ``e^{iωτ_j}``: on the distance grid tyre ``j``'s estimate is moved back to where the
  front one read the same road; ``e^{−iω dt/2}``: the grid places each state half a
  sample ahead (:mod:`hcobs.pipeline.tyres`). The grid's cubic interpolation, common to
  both tyres, is left out (it attenuates by under 1 % up to 1 cycle/m at 50 km/h and
  100 Hz).

So on the grid the estimates' Fourier coefficients are ``F̂ = h_f Z + noise`` and
``R̂ = h_r Z + noise``, ``Z`` the road's. A correct model's smoother renders the two
tyres a little differently (``h_f ≠ h_r``: the filter treats their roads as
independent and shrinks each towards its prior), so even the true car's estimates
disagree by ``|h_f − h_r|²`` of the road's power (measured on a noise-free drive of the
Table 3 car, 1 km of class C at 30 and 50 km/h: 1-6e-4 per band, matched band by band
by this response), and the disagreement's minimum moves off the true car (``Iz``
+0.9 %, ``kf`` −1.5 %). The cross-relation ``h_r F̂ − h_f R̂`` has no road left at
the model that produced the data, whatever ``Z`` (:mod:`hcobs.pipeline.agreement`).

The same path carries the sensor noise: :func:`estimator_responses` also gives each
raw sensor's white noise (``σ`` per sample) through the preparation and the
estimator, to each tyre on the grid.

Conventions: frequencies of the grid's DFT ``X(n) = Σ x(x_m) e^{−2πi n x_m}`` (the
transfers are evaluated at ``+ω``); a segment at the constant speed ``V`` (a varying
speed is approximated by its mean); ``dt_s`` the filter's sample interval.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hcobs.vehicles.base import VehicleModel

__all__ = ["SteadyStateEstimator", "estimator_responses"]


@dataclass(frozen=True)
class SteadyStateEstimator:
    """The constant-gain estimator of one segment (discrete, ``dt_s``).

    Attributes
    ----------
    A, C : ndarray
        The augmented model's transition and output matrices.
    K : ndarray
        The steady-state filter gain.
    F : ndarray
        The RTS smoother gain ``P̄ Aᵀ (P̄⁻)⁻¹``.
    rows : tuple of int
        The states of the tyres' roads (``vehicle.road_inputs`` order).
    dt_s : float
    smoother : bool
        Smoothed (True) or filtered estimates.
    """

    A: np.ndarray
    C: np.ndarray
    K: np.ndarray
    F: np.ndarray
    rows: tuple[int, ...]
    dt_s: float
    smoother: bool = True

    def transfer(self, omega_radps: np.ndarray, inputs: np.ndarray) -> np.ndarray:
        """The tyres' estimates of channel inputs ``inputs`` (shape (n_freq, n_ch, m)):
        ``e_jᵀ T(ω) inputs``, shape (n_freq, n_tyres, m)."""
        n = self.A.shape[0]
        identity = np.eye(n)
        z = np.exp(1j * omega_radps * self.dt_s)[:, None, None]
        phi = (identity - self.K @ self.C) @ self.A
        filtered = np.linalg.solve(identity - phi / z, self.K @ inputs)
        if self.smoother:
            filtered = np.linalg.solve(
                identity - self.F * z, (identity - self.F @ self.A) @ filtered
            )
        return filtered[:, list(self.rows), :]


def _channel_gains(kinds, frequency_hz, *, sample_rate_hz, highpass_hz, integration) -> np.ndarray:
    """``P``: each prepared channel against its quantity, shape (n_freq, n_channels)."""
    from hcobs.estimation.noise import preparation_gain
    from hcobs.signals.channels import CHANNEL_SOURCES
    from hcobs.signals.preparation import integrator_response

    columns = []
    for kind in kinds:
        order = CHANNEL_SOURCES[kind][1]
        if highpass_hz is None:
            gain = np.ones_like(frequency_hz)
        elif order == 0 or integration == "exact":
            # high-passed once (the exact reference's integrals too)
            gain = preparation_gain("acc", frequency_hz, sample_rate_hz=sample_rate_hz,
                                    highpass_hz=highpass_hz)  # fmt: skip
        else:
            gain = preparation_gain(kind, frequency_hz, sample_rate_hz=sample_rate_hz,
                                    highpass_hz=highpass_hz)  # fmt: skip
        if order and integration != "exact":  # the integrator's own gain: (θ cot θ)^p, or 1
            gain = gain * integrator_response(frequency_hz, sample_rate_hz=sample_rate_hz,
                                              n_integrations=order, method=integration)  # fmt: skip
        columns.append(gain)
    return np.column_stack(columns)


def _delays(vehicle: VehicleModel, speed_mps: float, omega_radps: np.ndarray) -> np.ndarray:
    """``e^{−iωτ_j}``, shape (n_freq, n_tyres)."""
    tau_s = np.asarray(vehicle.tyre_positions_m, dtype=float) / speed_mps
    return np.exp(-1j * omega_radps[:, None] * tau_s[None, :])


def estimator_responses(
    vehicle: VehicleModel,
    sensor_set,
    estimator: SteadyStateEstimator,
    wavenumber_cycle_per_m,
    *,
    speed_mps: float,
    highpass_hz: float | None,
    integration: str = "spectral",
    sensor_std: dict[str, float] | None = None,
) -> tuple[np.ndarray, np.ndarray | None]:
    """``h_j`` of each tyre (module docstring) and, given ``sensor_std``, each raw sensor's
    white noise through the preparation and the estimator, on the grid.

    The noise's response is ``e^{iωτ_j} e_jᵀ T(ω) P(ω) σ_s / (iω)^{p}`` per channel fed
    by sensor ``s`` (``p`` its integrations): the grid DFT of tyre ``j``'s estimate of
    sensor noise alone has ``E|N_j|² = M (V dt / dx) Σ_s |r_js|²`` over ``M`` grid rows
    (spacing ``dx``). One pass through the estimator serves both.

    Parameters
    ----------
    vehicle : VehicleModel
        The car the estimator was built for (also the one that drives the road).
    sensor_set : hcobs.models.sensors.SensorSet
        The channels (their order is the estimator's).
    estimator : SteadyStateEstimator
    wavenumber_cycle_per_m : array_like of shape (n_freq,)
        Spatial frequencies, cycle/m, positive.
    speed_mps : float
        The segment's speed.
    highpass_hz, integration :
        The channels' preparation (as in :class:`hcobs.pipeline.options.EstimateOptions`).
    sensor_std : dict of str to float, optional
        ``σ`` of each raw sensor (``"acc"`` m/s², ``"gyro"`` rad/s) per sample.

    Returns
    -------
    h : ndarray of shape (n_freq, n_tyres), complex
        1 for an estimator that renders the road exactly.
    r : ndarray of shape (n_freq, n_tyres, n_sensors), complex, or None
        Sensors in sorted order; None without ``sensor_std``.
    """
    from hcobs.models.statespace import first_order
    from hcobs.signals.channels import CHANNEL_SOURCES

    n = np.asarray(wavenumber_cycle_per_m, dtype=float)
    omega = 2.0 * np.pi * n * speed_mps
    Ac, Bc = first_order(vehicle)
    delays = _delays(vehicle, speed_mps, omega)
    # the car's response to the one road under all tyres, (n_freq, n_states, 1)
    plant = np.linalg.solve(
        1j * omega[:, None, None] * np.eye(Ac.shape[0]) - Ac, (Bc @ delays.T).T[:, :, None]
    )
    gains = _channel_gains(
        sensor_set.kinds, omega / (2 * np.pi), sample_rate_hz=1.0 / estimator.dt_s,
        highpass_hz=highpass_hz, integration=integration,
    )  # fmt: skip
    sources = sorted(sensor_std or {})
    inputs = np.zeros((n.size, len(sensor_set.kinds), 1 + len(sources)), dtype=complex)
    inputs[:, :, :1] = gains[:, :, None] * (sensor_set.output_matrix(vehicle, Ac) @ plant)
    for i, kind in enumerate(sensor_set.kinds):
        sensor, order = CHANNEL_SOURCES[kind]
        if sensor in sources:
            column = 1 + sources.index(sensor)
            inputs[:, i, column] = gains[:, i] * sensor_std[sensor] / (1j * omega) ** order  # type: ignore[index]
    # the grid places each state half a sample ahead (hcobs.pipeline.tyres)
    half_sample = np.exp(-0.5j * omega * estimator.dt_s)[:, None, None]
    out = estimator.transfer(omega, inputs) * half_sample / delays[:, :, None]
    return out[:, :, 0], (out[:, :, 1:] if sources else None)
