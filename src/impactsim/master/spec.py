"""What to simulate: FMUs, parameters, connections, algorithm. Independent of any file format, so
the YAML configuration layer (and tests) can build it from plain Python values."""

from __future__ import annotations

from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

Algorithm = Literal["jacobi", "gauss_seidel", "adaptive", "strong"]


def split_ref(ref: str) -> tuple[str, str]:
    """'fmu.var.with.dots' -> ('fmu', 'var.with.dots'): instance names carry no dots."""
    fmu, sep, var = ref.partition(".")
    if not sep or not fmu or not var:
        raise ValueError(f"expected 'instance.variable', got {ref!r}")
    return fmu, var


class Connection(BaseModel):
    """One signal from an output of one FMU to an input of another."""

    model_config = ConfigDict(frozen=True)
    src_fmu: str
    src_var: str
    dst_fmu: str
    dst_var: str

    @classmethod
    def of(cls, src: str, dst: str) -> Connection:
        """Connection.of('hammer.socket_tau', 'joint.drive_tau')."""
        (sf, sv), (df, dv) = split_ref(src), split_ref(dst)
        return cls(src_fmu=sf, src_var=sv, dst_fmu=df, dst_var=dv)

    @property
    def src(self) -> str:
        return f"{self.src_fmu}.{self.src_var}"

    @property
    def dst(self) -> str:
        return f"{self.dst_fmu}.{self.dst_var}"


class PowerBond(BaseModel):
    """An effort/flow pair of connections whose product is the power crossing the coupling,
    e.g. effort 'hammer.socket_tau -> joint.drive_tau' and flow 'joint.drive_w -> hammer.socket_w'.
    The flow must go back to the FMU the effort comes from."""

    model_config = ConfigDict(frozen=True)
    effort: Connection
    flow: Connection

    @model_validator(mode="after")
    def _closed(self) -> PowerBond:
        if self.flow.dst_fmu != self.effort.src_fmu or self.flow.src_fmu != self.effort.dst_fmu:
            raise ValueError("power bond: the flow must connect the effort's two FMUs the "
                             "other way round")
        return self


class StopCondition(BaseModel):
    """End the run at the first communication point (strong coupling: output point) where
    `signal op value` holds, e.g. StopCondition(signal="joint.preload", op=">=", value=25000.0),
    or at the first one `after` seconds past it (a rig that stops the tool a little later).
    The signal is recorded even if it is not among the outputs."""

    model_config = ConfigDict(frozen=True)
    signal: str
    op: Literal[">=", ">", "<=", "<"] = ">="
    value: float
    after: float = Field(0.0, ge=0)

    @model_validator(mode="after")
    def _ref(self) -> StopCondition:
        split_ref(self.signal)
        return self

    def holds(self, x: float) -> bool:
        if self.op == ">=":
            return x >= self.value
        if self.op == ">":
            return x > self.value
        if self.op == "<=":
            return x <= self.value
        return x < self.value


class Settings(BaseModel):
    """Algorithm settings; each algorithm reads the fields it needs."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    # defaults: a medium-speed impact (~0.3 ms pulse, stiff socket contact) within 0.5 % of
    # the strong-coupling peak torque (tests/master/test_hammer_bar.py)
    step: float = Field(5e-6, gt=0, description="fixed communication step; first step (adaptive)")
    extrapolation: Literal[0, 1] = Field(1, description="input extrapolation order")
    order: list[str] | None = Field(None, description="Gauss-Seidel order of instances")
    exchange: Literal["consistent", "after_step"] = Field(
        "consistent", description="outputs made consistent with the new inputs at each "
        "communication point (feedthrough order), or passed on as read after the step")
    # adaptive communication step
    base: Literal["jacobi", "gauss_seidel"] = "jacobi"
    error_estimate: Literal["doubling", "prediction", "energy", "both"] = "prediction"
    rtol: float = Field(1e-4, gt=0, description="relative tolerance (to the signal's range)")
    atol: float = Field(1e-6, gt=0, description="absolute tolerance on coupled outputs")
    power_atol: float = Field(1e-3, gt=0, description="absolute tolerance on mean power, W")
    power_bonds: list[PowerBond] = Field(default_factory=list)
    h_min: float = Field(1e-8, gt=0)
    # shorter than an impact, so no step can hold the coupled inputs across a whole impact
    h_max: float = Field(5e-4, gt=0)
    stability_guard: bool = Field(True, description="prediction estimate: cap the step where "
                                  "the coupling itself oscillates (master/adaptive.py)")
    compiled: bool = Field(True, description="the adaptive loop of Co-Simulation FMUs in C where "
                           "it applies (master/cosim_loop.py; bit for bit the Python loop)")
    # local solvers (Model Exchange FMUs in co-simulation; strong coupling)
    solver_rtol: float = Field(1e-8, gt=0)
    solver_atol: float = Field(1e-10, gt=0)
    method: str = Field("DOP853", description="scipy OdeSolver for strong coupling")
    output_interval: float | None = Field(None, description="strong coupling: output grid")


class SystemSpec(BaseModel):
    """A coupled system. `fmus` maps instance names to FMU files; `kinds` selects per instance
    'cs' (the FMU's own solver) or 'me' (driven by the master's local solver), default 'cs'.
    Every number is finite."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    fmus: dict[str, Path]
    kinds: dict[str, Literal["cs", "me"]] = Field(default_factory=dict)
    parameters: dict[str, dict[str, float]] = Field(default_factory=dict)
    connections: list[Connection] = Field(default_factory=list)
    algorithm: Algorithm = "adaptive"
    settings: Settings = Field(default_factory=Settings)
    start_time: float = 0.0
    stop_time: float = 1.0
    outputs: list[str] = Field(default_factory=list, description="'instance.var'; empty = all "
                               "outputs of all instances")
    stop_when: StopCondition | None = Field(None, description="end the run early when this "
                                            "holds at a communication point")

    @model_validator(mode="after")
    def _consistent(self) -> SystemSpec:
        names = set(self.fmus)
        for inst in [*self.kinds, *self.parameters]:
            if inst not in names:
                raise ValueError(f"unknown FMU instance {inst!r} (known: {sorted(names)})")
        for c in self.connections:
            for inst in (c.src_fmu, c.dst_fmu):
                if inst not in names:
                    raise ValueError(f"connection {c.src} -> {c.dst}: unknown instance {inst!r}")
        dsts = [c.dst for c in self.connections]
        dup = {d for d in dsts if dsts.count(d) > 1}
        if dup:
            raise ValueError(f"inputs connected more than once: {sorted(dup)}")
        if not self.stop_time > self.start_time:
            raise ValueError("stop_time must be after start_time")
        for ref in self.outputs:
            if split_ref(ref)[0] not in names:
                raise ValueError(f"output {ref!r}: unknown instance")
        if self.stop_when is not None and split_ref(self.stop_when.signal)[0] not in names:
            raise ValueError(f"stop_when signal {self.stop_when.signal!r}: unknown instance "
                             f"(known: {sorted(names)})")
        return self

    def kind(self, instance: str) -> str:
        return self.kinds.get(instance, "cs")
