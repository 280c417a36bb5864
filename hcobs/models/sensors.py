"""Phone channels on the car body and their rows in terms of the state (Eq. 45–46).

A phone on the body measures, with ``r`` the vehicle's body-point row at the
phone (:meth:`~hcobs.vehicles.VehicleModel.body_point_row`: for the half-car,
``d`` metres behind the front axle, ``r @ q = x + (d - Lf) theta``) and ``p`` its
pitch row (:meth:`~hcobs.vehicles.VehicleModel.pitch_row`):

=========  ===============================  ======================
channel    quantity (unit)                  in terms of ``q``
=========  ===============================  ======================
``acc``    vertical acceleration (m/s²)     ``r @ q''``
``gyro``   pitch angular velocity (rad/s)   ``p @ q'``
``vel``    vertical velocity (m/s)          ``r @ q'``
``disp``   vertical displacement (m)        ``r @ q``
``angle``  pitch angle (rad)                ``p @ q``
=========  ===============================  ======================

``disp`` and ``angle`` are obtained in practice by high-pass filtering and
integrating ``acc`` and ``gyro``; ``vel`` is the single integral of ``acc``. The
pitch channels do not depend on the location (a rigid body has one pitch rate),
so ``gyro`` and ``angle`` carry none. The acceleration row is taken from the rows
of the first-order system matrix (``docs/method.md`` §2): the body has no direct
feedthrough from the profile, since tyre forces act on the axles. A body that
does not pitch (the quarter-car) has no gyro or angle channel, and its channels
carry no location: every point of it moves alike.

A sensor set is written ``acc,gyro,disp,angle`` (all at the default location) or
with explicit locations ``acc@0.43,acc@2.47,gyro`` (several phones).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from hcobs._validation import InputError, check_finite
from hcobs.constants import DEFAULT_LOCATION_M
from hcobs.vehicles.base import VehicleModel

__all__ = [
    "CHANNELS",
    "PAPER_SENSORS",
    "PITCH_CHANNELS",
    "TYPICAL_NOISE_STD",
    "Channel",
    "SensorSet",
    "available_channels",
    "default_sensors",
    "parse_sensors",
]

#: Channel kinds and their units.
CHANNELS = {
    "acc": "m/s^2",
    "gyro": "rad/s",
    "vel": "m/s",
    "disp": "m",
    "angle": "rad",
}
_QUANTITY = {
    "acc": "vertical acceleration",
    "gyro": "pitch rate",
    "vel": "vertical velocity",
    "disp": "vertical displacement",
    "angle": "pitch angle",
}

#: Channels of the body's pitch: they need a body that pitches and carry no location.
PITCH_CHANNELS = frozenset({"gyro", "angle"})

#: Derivative order of each channel's quantity (0 position, 1 rate, 2 acceleration).
_ORDER = {"acc": 2, "gyro": 1, "vel": 1, "disp": 0, "angle": 0}

#: The paper's four channels.
PAPER_SENSORS = "acc,gyro,disp,angle"

#: Typical white noise of a phone's sensors per 100 Hz sample: acc 0.0125 m/s², gyro
#: 8.6e-4 rad/s, the order of a consumer MEMS IMU (noise densities ~180 µg/√Hz and
#: ~0.007 °/s/√Hz over a 50 Hz bandwidth). Used where no recording gives the level.
TYPICAL_NOISE_STD = {"acc": 0.0125, "gyro": 8.6e-4}


def available_channels(vehicle: VehicleModel) -> tuple[str, ...]:
    """The channel kinds a phone on this vehicle's body can have, in :data:`CHANNELS` order.

    Examples
    --------
    >>> from hcobs.vehicles import preset
    >>> available_channels(preset("golden-car"))
    ('acc', 'vel', 'disp')
    """
    return tuple(k for k in CHANNELS if vehicle.has_pitch or k not in PITCH_CHANNELS)


def default_sensors(vehicle: VehicleModel) -> str:
    """The paper's channels (:data:`PAPER_SENSORS`) this vehicle has: ``acc,disp`` without pitch."""
    kinds = available_channels(vehicle)
    return ",".join(k for k in PAPER_SENSORS.split(",") if k in kinds)


