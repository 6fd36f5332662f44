"""Units of configured values against the FMU's declared unit: spelling normalisation
(N.m = N*m = Nm = N·m), and conversion between compatible units (rpm -> rev/min, mm -> m,
kN -> N) on top of the Modelica unit parser of the FMU packager."""

from __future__ import annotations

import re

from impactsim.fmu.units import SIUnit, UnitError, parse_unit

# whole factors people write for the Modelica form (Modelica has no "Nm": it would be nano-metre)
_ALIASES = {"Nm": "N.m", "kNm": "kN.m", "Nms": "N.m.s", "rpm": "rev/min", "-": "1", "": "1",
            "deg/s": "deg/s", "°": "deg", "Ω": "Ohm"}
_DIMENSIONLESS = {"", "1", "-", "none"}


def normalise(unit: str) -> str:
    """Canonical Modelica spelling: '·', '*' and blanks become '.', '^' goes ('m^2' -> 'm2')."""
    u = unit.strip()
    if u.lower() in _DIMENSIONLESS:
        return "1"
    u = re.sub(r"\s*[·*×]\s*|\s+", ".", u).replace("^", "")
    parts = re.split(r"([/().])", u)
    return "".join(_ALIASES.get(p, p) for p in parts)


def parse(unit: str) -> SIUnit:
    return parse_unit(normalise(unit))


def same_dimension(a: SIUnit, b: SIUnit) -> bool:
    return a.exponents == b.exponents


def convert(value: float, given: str, target: str) -> float:
    """`value` in unit `given` expressed in unit `target`; UnitError if not convertible."""
    g, t = parse(given), parse(target)
    if not same_dimension(g, t):
        raise UnitError(f"{given!r} is not convertible to {target!r}")
    si = value * g.factor + g.offset
    return (si - t.offset) / t.factor


def equivalent(a: str, b: str) -> bool:
    """Same unit, spelled possibly differently (no conversion needed)."""
    try:
        ua, ub = parse(a), parse(b)
    except UnitError:
        return normalise(a) == normalise(b)
    return same_dimension(ua, ub) and abs(ua.factor - ub.factor) <= 1e-12 * abs(ub.factor) \
        and ua.offset == ub.offset


__all__ = ["UnitError", "convert", "equivalent", "normalise", "parse"]
