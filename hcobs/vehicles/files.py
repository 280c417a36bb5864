"""Named vehicles (presets) and vehicle files (TOML) for every vehicle model.

A vehicle file is TOML in SI units: an optional ``model`` (``"half-car"``, the
default, so the half-car files written before the quarter-car existed stay
valid, or ``"quarter-car"``), the model's parameter keys (half-car ``mH mf mr cf
cr kf kr ktf ktr Iz Lf L``; quarter-car ``ms mu cs ks kt``), an optional
``name`` and an optional ``[meta]`` table (provenance, kept and ignored by the
model). Any other key, or a missing one, is an error naming it.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Literal, overload

from hcobs._validation import InputError
from hcobs.vehicles.base import VehicleModel
from hcobs.vehicles.halfcar import HalfCar, table3, table6
from hcobs.vehicles.quartercar import QuarterCar, golden_car

__all__ = [
    "MODELS",
    "PRESETS",
    "load_vehicle",
    "preset",
    "read_vehicle_toml",
    "vehicle_from_mapping",
    "vehicle_to_toml",
]

#: The vehicle models by their name in vehicle files (``model = "..."``).
MODELS: Mapping[str, type[VehicleModel]] = {
    HalfCar.model_kind: HalfCar,
    QuarterCar.model_kind: QuarterCar,
}

#: Named vehicles: ``table3`` (the paper's simulation vehicle), ``table6`` (the
#: identified vehicle used as model error in Case 2, see
#: :func:`hcobs.vehicles.halfcar.table6`) and ``golden-car`` (the ASTM E1926
#: reference quarter-car at 250 kg, :func:`hcobs.vehicles.quartercar.golden_car`).
PRESETS: Mapping[str, Callable[[], VehicleModel]] = {
    "table3": table3,
    "table6": table6,
    "golden-car": golden_car,
}


@overload
def preset(name: Literal["table3", "table6"]) -> HalfCar: ...
@overload
def preset(name: Literal["golden-car"]) -> QuarterCar: ...
@overload
def preset(name: str) -> VehicleModel: ...
def preset(name: str) -> VehicleModel:
    """Return a named vehicle: ``table3``, ``table6`` or ``golden-car`` (see :data:`PRESETS`).

    Examples
    --------
    >>> preset("table6").cr
    2445.0
    >>> preset("golden-car").model_kind
    'quarter-car'
    """
    if name not in PRESETS:
        raise InputError(f"vehicle preset must be one of {', '.join(PRESETS)}; got {name!r}")
    return PRESETS[name]()


def load_vehicle(spec) -> VehicleModel:
    """A vehicle from a preset name, a vehicle file path, or a :class:`VehicleModel` itself."""
    if isinstance(spec, VehicleModel):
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


# -- reading ---------------------------------------------------------------------------------


def _toml_loads(text: str) -> dict:
    if sys.version_info >= (3, 11):
        import tomllib
    else:  # pragma: no cover - Python 3.10
        import tomli as tomllib
    return tomllib.loads(text)


def _model_class(data: Mapping, source: str) -> type[VehicleModel]:
    kind = data.get("model", HalfCar.model_kind)
    if kind not in MODELS:
        raise InputError(f"{source}: model must be one of {', '.join(MODELS)}; got {kind!r}")
    return MODELS[kind]


def vehicle_from_mapping(data: Mapping, *, source: str = "vehicle") -> VehicleModel:
    """Build a vehicle from a mapping of a model's keys (and optional model, name, meta)."""
    cls = _model_class(data, source)
    names = cls.parameter_names
    unknown = [key for key in data if key not in {*names, "model", "name", "meta"}]
    if unknown:
        raise InputError(
            f"{source}: unknown key {unknown[0]!r} (expected the keys {' '.join(names)}, "
            "an optional model, an optional name and an optional [meta] table)"
        )
    missing = [key for key in names if key not in data]
    if missing:
        key = missing[0]
        raise InputError(
            f"{source}: missing key {key!r} ({cls.parameter_descriptions[key]}, "
            f"{cls.parameter_units[key]})"
        )
    values = {}
    for key in names:
        value = data[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            unit = cls.parameter_units[key]
            raise InputError(f"{source}: {key} must be a number in {unit}, got {value!r}")
        values[key] = value
    meta = data.get("meta", {})
    if not isinstance(meta, Mapping):
        raise InputError(f"{source}: meta must be a table, got {meta!r}")
    # Unnamed: the file's stem, or the model's own default name for a mapping.
    name = data.get("name", Path(source).stem if source != "vehicle" else None)
    named = {} if name is None else {"name": str(name)}
    try:
        return cls(**values, **named, meta=meta)  # type: ignore[call-arg]
    except InputError as exc:
        raise InputError(f"{source}: {exc}") from None


def read_vehicle_toml(path) -> VehicleModel:
    """Read a vehicle file (see the module docstring for its keys).

    Raises
    ------
    InputError
        Malformed TOML, an unknown model, a missing or unknown key, or a non-physical value.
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


# -- writing ---------------------------------------------------------------------------------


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


def vehicle_to_toml(vehicle: VehicleModel) -> str:
    """Serialise a vehicle as a vehicle file (TOML), its model and meta included.

    Examples
    --------
    >>> for name in ("table3", "golden-car"):
    ...     car = preset(name)
    ...     assert vehicle_from_mapping(_toml_loads(vehicle_to_toml(car))) == car
    """
    units = dict.fromkeys(vehicle.parameter_units.values())  # in parameter order, once each
    lines = [
        f"# hcobs vehicle file: SI units ({', '.join(units)})",
        f"model = {_toml_value(vehicle.model_kind)}",
        f"name = {_toml_value(vehicle.name)}",
    ]
    for key, value in vehicle.parameters().items():
        what = f"{vehicle.parameter_descriptions[key]}, {vehicle.parameter_units[key]}"
        lines.append(f"{key} = {value!r}  # {what}")
    if vehicle.meta:
        lines.append("")
        lines.append("[meta]")
        for key, value in vehicle.meta.items():
            if isinstance(value, Mapping):
                raise InputError(f"vehicle meta {key!r} must not be a nested table")
            lines.append(f"{key} = {_toml_value(value)}")
    return "\n".join(lines) + "\n"
