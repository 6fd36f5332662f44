"""Checks of configured references against the FMUs' modelDescription: the variable exists
(else the closest names), has the causality its use needs, and a unit compatible with the
configured one (converted if needed). Also the interface every joint FMU must offer."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from fmpy import read_model_description

from . import units
from .errors import did_you_mean
from .units import UnitError

# what the hammer needs from a joint (socket coupling and the measured torque)
JOINT_INTERFACE: dict[str, str] = {"drive_tau": "input", "drive_phi": "output",
                                   "drive_w": "output", "measured_torque": "output"}
JOINT_INTERFACE_UNITS = {"drive_tau": "N.m", "drive_phi": "rad", "drive_w": "rad/s",
                         "measured_torque": "N.m"}


@dataclass(frozen=True)
class Variable:
    name: str
    causality: str
    variability: str
    type: str
    unit: str | None
    start: str | None
    min: float | None = None  # declared bounds (modelDescription min/max), in the FMU's unit
    max: float | None = None


@dataclass(frozen=True)
class FmuInfo:
    path: Path
    model_name: str
    fmi_version: str
    variables: dict[str, Variable]
    cs: bool
    me: bool

    def describe(self) -> str:
        return f"{self.path.name} ({self.model_name})"


@lru_cache(maxsize=64)
def _read(path: Path, mtime: float) -> FmuInfo:
    md = read_model_description(str(path), validate=False)
    variables = {}
    for v in md.modelVariables:
        unit = v.unit or (v.declaredType.unit if v.declaredType is not None else None)
        variables[v.name] = Variable(v.name, v.causality, v.variability, v.type, unit or None,
                                     None if v.start is None else str(v.start),
                                     _bound(v.min), _bound(v.max))
    return FmuInfo(path, md.modelName, md.fmiVersion, variables, md.coSimulation is not None,
                   md.modelExchange is not None)


def _bound(text: object) -> float | None:
    try:
        return None if text is None else float(text)
    except (TypeError, ValueError):  # an enumeration's or string's bound: not a number to check
        return None


def check_value(v: Variable, instance: str, value: float, fail: Fail) -> None:
    """A value given to an FMU variable must be finite and within its declared min/max."""
    ref = f"{instance}.{v.name}"
    if not math.isfinite(value):
        raise fail(f"'{ref}' = {value}: expected a finite number")
    unit = f" {v.unit}" if v.unit else ""
    if v.min is not None and value < v.min:
        raise fail(f"'{ref}' = {value:g}{unit} is below its minimum {v.min:g}{unit} (modelDescription)")
    if v.max is not None and value > v.max:
        raise fail(f"'{ref}' = {value:g}{unit} is above its maximum {v.max:g}{unit} (modelDescription)")


def fmu_info(path: Path) -> FmuInfo:
    """Parsed modelDescription (cached per file and modification time)."""
    return _read(path, path.stat().st_mtime)


Fail = Callable[[str], Exception]


def variable(info: FmuInfo, instance: str, name: str, fail: Fail) -> Variable:
    v = info.variables.get(name)
    if v is None:
        raise fail(f"FMU {info.describe()} of instance '{instance}' has no variable {name!r}; "
                   f"{did_you_mean(name, info.variables)}")
    return v


def check_causality(v: Variable, instance: str, wanted: tuple[str, ...], use: str,
                    fail: Fail) -> None:
    if v.causality not in wanted:
        raise fail(f"'{instance}.{v.name}' has causality {v.causality!r}, but {use} needs "
                   f"{' or '.join(repr(w) for w in wanted)}")


def to_fmu_unit(v: Variable, instance: str, value: float, unit: str | None,
                fail: Fail) -> tuple[float, dict[str, object]]:
    """`value` given in `unit` (None: the FMU's unit) as the FMU expects it, and a record of
    both for the run metadata."""
    ref = f"{instance}.{v.name}"
    rec: dict[str, object] = {"value": value, "unit": unit, "fmu_unit": v.unit}
    if unit is None or v.unit is None:
        # nothing to compare (a unit-less FMU variable takes the value as written)
        rec["fmu_value"] = value
        return value, rec
    try:
        if units.equivalent(unit, v.unit):
            out = value
        else:
            out = units.convert(value, unit, v.unit)
    except UnitError as e:
        raise fail(f"unit {unit!r} does not fit '{ref}' [{v.unit}]: {e}") from None
    rec["fmu_value"] = out
    return out, rec


# FMI 2's Real and FMI 3's floats are the one value type the master exchanges
REAL_TYPES = ("Real", "Float64", "Float32")


def value_kind(type_name: str) -> str:
    """'real' for any floating-point type of FMI 2 or 3, else the type's own name."""
    return "real" if type_name in REAL_TYPES else type_name


def check_joint_interface(info: FmuInfo, instance: str, fail: Fail) -> None:
    """A joint FMU must offer the socket interface; lists what is missing or wrong."""
    problems = []
    for name, causality in JOINT_INTERFACE.items():
        v = info.variables.get(name)
        if v is None:
            problems.append(f"missing {causality} {name!r}")
        elif v.causality != causality:
            problems.append(f"{name!r} is {v.causality!r}, must be {causality!r}")
        elif v.type not in REAL_TYPES:
            problems.append(f"{name!r} is {v.type}, must be Real")
    if problems:
        need = ", ".join(f"{n} ({c}, {JOINT_INTERFACE_UNITS[n]})" for n, c in JOINT_INTERFACE.items())
        raise fail(f"joint FMU {info.describe()} of instance '{instance}' does not offer the joint "
                   f"interface: {'; '.join(problems)}. Required: {need}")
