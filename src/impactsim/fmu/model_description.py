"""modelDescription.xml (FMI 2.0 and FMI 3.0) for a `CompiledModel`.

Variables follow the value-reference layout of `impactsim/runtime/README.md`. The runtime adds
the Co-Simulation solver settings and exposes the event indicators; `runtime_variables` lists
them so that the compiler need not.
"""

from __future__ import annotations

import warnings
import xml.etree.ElementTree as ET
from dataclasses import replace

from impactsim.compiler.compiled_model import CompiledModel, Variable
from impactsim.fmu.units import BASE, UnitError, parse_unit

GENERATION_TOOL = "impactsim"
LOG_CATEGORIES = {
    "logEvents": "mode changes and state events",
    "logStatusWarning": "warnings",
    "logStatusError": "errors: failed model evaluations, NaN/Inf, step size underflow",
}


def runtime_variables(model: CompiledModel) -> list[Variable]:
    """Solver settings and event indicators, placed after the model's own variables."""
    first = 1 + 2 * model.nx + model.nu + model.ny + model.np + model.npc + model.nw
    out = [
        Variable("solver.rtol", "parameter", first, start=1e-10, unit="1",
                 description="relative tolerance of the Co-Simulation solver (atol = rtol*nominal)"),
        Variable("solver.max_step", "parameter", first + 1, start=0.0, unit="s",
                 description="maximum step size of the Co-Simulation solver, 0 = no limit"),
        Variable("solver.method", "parameter", first + 2, type="Integer", start=0, min=0, max=2,
                 description="Co-Simulation solver: 0 Dormand-Prince 5(4), RODAS4 while stiff "
                             "(automatic); 1 Dormand-Prince only; 2 RODAS4 only"),
    ]
    out += [Variable(f"_eventIndicator[{i + 1}]", "local", first + 3 + i,
                     description="event indicator (relation of an if-expression)")
            for i in range(model.nz)]
    return out


def all_variables(model: CompiledModel) -> list[Variable]:
    """Model and runtime variables in value-reference order, derivatives named der(state)."""
    names = {v.name for v in model.variables}
    extra = [v for v in runtime_variables(model) if v.name not in names]
    by_vr = {v.vr: v for v in model.variables}
    out = []
    for v in sorted(model.variables + extra, key=lambda v: v.vr):
        if v.kind == "derivative":
            if v.derivative_of is None or v.derivative_of not in by_vr:
                raise ValueError(f"derivative {v.name!r} has no state (derivative_of)")
            v = replace(v, name=f"der({by_vr[v.derivative_of].name})")
        out.append(v)
    vrs = [v.vr for v in out]
    if len(set(vrs)) != len(vrs):
        raise ValueError("duplicate value references")
    return out


def _fmt(x: float | int | bool, type_: str) -> str:
    if type_ == "Boolean":
        return "true" if x else "false"
    if type_ == "Integer":
        return str(int(x))
    return repr(float(x))


def _unit_definitions(parent: ET.Element, variables: list[Variable]) -> None:
    units = sorted({v.unit for v in variables if v.unit})
    if not units:
        return
    defs = ET.SubElement(parent, "UnitDefinitions")
    for name in units:
        unit = ET.SubElement(defs, "Unit", name=name)
        try:
            si = parse_unit(name)
        except UnitError as e:
            warnings.warn(f"unit {name!r} left without BaseUnit: {e}", stacklevel=3)
            continue
        attrs = {k: str(si.exponents[k]) for k in BASE if si.exponents.get(k)}
        if si.factor != 1.0:
            attrs["factor"] = repr(si.factor)
        if si.offset != 0.0:
            attrs["offset"] = repr(si.offset)
        ET.SubElement(unit, "BaseUnit", attrs)


def _log_categories(parent: ET.Element) -> None:
    cats = ET.SubElement(parent, "LogCategories")
    for name, desc in LOG_CATEGORIES.items():
        ET.SubElement(cats, "Category", name=name, description=desc)


