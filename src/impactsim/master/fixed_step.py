"""The fixed communication step loop shared by Jacobi and Gauss-Seidel, and progress display."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from .coupling import Coupler, StepEnd
from .result import Recorder
from .spec import PowerBond

StepFn = Callable[[Coupler, float], StepEnd]


class Progress:
    """tqdm over simulated time, or nothing."""

    def __init__(self, enabled: bool, t0: float, t1: float, desc: str) -> None:
        self._bar: Any = None
        self._t = t0
        if enabled:
            from tqdm import tqdm

            fmt = "{l_bar}{bar}| {n:.4g}/{total:.4g} s [{elapsed}<{remaining}]"
            self._bar = tqdm(total=t1 - t0, desc=desc, unit="s", bar_format=fmt)

    def to(self, t: float) -> None:
        if self._bar is not None:
            self._bar.update(t - self._t)
        self._t = t

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()


def bond_label(b: PowerBond) -> str:
    return f"{b.effort.src} -> {b.effort.dst}"


def energy_residual(c: Coupler, bonds: Sequence[PowerBond], end: StepEnd, h: float) -> np.ndarray:
    """Energy that appeared or vanished in each bond over one step (trapezoidal rule): at the
    step start both sides agree (consistent exchange), at its end each side saw its own held or
    extrapolated input, so the power mismatch there measures the coupling error (ECCO)."""
    out = np.zeros(len(bonds))
    for k, b in enumerate(bonds):
        p_a, p_b = c.bond_power(b, end.u, end.y)
        out[k] = 0.5 * h * (p_a - p_b)
    return out


def run_fixed(c: Coupler, rec: Recorder, t1: float, h: float, step: StepFn,
              bonds: Sequence[PowerBond], progress: Progress) -> dict[str, Any]:
    t0 = c.t
    n = max(1, math.ceil((t1 - t0) / h - 1e-9))
    e_sum = np.zeros(len(bonds))
    done = 0
    if not rec.sample(c.t, c.y):
        for k in range(1, n + 1):
            # communication points from the index, so rounding does not accumulate
            t_next = t1 if k == n else t0 + k * h
            end = step(c, t_next - c.t)
            if bonds:
                e_sum += np.abs(energy_residual(c, bonds, end, t_next - c.t_prev))
            c.t = t_next
            done = k
            stop = rec.sample(c.t, c.y)
            progress.to(c.t)
            if stop:
                break
    return {"macro_steps": done, "step_sizes": np.diff(np.array(rec.t)),
            "energy_residual": {bond_label(b): float(e)
                                for b, e in zip(bonds, e_sum, strict=True)}}
