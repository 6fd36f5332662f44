"""Simulation engine for calibration: one evaluation = one short run at one speed, reduced to
the per-impact pulse table and a few state features.

The engine is a small interface (`Engine`): `MasterEngine` (the default) runs the configured
system, the hammer FMU and a joint FMU coupled by the co-simulation master exactly as
`impactsim simulate` runs them (configs/system.yaml: C&C² values, speed levels, the joint preset
or any joint FMU); `FmuEngine` runs one combined FMU (tool + rig, `HammerOnBar.fmu`) through
`cs_recording`, the strong-coupling reference. Speeds of both: benchmarks/README.md ("one
engine").
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import pandas as pd

from ..config.presets import speed_levels
from ..cs_recording import StopAt, extracted, record_cs
from ..master.spec import split_ref
from ..measurement.chain import MeasurementChain
from ..paths import FMUS
from ..pulses import detect_pulses
from .features import main_impacts, state_features

# the combined FMUs' names of parameters that the system's FMUs name otherwise: the rig's drive
# inertia (bar end, bolt head) is the joint FMU's J_drive
COMBINED_NAMES = {"barEnd.J": ("joint", "J_drive"), "boltHead.J": ("joint", "J_drive")}
HAMMER_OUTPUTS = ["measured_torque", "motor_speed", "hammer_speed", "anvil_speed", "hammer_travel",
                  "engagement", "top_force", "spring_force"]


def uncoupled(fmu: str) -> dict[str, Any]:
    """The certificate of a run of one combined FMU: nothing is coupled, so nothing to certify."""
    return {"method": "none", "fmu": fmu,
            "reason": "one FMU holds tool and rig: no coupling between FMUs to certify"}


class EngineError(RuntimeError):
    """An evaluation that failed (FMU error, non-finite output); message names FMU and parameters."""


class Engine(Protocol):
    def evaluate(self, params: dict[str, float], speed: str, duration: float,
                 seed: int | None) -> tuple[pd.DataFrame, dict[str, float]]: ...


def fmu_parameters(fmu: Path) -> dict[str, float | bool]:
    """Tunable/fixed parameters of an FMU with their start values."""
    _, md = extracted(Path(fmu))
    out: dict[str, float | bool] = {}
    for v in md.modelVariables:
        if v.causality == "parameter" and v.variability in ("fixed", "tunable") and v.start is not None:
            out[v.name] = (str(v.start).lower() == "true") if v.type == "Boolean" else float(v.start)
    return out


@dataclass
class EngineBase(ABC):
    """What every engine shares: the run-up excluded from the statistics, the output grid, the
    FMUs' solver tolerance, the scatter seed's parameter, the torque output, the measurement
    chain (filter, sampling, noise) the measured data went through, applied to the simulated
    torque so both sides are detected alike, and parameters held fixed."""
    t_settle: float = 0.15
    output_interval: float = 2e-5
    rtol: float | None = 1e-8
    seed_parameter: str | None = None
    torque_output: str = "measured_torque"
    measurement: MeasurementChain | None = None
    fixed: dict[str, float] = field(default_factory=dict)

    @abstractmethod
    def simulate(self, params: dict[str, float], speed: str, duration: float,
                 seed: int | None, outputs: list[str]) -> dict[str, np.ndarray]:
        """{"time": grid, output: values on it} of one run."""

    @abstractmethod
    def certified(self, params: dict[str, float], speed: str, duration: float,
                  seed: int | None, outputs: list[str], stop_at: StopAt | None = None
                  ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """One run as `simulate` gives it, with its coupling-error certificate (what the
        co-simulation alone adds to its torque peaks; headline numbers, no per-impact list),
        for the runs a result is reported from."""

    def certificate(self, params: dict[str, float], speed: str, duration: float,
                    seed: int | None, stop_at: StopAt | None = None) -> dict[str, Any]:
        """The certificate of one run (`certified` recording the torque only)."""
        return self.certified(params, speed, duration, seed, [self.torque_output], stop_at)[1]

    def evaluate(self, params: dict[str, float], speed: str, duration: float,
                 seed: int | None) -> tuple[pd.DataFrame, dict[str, float]]:
        """All pulses (column `main`: counted as an impact, see features.main_impacts) and the
        features of the run."""
        outs = [self.torque_output] + [o for o in HAMMER_OUTPUTS if o != self.torque_output]
        res = self.simulate(params, speed, duration, seed, outs)
        t, tau = res["time"], res[self.torque_output]
        if self.measurement is not None:
            # reproducible noise, independent of the run's own scatter draws
            t, tau = self.measurement.apply(t, tau, 7919 if seed is None else seed + 7919)
        pulses = detect_pulses(t, tau, t_min=self.t_settle)
        pulses["main"] = pulses.index.isin(main_impacts(pulses).index)
        feats = state_features(res, pulses, self.t_settle)
        return pulses, feats


@dataclass
class FmuEngine(EngineBase):
    """Co-Simulation of one combined FMU (tool + rig) through fmpy; `seed_parameter`: the FMU
    parameter that seeds the model's own per-cycle scatter draws (if it has one)."""
    fmu: Path = FMUS / "HammerOnBar.fmu"

    def parameters(self) -> dict[str, float | bool]:
        return fmu_parameters(Path(self.fmu))

    def check(self, names: list[str]) -> None:
        known = self.parameters()
        bad = [n for n in names if n not in known]
        if bad:
            raise EngineError(f"{self.fmu}: no parameter(s) {bad}; the FMU has e.g. "
                              f"{sorted(known)[:8]} ... (see modelica/README.md)")

    def certified(self, params: dict[str, float], speed: str, duration: float,
                  seed: int | None, outputs: list[str], stop_at: StopAt | None = None
                  ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        if stop_at is not None:
            raise EngineError(f"{Path(self.fmu).name}: the combined FMU's engine has no stop condition")
        return self.simulate(params, speed, duration, seed, outputs), uncoupled(Path(self.fmu).name)

    def certificate(self, params: dict[str, float], speed: str, duration: float,
                    seed: int | None, stop_at: StopAt | None = None) -> dict[str, Any]:
        return uncoupled(Path(self.fmu).name)  # known without running it

    def simulate(self, params: dict[str, float], speed: str, duration: float,
                 seed: int | None, outputs: list[str]) -> dict[str, np.ndarray]:
        levels = speed_levels()
        if speed not in levels:
            raise EngineError(f"unknown speed '{speed}', expected one of {list(levels)}")
        path, md = extracted(Path(self.fmu))
        start: dict[str, Any] = {"motor.n0_rpm": levels[speed], **self.fixed, **params}
        if self.rtol is not None:
            start["solver.rtol"] = self.rtol
        if seed is not None and self.seed_parameter:
            start[self.seed_parameter] = int(seed) if isinstance(seed, int) else seed
        try:
            res = record_cs(path, md, stop_time=duration, output_interval=self.output_interval,
                            start_values=start, outputs=outputs)
        except Exception as e:  # RecordingError, or fmpy's plain Exception while setting up
            raise EngineError(f"{Path(self.fmu).name} at speed={speed}, params={params}: {e}") from e
        for name in outputs:
            if not np.all(np.isfinite(res[name])):
                raise EngineError(f"{Path(self.fmu).name}: non-finite '{name}' with params={params}")
        return res


@dataclass
class MasterEngine(EngineBase):
    """The configured system through the co-simulation master (module docstring).

    Parameters and outputs keep the combined FMU's names (`socket.k`, `measured_torque`): each
    goes to the instance whose FMU has it (the solver's to both); the run is recorded at every
    macro step and interpolated onto the `output_interval` grid, which the pulses' macro steps
    (a few microseconds) resolve far finer than the grid."""
    system: Path | None = None  # default configs/system.yaml
    joint: str = "bar"  # preset name or joint FMU path

    def _configured(self, speed: str | None = None, overrides: dict[str, float] | None = None
                    ) -> Any:
        from ..config import ConfigError, load_system

        try:
            return load_system(self.system, speed=speed, joint=self.joint, overrides=overrides)
        except ConfigError as e:
            raise EngineError(str(e)) from None

    @cached_property
    def _fmu_parameters(self) -> dict[str, dict[str, float | bool]]:
        """Instance -> its FMU's parameters with their start values (read once per engine)."""
        cs = self._configured()
        return {inst: fmu_parameters(Path(path)) for inst, path in cs.spec.fmus.items()}

    def _owners(self) -> dict[str, list[tuple[str, str]]]:
        """Parameter name (the combined FMU's) -> the (instance, name) that carry it."""
        out: dict[str, list[tuple[str, str]]] = {}
        for inst, names in self._fmu_parameters.items():
            for name in names:
                out.setdefault(name, []).append((inst, name))
        for alias, (inst, name) in COMBINED_NAMES.items():
            if name in self._fmu_parameters.get(inst, {}):
                out[alias] = [(inst, name)]
        return out

    def parameters(self) -> dict[str, float | bool]:
        """Every parameter by the combined FMU's name, with its start value."""
        return {n: self._fmu_parameters[i][v] for n, ((i, v), *_) in self._owners().items()}

    def files(self) -> list[Path]:
        """The files whose content makes this engine's results: the system file, its FMUs and
        its C&C² file."""
        cs = self._configured()
        files = [Path(cs.meta["system_file"]), *map(Path, cs.spec.fmus.values())]
        return files + ([Path(cs.meta["cc2_file"])] if cs.meta["cc2_file"] else [])

    def check(self, names: list[str]) -> None:
        known = self._owners()
        bad = [n for n in names if n not in known]
        if bad:
            raise EngineError(f"system {self.system or 'configs/system.yaml'} (joint {self.joint}): "
                              f"no parameter(s) {bad} in its FMUs (see modelica/README.md)")

    def _overrides(self, params: dict[str, float], seed: int | None) -> dict[str, float]:
        values: dict[str, float] = {**self.fixed, **params}
        if self.rtol is not None:
            values["solver.rtol"] = self.rtol
        if seed is not None and self.seed_parameter:
            values[self.seed_parameter] = float(seed)
        owners = self._owners()
        missing = [n for n in values if n not in owners]
        if missing:
            raise EngineError(f"no FMU of the system has parameter(s) {missing}")
        return {f"{inst}.{name}": float(v) for n, v in values.items() for inst, name in owners[n]}

    def _ref(self, cs: Any, output: str) -> str:
        """A combined-FMU output name as the system's 'instance.variable'."""
        if output == "measured_torque":
            return cs.signals["torque"]
        for inst, path in cs.spec.fmus.items():
            _, md = extracted(Path(path))
            if any(v.name == output and v.causality == "output" for v in md.modelVariables):
                return f"{inst}.{output}"
        raise EngineError(f"no FMU of the system has output '{output}'")

    def _run(self, params: dict[str, float], speed: str, duration: float, seed: int | None,
             outputs: list[str], stop_at: StopAt | None, certify: bool = False
             ) -> tuple[Any, Any, dict[str, str]]:
        """The master's run (spec, Result, output name -> 'instance.variable'); `certify`: with
        the local certificate of the torque's impacts."""
        from ..master import CoSimulationError, LocalCheck, StopCondition, run

        if speed not in speed_levels():
            raise EngineError(f"unknown speed '{speed}', expected one of {list(speed_levels())}")
        cs = self._configured(speed, self._overrides(params, seed))
        refs = {o: self._ref(cs, o) for o in outputs}
        stop = None if stop_at is None else StopCondition(
            signal=self._ref(cs, stop_at.name), op=">=", value=stop_at.level,
            after=stop_at.margin_s)
        spec = cs.spec.model_copy(update={"stop_time": cs.spec.start_time + duration,
                                          "outputs": list(dict.fromkeys(refs.values())),
                                          "stop_when": stop})
        local = LocalCheck(refs[self.torque_output]) if certify else None
        try:
            return spec, run(spec, local=local), refs
        except CoSimulationError as e:
            raise EngineError(f"system at speed={speed}, params={params}: {e}") from e

    def certified(self, params: dict[str, float], speed: str, duration: float,
                  seed: int | None, outputs: list[str], stop_at: StopAt | None = None
                  ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """The run with its certificate (master.certificate.summarise: local where the master
        keeps states, else the re-run) for the impacts after `t_settle`."""
        from ..master.certificate import summarise

        outputs = list(dict.fromkeys([self.torque_output, *outputs]))
        spec, res, refs = self._run(params, speed, duration, seed, outputs, stop_at, certify=True)
        cert = summarise(spec, res, refs[self.torque_output], t_min=self.t_settle)
        cert = {k: v for k, v in cert.items() if k != "peaks"}
        return self._on_grid(spec, res, refs, params), {**cert, "speed": speed,
                                                         "duration_s": duration}

    def simulate(self, params: dict[str, float], speed: str, duration: float,
                 seed: int | None, outputs: list[str], stop_at: StopAt | None = None
                 ) -> dict[str, np.ndarray]:
        """`stop_at`: end `margin_s` after output `name` first reaches `level` (the grid then
        ends there), as cs_recording's."""
        spec, res, refs = self._run(params, speed, duration, seed, outputs, stop_at)
        return self._on_grid(spec, res, refs, params)

    def _on_grid(self, spec: Any, res: Any, refs: dict[str, str], params: dict[str, float]
                 ) -> dict[str, np.ndarray]:
        """The recorded outputs interpolated onto the `output_interval` grid."""
        end = float(res.time[-1]) - spec.start_time  # the stop condition may end it early
        grid = spec.start_time + self.output_interval * np.arange(
            int(np.floor(end / self.output_interval * (1 + 1e-12))) + 1)
        out = {"time": grid - spec.start_time}
        for o, ref in refs.items():
            y = res[ref]
            if not np.all(np.isfinite(y)):
                raise EngineError(f"system: non-finite '{split_ref(ref)[1]}' with params={params}")
            out[o] = np.interp(grid, res.time, y)
        return out
