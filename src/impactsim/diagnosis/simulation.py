"""Simulated counterparts of measurement bundles, one run per bundle, returned as signals named
like bundle columns: the project's combined FMUs (tool + rig) through fmpy Co-Simulation
(`engine="fmu"`), or the configured system through the co-simulation master (`engine="master"`:
the hammer FMU and the rig's joint preset of configs/system.yaml, as `impactsim simulate` runs
them).

This is the `simulate(params)` that `fit.fit_effect` and the diagnosis use (anything with the
same call signature can replace it)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..config.presets import DEFAULT_SYSTEM, rig_joints, speed_levels
from ..cs_recording import StopAt, extracted, record_cs
from ..measurement import Bundle
from ..measurement.chain import SIMULATED_OUTPUT_INTERVAL
from ..measurement.peaks import PeaksBundle
from ..paths import FMUS

# the FMU solver's relative tolerance: `make bench-tolerance` compares the features it gives
# with tighter runs in units of the diagnosis' sigma (README)
RTOL = 1e-8

# what simulates a bundle: "master", the configured system through the co-simulation master
# (as `impactsim simulate`), or "fmu", the rig's combined FMU (the strong-coupling reference)
ENGINES = ("master", "fmu")
DEFAULT_ENGINE = "master"
RIG_FMU = {"hopkinson_bar": "HammerOnBar.fmu", "bolted_joint": "HammerOnBoltedJoint.fmu"}
# the simulated record of a peak-statistics bundle, which has no record of its own: about 30-40
# main impacts at every power level after the run-up
PEAKS_RECORD_S = 1.0
# bundle column -> FMU output. Bolted joint: the spec's torque is "at the socket / bolt head";
# socket_tau is the torque the socket puts on the bolt head (measured_torque there is the head's
# friction-side torque, a different quantity).
RIG_OUTPUTS = {"hopkinson_bar": {"torque_Nm": "measured_torque", "reaction_torque_Nm": "reaction_torque"},
               "bolted_joint": {"torque_Nm": "socket_tau", "preload_N": "preload",
                                "thread_torque_Nm": "thread_torque", "reaction_torque_Nm": "reaction_torque"}}


def rtol_error(rtol: float) -> str | None:
    """What is wrong with a --rtol (None: nothing), for every command that takes it; the FMU
    would refuse it only at the first run, as a failed simulation."""
    if not 0.0 < rtol < 1.0:
        return f"--rtol {rtol}: expected a relative tolerance in (0, 1), e.g. 1e-9"
    return None


def rig_joint(rig: str, system: Path | None = None) -> str:
    """The joint preset that is a bundle's rig, as the system file says (`presets.joint.<name>.rig`,
    config.presets.rig_joints)."""
    joints = rig_joints(system or DEFAULT_SYSTEM)
    if rig not in joints:
        raise SimulationError(f"{system or DEFAULT_SYSTEM}: no joint preset is rig {rig!r} (give one "
                              f"`rig: {rig}` under presets.joint); rigs there: {sorted(joints)}")
    return joints[rig]


def fmu_defaults(rig: str, fmu_dir: Path | None = None, engine: str = DEFAULT_ENGINE
                 ) -> dict[str, float]:
    """Start values of the numeric parameters of a rig's FMU (engine "master": of the system's
    FMUs for that rig, by the combined FMU's names; {} if it is not built)."""
    if engine == "master":
        from ..calibration.engine import EngineError, MasterEngine

        try:
            values = MasterEngine(joint=rig_joint(rig)).parameters()
        except (EngineError, SimulationError):
            return {}
        return {k: float(v) for k, v in values.items() if not isinstance(v, bool)}
    path = (fmu_dir or FMUS) / RIG_FMU[rig]
    if not path.is_file():
        return {}
    _, md, _ = _fmu(str(path))
    out = {}
    for v in md.modelVariables:
        if v.causality == "parameter" and v.type == "Real" and v.start is not None:
            out[v.name] = float(v.start)
    return out


def record_length(bundle: Bundle | PeaksBundle) -> float:
    """Simulated seconds of a bundle: its record's, or PEAKS_RECORD_S for peak statistics."""
    return PEAKS_RECORD_S if isinstance(bundle, PeaksBundle) else float(bundle.data.time_s.iloc[-1])


class SimulationError(RuntimeError):
    """A simulation that failed; names FMU, bundle and parameters."""


