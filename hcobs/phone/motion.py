"""Phone motion relative to the car body: the pitch rate the vehicle model cannot produce.

A phone in a compliant cradle rotates relative to the body. Its gyro then records
the body's pitch rate *plus* the cradle's rocking, which the half-car does not
model; the estimator reads the excess as road input and the two axles' profiles
disagree (a real Android recording: pitch rate 4× what the model predicts from
its vertical acceleration, almost all of it at 3–50 Hz; below 3 Hz it matched).

:func:`mount_motion` measures that excess. On one wheel path both channels are
driven by the same road: the rear tyre meets the front tyre's road ``p / V`` s
later (``p`` its position behind the front tyre, ``V`` the speed), so the model's
responses ``H_acc(f)`` and ``H_gyro(f)`` (:func:`hcobs.models.statespace.plant`,
sum over the tyres of each tyre's response times ``exp(-j 2π f p / V)``) fix the
pitch rate a measured vertical acceleration implies. Per analysis window
(:data:`MOTION_WINDOW_S` of contiguous samples at a speed of at least
:data:`MIN_SPEED_MPS`) and per octave band, the predicted gyro power is the
measured acc power in the band times the model's gyro-to-acc power ratio there::

    P_gyro_pred(band) = P_acc(band) · Σ_band |H_gyro|² S_road / Σ_band |H_acc|² S_road

with the ISO 8608 road shape ``S_road(f) ∝ f⁻²`` (waviness 2) inside the band. The
band sums keep the ratio finite where ``H_acc`` has a zero (the comb of the
wheelbase delay) and the measured acc power carries the road's actual level
band by band. The **motion ratio** is ``sqrt(Σ P_gyro_measured / Σ P_gyro_pred)``
over the motion band (:data:`MOTION_BAND_HZ`, capped at :data:`NYQUIST_FRACTION`
of the Nyquist frequency), summed over the windows; the same ratio over the body
modes' band (:data:`REFERENCE_BAND_HZ`) is reported as the check that the model
holds where a cradle does not act. ``mount-motion`` is flagged when the motion
ratio exceeds :data:`hcobs.phone.quality.MOUNT_MOTION_RATIO_LIMIT`, and so does
its quotient by the reference ratio: a wrong vehicle model or phone location
raises both bands (a location 0.8 m off: 1.4–2.1 in the motion band, 1.25–1.75 in
the reference band), a cradle only the motion band.

A body that does not pitch (the quarter-car) has no pitch rate to compare:
:func:`mount_motion` returns None (not applicable).

:func:`deweighted_gyro_noise_radps` is what to do beyond the warning: tell the
filter that the gyro carries the measured excess as noise (``gyro_noise_radps``
of :class:`hcobs.pipeline.options.EstimateOptions`), so that it leans on the
acceleration. In simulation (a 13 Hz cradle, classes A–D) it cuts the track IRI
error at 60–100 km/h from 65–372 % to 14–34 %, but raises it at 30 km/h from
7–15 % to 12–27 %; low-passing the pitch rate at 3 Hz (tried on the real recording)
leaves 15–40 % and costs a firm mount 18–40 % (``docs/quality.md``). Neither
recovers a firm mount's accuracy: hcobs applies neither by itself, and the
warning stands.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from hcobs._validation import InputError, check_finite, check_positive
from hcobs.constants import DEFAULT_NOISE_PERCENT
from hcobs.phone.quality import MOUNT_MOTION_RATIO_LIMIT
from hcobs.recordings.quality import QualityWarning
from hcobs.recordings.recording import Recording
from hcobs.vehicles.base import VehicleModel

__all__ = [
    "MIN_SPEED_MPS",
    "MOTION_BAND_HZ",
    "MOTION_WINDOW_S",
    "NYQUIST_FRACTION",
    "REFERENCE_BAND_HZ",
    "MountMotion",
    "contiguous_runs",
    "deweighted_gyro_noise_radps",
    "mount_motion",
]

#: The band where a cradle rocks, Hz: above the body modes (bounce and pitch at
#: 1–1.5 Hz, heavily damped, for the paper's cars) up to 50 Hz, the band of a real
#: cradle's excess (``docs/quality.md``). The wheel-hop modes (8–12 Hz) lie inside:
#: the model predicts them.
MOTION_BAND_HZ = (3.0, 50.0)

#: The body modes' band, Hz, where a cradle does not act and the model must match
#: (above the 0.15 Hz high-pass of the preparation, which settles by 0.5 Hz).
REFERENCE_BAND_HZ = (0.5, 3.0)

#: The motion band stops at this fraction of the Nyquist frequency (anti-alias
#: filters of phones roll off before it).
NYQUIST_FRACTION = 0.9

#: Length of one analysis window, s: 0.125 Hz resolution, 8 bins in the lowest
#: octave of the reference band, short enough that the speed is nearly constant.
MOTION_WINDOW_S = 8.0

#: Windows slower than this are skipped, m/s: the wheelbase delay ``L / V`` grows
#: without bound and a stopped car's gyro sees the engine, not the road.
MIN_SPEED_MPS = 3.0

#: A hole in the time stamps is a step longer than this many median intervals.
_HOLE_STEPS = 1.5


@dataclass(frozen=True)
class MountMotion:
    """What :func:`mount_motion` measured.

    Attributes
    ----------
    ratio : float
        Measured over predicted rms pitch rate in the motion band (NaN: no window).
    band_hz : tuple of float
        The motion band used, Hz (its upper edge capped below Nyquist).
    reference_ratio : float
        The same ratio in :data:`REFERENCE_BAND_HZ` (about 1 when the model holds).
    octave_ratios : tuple of (float, float, float)
        ``(low_hz, high_hz, ratio)`` per octave of the motion band.
    excess_rms_radps : float
        rms of the pitch rate beyond the model's in the motion band, rad/s (0 when
        the measured is below the predicted).
    n_windows : int
        Analysis windows used.
    warning : QualityWarning or None
        ``mount-motion`` when ``ratio`` and ``ratio / reference_ratio`` both exceed
        :data:`hcobs.phone.quality.MOUNT_MOTION_RATIO_LIMIT`.
    """

    ratio: float
    band_hz: tuple[float, float]
    reference_ratio: float
    octave_ratios: tuple[tuple[float, float, float], ...]
    excess_rms_radps: float
    n_windows: int
    warning: QualityWarning | None

    def as_dict(self) -> dict:
        """JSON-ready numbers (NaN as None)."""

        def number(value: float) -> float | None:
            return None if math.isnan(value) else float(value)

        return {
            "mount_motion_ratio": number(self.ratio),
            "mount_motion_band_hz": list(self.band_hz),
            "mount_motion_reference_ratio": number(self.reference_ratio),
            "mount_motion_octaves": [
                {"low_hz": lo, "high_hz": hi, "ratio": number(r)}
                for lo, hi, r in self.octave_ratios
            ],
            "mount_motion_excess_rms_radps": number(self.excess_rms_radps),
            "mount_motion_windows": self.n_windows,
        }


def contiguous_runs(t_s: np.ndarray) -> list[slice]:
    """The contiguous runs of a recording's rows: split where a step exceeds 1.5 median steps.

    Examples
    --------
    >>> contiguous_runs(np.array([0.0, 0.01, 0.02, 5.0, 5.01]))
    [slice(0, 3, None), slice(3, 5, None)]
    """
    steps = np.diff(t_s)
    return _split_at_holes(steps, float(np.median(steps)))


def _split_at_holes(steps: np.ndarray, median_step: float) -> list[slice]:
    """:func:`contiguous_runs` from the time steps and their median."""
    cuts = np.flatnonzero(steps > _HOLE_STEPS * median_step) + 1
    edges = [0, *cuts.tolist(), int(steps.size + 1)]
    return [slice(a, b) for a, b in itertools.pairwise(edges)]


def _tyre_responses(vehicle, location_m, freq_hz):
    """``(H_acc, H_gyro)`` of each tyre's road input, shape (n_freq, n_tyres), per metre."""
    from hcobs.models.statespace import plant

    sys = plant(vehicle, "acc,gyro", location_m=location_m)
    A, B, C, D = (np.asarray(M, dtype=float) for M in (sys.A, sys.B, sys.C, sys.D))
    s = 2j * np.pi * freq_hz
    eye = np.eye(A.shape[0])
    # (s I - A)^-1 B for every frequency at once: solve a stack of small systems.
    states = np.linalg.solve(s[:, None, None] * eye - A, np.broadcast_to(B, (s.size, *B.shape)))
    H = C @ states + D  # (n_freq, 2 outputs, n_tyres in the plant's input order)
    order = [sys.find_input(label) for label in vehicle.road_inputs]
    return H[:, 0, order], H[:, 1, order]


