"""Export of a configured system as SSP 1.0 (System Structure and Parameterization): a zip with
SystemStructure.ssd (components, connectors, connections, default experiment), the FMUs under
resources/ and the parameter values as resources/parameters.ssv bound at system level.

fmpy's `simulate_ssp` (0.3.32) reads the SSD but applies only a ParameterSet passed by the
caller, and turns SSV Boolean strings ("false") into True; `parameter_set` reads the bound SSV
of an exported file into the form it needs:

    from fmpy.ssp.simulation import simulate_ssp
    simulate_ssp(path, stop_time=0.1, step_size=1e-5, parameter_set=parameter_set(path))
"""

from __future__ import annotations

import os
import tempfile
import zipfile
from pathlib import Path
from typing import Any

from lxml import etree

from impactsim.config import ConfiguredSystem
from impactsim.fmu.units import UnitError, parse_unit

SSD_NS = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC_NS = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV_NS = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
NSMAP = {"ssd": SSD_NS, "ssc": SSC_NS, "ssv": SSV_NS}
SSV_NAME = "resources/parameters.ssv"
_BASE = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


def _q(ns: str, tag: str) -> str:
    return f"{{{NSMAP[ns]}}}{tag}"


def _units(parent: etree._Element, ns: str, names: set[str]) -> None:
    """SSC unit definitions (SI base exponents) for the units the file references."""
    defs = []
    for name in sorted(names):
        try:
            u = parse_unit(name)
        except UnitError:
            continue
        attrs = {k: str(u.exponents[k]) for k in _BASE if u.exponents.get(k)}
        if u.factor != 1.0:
            attrs["factor"] = repr(u.factor)
        if u.offset:
            attrs["offset"] = repr(u.offset)
        defs.append((name, attrs))
    if defs:
        units = etree.SubElement(parent, _q(ns, "Units"))
        for name, attrs in defs:
            unit = etree.SubElement(units, _q("ssc", "Unit"), name=name)
            etree.SubElement(unit, _q("ssc", "BaseUnit"), **attrs)


def _ssv(cs: ConfiguredSystem) -> bytes:
    root = etree.Element(_q("ssv", "ParameterSet"), nsmap=NSMAP, version="1.0",
                         name="impactsim parameters")
    params = etree.SubElement(root, _q("ssv", "Parameters"))
    used_units: set[str] = set()
    for inst, values in cs.spec.parameters.items():
        for name, value in values.items():
            v = cs.infos[inst].variables[name]
            p = etree.SubElement(params, _q("ssv", "Parameter"), name=f"{inst}.{name}")
            if v.type == "Boolean":
                etree.SubElement(p, _q("ssv", "Boolean"), value="true" if value else "false")
            elif v.type in ("Integer", "Int32"):
                etree.SubElement(p, _q("ssv", "Integer"), value=str(int(value)))
            else:
                attrs = {"value": repr(float(value))}
                if v.unit:
                    attrs["unit"] = v.unit
                    used_units.add(v.unit)
                etree.SubElement(p, _q("ssv", "Real"), **attrs)
    _units(root, "ssv", used_units)
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True)


def _connectors(cs: ConfiguredSystem) -> dict[str, list[tuple[str, str]]]:
    """Per instance the connectors (name, kind): connected variables and recorded outputs."""
    wanted: dict[str, dict[str, str]] = {inst: {} for inst in cs.spec.fmus}
    for c in cs.spec.connections:
        wanted[c.src_fmu][c.src_var] = "output"
        wanted[c.dst_fmu][c.dst_var] = "input"
    outputs = cs.spec.outputs or [f"{i}.{n}" for i, info in cs.infos.items()
                                  for n, v in info.variables.items() if v.causality == "output"]
    for ref in outputs:
        inst, name = ref.split(".", 1)
        if cs.infos[inst].variables[name].causality == "output":
            wanted[inst].setdefault(name, "output")
    return {inst: list(d.items()) for inst, d in wanted.items()}