def _causality(v: Variable) -> tuple[str, str, str | None]:
    """(causality, variability, initial) with initial None where the default is right."""
    if v.kind == "state":
        return "local", "continuous", "exact" if v.fixed else (
            "approx" if v.start is not None else "calculated")
    if v.kind in ("derivative", "local"):
        return "local", "continuous", None
    if v.kind == "input":
        return "input", "continuous", None
    if v.kind == "output":
        return "output", "continuous", None
    if v.kind == "parameter":
        return "parameter", "tunable", None
    if v.kind == "calculatedParameter":
        return "calculatedParameter", "tunable", None
    raise ValueError(f"unknown variable kind {v.kind!r}")


def _needs_start(v: Variable, initial: str | None) -> bool:
    return v.kind in ("input", "parameter") or initial in ("exact", "approx")


def _check_start(v: Variable, needs: bool) -> None:
    if needs and v.start is None:
        raise ValueError(f"variable {v.name!r} ({v.kind}) needs a start value")


def _value_attrs(v: Variable, with_start: bool) -> dict[str, str]:
    attrs: dict[str, str] = {}
    if v.type == "Real" and v.unit:
        attrs["unit"] = v.unit
    for key in ("min", "max", "nominal"):
        val = getattr(v, key)
        if val is not None and (key != "nominal" or v.type == "Real"):
            attrs[key] = _fmt(val, v.type)
    if with_start:
        attrs["start"] = _fmt(v.start, v.type)  # type: ignore[arg-type]
    return attrs


def _root(fmi_version: str, model: CompiledModel) -> ET.Element:
    attrs = {
        "fmiVersion": fmi_version,
        "modelName": model.modelica_name,
        "description": model.description,
        "generationTool": GENERATION_TOOL,
        "variableNamingConvention": "flat",
    }
    if fmi_version == "2.0":
        attrs["guid"] = model.token
        attrs["numberOfEventIndicators"] = str(model.nz)
    else:
        attrs["instantiationToken"] = model.token
    return ET.Element("fmiModelDescription", attrs)


def _dependencies(model: CompiledModel, vr: int, index: dict[int, int]) -> dict[str, str]:
    if vr not in model.dependencies:
        return {}  # absent attribute: depends on all knowns
    return {"dependencies": " ".join(str(index[d]) for d in sorted(model.dependencies[vr],
                                                                    key=lambda d: index[d]))}


