"""Phone channels on the car body and their rows in terms of the state (Eq. 45–46).

A phone at distance ``d`` (m) behind the front axle measures, on the rigid body:

=========  ===============================  ======================================
channel    quantity (unit)                  in terms of the half-car coordinates
=========  ===============================  ======================================
``acc``    vertical acceleration (m/s²)     ``x'' + (d - Lf) theta''``
``gyro``   pitch angular velocity (rad/s)   ``theta'``
``vel``    vertical velocity (m/s)          ``x' + (d - Lf) theta'``
``disp``   vertical displacement (m)        ``x + (d - Lf) theta``
``angle``  pitch angle (rad)                ``theta``
=========  ===============================  ======================================

``disp`` and ``angle`` are obtained in practice by high-pass filtering and
integrating ``acc`` and ``gyro``; ``vel`` is the single integral of ``acc``. The
pitch channels do not depend on ``d`` (a rigid body has one pitch rate), so
``gyro`` and ``angle`` carry no location. The acceleration row is taken from the
rows of the first-order system matrix (SPEC section 2): the body has no direct
feedthrough from the profile, since tyre forces act on the axles.

A sensor set is written ``acc,gyro,disp,angle`` (all at the default location) or
with explicit locations ``acc@0.43,acc@2.47,gyro`` (several phones).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from hcobs._validation import InputError, check_finite

__all__ = [
    "CHANNELS",
    "DEFAULT_LOCATION_M",
    "PAPER_SENSORS",
    "TYPICAL_NOISE_STD",
    "Channel",
    "SensorSet",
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
_LOCATION_FREE = frozenset({"gyro", "angle"})

#: The paper's phone location, metres behind the front axle.
DEFAULT_LOCATION_M = 1.8

#: The paper's four channels.
PAPER_SENSORS = "acc,gyro,disp,angle"

#: Typical white noise of a phone's sensors per 100 Hz sample: acc 0.0125 m/s², gyro
#: 8.6e-4 rad/s, the order of a consumer MEMS IMU (noise densities ~180 µg/√Hz and
#: ~0.007 °/s/√Hz over a 50 Hz bandwidth). Used where no recording gives the level.
TYPICAL_NOISE_STD = {"acc": 0.0125, "gyro": 8.6e-4}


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
        the rear axle). ``None`` for ``gyro`` and ``angle``, which do not depend on it.
    """

    kind: str
    location_m: float | None = None

    def __post_init__(self):
        if self.kind not in CHANNELS:
            raise InputError(
                f"sensor channel must be one of {', '.join(CHANNELS)}; got {self.kind!r}"
            )
        if self.kind in _LOCATION_FREE:
            object.__setattr__(self, "location_m", None)
        else:
            if self.location_m is None:
                raise InputError(f"sensor channel {self.kind} needs a location in metres")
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
        where = (
            "" if self.location_m is None else f" at {self.location_m:.2f} m behind the front axle"
        )
        return f"{_QUANTITY[self.kind]}{where} ({self.unit})"

    def row(self, Ac: np.ndarray, Lf: float) -> np.ndarray:
        """Row of the output matrix over the 8 plant states ``[q, q']``.

        Parameters
        ----------
        Ac : ndarray of shape (8, 8)
            The first-order system matrix (Eq. 10–14); its rows 4 and 5 give the
            accelerations of ``x`` and ``theta``.
        Lf : float
            Front axle to centre of gravity, m.
        """
        arm = 0.0 if self.location_m is None else self.location_m - Lf
        row = np.zeros(8)
        if self.kind == "acc":
            return Ac[4] + arm * Ac[5]
        if self.kind == "gyro":
            row[5] = 1.0
        elif self.kind == "vel":
            row[4], row[5] = 1.0, arm
        elif self.kind == "disp":
            row[0], row[1] = 1.0, arm
        elif self.kind == "angle":
            row[1] = 1.0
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

    def output_matrix(self, Ac: np.ndarray, Lf: float) -> np.ndarray:
        """Output matrix over the 8 plant states, ndarray of shape (n_channels, 8)."""
        return np.vstack([c.row(Ac, Lf) for c in self.channels])


def parse_sensors(spec, *, location_m: float = DEFAULT_LOCATION_M) -> SensorSet:
    """Parse a sensor set such as ``"acc,gyro,disp,angle"`` or ``"acc@0.43,acc@2.47,gyro"``.

    Parameters
    ----------
    spec : str, SensorSet or iterable of Channel/str
        Comma-separated channel names, each optionally ``@LOCATION`` in metres
        behind the front axle.
    location_m : float, keyword-only
        Location of channels given without one, m. Default 1.8 (the paper's).

    Raises
    ------
    InputError
        Unknown channel, malformed or non-finite location, duplicate channel, empty set.
    """
    if isinstance(spec, SensorSet):
        return spec
    default = check_finite("location (m)", location_m)
    items = spec.split(",") if isinstance(spec, str) else list(spec)
    channels = []
    for item in items:
        if isinstance(item, Channel):
            channels.append(item)
            continue
        text = str(item).strip()
        if not text:
            raise InputError(f"sensors must be a comma-separated list of channels, got {spec!r}")
        kind, sep, where = text.partition("@")
        kind = kind.strip()
        if kind not in CHANNELS:
            raise InputError(f"sensor channel must be one of {', '.join(CHANNELS)}; got {kind!r}")
        loc = default
        if sep:
            try:
                loc = float(where)
            except ValueError:
                raise InputError(
                    f"sensor location in {text!r} must be a number of metres, got {where!r}"
                ) from None
            if not math.isfinite(loc):
                raise InputError(f"sensor location in {text!r} must be finite, got {where!r}")
        channels.append(Channel(kind, loc))
    return SensorSet(tuple(channels))
