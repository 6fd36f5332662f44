"""Packaging of a `CompiledModel` as an FMI 2.0 or FMI 3.0 FMU (ME and CS in one binary)."""

from impactsim.fmu.packaging import FMUBuildError, build_fmu

__all__ = ["FMUBuildError", "build_fmu"]