def _serialize(root: ET.Element) -> str:
    ET.indent(root, space="  ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def model_description_fmi2(model: CompiledModel, source_files: list[str]) -> str:
    """FMI 2.0 modelDescription.xml; `source_files` are the C files in sources/ to compile."""
    root = _root("2.0", model)
    variables = all_variables(model)
    caps = {"modelIdentifier": model.identifier, "canGetAndSetFMUstate": "true",
            "canSerializeFMUstate": "true", "providesDirectionalDerivative": "true"}
    me = ET.SubElement(root, "ModelExchange", caps, completedIntegratorStepNotNeeded="true")
    cs = ET.SubElement(root, "CoSimulation", caps, canHandleVariableCommunicationStepSize="true",
                       canInterpolateInputs="true", maxOutputDerivativeOrder="1")
    for elem in (me, cs):
        files = ET.SubElement(elem, "SourceFiles")
        for name in source_files:
            ET.SubElement(files, "File", name=name)
    _unit_definitions(root, variables)
    _log_categories(root)

    index = {v.vr: i + 1 for i, v in enumerate(variables)}  # FMI 2 refers to 1-based indices
    mv = ET.SubElement(root, "ModelVariables")
    for v in variables:
        causality, variability, initial = _causality(v)
        attrs = {"name": v.name, "valueReference": str(v.vr), "causality": causality,
                 "variability": variability}
        if initial:
            attrs["initial"] = initial
        if v.description:
            attrs["description"] = v.description
        sv = ET.SubElement(mv, "ScalarVariable", attrs)
        needs = _needs_start(v, initial)
        _check_start(v, needs)
        type_attrs = _value_attrs(v, needs)
        if v.kind == "derivative":
            type_attrs["derivative"] = str(index[v.derivative_of])  # type: ignore[index]
        ET.SubElement(sv, v.type, type_attrs)

    ms = ET.SubElement(root, "ModelStructure")
    outputs = [v for v in variables if v.kind == "output"]
    derivs = [v for v in variables if v.kind == "derivative"]
    if outputs:
        el = ET.SubElement(ms, "Outputs")
        for v in outputs:
            ET.SubElement(el, "Unknown", index=str(index[v.vr]), **_dependencies(model, v.vr, index))
    if derivs:
        el = ET.SubElement(ms, "Derivatives")
        for v in derivs:
            ET.SubElement(el, "Unknown", index=str(index[v.vr]), **_dependencies(model, v.vr, index))
    initial_unknowns = _initial_unknowns(variables)
    if initial_unknowns:
        el = ET.SubElement(ms, "InitialUnknowns")
        for v in initial_unknowns:  # no dependencies attribute: depends on all knowns
            ET.SubElement(el, "Unknown", index=str(index[v.vr]))
    return _serialize(root)


def _initial_unknowns(variables: list[Variable]) -> list[Variable]:
    """Outputs, calculated parameters, non-exact states and all derivatives, in index order."""
    out = []
    for v in variables:
        _, _, initial = _causality(v)
        if v.kind in ("output", "calculatedParameter", "derivative") or (
            v.kind == "state" and initial != "exact"
        ):
            out.append(v)
    return out


_FMI3_TYPES = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean"}


def model_description_fmi3(model: CompiledModel) -> str:
    """FMI 3.0 modelDescription.xml (sources are listed in sources/buildDescription.xml)."""
    root = _root("3.0", model)
    variables = all_variables(model)
    caps = {"modelIdentifier": model.identifier, "canGetAndSetFMUState": "true",
            "canSerializeFMUState": "true", "providesDirectionalDerivatives": "true",
            "providesAdjointDerivatives": "false"}
    ET.SubElement(root, "ModelExchange", caps, needsCompletedIntegratorStep="false")
    ET.SubElement(root, "CoSimulation", caps, canHandleVariableCommunicationStepSize="true",
                  maxOutputDerivativeOrder="1", hasEventMode="false",
                  providesIntermediateUpdate="false")
    _unit_definitions(root, variables)
    _log_categories(root)

    mv = ET.SubElement(root, "ModelVariables")
    ET.SubElement(mv, "Float64", name="time", valueReference="0", causality="independent",
                  variability="continuous", description="simulation time", unit="s")
    if any(v.vr == 0 for v in variables):
        raise ValueError("value reference 0 is reserved for time")
    for v in variables:
        causality, variability, initial = _causality(v)
        attrs = {"name": v.name, "valueReference": str(v.vr), "causality": causality,
                 "variability": variability}
        if v.type != "Real" and variability == "continuous":
            raise ValueError(f"{v.type} variable {v.name!r} cannot be continuous")
        if initial:
            attrs["initial"] = initial
        if v.description:
            attrs["description"] = v.description
        needs = _needs_start(v, initial)
        _check_start(v, needs)
        attrs.update(_value_attrs(v, needs))
        if v.kind == "derivative":
            attrs["derivative"] = str(v.derivative_of)
        ET.SubElement(mv, _FMI3_TYPES[v.type], attrs)

    ms = ET.SubElement(root, "ModelStructure")
    identity = {v.vr: v.vr for v in variables}
    for v in variables:
        if v.kind == "output":
            ET.SubElement(ms, "Output", valueReference=str(v.vr),
                          **_dependencies(model, v.vr, identity))
    for v in variables:
        if v.kind == "derivative":
            ET.SubElement(ms, "ContinuousStateDerivative", valueReference=str(v.vr),
                          **_dependencies(model, v.vr, identity))
    for v in _initial_unknowns(variables):
        ET.SubElement(ms, "InitialUnknown", valueReference=str(v.vr))
    first_z = runtime_variables(model)[-model.nz].vr if model.nz else 0
    for vr in range(first_z, first_z + model.nz):
        ET.SubElement(ms, "EventIndicator", valueReference=str(vr))
    return _serialize(root)


def model_description(model: CompiledModel, fmi_version: int, source_files: list[str]) -> str:
    if fmi_version == 2:
        return model_description_fmi2(model, source_files)
    if fmi_version == 3:
        return model_description_fmi3(model)
    raise ValueError(f"unsupported FMI version {fmi_version}")
