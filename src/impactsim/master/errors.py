"""The one exception a co-simulation run raises when an FMU fails."""

from __future__ import annotations


class CoSimulationError(RuntimeError):
    """An FMU failed (FMI call error, NaN/Inf value) or the system cannot be simulated.

    `fmu`, `time` and `variable` are kept as attributes so callers (calibration, the CLI) can
    report or skip the failing case without parsing the message.
    """

    def __init__(self, fmu: str | None, time: float | None, message: str,
                 variable: str | None = None) -> None:
        self.fmu = fmu
        self.time = time
        self.variable = variable
        self.detail = message
        where = []
        if fmu is not None:
            where.append(f"FMU '{fmu}'")
        if variable is not None:
            where.append(f"variable '{variable}'")
        if time is not None:
            where.append(f"t={time:.9g} s")
        prefix = ", ".join(where)
        super().__init__(f"{prefix}: {message}" if prefix else message)
