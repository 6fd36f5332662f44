"""Errors the compiler reports to users: each names the file, line or variables concerned."""

from __future__ import annotations


class CompilerError(Exception):
    """Base class of every error a Modelica model can cause in the compiler."""


class UnsupportedConstructError(CompilerError):
    """A construct of the Modelica language that the compiler does not implement."""

    def __init__(self, path: str, line: int, construct: str, hint: str = "") -> None:
        self.path, self.line, self.construct = path, line, construct
        msg = f"{path}:{line}: unsupported Modelica construct '{construct}'"
        super().__init__(msg + (f" ({hint})" if hint else ""))


class ModelError(CompilerError):
    """The model is parsed but cannot be turned into an ODE (unbalanced, singular, ...)."""
