"""Modelica unit strings -> SI base-unit exponents, for FMI `UnitDefinitions`.

The Modelica unit grammar (Modelica Language Specification, 19.1): factors joined by ".", an
optional integer exponent glued to each factor ("m2", "s-1"), one optional "/" with a factor or
parenthesised expression as denominator, "1" for dimensionless, SI prefixes on unit symbols.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

BASE = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


@dataclass(frozen=True)
class SIUnit:
    """A unit as factor * product(base ** exponent) + offset, as FMI's BaseUnit expresses it."""

    exponents: dict[str, int] = field(default_factory=dict)
    factor: float = 1.0
    offset: float = 0.0

    def __mul__(self, other: SIUnit) -> SIUnit:
        exps = dict(self.exponents)
        for k, v in other.exponents.items():
            exps[k] = exps.get(k, 0) + v
        return SIUnit({k: v for k, v in exps.items() if v}, self.factor * other.factor)

    def __pow__(self, n: int) -> SIUnit:
        return SIUnit({k: v * n for k, v in self.exponents.items() if v * n},
                      self.factor**n)


def _u(factor: float = 1.0, offset: float = 0.0, **exps: int) -> SIUnit:
    return SIUnit(exps, factor, offset)


# base and derived SI units plus the non-SI units Modelica libraries commonly use
_SYMBOLS: dict[str, SIUnit] = {
    "1": _u(),
    "kg": _u(kg=1), "g": _u(1e-3, kg=1), "m": _u(m=1), "s": _u(s=1), "A": _u(A=1),
    "K": _u(K=1), "mol": _u(mol=1), "cd": _u(cd=1), "rad": _u(rad=1), "sr": _u(),
    "N": _u(kg=1, m=1, s=-2), "J": _u(kg=1, m=2, s=-2), "W": _u(kg=1, m=2, s=-3),
    "Pa": _u(kg=1, m=-1, s=-2), "Hz": _u(s=-1), "C": _u(A=1, s=1),
    "V": _u(kg=1, m=2, s=-3, A=-1), "Ohm": _u(kg=1, m=2, s=-3, A=-2),
    "S": _u(kg=-1, m=-2, s=3, A=2), "F": _u(kg=-1, m=-2, s=4, A=2),
    "H": _u(kg=1, m=2, s=-2, A=-2), "Wb": _u(kg=1, m=2, s=-2, A=-1), "T": _u(kg=1, s=-2, A=-1),
    "deg": _u(math.pi / 180, rad=1), "rev": _u(2 * math.pi, rad=1),
    "min": _u(60.0, s=1), "h": _u(3600.0, s=1), "d": _u(86400.0, s=1),
    "rpm": _u(2 * math.pi / 60, rad=1, s=-1), "l": _u(1e-3, m=3), "bar": _u(1e5, kg=1, m=-1, s=-2),
    "degC": _u(1.0, 273.15, K=1),
}
_PREFIXES = {"Y": 1e24, "Z": 1e21, "E": 1e18, "P": 1e15, "T": 1e12, "G": 1e9, "M": 1e6,
             "k": 1e3, "h": 1e2, "da": 1e1, "d": 1e-1, "c": 1e-2, "m": 1e-3, "u": 1e-6,
             "n": 1e-9, "p": 1e-12, "f": 1e-15, "a": 1e-18, "z": 1e-21, "y": 1e-24}
_FACTOR = re.compile(r"^([A-Za-z]+)([+-]?\d+)?$")


class UnitError(ValueError):
    """A unit string that is not valid Modelica unit syntax or uses an unknown symbol."""


def _symbol(sym: str) -> SIUnit:
    if sym in _SYMBOLS:  # exact symbols win: "min" is minutes, "m" metre, "Pa" pascal
        return _SYMBOLS[sym]
    for p in sorted(_PREFIXES, key=len, reverse=True):
        rest = sym[len(p):]
        if sym.startswith(p) and rest in _SYMBOLS and rest not in ("1", "kg", "degC"):
            base = _SYMBOLS[rest]
            return SIUnit(base.exponents, base.factor * _PREFIXES[p])
    raise UnitError(f"unknown unit symbol {sym!r}")


def _factors(text: str) -> SIUnit:
    text = text.strip()
    if text.startswith("(") and text.endswith(")"):
        return parse_unit(text[1:-1])
    result = SIUnit()
    if text == "1":
        return result
    for part in text.split("."):
        match = _FACTOR.match(part)
        if not match:
            raise UnitError(f"bad unit factor {part!r} in {text!r}")
        result = result * (_symbol(match.group(1)) ** int(match.group(2) or 1))
    return result


def parse_unit(text: str) -> SIUnit:
    """Parse a Modelica unit string such as "N.m/rad", "kg.m2", "rad/s" or "1/s"."""
    text = text.strip()
    if not text:
        raise UnitError("empty unit string")
    # a lone offset unit keeps its offset; in products the offset has no meaning
    if text in _SYMBOLS and _SYMBOLS[text].offset:
        return _SYMBOLS[text]
    depth, split = 0, -1
    for i, ch in enumerate(text):
        depth += ch == "("
        depth -= ch == ")"
        if ch == "/" and depth == 0:
            split = i
    if split < 0:
        return _factors(text)
    return parse_unit(text[:split]) * (_factors(text[split + 1:]) ** -1)
