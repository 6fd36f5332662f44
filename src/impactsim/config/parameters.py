"""Parameter values going into the FMUs, checked against the modelDescription as they are
collected: the variable exists and is a parameter, the value fits its type, the unit is the
FMU's or convertible to it. Later assignments win (cc2 < presets < overrides); each keeps a
record of where it came from and of the value and unit as written. A value must be finite and
within the variable's declared min/max."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from impactsim.master.spec import split_ref

from .errors import ConfigError
from .validate import FmuInfo, check_causality, check_value, to_fmu_unit, variable

Fail = Callable[[str], Exception]


def ref_parts(ref: str, fail: Fail) -> tuple[str, str]:
    try:
        return split_ref(ref)
    except ValueError:
        raise fail(f"expected 'instance.variable', got {ref!r}") from None


def instance_info(infos: dict[str, FmuInfo], inst: str, ref: str, fail: Fail) -> FmuInfo:
    if inst not in infos:
        raise fail(f"{ref!r}: unknown FMU instance {inst!r} (instances: {', '.join(infos)})")
    return infos[inst]


@dataclass
class ParameterSet:
    infos: dict[str, FmuInfo]
    values: dict[str, dict[str, float]] = field(default_factory=dict)
    records: dict[str, dict[str, Any]] = field(default_factory=dict)

    def set(self, ref: str, value: float | bool, unit: str | None, origin: str,
            fail: Fail) -> tuple[float, dict[str, Any]]:
        """Validate and store `ref = value [unit]`; returns the FMU value and its record."""
        inst, name = ref_parts(ref, fail)
        info = instance_info(self.infos, inst, ref, fail)
        v = variable(info, inst, name, fail)
        check_causality(v, inst, ("parameter",), "setting a value", fail)
        if v.type == "Boolean":
            if isinstance(value, bool) or value in (0, 1):
                fmu_value, rec = float(bool(value)), {"value": bool(value), "unit": None,
                                                      "fmu_unit": None, "fmu_value": bool(value)}
            else:
                raise fail(f"'{ref}' is Boolean: expected true/false, got {value!r}")
            if unit not in (None, "1", ""):
                raise fail(f"'{ref}' is Boolean and has no unit, got unit {unit!r}")
        elif isinstance(value, bool):
            raise fail(f"'{ref}' is {v.type}: expected a number, got {value!r}")
        else:
            fmu_value, rec = to_fmu_unit(v, inst, float(value), unit, fail)
            check_value(v, inst, float(fmu_value), fail)
            if v.type in ("Integer", "Int32", "Enumeration") and fmu_value != int(fmu_value):
                raise fail(f"'{ref}' is {v.type}: expected an integer, got {value!r}")
        rec["origin"] = origin
        prev = self.records.get(ref)
        if prev is not None:
            rec["replaces"] = prev["origin"]
        self.values.setdefault(inst, {})[name] = float(fmu_value)
        self.records[ref] = rec
        return float(fmu_value), rec


def apply_overrides(params: ParameterSet, overrides: dict[str, float] | None,
                    file: Path) -> None:
    """Programmatic overrides ('instance.parameter': value in the FMU's unit)."""
    for ref, value in (overrides or {}).items():
        def fail(msg: str, ref: str = ref) -> ConfigError:
            return ConfigError(file, f"overrides[{ref}]", msg)
        if isinstance(value, str) or not isinstance(value, int | float):
            raise fail(f"expected a number in the FMU's unit, got {value!r}")
        params.set(ref, value, None, "override", fail)
