"""Modelica → FMU compiler: pymoca front end, CasADi back end, C code generation.

`compile_model_path(library, "Pkg.Model")` returns a `CompiledModel`; `impactsim.fmu.packaging`
turns it into an FMU.
"""

from __future__ import annotations

from pathlib import Path

from .codegen import compile_model
from .compiled_model import CompiledModel, Variable
from .dae import build_dae
from .errors import CompilerError, ModelError, UnsupportedConstructError
from .frontend import flatten
from .ode import Ode, to_ode

__all__ = ["CompiledModel", "CompilerError", "ModelError", "Ode", "UnsupportedConstructError",
           "Variable", "compile_model_path", "ode_for"]


def ode_for(library_root: Path, model_name: str) -> Ode:
    """Flatten and reduce a model to its explicit ODE (no C code yet)."""
    return to_ode(build_dae(flatten(Path(library_root), model_name)))


def compile_model_path(library_root: Path, model_name: str,
                       identifier: str | None = None) -> CompiledModel:
    ode = ode_for(library_root, model_name)
    cm = compile_model(ode, identifier)
    cm.source_files = [str(p) for p in sorted(Path(library_root).rglob("*.mo"))]
    return cm
