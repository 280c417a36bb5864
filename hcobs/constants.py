"""Numbers the whole toolbox shares, each stated once (SI units).

Every default below is the one the library, the command line and the reports use;
change it here and nowhere else. Where a value comes from the method or a
standard, the comment says which (see ``docs/method.md`` §11).
"""

from __future__ import annotations

__all__ = [
    "DEFAULT_DT_S",
    "DEFAULT_LOCATION_M",
    "DEFAULT_NOISE_PERCENT",
    "DEFAULT_SPEEDS_KMH",
    "HIGHPASS_CUTOFF_HZ",
    "HIGHPASS_ORDER",
    "HUMP_HEIGHT_M",
    "HUMP_LENGTH_M",
    "ISO8608_CLASSES",
    "ISO8608_CLASS_A_GD_N0_M3",
    "ISO8608_N0_CYCLE_PER_M",
    "ROAD_DX_M",
    "iso8608_class_gd_n0",
]

#: Sampling interval of the discrete models and simulated recordings, s (100 Hz).
DEFAULT_DT_S = 0.01

#: Default phone location, metres behind the front axle (the paper's set-up).
DEFAULT_LOCATION_M = 1.8

#: Default measurement noise as a percentage of each signal's standard deviation (Eq. 55).
DEFAULT_NOISE_PERCENT = 10.0

#: Speeds of the paper's Table 7 (the design report's spatial bands), km/h.
DEFAULT_SPEEDS_KMH = (10.0, 30.0, 50.0, 70.0, 100.0, 130.0)

#: Cut-off of the zero-phase high-pass applied before integrating acc and gyro, Hz.
HIGHPASS_CUTOFF_HZ = 0.15

#: Butterworth order of that high-pass, per pass (filtfilt doubles it).
HIGHPASS_ORDER = 2

#: The paper's calibration hump: a half-sine 0.30 m long and 0.05 m high (Table 4 set-up).
HUMP_LENGTH_M = 0.30
HUMP_HEIGHT_M = 0.05

#: ISO 8608 reference spatial frequency n0, cycle/m.
ISO8608_N0_CYCLE_PER_M = 0.1

#: Spacing of a generated road's samples, m (the paper's 0.05 m; the simulator runs the
#: road linear between them): the road resolution the ALS road model assumes by default.
ROAD_DX_M = 0.05

#: ISO 8608 road classes, smoothest first.
ISO8608_CLASSES = ("A", "B", "C", "D", "E", "F", "G", "H")

#: Geometric mean Gd(n0) of ISO 8608 class A, m³; each class is 4 times the previous.
ISO8608_CLASS_A_GD_N0_M3 = 16e-6


def iso8608_class_gd_n0(class_index: float) -> float:
    """Gd(n0) in m³ of class index ``k`` (A = 0 ... H = 7; fractional k between classes).

    Examples
    --------
    >>> iso8608_class_gd_n0(2)  # class C
    0.000256
    """
    return ISO8608_CLASS_A_GD_N0_M3 * 4.0**class_index
