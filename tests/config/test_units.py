"""Unit spelling normalisation and conversion to the FMU's unit."""

from __future__ import annotations

import math

import pytest

from impactsim.config import units


@pytest.mark.parametrize(("given", "canonical"), [
    ("N*m", "N.m"), ("Nm", "N.m"), ("N·m", "N.m"), ("N m", "N.m"), ("kg*m^2", "kg.m2"),
    ("rpm", "rev/min"), ("-", "1"), ("", "1"), ("Nm/rad", "N.m/rad")])
def test_normalise(given: str, canonical: str) -> None:
    assert units.normalise(given) == canonical


@pytest.mark.parametrize(("value", "given", "target", "expected"), [
    (12000, "rpm", "rev/min", 12000.0),
    (12000, "rpm", "rad/s", 12000 * 2 * math.pi / 60),
    (4.0, "mm", "m", 4.0e-3),
    (25, "kN", "N", 25000.0),
    (40, "N/mm", "N/m", 40000.0),
    (80, "GPa", "Pa", 80e9),
    (30, "deg", "rad", math.pi / 6),
    (1.5, "kN.m", "N.m", 1500.0),
    (20, "degC", "K", 293.15),
])
def test_convert(value: float, given: str, target: str, expected: float) -> None:
    assert units.convert(value, given, target) == pytest.approx(expected, rel=1e-12)


def test_incompatible_units() -> None:
    with pytest.raises(units.UnitError, match="not convertible"):
        units.convert(1.0, "N", "N.m")
    # rad is a base unit here: a speed in rad/s is no frequency in 1/s
    with pytest.raises(units.UnitError):
        units.convert(1.0, "rad/s", "1/s")


def test_equivalent() -> None:
    assert units.equivalent("N*m/rad", "N.m/rad")
    assert not units.equivalent("kN", "N")
