"""The compiled model: what the back end hands to code generation and packaging.

A `CompiledModel` is language-neutral: variables with FMI-ready attributes and value references
(layout in `impactsim/runtime/README.md`), structural dependencies for `ModelStructure`, and the
generated C sources that implement the model contract of `runtime/model.h`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

VariableKind = Literal[
    "state", "derivative", "input", "output", "parameter", "calculatedParameter", "local"
]
VariableType = Literal["Real", "Integer", "Boolean"]


@dataclass
class Variable:
    """One model variable as the FMU exposes it."""

    name: str
    kind: VariableKind
    vr: int
    type: VariableType = "Real"
    start: float | None = None
    unit: str | None = None
    description: str = ""
    min: float | None = None
    max: float | None = None
    nominal: float | None = None
    # for kind == "derivative": value reference of the state it is the derivative of
    derivative_of: int | None = None
    # for kind == "state": True when the start value is fixed (initial = exact)
    fixed: bool = True


@dataclass
class CompiledModel:
    """A model compiled to an explicit ODE with event indicators, ready to package as an FMU."""

    identifier: str  # C identifier, also the FMU's modelIdentifier and binary name
    modelica_name: str  # full Modelica path, e.g. "ImpactWrench.Joints.HopkinsonBar"
    description: str
    token: str  # GUID / instantiation token, a hash of the model's structure
    variables: list[Variable]
    nx: int
    nu: int
    ny: int
    np: int
    npc: int
    nw: int
    nz: int
    # vr of each derivative / output -> vrs of states and inputs it depends on (structural)
    dependencies: dict[int, list[int]] = field(default_factory=dict)
    # generated C sources, file name -> text (model_funcs.c, model_funcs.h, model_glue.c)
    c_sources: dict[str, str] = field(default_factory=dict)
    # the .mo files the model was compiled from (shipped in documentation/ of the FMU)
    source_files: list[str] = field(default_factory=list)

    def by_kind(self, kind: VariableKind) -> list[Variable]:
        return [v for v in self.variables if v.kind == kind]

    def by_name(self, name: str) -> Variable:
        for v in self.variables:
            if v.name == name:
                return v
        raise KeyError(name)
