"""The pitch half-car: parameters (Table 1), matrices M, C, K, P (Eq. 1–7), modes.

Generalised coordinates ``q = [x, theta, xf, xr]``: body heave at the centre of
gravity (m, up positive), body pitch (rad, positive when the rear rises: a body
point ``d`` metres behind the front axle moves by ``x + (d - Lf) theta``), front
and rear axle heave (m). Inputs: the road profile under the front and rear tyre,
``y = [yf, yr]`` (m). Equation of motion (Eq. 1)::

    M q'' + C q' + K q = P y

All quantities are SI: kg, kg m², N/m, N s/m, m.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from pathlib import Path
from types import MappingProxyType

import numpy as np

from hcobs._validation import InputError, check_finite
from hcobs.vehicles.base import VehicleModel

__all__ = [
    "COORDINATES",
    "PARAMETER_NAMES",
    "PRESETS",
    "HalfCar",
    "ModalAnalysis",
    "Mode",
    "coupling_matrix",
    "load_vehicle",
    "modal_analysis",
    "preset",
    "read_vehicle_toml",
    "vehicle_to_toml",
]

#: Names of the generalised coordinates, in the order of ``q``.
COORDINATES = ("x", "theta", "xf", "xr")

#: Parameter names of a vehicle file, in Table 1's order (SI units).
PARAMETER_NAMES = ("mH", "mf", "mr", "cf", "cr", "kf", "kr", "ktf", "ktr", "Iz", "Lf", "L")

_UNITS = {
    "mH": "kg",
    "mf": "kg",
    "mr": "kg",
    "cf": "N s/m",
    "cr": "N s/m",
    "kf": "N/m",
    "kr": "N/m",
    "ktf": "N/m",
    "ktr": "N/m",
    "Iz": "kg m^2",
    "Lf": "m",
    "L": "m",
}
_DESCRIPTIONS = {
    "mH": "sprung (body) mass",
    "mf": "front unsprung (axle) mass",
    "mr": "rear unsprung (axle) mass",
    "cf": "front suspension damping",
    "cr": "rear suspension damping",
    "kf": "front suspension stiffness",
    "kr": "rear suspension stiffness",
    "ktf": "front tyre stiffness",
    "ktr": "rear tyre stiffness",
    "Iz": "body pitch moment of inertia",
    "Lf": "distance from the front axle to the centre of gravity",
    "L": "wheelbase",
}

#: Mode labels, indexed like :data:`COORDINATES` (the coordinate that dominates the mode).
MODE_LABELS = ("bounce", "pitch", "front axle hop", "rear axle hop")


def coupling_matrix(Lf, Lr, front, rear, tyre_front, tyre_rear) -> np.ndarray:
    """The stiffness (or damping) pattern of Eq. 1 over ``q = [x, theta, xf, xr]``.

    ``front``/``rear`` are the suspension coefficients (kf, kr or cf, cr) and
    ``tyre_front``/``tyre_rear`` the tyre ones (ktf, ktr; 0 for damping). Linear in
    the four coefficients. Arguments broadcast: arrays of shape ``s`` give an array
    of shape ``s + (4, 4)`` (a population of cars at once).

    Examples
    --------
    >>> coupling_matrix(1.0, 2.0, 10.0, 20.0, 0.0, 0.0)[1]
    array([ 30., 90., 10., -40.])
    """
    Lf, Lr, f, r, tf, tr = np.broadcast_arrays(
        *(np.asarray(v, dtype=float) for v in (Lf, Lr, front, rear, tyre_front, tyre_rear))
    )
    zero = np.zeros_like(f)
    rows = [
        [f + r, Lr * r - Lf * f, -f, -r],
        [Lr * r - Lf * f, Lf**2 * f + Lr**2 * r, Lf * f, -Lr * r],
        [-f, Lf * f, f + tf, zero],
        [-r, -Lr * r, zero, r + tr],
    ]
    return np.moveaxis(np.array(rows), (0, 1), (-2, -1))


@dataclasses.dataclass(frozen=True)
class HalfCar(VehicleModel):
    """Pitch half-car parameters (Table 1 of the paper), validated and immutable.

    Parameters
    ----------
    mH, mf, mr : float
        Body (sprung) mass and front/rear axle (unsprung) masses, kg; positive.
    cf, cr : float
        Front/rear suspension damping, N s/m; non-negative.
    kf, kr : float
        Front/rear suspension stiffness, N/m; positive.
    ktf, ktr : float
        Front/rear tyre stiffness, N/m; positive (tyres are undamped).
    Iz : float
        Body pitch moment of inertia about the centre of gravity, kg m²; positive.
    Lf : float
        Distance from the front axle back to the centre of gravity, m; ``0 < Lf < L``.
    L : float
        Wheelbase, m; positive. ``Lr = L - Lf``.
    name : str, optional
        A label used in reports.
    meta : mapping, optional
        Provenance (for example a calibration's speed, objective and seed); kept
        and written back to vehicle files, ignored by the model.

    Raises
    ------
    InputError
        If a value is not a finite number, a mass, stiffness or inertia is not
        positive, a damping is negative, or ``Lf`` is not strictly between 0 and ``L``.

    Examples
    --------
    >>> car = preset("table3")
    >>> car.Lr
    1.47
    >>> car.total_mass
    1098.0
    """

    mH: float
    mf: float
    mr: float
    cf: float
    cr: float
    kf: float
    kr: float
    ktf: float
    ktr: float
    Iz: float
    Lf: float
    L: float
    name: str = "vehicle"
    meta: Mapping = dataclasses.field(default_factory=dict, compare=False, repr=False)

    model_kind = "half-car"

    def __post_init__(self):
        for key in PARAMETER_NAMES:
            value = check_finite(
                f"vehicle parameter {key} ({_DESCRIPTIONS[key]}, {_UNITS[key]})", getattr(self, key)
            )
            object.__setattr__(self, key, value)
        for key in ("mH", "mf", "mr", "kf", "kr", "ktf", "ktr", "Iz", "L"):
            if getattr(self, key) <= 0:
                raise InputError(
                    f"vehicle parameter {key} ({_DESCRIPTIONS[key]}) must be positive, "
                    f"got {getattr(self, key)!r} {_UNITS[key]}"
                )
        for key in ("cf", "cr"):
            if getattr(self, key) < 0:
                raise InputError(
                    f"vehicle parameter {key} ({_DESCRIPTIONS[key]}) must be non-negative, "
                    f"got {getattr(self, key)!r} {_UNITS[key]}"
                )
        if not 0 < self.Lf < self.L:
            raise InputError(
                "vehicle parameter Lf must be strictly between 0 and the wheelbase "
                f"L = {self.L!r} m, got {self.Lf!r} m"
            )
        if not isinstance(self.name, str):
            raise InputError(f"vehicle name must be a string, got {self.name!r}")
        if not isinstance(self.meta, Mapping):
            raise InputError(f"vehicle meta must be a mapping, got {type(self.meta).__name__}")
        object.__setattr__(self, "meta", MappingProxyType(dict(self.meta)))

    # -- labels and body geometry (the VehicleModel interface) -----------------------------
    @property
    def coordinates(self) -> tuple[str, ...]:
        return COORDINATES

    @property
    def road_inputs(self) -> tuple[str, ...]:
        return ("yf", "yr")

    @property
    def tyre_positions_m(self) -> tuple[float, ...]:
        return (0.0, self.L)

    @property
    def mode_labels(self) -> tuple[str, ...]:
        return MODE_LABELS

    @property
    def parameter_names(self) -> tuple[str, ...]:
        return PARAMETER_NAMES

    @property
    def mass_parameters(self) -> tuple[str, ...]:
        return ("mH", "mf", "mr")

    @property
    def has_pitch(self) -> bool:
        return True

    def body_point_row(self, location_m: float | None) -> np.ndarray:
        """``[1, d - Lf, 0, 0]``: a body point ``d`` m behind the front axle."""
        if location_m is None:
            raise InputError(
                "a half-car body point needs a location in metres behind the front axle"
            )
        return np.array([1.0, float(location_m) - self.Lf, 0.0, 0.0])

    def pitch_row(self) -> np.ndarray:
        return np.array([0.0, 1.0, 0.0, 0.0])

    # -- derived quantities ------------------------------------------------------------------
    @property
    def Lr(self) -> float:
        """Distance from the centre of gravity back to the rear axle, m."""
        return self.L - self.Lf

    @property
    def total_mass(self) -> float:
        """Total mass mH + mf + mr, kg."""
        return self.mH + self.mf + self.mr

    def parameters(self) -> dict[str, float]:
        """The twelve parameters as a dict, in :data:`PARAMETER_NAMES` order."""
        return {key: getattr(self, key) for key in PARAMETER_NAMES}

    def replace(self, **changes) -> HalfCar:
        """A copy with some parameters changed (validated again)."""
        return dataclasses.replace(self, **changes)

    # -- matrices (Eq. 1–7) -----------------------------------------------------------------
    def mass_matrix(self) -> np.ndarray:
        """M = diag(mH, Iz, mf, mr), ndarray of shape (4, 4)."""
        return np.diag([self.mH, self.Iz, self.mf, self.mr])

    def stiffness_matrix(self) -> np.ndarray:
        """K of Eq. 1 (suspension and tyre stiffness), ndarray of shape (4, 4), N/m and N m/rad."""
        return coupling_matrix(self.Lf, self.Lr, self.kf, self.kr, self.ktf, self.ktr)

    def damping_matrix(self) -> np.ndarray:
        """C of Eq. 1 (suspension damping; tyres undamped), ndarray of shape (4, 4)."""
        return coupling_matrix(self.Lf, self.Lr, self.cf, self.cr, 0.0, 0.0)

    def input_matrix(self) -> np.ndarray:
        """P of Eq. 1: tyre forces from the profiles [yf, yr], ndarray of shape (4, 2)."""
        return np.array([[0.0, 0.0], [0.0, 0.0], [self.ktf, 0.0], [0.0, self.ktr]])

    def matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(M, C, K, P) of Eq. 1."""
        return (
            self.mass_matrix(),
            self.damping_matrix(),
            self.stiffness_matrix(),
            self.input_matrix(),
        )

    def to_dict(self) -> dict:
        """Parameters, name and meta as plain data (for JSON reports)."""
        return {
            "name": self.name,
            **self.parameters(),
            "Lr": self.Lr,
            "total_mass": self.total_mass,
        }


# -- presets ---------------------------------------------------------------------------------


def _table3() -> HalfCar:
    """Table 3: the paper's simulation vehicle."""
    return HalfCar(
        mH=840,
        mf=106,
        mr=152,
        cf=2500,
        cr=2500,
        kf=20000,
        kr=26000,
        ktf=400000,
        ktr=400000,
        Iz=1100,
        Lf=1.4,
        L=2.87,
        name="table3",
    )


def _table6() -> HalfCar:
    """Table 6: the vehicle identified by the GA, used as 'model error' in Case 2.

    See :func:`preset` for how the three entries that do not match Table 3 are read.
    """
    return HalfCar(
        mH=833,
        mf=114,
        mr=151,
        cf=2297.5,
        cr=2445,
        kf=21900,
        kr=28158,
        ktf=346800,
        ktr=416000,
        Iz=1168,
        Lf=1.48,
        L=2.87,
        name="table6",
    )


#: Named vehicles: ``table3`` (the paper's simulation vehicle) and ``table6`` (the
#: identified vehicle used as model error in Case 2; see :func:`preset`).
PRESETS = {"table3": _table3, "table6": _table6}


def preset(name: str) -> HalfCar:
    """Return a named vehicle.

    ``table3`` is the paper's simulation vehicle (Table 3). ``table6`` is the
    vehicle the paper's GA identified (Table 6), used as model error in Case 2.
    Eight of its printed estimates are taken as printed: mH 833, mf 114, mr 151,
    kf 21900, ktf 346800, ktr 416000, Iz 1168, Lf 1.48 (L = 2.87). The other three,
    cf 368, cr 391 and kr 21660, cannot be estimates of Table 3's 2500, 2500 and
    26000 (errors of 85 %, 84 % and 17 %; used as printed, Case 2's IRI errors
    exceed 90 %). They match the printed relative errors, to the printed digits,
    against round values of another vehicle: 400 (1 − 0.081) = 367.6,
    400 (1 − 0.022) = 391.2, 20000 (1 + 0.083) = 21660. So the paper's errors were
    measured against cf = cr = 400 N s/m and kr = 20000 N/m, and they say which way
    each estimate was off. hcobs applies the printed relative errors, with those signs, to
    Table 3: cf = 2500 (1 − 0.081) = 2297.5, cr = 2500 (1 − 0.022) = 2445,
    kr = 26000 (1 + 0.083) = 28158. ``python -m analysis.table6_readings`` shows
    how much Case 2 depends on these three signs.

    Examples
    --------
    >>> preset("table6").cr
    2445.0
    """
    if name not in PRESETS:
        raise InputError(f"vehicle preset must be one of {', '.join(PRESETS)}; got {name!r}")
    return PRESETS[name]()


# -- vehicle files (TOML) --------------------------------------------------------------------


def _toml_loads(text: str) -> dict:
    try:
        import tomllib
    except ModuleNotFoundError:  # pragma: no cover - Python 3.10
        import tomli as tomllib
    return tomllib.loads(text)


def vehicle_from_mapping(data: Mapping, *, source: str = "vehicle") -> HalfCar:
    """Build a :class:`HalfCar` from a mapping of the twelve keys (and optional name, meta)."""
    allowed = set(PARAMETER_NAMES) | {"name", "meta"}
    unknown = [key for key in data if key not in allowed]
    if unknown:
        raise InputError(
            f"{source}: unknown key {unknown[0]!r} (expected the keys {' '.join(PARAMETER_NAMES)}, "
            "an optional name and an optional [meta] table)"
        )
    missing = [key for key in PARAMETER_NAMES if key not in data]
    if missing:
        raise InputError(
            f"{source}: missing key {missing[0]!r} ({_DESCRIPTIONS[missing[0]]}, "
            f"{_UNITS[missing[0]]})"
        )
    values = {}
    for key in PARAMETER_NAMES:
        value = data[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise InputError(f"{source}: {key} must be a number in {_UNITS[key]}, got {value!r}")
        values[key] = value
    meta = data.get("meta", {})
    if not isinstance(meta, Mapping):
        raise InputError(f"{source}: meta must be a table, got {meta!r}")
    name = data.get("name", Path(source).stem if source != "vehicle" else "vehicle")
    try:
        return HalfCar(**values, name=str(name), meta=meta)
    except InputError as exc:
        raise InputError(f"{source}: {exc}") from None


def read_vehicle_toml(path) -> HalfCar:
    """Read a vehicle file.

    The file is TOML with the keys ``mH mf mr cf cr kf kr ktf ktr Iz Lf L`` in SI
    units, an optional ``name`` and an optional ``[meta]`` table (provenance, kept
    and ignored by the model). Any other key, or a missing one, is an error naming it.

    Raises
    ------
    InputError
        Malformed TOML, a missing or unknown key, or a non-physical value.
    FileNotFoundError
        If the file does not exist.
    """
    path = Path(path)
    text = path.read_text(encoding="utf-8")
    try:
        data = _toml_loads(text)
    except ValueError as exc:  # tomllib.TOMLDecodeError subclasses ValueError
        raise InputError(f"{path}: malformed TOML: {exc}") from None
    return vehicle_from_mapping(data, source=str(path))


def _toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        if isinstance(value, float) and not math.isfinite(value):
            return {math.inf: "inf", -math.inf: "-inf"}.get(value, "nan")
        return repr(value)
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise InputError(f"vehicle meta values must be numbers, strings or lists, got {value!r}")


def vehicle_to_toml(vehicle: HalfCar) -> str:
    """Serialise a vehicle as a vehicle file (TOML), meta included.

    Examples
    --------
    >>> car = preset("table3")
    >>> vehicle_from_mapping(_toml_loads(vehicle_to_toml(car))) == car
    True
    """
    lines = [
        "# hcobs vehicle file: SI units (kg, kg m^2, N/m, N s/m, m)",
        f"name = {_toml_value(vehicle.name)}",
    ]
    for key in PARAMETER_NAMES:
        lines.append(f"{key} = {getattr(vehicle, key)!r}  # {_DESCRIPTIONS[key]}, {_UNITS[key]}")
    if vehicle.meta:
        lines.append("")
        lines.append("[meta]")
        for key, value in vehicle.meta.items():
            if isinstance(value, Mapping):
                raise InputError(f"vehicle meta {key!r} must not be a nested table")
            lines.append(f"{key} = {_toml_value(value)}")
    return "\n".join(lines) + "\n"


def load_vehicle(spec) -> HalfCar:
    """A vehicle from a preset name (``table3``, ``table6``), a file path, or a HalfCar."""
    if isinstance(spec, HalfCar):
        return spec
    text = str(spec)
    if text in PRESETS:
        return preset(text)
    path = Path(text)
    if not path.exists():
        raise InputError(
            f"vehicle must be a preset ({', '.join(PRESETS)}) or an existing TOML file, "
            f"got {text!r}"
        )
    return read_vehicle_toml(path)


# -- modal analysis ----------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class Mode:
    """One vibration mode of the half-car.

    Attributes
    ----------
    label : str
        ``bounce``, ``pitch``, ``front axle hop`` or ``rear axle hop``: the coordinate
        that carries most of the mode's kinetic energy (see :func:`modal_analysis`).
    frequency_hz : float
        Undamped natural frequency, Hz (from ``K phi = w^2 M phi``).
    shape : ndarray of shape (4,)
        Undamped mode shape over ``[x, theta, xf, xr]``, mass-normalised
        (``phi^T M phi = 1``), sign chosen so the largest-energy entry is positive.
    energy_fractions : ndarray of shape (4,)
        Share of the mode's kinetic energy in each coordinate, ``M_ii phi_i^2 / phi^T M phi``.
    damped_frequency_hz : float
        Damped natural frequency ``|Im(pole)| / 2 pi`` of the matching damped mode, Hz.
    damping_ratio : float
        Damping ratio of the matching damped mode (python-control ``damp``).
    pole : complex
        The damped pole with positive imaginary part (rad/s).
    """

    label: str
    frequency_hz: float
    shape: np.ndarray
    energy_fractions: np.ndarray
    damped_frequency_hz: float
    damping_ratio: float
    pole: complex


@dataclasses.dataclass(frozen=True)
class ModalAnalysis:
    """Modes of a half-car, ascending by undamped natural frequency."""

    modes: tuple[Mode, ...]

    @property
    def natural_frequencies_hz(self) -> np.ndarray:
        """Undamped natural frequencies, Hz, ascending, shape (4,)."""
        return np.array([mode.frequency_hz for mode in self.modes])

    def by_label(self, label: str) -> Mode:
        """The mode with the given label."""
        for mode in self.modes:
            if mode.label == label:
                return mode
        raise InputError(f"mode label must be one of {', '.join(MODE_LABELS)}; got {label!r}")


def _energy_fractions(shapes: np.ndarray, mass_diag: np.ndarray) -> np.ndarray:
    """Rows: modes; columns: coordinates. shapes has modes as columns (4, m), maybe complex."""
    energy = np.abs(shapes) ** 2 * mass_diag[:, None]
    return (energy / energy.sum(axis=0, keepdims=True)).T


def modal_analysis(vehicle: HalfCar) -> ModalAnalysis:
    """Undamped and damped modes of the half-car, labelled from their shapes.

    Undamped modes solve ``K phi = w^2 M phi`` (``scipy.linalg.eigh``). Damped modes
    are the poles of the first-order form (Eq. 10–14) from python-control's ``damp``.
    Each mode is labelled by the coordinate that carries most of its kinetic energy
    (``M_ii |phi_i|^2``), with the labels assigned one-to-one by maximising the total
    energy share (``scipy.optimize.linear_sum_assignment``), and damped modes are
    matched to undamped ones the same way through the position part of their
    eigenvectors. Labels never come from the order of the frequencies: for the
    paper's Table 3 vehicle the 8.43 Hz mode is the **rear** axle hop
    (``sqrt((kr + ktr)/mr) / 2 pi``), although the paper lists it as the front.

    Returns
    -------
    ModalAnalysis
        Four :class:`Mode` objects, ascending by undamped natural frequency.

    Examples
    --------
    >>> modes = modal_analysis(preset("table3"))
    >>> [round(float(f), 2) for f in modes.natural_frequencies_hz]
    [1.11, 1.46, 8.43, 10.02]
    >>> [m.label for m in modes.modes]
    ['bounce', 'pitch', 'rear axle hop', 'front axle hop']
    """
    import control
    import scipy.linalg
    from scipy.optimize import linear_sum_assignment

    M, C, K, _ = vehicle.matrices()
    mass_diag = np.diag(M)
    omega2, shapes = scipy.linalg.eigh(K, M)  # ascending; columns M-orthonormal
    frequencies = np.sqrt(np.maximum(omega2, 0.0)) / (2 * np.pi)
    fractions = _energy_fractions(shapes, mass_diag)
    rows, cols = linear_sum_assignment(-fractions)
    label_of = dict(zip(rows, cols))

    # Damped modes: poles of the first-order system, matched by eigenvector energy.
    Minv = np.diag(1.0 / mass_diag)
    A = np.block([[np.zeros((4, 4)), np.eye(4)], [-Minv @ K, -Minv @ C]])
    _, zeta, poles = control.damp(control.ss(A, np.zeros((8, 1)), np.eye(1, 8), 0), doprint=False)
    eigenvalues, vectors = np.linalg.eig(A)
    upper = np.flatnonzero(eigenvalues.imag > 0)
    if upper.size != 4:
        # An overdamped mode (two real poles): match all poles, keep the slowest per mode.
        upper = np.arange(eigenvalues.size)
    damped_fractions = _energy_fractions(vectors[:4, upper], mass_diag)
    # cost: undamped mode i vs damped pole j, by similarity of energy distribution.
    cost = np.abs(fractions[:, None, :] - damped_fractions[None, :, :]).sum(axis=2)
    und, dam = linear_sum_assignment(cost)
    damped_of = dict(zip(und, upper[dam]))

    modes = []
    for i in range(4):
        pole = complex(eigenvalues[damped_of[i]])
        j = int(np.argmin(np.abs(poles - pole)))
        shape = shapes[:, i].copy()
        dominant = int(np.argmax(fractions[i]))
        if shape[dominant] < 0:
            shape = -shape
        modes.append(
            Mode(
                label=MODE_LABELS[label_of[i]],
                frequency_hz=float(frequencies[i]),
                shape=shape,
                energy_fractions=fractions[i],
                damped_frequency_hz=abs(pole.imag) / (2 * np.pi),
                damping_ratio=float(zeta[j]),
                pole=pole if pole.imag >= 0 else pole.conjugate(),
            )
        )
    return ModalAnalysis(modes=tuple(modes))