def _ssd(cs: ConfiguredSystem, sources: dict[str, str]) -> bytes:
    root = etree.Element(_q("ssd", "SystemStructureDescription"), nsmap=NSMAP, version="1.0",
                         name="impactsim", generationTool="impactsim")
    system = etree.SubElement(root, _q("ssd", "System"), name="system",
                              description=str(cs.meta.get("presets", "")))
    bindings = etree.SubElement(system, _q("ssd", "ParameterBindings"))
    etree.SubElement(bindings, _q("ssd", "ParameterBinding"), source=SSV_NAME,
                     type="application/x-ssp-parameter-set")
    elements = etree.SubElement(system, _q("ssd", "Elements"))
    used_units: set[str] = set()
    for inst, conns in _connectors(cs).items():
        comp = etree.SubElement(elements, _q("ssd", "Component"), name=inst,
                                type="application/x-fmu-sharedlibrary", source=sources[inst])
        cons = etree.SubElement(comp, _q("ssd", "Connectors"))
        for name, kind in conns:
            v = cs.infos[inst].variables[name]
            con = etree.SubElement(cons, _q("ssd", "Connector"), name=name, kind=kind)
            tag = {"Boolean": "Boolean", "Integer": "Integer"}.get(v.type, "Real")
            attrs = {}
            if tag == "Real" and v.unit:
                attrs["unit"] = v.unit
                used_units.add(v.unit)
            etree.SubElement(con, _q("ssc", tag), **attrs)
    connections = etree.SubElement(system, _q("ssd", "Connections"))
    for c in cs.spec.connections:
        etree.SubElement(connections, _q("ssd", "Connection"), startElement=c.src_fmu,
                         startConnector=c.src_var, endElement=c.dst_fmu, endConnector=c.dst_var)
    _units(root, "ssd", used_units)
    etree.SubElement(root, _q("ssd", "DefaultExperiment"), startTime=repr(cs.spec.start_time),
                     stopTime=repr(cs.spec.stop_time))
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True)


def export_ssp(configured: ConfiguredSystem, path: Path) -> Path:
    """Write `configured` as an .ssp archive at `path` (atomically) and return the path."""
    path = Path(path)
    if path.suffix != ".ssp":
        path = path.with_suffix(".ssp")
    path.parent.mkdir(parents=True, exist_ok=True)
    sources: dict[str, str] = {}
    files: dict[str, Path] = {}
    for inst, fmu in configured.spec.fmus.items():
        # one archive entry per distinct FMU file; same stem from different dirs kept apart
        name = f"resources/{Path(fmu).name}"
        if name in files and files[name] != Path(fmu):
            name = f"resources/{inst}_{Path(fmu).name}"
        files[name] = Path(fmu)
        sources[inst] = name
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zf:
            zf.writestr("SystemStructure.ssd", _ssd(configured, sources))
            zf.writestr(SSV_NAME, _ssv(configured))
            for name, fmu in files.items():
                zf.write(fmu, name)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def parameter_set(ssp: Path) -> Any:
    """The system-level parameter values of an .ssp as an fmpy ParameterSet that
    `fmpy.ssp.simulation.simulate_ssp` applies correctly (typed values, Booleans as 0/1)."""
    from fmpy.ssp.ssd import ParameterSet, read_ssd

    ssd = read_ssd(str(ssp))
    out = ParameterSet(name="impactsim")
    for binding in ssd.system.parameterBindings:
        prefix = binding.prefix or ""
        for ps in binding.parameterValues:
            for p in ps.parameters:
                p.name = prefix + p.name
                if p.type == "Boolean":
                    p.value = 1.0 if str(p.value).lower() in ("true", "1") else 0.0
                elif p.type in ("Real", "Integer"):
                    p.value = float(p.value)
                out.parameters.append(p)
    return out
