"""Adaptive communication step with rollback (FMU get/set state).

Error estimates, either or both:
- step doubling: one step of h against two of h/2 from the same snapshot; the difference of all
  exchanged outputs, scaled by atol + rtol * (largest magnitude seen so far of that output), so
  the tolerance is relative to the signal's range and a torque that is zero between impacts does
  not force tiny steps. The two half steps are kept (the better result).
- energy residual on power bonds (ECCO, Sadjina et al.): the power mismatch between the two
  sides of a bond at the step end, as mean power over the step, scaled by power_atol + rtol *
  (largest bond power seen so far). Costs no extra step.
A step is accepted when the estimate is <= 1, else it is rolled back and retried smaller; this
refines the step around impacts without knowing where they are.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .coupling import Coupler
from .fixed_step import Progress, StepFn, bond_label, energy_residual
from .result import Recorder
from .spec import Settings


def _concat(y: dict[str, np.ndarray]) -> np.ndarray:
    return np.concatenate([v for v in y.values()]) if y else np.zeros(0)


def run_adaptive(c: Coupler, rec: Recorder, t1: float, st: Settings, step: StepFn,
                 progress: Progress) -> dict[str, Any]:
    use_doubling = st.error_estimate in ("doubling", "both")
    bonds = st.power_bonds if st.error_estimate in ("energy", "both") else []
    if st.error_estimate == "energy" and not bonds:
        raise ValueError("error_estimate='energy' needs settings.power_bonds")
    q_doubling = 2.0 + c.order  # local error order of the step-doubling difference
    q_energy = 1.0 + c.order  # the mean power mismatch shrinks one order less
    y_scale = np.abs(_concat(c.y))
    p_scale = 0.0
    h = min(st.step, st.h_max)
    rec.sample(c.t, c.y)
    accepted = rejected = 0
    sizes: list[float] = []
    errors: list[float] = []
    e_sum = np.zeros(len(st.power_bonds))
    while c.t < t1 * (1 - 1e-14) - 1e-300:
        remaining = t1 - c.t
        h = min(h, st.h_max)
        if h >= remaining or remaining - h < 1e-3 * h:
            h = remaining
        t_start = c.t
        snap = c.save()
        err = 0.0
        samples: list[tuple[float, dict[str, np.ndarray]]] = []
        de = np.zeros(len(bonds))
        if use_doubling:
            step(c, h)
            y_full = _concat(c.y)
            c.restore(snap)
            hh = 0.5 * h
            end = step(c, hh)
            de += energy_residual(c, bonds, end, hh) if bonds else 0.0
            samples.append((c.t, {n: v.copy() for n, v in c.y.items()}))
            end = step(c, h - hh)
            de += energy_residual(c, bonds, end, h - hh) if bonds else 0.0
            y_half = _concat(c.y)
            scale = st.atol + st.rtol * np.maximum(y_scale, np.abs(y_half))
            err = float(np.max(np.abs(y_full - y_half) / scale)) if y_half.size else 0.0
            fac = 0.9 * max(err, 1e-10) ** (-1.0 / q_doubling)
        else:
            end = step(c, h)
            de += energy_residual(c, bonds, end, h)
            fac = 5.0
        if bonds:
            powers = [abs(v) for b in bonds for v in c.bond_power(b, end.u, end.y)]
            p_now = max(powers) if powers else 0.0
            err_e = float(np.max(np.abs(de))) / h / (st.power_atol + st.rtol * max(p_scale, p_now))
            fac = min(fac, 0.9 * max(err_e, 1e-10) ** (-1.0 / q_energy))
            err = max(err, err_e)
        if err <= 1.0 or h <= st.h_min * (1 + 1e-9):
            c.discard(snap)
            c.t = t_start + h
            for ts, ys in samples:
                rec.sample(ts, ys)
            rec.sample(c.t, c.y)
            y_scale = np.maximum(y_scale, np.abs(_concat(c.y)))
            if bonds:
                p_scale = max(p_scale, p_now)
                idx = [st.power_bonds.index(b) for b in bonds]
                e_sum[idx] += np.abs(de)
            accepted += 1
            sizes.append(h)
            errors.append(err)
            progress.to(c.t)
            h = h * min(2.0, max(0.2, fac))
        else:
            c.restore(snap)
            c.discard(snap)
            rejected += 1
            h = max(st.h_min, h * min(0.9, max(0.1, fac)))
    return {"macro_steps": accepted, "rejected_steps": rejected, "step_sizes": np.array(sizes),
            "error_estimates": np.array(errors),
            "energy_residual": {bond_label(b): float(e)
                                for b, e in zip(st.power_bonds, e_sum, strict=True)}}
