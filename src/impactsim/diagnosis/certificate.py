"""The coupling-error certificate of the runs a verdict is judged on (the master's local
certificate, master/certificate.py), for diagnosis.json's `engine`."""

from __future__ import annotations

from tqdm import tqdm

from ..measurement.case import Case
from .base import BaseRun
from .decision import Decision
from .effects import EFFECTS
from .simulation import SimulationError


def certificates(case: Case, base: BaseRun, d: Decision, progress: bool) -> dict[str, dict]:
    """The coupling-error certificate of the runs the verdict is judged on: the holdout bundles
    of the base and of the verdict (at its fitted parameters), so that no reported gap is a
    co-simulation artefact."""
    sim = base.simulate
    hold = [b for b in case.holdout if b in getattr(sim, "runs", {})]
    if not hasattr(sim, "certificate") or not hold:
        return {"base": {"method": "none", "reason": "the simulator certifies no runs"}}
    runs = {"base": dict(base.parameters)}
    if d.verdict in d.parameters:
        runs[d.verdict] = EFFECTS[d.verdict].on(base.parameters, d.parameters[d.verdict])
    out: dict[str, dict] = {}
    for label, params in tqdm(runs.items(), desc="coupling-error certificate", disable=not progress):
        try:
            out[label] = sim.certificate(params, hold)
        except SimulationError as e:
            out[label] = {"method": "failed", "reason": str(e)}
    return out