def _fmu(path: str) -> tuple[str, object, frozenset[str]]:
    unpacked, md = extracted(path)
    return unpacked, md, frozenset(v.name for v in md.modelVariables if v.causality == "parameter")


@dataclass(frozen=True)
class BundleRun:
    rig: str
    speed: str
    duration_s: float
    fixed: Mapping[str, float] = field(default_factory=dict)  # e.g. per-bundle scatter phases
    # bolted joint: stop `stop_margin_s` after the preload first reaches `stop_preload_N` (the
    # rig stopping the tool), `duration_s` is then only the maximum
    stop_preload_N: float | None = None
    stop_margin_s: float = 0.0
    # replicates.py: one run per entry, each with these values on top of `fixed` (the jaw
    # scatter's phases); the bundle's result is then the list of the runs' results
    replicates: tuple[Mapping[str, float], ...] = ()


def _start(run: BundleRun, names: frozenset[str] | set[str], params: Mapping[str, float],
           extra: Mapping[str, float] | None) -> dict[str, float | bool]:
    """The rig's parameter values of one run, only those its FMUs have (`names`)."""
    start = {**run.fixed, **(extra or {})}
    # a parameter the rig's FMU does not have (bolt.* on the bar) cannot act there: drop it
    start.update({k: v for k, v in params.items() if k in names})
    # "rig:name" sets a parameter on that rig's runs only (a base re-fit of the bolted rig's
    # structure must not move the bar runs that share the tool's parameter names)
    start.update({k.split(":", 1)[1]: v for k, v in params.items()
                  if k.startswith(run.rig + ":") and k.split(":", 1)[1] in names})
    return {k: (bool(v) if k.split(".")[-1] in _FLAGS else v) for k, v in start.items() if k in names}


def _stop(run: BundleRun) -> StopAt | None:
    """Where the rig stops the tool: `stop_margin_s` after the preload first reaches
    `stop_preload_N` (a rig with a preload output only)."""
    preload = RIG_OUTPUTS[run.rig].get("preload_N")
    if run.stop_preload_N is None or preload is None:
        return None
    return StopAt(preload, run.stop_preload_N, run.stop_margin_s)