def _format_location(location_m: float) -> str:
    """'1.8' -> '1p80' (python-control rejects '.' in signal names)."""
    text = f"{location_m:.2f}".replace("-", "m").replace(".", "p")
    return text


@dataclasses.dataclass(frozen=True)
class Channel:
    """One measured channel.

    Parameters
    ----------
    kind : str
        ``acc``, ``gyro``, ``vel``, ``disp`` or ``angle``.
    location_m : float or None
        Distance behind the front axle, m (may be negative, ahead of it, or beyond
        the rear axle). ``None`` for ``gyro`` and ``angle``, which do not depend on it,
        and for the channels of a body that does not pitch.
    """

    kind: str
    location_m: float | None = None

    def __post_init__(self):
        if self.kind not in CHANNELS:
            raise InputError(
                f"sensor channel must be one of {', '.join(CHANNELS)}; got {self.kind!r}"
            )
        if self.kind in PITCH_CHANNELS:
            object.__setattr__(self, "location_m", None)
        elif self.location_m is not None:
            object.__setattr__(
                self, "location_m", check_finite(f"location of {self.kind} (m)", self.location_m)
            )

    @property
    def unit(self) -> str:
        """Physical unit of the channel."""
        return CHANNELS[self.kind]

    @property
    def label(self) -> str:
        """Human-readable name, e.g. ``acc@1.80`` or ``gyro``."""
        if self.location_m is None:
            return self.kind
        return f"{self.kind}@{self.location_m:.2f}"

    @property
    def signal_name(self) -> str:
        """Name usable as a python-control signal, e.g. ``acc@1p80``."""
        if self.location_m is None:
            return self.kind
        return f"{self.kind}@{_format_location(self.location_m)}"

    def describe(self) -> str:
        """E.g. 'vertical acceleration at 1.80 m behind the front axle (m/s^2)'."""
        if self.location_m is not None:
            where = f" at {self.location_m:.2f} m behind the front axle"
        else:
            where = "" if self.kind in PITCH_CHANNELS else " of the body"
        return f"{_QUANTITY[self.kind]}{where} ({self.unit})"

    def kinematic_row(self, vehicle: VehicleModel) -> np.ndarray:
        """The row ``r`` over ``q`` whose derivative of the channel's order it measures.

        ``vehicle.pitch_row()`` for the pitch channels, the body-point row at the
        channel's location for the others; the vehicle's own one-line error (naming
        the channel) where the channel does not apply to it.
        """
        try:
            if self.kind in PITCH_CHANNELS:
                return vehicle.pitch_row()
            return vehicle.body_point_row(self.location_m)
        except InputError as exc:
            raise InputError(f"sensor channel {self.label}: {exc}") from None

    def row(self, vehicle: VehicleModel, Ac: np.ndarray) -> np.ndarray:
        """Row of the output matrix over the plant states ``[q, q']``.

        Parameters
        ----------
        vehicle : VehicleModel
        Ac : ndarray of shape (2 n_q, 2 n_q)
            The first-order system matrix (Eq. 10–14); its last ``n_q`` rows give the
            accelerations ``q''``.
        """
        r = self.kinematic_row(vehicle)
        n_q = r.size
        order = _ORDER[self.kind]
        if order == 2:
            return r @ Ac[n_q:]
        row = np.zeros(2 * n_q)
        row[order * n_q : (order + 1) * n_q] = r
        return row