def _octaves(low_hz: float, high_hz: float) -> list[tuple[float, float]]:
    """Octave bands from ``low_hz`` up to ``high_hz``; the last spans 1.5 to 3 times its start.

    Examples
    --------
    >>> _octaves(3.0, 45.0)
    [(3.0, 6.0), (6.0, 12.0), (12.0, 24.0), (24.0, 45.0)]
    >>> _octaves(3.0, 48.0000001)[-1]
    (24.0, 48.0000001)
    """
    edges = [low_hz]
    while edges[-1] * 3 <= high_hz:  # never a sliver of a band at the top
        edges.append(edges[-1] * 2)
    edges.append(high_hz)
    return list(itertools.pairwise(edges))


def _window_powers(acc, gyro, speed_mps, freq_hz, responses, delays_m, bands):
    """``(measured, predicted)`` gyro power per band and window (arbitrary common unit).

    ``acc`` and ``gyro`` are (windows, samples), ``speed_mps`` (windows,): every window
    in one FFT, each band a row of a 0/1 matrix summed over its frequencies.
    """
    taper = np.hanning(acc.shape[1])
    acc_power = np.abs(np.fft.rfft((acc - acc.mean(axis=1, keepdims=True)) * taper)) ** 2
    gyro_power = np.abs(np.fft.rfft((gyro - gyro.mean(axis=1, keepdims=True)) * taper)) ** 2
    delays_s = np.asarray(delays_m)[None, :] / np.asarray(speed_mps)[:, None]  # (windows, tyres)
    phasors = np.exp(-2j * np.pi * freq_hz[None, :, None] * delays_s[:, None, :])
    h_acc = np.abs(np.sum(responses[0] * phasors, axis=2)) ** 2  # (windows, frequencies)
    h_gyro = np.abs(np.sum(responses[1] * phasors, axis=2)) ** 2
    road = np.zeros_like(freq_hz)
    road[1:] = freq_hz[1:] ** -2.0  # ISO 8608 shape in time at a constant speed
    in_band = np.array([(freq_hz >= lo) & (freq_hz < hi) for lo, hi in bands], float).T
    gain = ((h_gyro * road) @ in_band) / ((h_acc * road) @ in_band)
    return gyro_power @ in_band, (acc_power @ in_band) * gain


