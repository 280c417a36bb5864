"""Recording + vehicle -> road profile under both tyres -> IRI (the paper's section 4).

Steps of :func:`estimate_profile`:

1. **Preparation** (:mod:`hcobs.signals.preparation`): jittered time stamps are resampled by
   time stamp and short gaps filled (:func:`uniform_recording`, with a warning); acc and gyro are
   high-passed at 0.15 Hz (zero-phase Butterworth) and integrated to the
   displacement at the phone (twice) and the pitch angle (once), each integration
   followed by the same high-pass. ``integration="exact"`` uses a simulation's exact
   displacement and angle instead (SPEC section 7, Case 1 reference variant).
2. **Model**: the augmented 12-state model (Eq. 40–44) of the given vehicle, the
   chosen channels at the phone location, discretised at the recording's rate
   (Eq. 25). The sensor set must make the profile observable.
3. **Noise**: ``R`` from the sensor noise of acc and gyro (physical, or ``noise_percent``
   of their standard deviation, Eq. 55), carried through each channel's preparation
   chain (:func:`measurement_noise`), ``S`` from the ISO 8608 class and the
   mean speed (:func:`hcobs.estimation.noise.profile_noise`), ``Q`` on the vehicle velocities
   as an unmodelled force of ``model_error_percent`` of each coordinate's
   acceleration (:func:`default_process_noise`; 0 by default: in simulation a
   non-zero ``Q`` did not reduce the IRI error of the Table 6 model error and
   increased it without model error).
4. **Filter and smoother** (:mod:`hcobs.estimation.kalman`): time-varying (default, with its
   converged fast path) or steady-state; RTS smoothing unless turned off.
5. **Distance**: the rear axle is at road distance 0 at the first sample and moves
   with the GPS speed (linear between fixes, held outside); the front tyre is the
   wheelbase ahead. Both time-domain profiles are interpolated linearly onto a
   common grid every ``dx_m`` (0.05 m), with their standard deviations.
6. **Track** (beyond the paper): in the pitch half-car both tyres run on one wheel
   path, so the front and rear estimates at a road distance are two estimates of the
   same elevation, made a wheelbase apart in time through different dynamic paths.
   :func:`combine_tyres` weights them by their inverse posterior variances into the
   *track* estimate (``track_m``). With model error their biases tend to have
   opposite signs (a wrong ``Lf`` moves response from one axle to the other):
   Case 2 at 30 km/h, Table 6 model, IRI error front 4.5 %, rear 7.7 %, track 3.0 %
   (``python -m analysis.estimation_cases``; how these depend on the reading of
   Table 6's unreadable entries: ``python -m analysis.table6_readings``).

Known limitation, record ends: the 0.15 Hz high-pass and the integrations of step 1
settle over about ``1 / highpass_hz`` (≈ 7 s) at each end of the record, and the
posterior standard deviations do not include that error (``R`` assumes stationary
channels). Measured with the true model and no noise (class C road, 1000 m): at
30 km/h the ends are as good as the middle (within 1.2 mm RMS, the front's first
25 m 3.8 mm); at 50 and 70 km/h the last 25 m are off by 10–12 mm RMS against
1.2–1.5 mm mid-road, while ``front_std_m`` and ``rear_std_m`` stay below 0.8 mm.
The error lies near the cut-off (above 0.5 Hz the last 25 m are within 3.5 mm, above
1 Hz within 1.7 mm), so the IRI is not affected: at 50 km/h the 200 m windows at
the ends have the IRI ratio of mid-road windows within 0.2 points. Drive a few
seconds beyond both ends of a stretch whose profile (not only IRI) is assessed.

Conventions: SI units; arrays time first; sample ``k`` at ``t_s[k]``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hcobs._validation import InputError, check_choice, check_positive
from hcobs.models.sensors import parse_sensors

__all__ = [
    "PIPELINE_CHANNELS",
    "ProfileEstimate",
    "combine_tyres",
    "default_process_noise",
    "estimate_profile",
    "measurement_noise",
    "noise_variances",
    "preparation_gain",
    "prepare_channels",
    "uniform_recording",
]

#: Channels the pipeline can feed the filter from one phone.
PIPELINE_CHANNELS = ("acc", "gyro", "vel", "disp", "angle")


@dataclass(frozen=True)
class ProfileEstimate:
    """Estimated road profiles under both tyres, in time and on a distance grid.

    Attributes
    ----------
    distance_m : ndarray of shape (n_grid,)
        Road distance of the grid, m, every ``dx_m`` from 0 (rear axle at the first
        sample) to the front tyre's last position.
    front_m, rear_m : ndarray of shape (n_grid,)
        Estimated profile under the front and rear tyre at those distances, m; NaN
        where that tyre did not pass.
    front_std_m, rear_std_m : ndarray of shape (n_grid,)
        Their posterior standard deviations, m (from the filter or smoother
        covariance; NaN where the tyre did not pass).
    track_m, track_std_m : ndarray of shape (n_grid,)
        Both tyres' estimates combined (:func:`combine_tyres`): the wheel path's
        profile and its standard deviation, m; the one tyre's estimate where only
        one has passed (the first and the last wheelbase).
    time_s : ndarray of shape (n_steps,)
    front_time_m, rear_time_m, front_time_std_m, rear_time_std_m : ndarray of shape (n_steps,)
        The same in time (the estimates of ``yf`` and ``yr`` at each sample).
    rear_distance_m : ndarray of shape (n_steps,)
        Road distance of the rear axle at each sample (front = rear + L).
    measurements : ndarray of shape (n_steps, n_channels)
        The prepared channels fed to the filter.
    channels : tuple of str
    location_m, dt_s, dx_m : float
    filter : str
        ``"time-varying"`` or ``"steady-state"``.
    smoothed : bool
    integration : str
    highpass_hz : float
    log_likelihood : float
    R, Q, S : ndarray
        The noise covariances used (discrete).
    vehicle_name : str
    """

    distance_m: np.ndarray
    front_m: np.ndarray
    rear_m: np.ndarray
    front_std_m: np.ndarray
    rear_std_m: np.ndarray
    track_m: np.ndarray
    track_std_m: np.ndarray
    time_s: np.ndarray
    front_time_m: np.ndarray
    rear_time_m: np.ndarray
    front_time_std_m: np.ndarray
    rear_time_std_m: np.ndarray
    rear_distance_m: np.ndarray
    measurements: np.ndarray = field(repr=False)
    channels: tuple[str, ...]
    location_m: float
    dt_s: float
    dx_m: float
    filter: str
    smoothed: bool
    integration: str
    highpass_hz: float
    log_likelihood: float
    R: np.ndarray = field(repr=False)
    Q: np.ndarray = field(repr=False)
    S: np.ndarray = field(repr=False)
    vehicle_name: str
    wheelbase_m: float

    def front_profile(self):
        """The front-tyre estimate as a :class:`hcobs.roads.profile.Profile` (where it exists)."""
        return self._profile(self.front_m)

    def rear_profile(self):
        """The rear-tyre estimate as a :class:`hcobs.roads.profile.Profile` (where it exists)."""
        return self._profile(self.rear_m)

    def track_profile(self):
        """Both tyres combined (:func:`combine_tyres`) as a :class:`hcobs.roads.profile.Profile`."""
        return self._profile(self.track_m)

    def _profile(self, values):
        from hcobs.roads.profile import Profile

        ok = np.isfinite(values)
        return Profile(self.distance_m[ok], values[ok])

    def columns(self) -> dict[str, np.ndarray]:
        """The CSV columns ``distance_m, front_m, rear_m, front_std_m, rear_std_m, track_m,
        track_std_m``."""
        return {
            "distance_m": self.distance_m,
            "front_m": self.front_m,
            "rear_m": self.rear_m,
            "front_std_m": self.front_std_m,
            "rear_std_m": self.rear_std_m,
            "track_m": self.track_m,
            "track_std_m": self.track_std_m,
        }


def prepare_channels(
    recording, channels, *, highpass_hz: float | None = 0.15, integration: str = "spectral"
) -> np.ndarray:
    """The filter's measurements from a recording, shape (n_steps, len(channels)).

    ``acc`` and ``gyro`` are high-passed; ``vel`` and ``disp`` are the single and
    double integral of ``acc``, ``angle`` the integral of ``gyro``, each by
    :func:`hcobs.signals.preparation.integrate` (high-pass, integrate, high-pass). With
    ``highpass_hz=None`` nothing is high-passed (only sensible with
    ``integration="exact"``, the noise-free Case 1 reference). With
    ``integration="exact"`` the recording's exact ``disp_m`` and ``angle_rad``
    columns (from a simulation) are used for ``disp`` and ``angle``.
    """
    from hcobs.signals.preparation import highpass, integrate

    integration = check_choice("integration", integration, ("spectral", "trapezoid", "exact"))
    fs = recording.sample_rate_hz
    acc, gyro = recording.acc_mps2, recording.gyro_radps

    def hp(x):
        return x if highpass_hz is None else highpass(x, sample_rate_hz=fs, cutoff_hz=highpass_hz)

    def integral(x, n):
        if highpass_hz is None:
            raise InputError("highpass_hz=None needs integration='exact' for vel, disp, angle")
        return integrate(
            x, sample_rate_hz=fs, n_integrations=n, cutoff_hz=highpass_hz, method=integration
        )

    columns = []
    for kind in channels:
        if kind == "acc":
            columns.append(hp(acc))
        elif kind == "gyro":
            columns.append(hp(gyro))
        elif kind in ("disp", "angle") and integration == "exact":
            exact = recording.disp_m if kind == "disp" else recording.angle_rad
            if exact is None:
                raise InputError(
                    "integration='exact' needs a recording with the exact disp_m "
                    "and angle_rad columns (a simulation's)"
                )
            columns.append(hp(exact))
        elif kind == "vel":
            if integration == "exact":
                raise InputError("integration='exact' has no exact vel column; drop vel")
            columns.append(integral(acc, 1))
        elif kind == "disp":
            columns.append(integral(acc, 2))
        elif kind == "angle":
            columns.append(integral(gyro, 1))
        else:
            raise InputError(f"channels must be among {', '.join(PIPELINE_CHANNELS)}; got {kind!r}")
    return np.column_stack(columns)


def measurement_noise(
    recording,
    channels,
    *,
    noise_percent: float = 10.0,
    acc_noise_mps2: float | None = None,
    gyro_noise_radps: float | None = None,
    highpass_hz: float | None = 0.15,
    prepared=None,
) -> np.ndarray:
    """Measurement covariance ``R`` (diagonal) of the prepared channels, from the sensor noise.

    The sensor noise is white with standard deviation ``σ_acc`` (m/s²) and ``σ_gyro``
    (rad/s): given in physical units, or by the paper's Eq. 55 convention as
    ``noise_percent`` of the recorded signal's standard deviation. Each prepared
    channel carries that noise through its own preparation chain, so its variance is
    the white-noise variance times the chain's noise gain::

        R_ii = σ² · (2 / fs) ∫₀^{fs/2} |G_p(f) / (j 2π f)^p|² df

    with ``G_p`` the zero-phase gain of :func:`hcobs.signals.preparation.preparation_response`
    (``p`` = 0 for acc and gyro, 1 for vel and angle, 2 for disp). The integrated
    channels are thus weighted by the noise they really carry (strongly reduced at
    high frequency, dominated by the band near the high-pass), instead of an
    arbitrary share of their signal. Without a high-pass (``highpass_hz=None``, the
    exact Case 1 variant) the integrated channels get ``noise_percent`` of their own
    standard deviation (``prepared`` must then be given).

    Returns
    -------
    ndarray of shape (n_channels, n_channels)
    """
    fs = recording.sample_rate_hz
    pct = check_positive("noise_percent", noise_percent) / 100.0
    sigma = {
        "acc": (
            check_positive("acc_noise_mps2", acc_noise_mps2)
            if acc_noise_mps2 is not None
            else pct * float(np.std(recording.acc_mps2))
        ),
        "gyro": (
            check_positive("gyro_noise_radps", gyro_noise_radps)
            if gyro_noise_radps is not None
            else pct * float(np.std(recording.gyro_radps))
        ),
    }
    if highpass_hz is None:
        variances = [
            sigma[_SOURCE[kind][0]] ** 2
            if _SOURCE[kind][1] == 0
            else (pct * float(np.std(prepared[:, i]))) ** 2
            for i, kind in enumerate(channels)
        ]
        return np.diag(variances)
    return np.diag(
        noise_variances(
            channels,
            acc_noise_mps2=sigma["acc"],
            gyro_noise_radps=sigma["gyro"],
            sample_rate_hz=fs,
            highpass_hz=highpass_hz,
        )
    )


#: Raw sensor and number of integrations behind each prepared channel.
_SOURCE = {
    "acc": ("acc", 0),
    "gyro": ("gyro", 0),
    "vel": ("acc", 1),
    "disp": ("acc", 2),
    "angle": ("gyro", 1),
}


def preparation_gain(
    kind: str, frequency_hz, *, sample_rate_hz: float, highpass_hz: float = 0.15
) -> np.ndarray:
    """Zero-phase gain of a prepared channel relative to the true quantity it stands for.

    ``acc`` and ``gyro`` are high-passed once (``|H_b|²``, zero-phase Butterworth of
    :func:`hcobs.signals.preparation.highpass`); ``vel``, ``angle`` and ``disp`` go through
    :func:`hcobs.signals.preparation.integrate` (``|H_b|^(2 (p + 1))``, ``p`` integrations).

    Parameters
    ----------
    kind : str
    frequency_hz : array_like
    sample_rate_hz, highpass_hz : float, keyword-only

    Returns
    -------
    ndarray, same shape as ``frequency_hz``, in [0, 1].
    """
    from hcobs.signals.preparation import DEFAULT_ORDER, preparation_response

    f = np.asarray(frequency_hz, dtype=float)
    _, p = _SOURCE[kind]
    if p == 0:
        w = (np.abs(f) / highpass_hz) ** (2 * DEFAULT_ORDER)
        return w / (1.0 + w)
    return preparation_response(
        np.abs(f), sample_rate_hz=sample_rate_hz, n_integrations=p, cutoff_hz=highpass_hz
    )


def noise_variances(
    channels,
    *,
    acc_noise_mps2: float,
    gyro_noise_radps: float,
    sample_rate_hz: float,
    highpass_hz: float = 0.15,
) -> np.ndarray:
    """Variance of white sensor noise after each channel's preparation chain.

    ``σ² (2 / fs) ∫₀^{fs/2} |G_p(f) / (2π f)^p|² df`` with ``G_p`` the
    :func:`preparation_gain` and ``σ`` the acc (m/s²) or gyro (rad/s) noise std.

    Returns
    -------
    ndarray of shape (n_channels,), channel units squared.
    """
    sigma = {
        "acc": check_positive("acc_noise_mps2", acc_noise_mps2),
        "gyro": check_positive("gyro_noise_radps", gyro_noise_radps),
    }
    fs = check_positive("sample_rate_hz", sample_rate_hz)
    f = np.geomspace(1e-5, 0.5 * fs, 20001)
    out = []
    for kind in channels:
        base, p = _SOURCE[kind]
        gain = preparation_gain(kind, f, sample_rate_hz=fs, highpass_hz=highpass_hz)
        gain = gain / (2 * np.pi * f) ** p
        out.append(sigma[base] ** 2 * 2.0 / fs * np.trapezoid(gain**2, f))
    return np.array(out)


def default_process_noise(
    vehicle, *, speed_mps: float, dt_s: float, road_class: str, model_error_percent: float
) -> np.ndarray:
    """Model-error covariance ``Q`` (8 x 8) on the vehicle states.

    The paper sets ``Q`` "by reference to the rate of change of the states". hcobs
    makes that concrete: a model error of ``p`` percent shows up as an unmodelled
    force, i.e. an error of about ``p`` percent of each coordinate's acceleration.
    Over one step it changes that coordinate's velocity by ``(p/100) σ_a dt``, so
    ``Q`` is diagonal with ``((p/100) σ_a,i dt)²`` on the four velocity states and 0
    on the positions. ``σ_a,i`` is the standard deviation of coordinate ``i``'s
    acceleration on an ISO 8608 road of ``road_class`` at ``speed_mps`` (front and
    rear profiles independent), from the plant's frequency response:
    ``σ² = ∫ |H_i(f)|² G_t(f) df`` with ``G_t(f) = Gd(n0) n0² V / f²`` (one-sided,
    0.01 Hz to the Nyquist frequency).

    Returns
    -------
    ndarray of shape (8, 8), diagonal, SI units squared.
    """
    from hcobs.models.statespace import first_order
    from hcobs.roads.iso8608 import iso8608_gd_n0

    p = check_positive("model_error_percent", model_error_percent, allow_zero=True)
    Q = np.zeros((8, 8))
    if p == 0:
        return Q
    Ac, Bc = first_order(vehicle)
    f = np.geomspace(0.01, 0.5 / dt_s, 2000)
    s = 2j * np.pi * f
    # accelerations of the four coordinates: rows 4..7 of Ac x + Bc y
    H = np.linalg.solve(s[:, None, None] * np.eye(8) - Ac, np.broadcast_to(Bc, (f.size, 8, 2)))
    acc = np.einsum("ij,fjk->fik", Ac[4:], H) + Bc[4:]
    G = iso8608_gd_n0(road_class) * 0.1**2 * speed_mps / f**2
    sigma2 = np.trapezoid(np.sum(np.abs(acc) ** 2, axis=2) * G[:, None], f, axis=0)
    Q[4:, 4:] = np.diag((p / 100.0 * np.sqrt(sigma2) * dt_s) ** 2)
    return Q


def _distance_grid(recording, wheelbase: float, dx: float):
    rear = recording.distance_m()
    total = rear[-1] + wheelbase
    grid = np.arange(0.0, total + 0.5 * dx, dx)
    return rear, grid


def combine_tyres(front_m, front_std_m, rear_m, rear_std_m) -> tuple[np.ndarray, np.ndarray]:
    """Inverse-variance combination of the two tyres' estimates of one wheel path.

    Where both are finite::

        w = σr² / (σf² + σr²),   track = w front + (1 − w) rear,
        σ_track = σf σr / sqrt(σf² + σr²)

    and where only one is finite, that one (NaN where neither is). The two errors
    are treated as independent. They are not exactly: the front value at a
    distance and the rear value there are estimated ``L/V`` apart, and their
    stationary posterior correlation ``[F^d P]_{yf,yr} / (σf σr)`` (``d`` the
    delay in samples, ``F`` the smoother gain; for the filter ``(I − KC)A`` in
    its place) is small — 0.018 smoothed / 0.002 filtered at 30 km/h, 0.07 /
    0.05 at 130 km/h for the Table 6 model at 1.8 m — so ``σ_track`` is
    optimistic by at most a few percent.

    Parameters
    ----------
    front_m, front_std_m, rear_m, rear_std_m : array_like of shape (n,)
        The estimates and their standard deviations (≥ 0) on one distance grid, m.
        A zero standard deviation takes that estimate alone (both zero: the mean).

    Returns
    -------
    track_m, track_std_m : ndarray of shape (n,)

    Examples
    --------
    >>> t, s = combine_tyres([1.0, 2.0, np.nan], [1.0, 1.0, np.nan],
    ...                      [3.0, np.nan, 5.0], [1.0, np.nan, 2.0])
    >>> t.tolist(), s.round(4).tolist()
    ([2.0, 2.0, 5.0], [0.7071, 1.0, 2.0])
    """
    arrays = [np.asarray(a, dtype=float) for a in (front_m, front_std_m, rear_m, rear_std_m)]
    names = ("front_m", "front_std_m", "rear_m", "rear_std_m")
    for name, a in zip(names, arrays):
        if a.shape != arrays[0].shape or a.ndim != 1:
            raise InputError(
                f"{name} must be 1-D with the shape of front_m "
                f"{arrays[0].shape}; got shape {a.shape}"
            )
    f, sf, r, sr = arrays
    if np.any(sf < 0) or np.any(sr < 0):
        raise InputError("front_std_m and rear_std_m must be >= 0")
    both = np.isfinite(f) & np.isfinite(sf) & np.isfinite(r) & np.isfinite(sr)
    only_f = np.isfinite(f) & ~both
    only_r = np.isfinite(r) & ~both
    vf = np.maximum(sf[both] ** 2, np.finfo(float).tiny)
    vr = np.maximum(sr[both] ** 2, np.finfo(float).tiny)
    w = vr / (vf + vr)
    track = np.full(f.shape, np.nan)
    std = np.full(f.shape, np.nan)
    track[both] = w * f[both] + (1.0 - w) * r[both]
    h = np.hypot(sf[both], sr[both])
    std[both] = sf[both] * sr[both] / np.where(h > 0, h, 1.0)
    track[only_f], std[only_f] = f[only_f], sf[only_f]
    track[only_r], std[only_r] = r[only_r], sr[only_r]
    return track, std


def _on_grid(position, values, grid):
    """Linear interpolation of values at non-decreasing positions; NaN outside."""
    keep = np.concatenate([[True], np.diff(position) > 0])
    x, y = position[keep], values[keep]
    out = np.interp(grid, x, y)
    out[(grid < x[0]) | (grid > x[-1])] = np.nan
    return out


def uniform_recording(recording, *, max_gap_s: float = 0.1):
    """The recording on a uniform time grid, with short gaps filled (SPEC section 9).

    A recording whose time stamps are uniform and complete is returned as is.
    Otherwise acc and gyro are resampled by their time stamps onto
    ``t0 + k / rate`` (``rate`` = the median sample rate rounded to 1 Hz) with a
    not-a-knot cubic spline (:func:`hcobs.signals.preparation.resample_uniform`): rows with a
    NaN are dropped, gaps up to ``max_gap_s`` are interpolated over with a
    :class:`hcobs.signals.preparation.SignalWarning`, longer gaps are an error. Each GPS fix
    moves to the nearest new row.

    Raises
    ------
    InputError
        A gap longer than ``max_gap_s``, or fewer than 4 valid samples.
    """
    import warnings
    from dataclasses import replace

    from hcobs.signals.preparation import SignalWarning, resample_uniform

    if recording.is_uniform and recording.n_missing == 0:
        return recording
    rate = float(np.round(recording.sample_rate_hz))
    values = np.column_stack([recording.acc_mps2, recording.gyro_radps])
    resampled = resample_uniform(recording.t_s, values, rate_hz=rate, max_gap_s=max_gap_s)
    t = resampled.time_s
    speed = np.full(t.size, np.nan)
    rows = np.clip(np.round((recording.gps_time_s - t[0]) * rate).astype(int), 0, t.size - 1)
    speed[rows] = recording.gps_speed_mps
    if not recording.is_uniform:
        warnings.warn(
            f"time stamps were not uniform: resampled to {rate:g} Hz by cubic spline",
            SignalWarning,
            stacklevel=2,
        )
    return replace(
        recording,
        t_s=t,
        acc_mps2=resampled.values[:, 0],
        gyro_radps=resampled.values[:, 1],
        speed_mps=speed,
        disp_m=None,
        angle_rad=None,
        allow_missing=False,
    )


def estimate_profile(
    recording,
    vehicle,
    *,
    location_m: float = 1.8,
    sensors: str = "acc,gyro,disp,angle",
    filter: str = "time-varying",
    smoother: bool = True,
    highpass_hz: float | None = 0.15,
    integration: str = "spectral",
    noise_percent: float = 10.0,
    acc_noise_mps2: float | None = None,
    gyro_noise_radps: float | None = None,
    road_class: str = "C",
    profile_model: str = "mixed",
    model_error_percent: float = 0.0,
    dx_m: float = 0.05,
) -> ProfileEstimate:
    """Estimate the road profile under both tyres from a phone recording.

    Parameters
    ----------
    recording : hcobs.recordings.recording.Recording
        Acc, gyro and GPS speed. Jittered time stamps and short gaps (NaN rows, up
        to 0.1 s) are handled by :func:`uniform_recording`, with a warning.
    vehicle : HalfCar
        The model of the car (e.g. a calibrated one).
    location_m : float, keyword-only
        Phone location, m behind the front axle.
    sensors : str, keyword-only
        Channels fed to the filter, among ``acc, gyro, vel, disp, angle`` (default the
        paper's four); they must make the profile observable.
    filter : {"time-varying", "steady-state"}, keyword-only
    smoother : bool, keyword-only
        Apply RTS smoothing (default True).
    highpass_hz : float or None, keyword-only
        High-pass cut-off, Hz (default 0.15, the paper's).
    integration : {"spectral", "trapezoid", "exact"}, keyword-only
        How disp and angle are obtained (see :func:`prepare_channels`).
    noise_percent : float, keyword-only
        Sensor noise of acc and gyro as a percent of the recorded signal's standard
        deviation (Eq. 55 convention; default 10, the paper's Case 2 level). ``R``
        follows for every prepared channel (:func:`measurement_noise`).
    acc_noise_mps2, gyro_noise_radps : float, keyword-only, optional
        The sensor noise in physical units instead (white, per sample).
    road_class : str, keyword-only
        ISO 8608 class for the profile noise ``S`` (default C).
    profile_model : {"mixed", "double-integrator", "random-walk"}, keyword-only
        How the profile noise ``S`` matches the ISO road
        (:func:`hcobs.estimation.noise.profile_noise`).
    model_error_percent : float, keyword-only
        Scale of ``Q`` on the vehicle states (default 0: the model is trusted; see
        :func:`default_process_noise`).
    dx_m : float, keyword-only
        Spacing of the output grid, m (default 0.05).

    Returns
    -------
    ProfileEstimate

    Raises
    ------
    InputError
        A gap longer than 0.1 s, a sensor set that does not make the profile
        observable, a recording too short for the high-pass, bad options.

    Warns
    -----
    hcobs.signals.preparation.SignalWarning
        When time stamps were resampled or gaps interpolated.
    """
    from hcobs.estimation.kalman import (
        kalman_filter,
        rts_smoother,
        steady_state,
        steady_state_filter,
    )
    from hcobs.estimation.noise import process_covariance, profile_noise
    from hcobs.lti.observability import observability
    from hcobs.models.statespace import augmented, discretize

    filter = check_choice("filter", filter, ("time-varying", "steady-state"))
    dx_m = check_positive("dx_m", dx_m)
    recording = uniform_recording(recording)
    t = recording.t_s
    dt = float(np.median(np.diff(t)))
    sensor_set = parse_sensors(sensors, location_m=location_m)
    kinds = sensor_set.kinds
    for c in sensor_set:
        if c.location_m not in (None, location_m):
            raise InputError(
                f"sensors must all be at the phone location {location_m} m; got {c.label}"
            )
    for kind in kinds:
        if kind not in PIPELINE_CHANNELS:  # pragma: no cover - parse_sensors checked
            raise InputError(f"sensors must be among {', '.join(PIPELINE_CHANNELS)}")

    continuous = augmented(vehicle, sensor_set)
    obs = observability(continuous)
    if not obs.observable:
        raise InputError(
            f"sensors {sensor_set.to_text()} do not make the profile observable (rank "
            f"{obs.rank}/{obs.n_states}); `hcobs design --sensors {sensor_set.to_text()}` "
            "says what to add"
        )
    model = discretize(continuous, dt)
    A, C = np.asarray(model.A), np.asarray(model.C)

    Y = prepare_channels(recording, kinds, highpass_hz=highpass_hz, integration=integration)
    R = measurement_noise(
        recording,
        kinds,
        noise_percent=noise_percent,
        acc_noise_mps2=acc_noise_mps2,
        gyro_noise_radps=gyro_noise_radps,
        highpass_hz=highpass_hz,
        prepared=Y,
    )
    gps = recording.gps_speed_mps
    speed = float(np.mean(gps[gps > 0])) if np.any(gps > 0) else float(np.mean(gps))
    if speed <= 0:
        raise InputError(
            "recording speed_mps must have a positive GPS speed to map time to distance"
        )
    profile = profile_noise(speed, dt, road_class=road_class, model=profile_model)
    S = profile.covariance
    Q8 = default_process_noise(
        vehicle,
        speed_mps=speed,
        dt_s=dt,
        road_class=road_class,
        model_error_percent=model_error_percent,
    )
    Qfull = process_covariance(Q8, S)

    stationary = steady_state(A, C, Qfull, R)
    P0 = 100.0 * stationary.predicted_covariance
    if filter == "time-varying":
        result = kalman_filter(A, C, Qfull, R, Y, P0=P0)
    else:
        result = steady_state_filter(A, C, Qfull, R, Y)
    final = rts_smoother(result) if smoother else result
    mean = final.mean
    std = (
        final.covariance.std()
        if hasattr(final.covariance, "std")
        else np.sqrt(np.maximum(np.diagonal(np.asarray(final.covariance), axis1=1, axis2=2), 0.0))
    )
    yf, yr = mean[:, 8], mean[:, 10]
    sf, sr = std[:, 8], std[:, 10]

    rear_distance, grid = _distance_grid(recording, vehicle.L, dx_m)
    front_distance = rear_distance + vehicle.L
    front_m, front_std_m = _on_grid(front_distance, yf, grid), _on_grid(front_distance, sf, grid)
    rear_m, rear_std_m = _on_grid(rear_distance, yr, grid), _on_grid(rear_distance, sr, grid)
    track_m, track_std_m = combine_tyres(front_m, front_std_m, rear_m, rear_std_m)
    return ProfileEstimate(
        distance_m=grid,
        front_m=front_m,
        rear_m=rear_m,
        front_std_m=front_std_m,
        rear_std_m=rear_std_m,
        track_m=track_m,
        track_std_m=track_std_m,
        time_s=t,
        front_time_m=yf,
        rear_time_m=yr,
        front_time_std_m=sf,
        rear_time_std_m=sr,
        rear_distance_m=rear_distance,
        measurements=Y,
        channels=tuple(sensor_set.labels),
        location_m=float(location_m),
        dt_s=dt,
        dx_m=dx_m,
        filter=filter,
        smoothed=smoother,
        integration=integration,
        highpass_hz=float("nan") if highpass_hz is None else highpass_hz,
        log_likelihood=result.log_likelihood,
        R=R,
        Q=Q8,
        S=S,
        vehicle_name=vehicle.name,
        wheelbase_m=vehicle.L,
    )