@dataclasses.dataclass(frozen=True)
class SensorSet:
    """An ordered set of distinct channels (one or several phones).

    Examples
    --------
    >>> s = parse_sensors("acc,gyro,disp,angle", location_m=1.8)
    >>> s.labels
    ('acc@1.80', 'gyro', 'disp@1.80', 'angle')
    >>> parse_sensors("acc@0.43,acc@2.47,gyro").labels
    ('acc@0.43', 'acc@2.47', 'gyro')
    """

    channels: tuple[Channel, ...]

    def __post_init__(self):
        channels = tuple(self.channels)
        if not channels:
            raise InputError("sensors must name at least one channel, got none")
        seen = set()
        for channel in channels:
            if not isinstance(channel, Channel):
                raise InputError(f"sensors must be Channel objects, got {channel!r}")
            loc = channel.location_m
            key = (channel.kind, None if loc is None else round(loc, 9))
            if key in seen:
                raise InputError(f"sensors: channel {channel.label} is listed twice")
            seen.add(key)
        object.__setattr__(self, "channels", channels)

    def __len__(self) -> int:
        return len(self.channels)

    def __iter__(self):
        return iter(self.channels)

    @property
    def labels(self) -> tuple[str, ...]:
        return tuple(c.label for c in self.channels)

    @property
    def kinds(self) -> tuple[str, ...]:
        return tuple(c.kind for c in self.channels)

    @property
    def signal_names(self) -> tuple[str, ...]:
        return tuple(c.signal_name for c in self.channels)

    def to_text(self) -> str:
        """The sensor set in the ``acc@1.80,gyro`` notation."""
        return ",".join(self.labels)

    def check(self, vehicle: VehicleModel) -> SensorSet:
        """This set, after checking that every channel applies to ``vehicle`` (else InputError)."""
        for channel in self.channels:
            channel.kinematic_row(vehicle)
        return self

    def output_matrix(self, vehicle: VehicleModel, Ac: np.ndarray) -> np.ndarray:
        """Output matrix over the plant states ``[q, q']``, shape (n_channels, 2 n_q)."""
        return np.vstack([c.row(vehicle, Ac) for c in self.channels])


def _parse_channel(item, spec, default: float | None) -> Channel:
    if isinstance(item, Channel):
        return item
    text = str(item).strip()
    if not text:
        raise InputError(f"sensors must be a comma-separated list of channels, got {spec!r}")
    kind, sep, where = text.partition("@")
    kind = kind.strip()
    if kind not in CHANNELS:
        raise InputError(f"sensor channel must be one of {', '.join(CHANNELS)}; got {kind!r}")
    if not sep:
        return Channel(kind, default)
    try:
        loc = float(where)
    except ValueError:
        raise InputError(
            f"sensor location in {text!r} must be a number of metres, got {where!r}"
        ) from None
    if not math.isfinite(loc):
        raise InputError(f"sensor location in {text!r} must be finite, got {where!r}")
    return Channel(kind, loc)


def parse_sensors(
    spec, *, location_m: float = DEFAULT_LOCATION_M, vehicle: VehicleModel | None = None
) -> SensorSet:
    """Parse a sensor set such as ``"acc,gyro,disp,angle"`` or ``"acc@0.43,acc@2.47,gyro"``.

    Parameters
    ----------
    spec : str, SensorSet or iterable of Channel/str
        Comma-separated channel names, each optionally ``@LOCATION`` in metres
        behind the front axle.
    location_m : float, keyword-only
        Location of channels given without one, m. Default 1.8 (the paper's). It
        applies where the body pitches; the channels of a ``vehicle`` that does not
        pitch carry no location, whatever this is.
    vehicle : VehicleModel, keyword-only, optional
        The vehicle the phone is on: the channels are checked against it (an
        explicit location or a pitch channel on a body that does not pitch is refused).

    Raises
    ------
    InputError
        Unknown channel, malformed or non-finite location, duplicate channel, empty
        set, or a channel the vehicle does not have.

    Examples
    --------
    >>> from hcobs.vehicles import preset
    >>> parse_sensors("acc,disp", vehicle=preset("golden-car")).labels
    ('acc', 'disp')
    """
    default: float | None = check_finite("location (m)", location_m)
    if vehicle is not None and not vehicle.has_pitch:
        default = None  # every point of the body moves alike
    if isinstance(spec, SensorSet):
        sensor_set = spec
    else:
        items = spec.split(",") if isinstance(spec, str) else list(spec)
        sensor_set = SensorSet(tuple(_parse_channel(item, spec, default) for item in items))
    return sensor_set if vehicle is None else sensor_set.check(vehicle)
