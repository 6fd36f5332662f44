"""modelDescription.xml, units, build description and the packaging contract."""

from __future__ import annotations

import math
import subprocess
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import pytest
from contact_model import contact_oscillator
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from impactsim.fmu.packaging import FMUBuildError, build_fmu, platform_dir
from impactsim.fmu.units import UnitError, parse_unit


def test_validates_without_messages(fmu_any: tuple[int, Path]) -> None:
    assert validate_fmu(str(fmu_any[1])) == []


def test_model_structure(fmu_any: tuple[int, Path]) -> None:
    version, path = fmu_any
    md = read_model_description(str(path))
    assert md.numberOfEventIndicators == 1
    assert md.numberOfContinuousStates == 6
    by_name = {v.name: v for v in md.modelVariables}
    der = by_name["der(phi2)"]
    assert der.derivative is by_name["phi2"]
    assert [u.variable.name for u in md.outputs] == ["contact.tau", "J3.phi", "J3.w"]
    tau_deps = {v.name for v in md.outputs[0].dependencies}
    assert tau_deps == {"phi2", "w2", "phi3", "w3"}
    w1_deps = {v.name for v in md.derivatives[1].dependencies}
    assert w1_deps == {"phi1", "w1", "phi2", "w2", "tau_in"}
    assert by_name["phi1"].initial == "exact" and by_name["phi1"].start == "0.0"
    assert by_name["Jeff"].causality == "calculatedParameter"
    assert by_name["kc"].variability == "tunable"
    assert by_name["fail_kind"].type == ("Integer" if version == 2 else "Int32")
    assert by_name["contact_on"].type == "Boolean"
    assert 0.0 < float(by_name["solver.rtol"].start) <= 1e-8  # default of the runtime
    for caps in (md.modelExchange, md.coSimulation):
        assert caps.canGetAndSetFMUstate and caps.canSerializeFMUstate
    with zipfile.ZipFile(path) as zf:
        root = ET.fromstring(zf.read("modelDescription.xml"))
    attr = "providesDirectionalDerivative" + ("" if version == 2 else "s")
    assert all(root.find(k).get(attr) == "true" for k in ("ModelExchange", "CoSimulation"))
    assert md.coSimulation.canHandleVariableCommunicationStepSize
    assert md.coSimulation.maxOutputDerivativeOrder == 1
    if version == 3:
        assert by_name["time"].causality == "independent"
        assert [u.variable.name for u in md.eventIndicators] == ["_eventIndicator[1]"]
    else:
        assert md.coSimulation.canInterpolateInputs


def test_unit_definitions_have_si_exponents(fmu3: Path) -> None:
    md = read_model_description(str(fmu3))
    units = {u.name: u.baseUnit for u in md.unitDefinitions}
    torque_per_rad = units["N.m/rad"]
    assert (torque_per_rad.kg, torque_per_rad.m, torque_per_rad.s, torque_per_rad.rad) == \
        (1, 2, -2, -1)
    assert (units["kg.m2"].kg, units["kg.m2"].m) == (1, 2)


@pytest.mark.parametrize(("text", "exps", "factor"), [
    ("N.m/rad", {"kg": 1, "m": 2, "s": -2, "rad": -1}, 1.0),
    ("N.m.s/rad", {"kg": 1, "m": 2, "s": -1, "rad": -1}, 1.0),
    ("kg.m2", {"kg": 1, "m": 2}, 1.0),
    ("rad/s", {"rad": 1, "s": -1}, 1.0),
    ("m/s2", {"m": 1, "s": -2}, 1.0),
    ("Ohm", {"kg": 1, "m": 2, "s": -3, "A": -2}, 1.0),
    ("V", {"kg": 1, "m": 2, "s": -3, "A": -1}, 1.0),
    ("1/s", {"s": -1}, 1.0),
    ("1", {}, 1.0),
    ("mm", {"m": 1}, 1e-3),
    ("kN.m", {"kg": 1, "m": 2, "s": -2}, 1e3),
    ("N/(m.s)", {"kg": 1, "s": -3}, 1.0),
    ("deg", {"rad": 1}, math.pi / 180),
])
def test_parse_unit(text: str, exps: dict[str, int], factor: float) -> None:
    unit = parse_unit(text)
    assert unit.exponents == exps
    assert unit.factor == pytest.approx(factor, rel=1e-15)


@pytest.mark.parametrize("text", ["", "N.", "furlong", "m^2"])
def test_parse_unit_rejects(text: str) -> None:
    with pytest.raises(UnitError):
        parse_unit(text)


def test_zip_layout_and_binary_links_only_libc_libm(fmu_any: tuple[int, Path],
                                                    tmp_path: Path) -> None:
    version, path = fmu_any
    with zipfile.ZipFile(path) as zf:
        names = set(zf.namelist())
        so = f"binaries/{platform_dir(version)}/ContactOscillator.so"
        assert {"modelDescription.xml", "sources/buildDescription.xml", "sources/model.h",
                "sources/model_glue.c", so} <= names
        zf.extract(so, tmp_path)
    needed = subprocess.run(["readelf", "-d", str(tmp_path / so)], capture_output=True,
                            text=True, check=True).stdout
    libs = {line.split("[")[1].rstrip("]") for line in needed.splitlines() if "NEEDED" in line}
    assert libs <= {"libc.so.6", "libm.so.6"}


def test_compile_error_raises_and_leaves_no_partial_fmu(tmp_path: Path) -> None:
    model = contact_oscillator()
    model.c_sources["model_glue.c"] += "\nthis is not C;\n"
    out = tmp_path / "Broken.fmu"
    with pytest.raises(FMUBuildError, match="gcc failed") as err:
        build_fmu(model, 2, out)
    assert "model_glue.c" in str(err.value)
    assert list(tmp_path.iterdir()) == []


def test_failed_rebuild_keeps_previous_fmu(tmp_path: Path) -> None:
    out = build_fmu(contact_oscillator(), 3, tmp_path / "M.fmu")
    before = out.read_bytes()
    model = contact_oscillator()
    model.c_sources["model_funcs.c"] = "#error broken\n"
    with pytest.raises(FMUBuildError):
        build_fmu(model, 3, out)
    assert out.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["M.fmu"]
