"""Thin helpers to drive an FMU through fmpy's low-level API (FMI 2 and FMI 3 alike)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Model, FMU2Slave
from fmpy.fmi3 import FMU3Model, FMU3Slave

_EXTRACTED: dict[Path, str] = {}


def vrs(path: Path) -> dict[str, int]:
    md = read_model_description(str(path))
    return {v.name: v.valueReference for v in md.modelVariables}


def open_fmu(path: Path, version: int, cs: bool, start: dict[str, float] | None = None) -> Any:
    """Instantiate and initialize; returns the fmpy FMU object (in step or event mode)."""
    md = read_model_description(str(path))
    if path not in _EXTRACTED:
        _EXTRACTED[path] = extract(str(path))
    ident = (md.coSimulation if cs else md.modelExchange).modelIdentifier
    common = dict(unzipDirectory=_EXTRACTED[path], modelIdentifier=ident, instanceName="test")
    if version == 2:
        fmu = (FMU2Slave if cs else FMU2Model)(guid=md.guid, **common)
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        _set_start(fmu, path, start)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
    else:
        fmu = (FMU3Slave if cs else FMU3Model)(guid=md.guid, **common)
        fmu.instantiate()
        _set_start(fmu, path, start)
        fmu.enterInitializationMode(startTime=0.0)
        fmu.exitInitializationMode()
    return fmu


def _set_start(fmu: Any, path: Path, start: dict[str, float] | None) -> None:
    if not start:
        return
    refs = vrs(path)
    setter = fmu.setReal if hasattr(fmu, "setReal") else fmu.setFloat64
    setter([refs[k] for k in start], list(start.values()))


def get_real(fmu: Any, refs: list[int]) -> list[float]:
    return list(fmu.getReal(refs) if hasattr(fmu, "getReal") else fmu.getFloat64(refs))


def open_logged_cs3(path: Path, params: dict[str, float], method: int) -> tuple[Any, list[str]]:
    """An FMI 3 Co-Simulation instance with logging on, parameters and `solver.method` set,
    initialized at t = 0; returns it and its (growing) list of logged messages."""
    md = read_model_description(str(path))
    if path not in _EXTRACTED:
        _EXTRACTED[path] = extract(str(path))
    refs = vrs(path)
    messages: list[str] = []
    fmu = FMU3Slave(guid=md.guid, unzipDirectory=_EXTRACTED[path],
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="logged")
    fmu.instantiate(loggingOn=True,
                    logMessage=lambda env, status, category, msg: messages.append(msg.decode()))
    if params:
        fmu.setFloat64([refs[k] for k in params], list(params.values()))
    fmu.setInt32([refs["solver.method"]], [method])
    fmu.enterInitializationMode(startTime=0.0)
    fmu.exitInitializationMode()
    return fmu, messages