def _windows(recording: Recording, n_window: int, dt_s: float):
    """``(acc, gyro, mean speed)`` of the whole analysis windows fast enough to use and
    without a NaN: arrays of shape (windows, n_window), (windows, n_window), (windows,)."""
    runs = _split_at_holes(np.diff(recording.t_s), dt_s)
    starts = [np.arange(run.start, run.stop - n_window + 1, n_window) for run in runs]
    rows = np.concatenate(starts)[:, None] + np.arange(n_window)  # sample indices per window
    speed = np.mean(recording.speed_at_samples()[rows], axis=1)
    acc, gyro = recording.acc_mps2[rows], recording.gyro_radps[rows]
    usable = (
        (speed >= MIN_SPEED_MPS)
        & np.all(np.isfinite(acc), axis=1)
        & np.all(np.isfinite(gyro), axis=1)
    )
    return acc[usable], gyro[usable], speed[usable]


def _band_powers(recording, vehicle, location_m, bands):
    """Measured and predicted gyro power per band summed over the windows, and their count."""
    dt = recording.dt_s
    n_window = round(MOTION_WINDOW_S / dt)
    acc, gyro, speeds = _windows(recording, n_window, dt)
    if not speeds.size:
        return np.zeros(len(bands)), np.zeros(len(bands)), 0, n_window
    freq = np.fft.rfftfreq(n_window, dt)
    responses = _tyre_responses(vehicle, location_m, freq)
    delays = vehicle.tyre_positions_m
    measured, predicted = _window_powers(acc, gyro, speeds, freq, responses, delays, bands)
    return measured.sum(axis=0), predicted.sum(axis=0), int(speeds.size), n_window


def _ratio(measured: float, predicted: float) -> float:
    return math.sqrt(measured / predicted) if predicted > 0 else float("nan")


def _motion_warning(ratio, reference, band, worst) -> QualityWarning | None:
    """``mount-motion`` when the motion band's ratio is past the limit, on its own and
    relative to the body modes' band (where it is not, the model or the phone location
    is off in both bands, not the mount)."""
    relative = ratio / reference if reference > 0 else ratio
    if not (ratio > MOUNT_MOTION_RATIO_LIMIT and relative > MOUNT_MOTION_RATIO_LIMIT):
        return None
    return QualityWarning(
        "mount-motion",
        f"the pitch rate at {band[0]:g}-{band[1]:.3g} Hz is {ratio:.2f}x what the vehicle "
        f"model predicts from the vertical acceleration (limit {MOUNT_MOTION_RATIO_LIMIT:g}; "
        f"most at {worst[0]:.3g}-{worst[1]:.3g} Hz, {worst[2]:.2f}x; {reference:.2f}x at "
        f"{REFERENCE_BAND_HZ[0]:g}-{REFERENCE_BAND_HZ[1]:g} Hz): the phone moves in its mount",
    )


