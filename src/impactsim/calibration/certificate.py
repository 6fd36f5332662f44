"""The coupling-error certificate of a calibration's reported runs: the calibrated values
simulated once more per power level with the engine's certificate on (master: each impact
again from its kept state at a ten times tighter coupling tolerance, master/certificate.py), so
that no reported gap between simulation and measurement can be a co-simulation artefact."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from .config import CalibrationConfig
from .scatter import fmu_params_for_seed


def final_certificates(cfg: CalibrationConfig, values: dict[str, float], speeds: Iterable[str],
                       duration: float | None = None) -> dict[str, dict[str, Any]]:
    """Per speed, the certificate of the run at `values` with the first Monte-Carlo seed's
    draws (`cfg.runs.seed0`), the impacts after the engine's run-up."""
    engine = cfg.make_engine()
    seed = cfg.runs.seed0
    params = fmu_params_for_seed(values, seed, cfg.uniform())
    return {speed: engine.certificate(params, speed, duration or cfg.runs.duration, seed)
            for speed in speeds}


def certificate_line(certs: dict[str, dict[str, Any]]) -> str:
    """One line for the terminal: the worst coupling error of the reported impacts."""
    parts = []
    for speed, c in certs.items():
        if c.get("method") == "none":
            parts.append(f"{speed}: {c['reason']}")
        else:
            parts.append(f"{speed}: {c['n_peaks']} impacts, coupling error <= "
                         f"{100 * c['max_rel_error']:.2g} % of the peak")
    return "coupling-error certificate: " + "; ".join(parts)
