"""Co-Simulation runs of the model FMUs through FMPy, and per-impact analysis of their outputs."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from fmpy import simulate_fmu

JAW_HEIGHT = 4.0e-3  # jaws.h default [m]


def run_cs(fmu: Path, stop: float, outputs: list[str], start_values: dict | None = None,
           dt: float = 1e-5) -> np.ndarray:
    """Structured array with `time` and `outputs`, sampled every `dt` (the FMU's own solver,
    rtol 1e-10, integrates between the samples)."""
    return simulate_fmu(str(fmu), stop_time=stop, output_interval=dt, output=outputs,
                        start_values=start_values or {}, fmi_type="CoSimulation")


def impact_kinds(t: np.ndarray, jaw_torque: np.ndarray, top_force: np.ndarray,
                 engagement: np.ndarray, t_min: float = 0.0) -> dict[str, int]:
    """Counts of C&C2 impact kinds and jump-overs, with the rules of tests/reference/classify_states.py:
    an impact starts where the jaw-face torque (no anvil-top contact) rises above 5 N m (onsets
    within 1 ms are one impact); engagement fraction at the onset < 0.3 -> 3a, < 0.8 -> 3b, else 3c.
    Between two impact onsets a jump-over happened if the engagement went below 0; it is 6a if
    the anvil-top force exceeded 20 N after that point, else 6b."""
    front = (jaw_torque > 5.0) & (top_force == 0.0)
    ons = np.flatnonzero(np.diff(front.astype(int)) == 1) + 1
    ons = ons[t[ons] >= t_min]
    impacts: list[int] = []
    for i in ons:
        if not impacts or t[i] - t[impacts[-1]] >= 1e-3:
            impacts.append(int(i))
    kinds = {"3a": 0, "3b": 0, "3c": 0, "6a": 0, "6b": 0}
    for i in impacts:
        fr = engagement[i] / JAW_HEIGHT
        kinds["3a" if fr < 0.3 else "3b" if fr < 0.8 else "3c"] += 1
    bounds = impacts + [len(t) - 1]
    for a, b in zip(bounds[:-1], bounds[1:], strict=True):
        neg = np.flatnonzero(engagement[a:b] < 0)
        if neg.size:
            kinds["6a" if (top_force[a + neg[0]:b] > 20.0).any() else "6b"] += 1
    return kinds


class MEProbe:
    """A Model Exchange instance whose states are set directly, for quasi-static checks: outputs
    and derivatives of the model function at chosen states (no integration)."""

    def __init__(self, fmu: Path, parameters: dict[str, float | bool] | None = None) -> None:
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Model

        self.md = read_model_description(str(fmu))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.states = [d.variable.derivative.name for d in self.md.derivatives]
        self.fmu = FMU2Model(guid=self.md.guid, unzipDirectory=extract(str(fmu)),
                             modelIdentifier=self.md.modelExchange.modelIdentifier,
                             instanceName="probe")
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        for name, value in (parameters or {}).items():
            if isinstance(value, bool):
                self.fmu.setBoolean([self.vr[name]], [value])
            else:
                self.fmu.setReal([self.vr[name]], [float(value)])
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self.fmu.enterContinuousTimeMode()

    def eval(self, states: dict[str, float], outputs: list[str],
             inputs: dict[str, float] | None = None) -> dict[str, float]:
        """Outputs (or any variable, including `der(<state>)`) at the given states; states not
        named keep their current values."""
        x = np.array(self.fmu.getReal([self.vr[s] for s in self.states]))
        for name, value in states.items():
            x[self.states.index(name)] = value
        from fmpy.fmi2 import fmi2Real

        self.fmu.setContinuousStates((fmi2Real * len(x))(*x), len(x))
        for name, value in (inputs or {}).items():
            self.fmu.setReal([self.vr[name]], [value])
        return dict(zip(outputs, self.fmu.getReal([self.vr[n] for n in outputs]), strict=True))

    def close(self) -> None:
        self.fmu.terminate()
        self.fmu.freeInstance()