def mount_motion(
    recording: Recording, vehicle: VehicleModel, location_m: float
) -> MountMotion | None:
    """Measure pitch rate the vehicle model cannot produce from the same drive.

    Parameters
    ----------
    recording : Recording
        In the vehicle frame (``acc_mps2`` vertical, ``gyro_radps`` the pitch rate),
        from any source, on a uniform grid (as :mod:`hcobs.phone.convert` gives; a
        jittered one is read at its median interval); holes (jumps in ``t_s``),
        windows with a NaN and slow stretches are skipped.
    vehicle : VehicleModel
        The car's model (e.g. a calibrated half-car).
    location_m : float
        Phone location, m behind the front axle.

    Returns
    -------
    MountMotion or None
        None for a body that does not pitch (nothing to compare). ``ratio`` is NaN
        (and no warning) when no window of :data:`MOTION_WINDOW_S` at
        :data:`MIN_SPEED_MPS` or faster exists.

    Examples
    --------
    >>> from hcobs.roads import generate_iso8608
    >>> from hcobs.simulation.drive import simulate_drive
    >>> from hcobs.vehicles import preset
    >>> road = generate_iso8608(length_m=600.0, road_class="C", seed=2).profile
    >>> car = preset("table3")
    >>> drive = simulate_drive(car, road, speed_mps=15.0, noise_percent=10, seed=2)
    >>> motion = mount_motion(drive.recording, car, 1.8)
    >>> bool(motion.ratio < MOUNT_MOTION_RATIO_LIMIT), motion.warning is None
    (True, True)
    """
    if not isinstance(vehicle, VehicleModel):
        raise InputError(f"vehicle must be a VehicleModel, got {type(vehicle).__name__}")
    if not vehicle.has_pitch:
        return None
    location = check_finite("location_m", location_m)
    nyquist = 0.5 * recording.sample_rate_hz
    band = (MOTION_BAND_HZ[0], min(MOTION_BAND_HZ[1], NYQUIST_FRACTION * nyquist))
    if band[1] <= band[0]:
        raise InputError(
            f"recording sample rate must exceed {2 * band[0] / NYQUIST_FRACTION:.3g} Hz for "
            f"the mount-motion check, got {recording.sample_rate_hz:g} Hz"
        )
    octaves = _octaves(*band)
    bands = [*octaves, REFERENCE_BAND_HZ]
    measured, predicted, count, n_window = _band_powers(recording, vehicle, location, bands)
    ratio = _ratio(measured[:-1].sum(), predicted[:-1].sum())
    # Parseval with the Hann window: a power sum over bins is n Σ w² times the mean square.
    scale = n_window * np.sum(np.hanning(n_window) ** 2) * max(count, 1)
    excess = math.sqrt(max(measured[:-1].sum() - predicted[:-1].sum(), 0.0) / scale * 2)
    per_octave = tuple(
        (lo, hi, _ratio(m, p)) for (lo, hi), m, p in zip(octaves, measured, predicted)
    )
    reference = _ratio(measured[-1], predicted[-1])
    # Name the octave that holds most of the excess (not the largest ratio: the
    # model's pitch rate is tiny in the top octave, so any tail there has a large one).
    worst = per_octave[int(np.argmax(measured[:-1] - predicted[:-1]))]
    warning = _motion_warning(ratio, reference, band, worst)
    return MountMotion(
        ratio=ratio,
        band_hz=band,
        reference_ratio=reference,
        octave_ratios=per_octave,
        excess_rms_radps=excess,
        n_windows=count,
        warning=warning,
    )


def deweighted_gyro_noise_radps(
    motion: MountMotion, recording: Recording, noise_percent: float = DEFAULT_NOISE_PERCENT
) -> float:
    """The gyro noise to give the filter when the phone moves: the excess added to the usual.

    ``hypot(motion.excess_rms_radps, noise_percent / 100 · std(gyro))``, rad/s: the
    usual share of the recorded signal's standard deviation (the Eq. 55 default of
    :class:`hcobs.pipeline.options.EstimateOptions`) plus the measured pitch rate
    beyond the model's, treated as white noise. Pass it as ``gyro_noise_radps``.

    Examples
    --------
    >>> motion = MountMotion(6.0, (3.0, 45.0), 1.0, (), 0.2, 20, None)
    >>> rec = Recording(t_s=[0.0, 0.01, 0.02], acc_mps2=[0.0, 0.0, 0.0],
    ...                 gyro_radps=[0.0, 0.3, 0.0], speed_mps=[10.0, np.nan, np.nan])
    >>> round(deweighted_gyro_noise_radps(motion, rec), 4)
    0.2005
    """
    usual = (
        check_positive("noise_percent", noise_percent)
        / 100.0
        * float(np.nanstd(recording.gyro_radps))
    )
    return math.hypot(motion.excess_rms_radps, usual)
