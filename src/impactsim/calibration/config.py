"""The calibration configuration file (default: calibration.yaml beside this module)."""

from __future__ import annotations

from pathlib import Path
from typing import Literal

from pydantic import BaseModel, Field

from ..config.errors import ConfigError as SchemaError
from ..config.schema import load_yaml_model
from ..paths import REPO
from .engine import FmuEngine, MasterEngine
from .problem import ParamSpec

DEFAULT_CONFIG = Path(__file__).with_name("calibration.yaml")


class ConfigError(ValueError):
    """Bad calibration configuration; the message names file, key and expectation."""


class EngineConfig(BaseModel):
    # master: the configured system (hammer FMU + joint FMU) through the co-simulation master,
    # as `impactsim simulate` runs it; fmu: one combined FMU (the strong-coupling reference)
    kind: Literal["master", "fmu"] = "master"
    system: Path | None = None  # master: the system file (default configs/system.yaml)
    joint: str = "bar"  # master: a joint preset or the path of any joint FMU
    fmu: Path = Path("fmus/HammerOnBar.fmu")  # fmu: the combined FMU
    t_settle: float = Field(0.15, ge=0)
    output_interval: float = Field(2e-5, gt=0)
    rtol: float | None = 1e-8
    seed_parameter: str | None = None
    fixed: dict[str, bool | float] = Field(default_factory=dict)  # e.g. a level-law switch


class RunsConfig(BaseModel):
    duration: float = Field(0.45, gt=0)
    monte_carlo_runs: int = Field(6, ge=1)
    seed0: int = 1000
    fd_runs: int = Field(1, ge=1)


class StepConfig(BaseModel):
    name: str
    states: list[str] = Field(default_factory=list)
    parameters: list[str] | Literal["all", "fitted"]  # fitted: those an earlier step determined
    targets: list[str] | Literal["all"]
    monte_carlo: bool = False
    # "global": a differential-evolution search over the step's parameters within their bounds
    # before the local least squares (for a response with several regimes, such as the peaks over
    # the power levels); its budget is population (popsize x parameters) x (generations + 1)
    search: Literal["local", "global"] = "local"
    generations: int = Field(3, ge=1)
    popsize: int = Field(3, ge=1)


class UniformDraw(BaseModel):
    low: float = 0.0
    high: float


class CalibrationConfig(BaseModel):
    format: Literal["impactsim-calibration/1"]
    engine: EngineConfig = Field(default_factory=EngineConfig)
    runs: RunsConfig = Field(default_factory=RunsConfig)
    # FMU parameters drawn uniformly per Monte-Carlo run (phases of the per-passage scatter)
    scatter_draws: dict[str, UniformDraw] = Field(default_factory=dict)
    parameters: dict[str, ParamSpec]
    steps: list[StepConfig]
    max_nfev: int = Field(8, ge=1)

    def step_parameters(self, step: StepConfig) -> list[str]:
        if step.parameters in ("all", "fitted"):
            return list(self.parameters)
        return list(step.parameters)

    def uniform(self) -> dict[str, tuple[float, float]]:
        return {k: (d.low, d.high) for k, d in self.scatter_draws.items()}

    def make_engine(self) -> FmuEngine | MasterEngine:
        e = self.engine
        common = {"t_settle": e.t_settle, "output_interval": e.output_interval, "rtol": e.rtol,
                  "seed_parameter": e.seed_parameter, "fixed": dict(e.fixed)}
        if e.kind == "master":
            return MasterEngine(system=e.system, joint=e.joint, **common)
        return FmuEngine(fmu=e.fmu if e.fmu.is_absolute() else REPO / e.fmu, **common)

    def engine_files(self) -> list[Path]:
        """The files whose content makes the engine's results: the FMUs it runs (and, through
        the master, the system and C&C² files)."""
        e = self.engine
        if e.kind == "fmu":
            return [e.fmu if e.fmu.is_absolute() else REPO / e.fmu]
        return MasterEngine(system=e.system, joint=e.joint).files()

    def engine_meta(self) -> dict[str, object]:
        """What ran, for a result's metadata: the engine's kind, rig and every file with its
        SHA-256."""
        from ..runs import sha256_file

        e = self.engine
        return {"kind": e.kind, "joint": e.joint if e.kind == "master" else None,
                "files": {str(p): sha256_file(p) for p in self.engine_files()}}


def load_config(path: Path | None = None) -> CalibrationConfig:
    path = Path(path or DEFAULT_CONFIG)
    try:
        cfg = load_yaml_model(path, CalibrationConfig)
    except SchemaError as e:
        raise ConfigError(str(e)) from None
    for i, step in enumerate(cfg.steps):
        if step.parameters not in ("all", "fitted"):
            unknown = [p for p in step.parameters if p not in cfg.parameters]
            if unknown:
                raise ConfigError(f"{path}: key 'steps.{i}.parameters': {unknown} not defined under "
                                  f"'parameters' (have {list(cfg.parameters)})")
    return cfg