@dataclass
class FmuSimulator:
    runs: dict[str, BundleRun]
    fmu_dir: Path = FMUS
    output_interval: float = SIMULATED_OUTPUT_INTERVAL
    rtol: float = RTOL
    workers: int = 2
    engine: str = DEFAULT_ENGINE  # ENGINES
    system: Path | None = None  # engine "master": the system file (default configs/system.yaml)
    _engines: dict = field(default_factory=dict, init=False, repr=False)  # rig -> MasterEngine

    def run_one(self, bundle: str, params: Mapping[str, float], extra: Mapping[str, float] | None = None
                ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        run = self.runs[bundle]
        outs = RIG_OUTPUTS[run.rig]
        stop = _stop(run)
        if self.engine == "master":
            label, (time, res) = f"the system ({self._engine(run.rig).joint})", self._system_run(
                bundle, params, extra, list(outs.values()), stop)
        else:
            label, (time, res) = RIG_FMU[run.rig], self._fmu_run(bundle, params, extra,
                                                                 list(outs.values()), stop)
        sig = {col: np.asarray(res[o], dtype=float) for col, o in outs.items()}
        for col, y in sig.items():
            if not np.all(np.isfinite(y)):
                raise SimulationError(f"{label} for bundle {bundle}: non-finite {col} "
                                      f"with {dict(params)}")
        return np.asarray(time, dtype=float), sig

    def _fmu_run(self, bundle: str, params: Mapping[str, float], extra: Mapping[str, float] | None,
                 outputs: list[str], stop: StopAt | None) -> tuple[np.ndarray, dict]:
        run = self.runs[bundle]
        path = self.fmu_dir / RIG_FMU[run.rig]
        if not path.is_file():
            raise SimulationError(f"{path}: FMU missing (run `make fmus`)")
        unpacked, md, names = _fmu(str(path))
        start = {"motor.n0_rpm": speed_levels()[run.speed], "solver.rtol": self.rtol,
                 **_start(run, names, params, extra)}
        try:
            res = record_cs(unpacked, md, stop_time=run.duration_s, output_interval=self.output_interval,
                            start_values=start, outputs=outputs, stop_at=stop)
        except Exception as e:  # RecordingError, or fmpy's plain Exception while setting up
            raise SimulationError(f"{path.name} for bundle {bundle} with {dict(params)}: {e}") from e
        return res["time"], res

    def _engine(self, rig: str):  # noqa: ANN202 - a calibration.engine.MasterEngine
        from ..calibration.engine import MasterEngine

        eng = self._engines.get(rig)
        if eng is None:
            eng = self._engines[rig] = MasterEngine(
                system=self.system, joint=rig_joint(rig, self.system), t_settle=0.0,
                output_interval=self.output_interval, rtol=self.rtol)
        return eng

    def files(self) -> list[Path]:
        """The files whose content makes the simulated bundles: the rigs' combined FMUs, or the
        system file, its FMUs and C&C² file for each rig's joint."""
        rigs = sorted({r.rig for r in self.runs.values()})
        if self.engine == "master":
            return sorted({f for rig in rigs for f in self._engine(rig).files()})
        return [self.fmu_dir / RIG_FMU[r] for r in rigs]

    def _system_run(self, bundle: str, params: Mapping[str, float],
                    extra: Mapping[str, float] | None, outputs: list[str], stop: StopAt | None
                    ) -> tuple[np.ndarray, dict]:
        from ..calibration.engine import EngineError

        run = self.runs[bundle]
        eng = self._engine(run.rig)
        try:
            res = eng.simulate(self._system_start(run, params, extra), run.speed, run.duration_s,
                               None, outputs, stop_at=stop)
        except EngineError as e:
            raise SimulationError(f"the system ({eng.joint}) for bundle {bundle}: {e}") from e
        return res["time"], res

    def _system_start(self, run: BundleRun, params: Mapping[str, float],
                      extra: Mapping[str, float] | None) -> dict[str, float]:
        """The values of one run for the system's FMUs (by the combined FMU's names)."""
        start = _start(run, set(self._engine(run.rig).parameters()), params, extra)
        return {k: float(v) for k, v in start.items()}

    def certificate(self, params: Mapping[str, float], bundles: Sequence[str]
                    ) -> dict[str, dict]:
        """Per bundle, the coupling-error certificate of its run at `params` (engine master:
        MasterEngine.certificate, each impact again from its kept state; engine fmu: one FMU
        holds tool and rig, nothing is coupled). A bundle with replicate runs: its first."""
        from ..calibration.engine import uncoupled

        names = [b for b in bundles if b in self.runs]
        if self.engine != "master":
            return {b: uncoupled(RIG_FMU[self.runs[b].rig]) for b in names}
        with ThreadPoolExecutor(max_workers=max(1, self.workers)) as pool:
            certs = list(pool.map(lambda b: self._certify(b, params), names))
        return dict(zip(names, certs))

    def _certify(self, bundle: str, params: Mapping[str, float]) -> dict:
        from ..calibration.engine import EngineError

        run = self.runs[bundle]
        eng = self._engine(run.rig)
        start = self._system_start(run, params, (run.replicates or (None,))[0])
        try:
            return eng.certificate(start, run.speed, run.duration_s, None, stop_at=_stop(run))
        except EngineError as e:
            raise SimulationError(f"the system ({eng.joint}) for bundle {bundle}: {e}") from e

    def __call__(self, params: Mapping[str, float], bundles: Sequence[str] | None = None
                 ) -> dict[str, tuple[np.ndarray, dict[str, np.ndarray]] | list]:
        """{bundle: (time, signals)}, or a list of them for a bundle with replicate runs."""
        names = list(self.runs) if bundles is None else [b for b in bundles if b in self.runs]
        jobs = [(b, x) for b in names for x in (self.runs[b].replicates or (None,))]
        with ThreadPoolExecutor(max_workers=max(1, self.workers)) as pool:  # ctypes drops the GIL
            results = list(pool.map(lambda j: self.run_one(j[0], params, j[1]), jobs))
        out: dict = {}
        for (b, x), r in zip(jobs, results):
            if x is None:
                out[b] = r
            else:
                out.setdefault(b, []).append(r)
        return out

    def restricted(self, bundles: Sequence[str]):  # noqa: ANN201 - a Simulate callable
        return lambda params: self(params, bundles)


_FLAGS = {"battery_sag", "socket_backlash", "jaw_edge_contact", "anvil_torsion_mode", "hand_reaction",
          "thread_friction_preload", "stribeck_thread", "head_misalignment"}
