"""Packaging of a `CompiledModel` as an FMI 2.0 or FMI 3.0 FMU (ME and CS in one binary):
`impactsim.fmu.packaging.build_fmu`. The package itself imports nothing, so that readers of
FMU units and model descriptions do not load the compiler."""
