"""Adaptive communication step with rollback (FMU get/set state).

Error estimates, either or both:
- step doubling: one step of h against two of h/2 from the same snapshot; the difference of all
  exchanged outputs, scaled by atol + rtol * (largest magnitude seen so far of that output), so
  the tolerance is relative to the signal's range and a torque that is zero between impacts does
  not force tiny steps. The two half steps are kept (the better result).
- input prediction (Schierz, Arnold & Clauss 2012): the inputs the slaves used at the step end
  (held or extrapolated from past communication points) against the values exchanged there;
  the difference is what the coupling got wrong over the step. Costs no extra step, so the
  step can follow the impacts at the price of one step (plus rollback on rejection); scaled
  by atol + rtol * (largest magnitude seen so far of that input).
- energy residual on power bonds (ECCO, Sadjina et al.): the power mismatch between the two
  sides of a bond at the step end, as mean power over the step, scaled by power_atol + rtol *
  (largest bond power seen so far). Costs no extra step.
A step is accepted when the estimate is <= 1, else it is rolled back and retried smaller; this
refines the step around impacts without knowing where they are.

Stability guard (with the prediction estimate): an explicit coupling has a largest stable step,
and an error controller that accepts errors below tolerance settles at it, where the coupled
values carry an oscillation of period two macro steps (linear extrapolation amplifies that
frequency threefold). Such an oscillation is never physics (the steps cannot resolve it), and
each slave must integrate it, at its own much finer tolerance. It shows as a prediction error
that changes sign from each accepted step to the next: after ALT_STEPS such errors in a row
(each at least ALT_MIN of the tolerance) the step is capped at CAP_SHRINK times the step that
showed it; the cap grows by CAP_RELAX per accepted step, so it follows the stability limit as
the coupled dynamics change.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from .coupling import Coupler
from .fixed_step import Progress, StepFn, bond_label, energy_residual
from .flat_coupler import FlatCoupler
from .result import Recorder
from .spec import Settings

ALT_STEPS = 3      # prediction errors of alternating sign in a row that mark the stability limit
ALT_MIN = 0.05     # ... each at least this share of the tolerance (not round-off)
CAP_SHRINK = 0.5   # the cap after a detection, times the step that showed it
CAP_RELAX = 1.01   # the cap's growth per accepted step


def _concat(y: dict[str, np.ndarray], names: list[str]) -> np.ndarray:
    # by the wiring's name order, not the dict's: Gauss-Seidel builds its end-of-step inputs in
    # stepping order, and comparing those with the exchanged inputs slot by slot must pair the
    # same variables
    return np.concatenate([y[n] for n in names]) if names else np.zeros(0)


@dataclass
class _Views:
    """The exchanged outputs and inputs as flat arrays, and the inputs a step ended with."""

    y_all: Callable[[], np.ndarray]
    u_all: Callable[[], np.ndarray]
    u_end: Callable[[Any], np.ndarray]


def _views(c: Coupler) -> _Views:
    if isinstance(c, FlatCoupler):  # the flat arrays themselves: no concatenation per step
        return _Views(lambda: c.Y.copy(), lambda: c.U, lambda e: c.U_end)
    names = list(c.w.names)
    return _Views(lambda: _concat(c.y, names), lambda: _concat(c.u, names),
                  lambda e: _concat(e.u, names))


@dataclass
class _Trial:
    """One tried macro step: its error estimate (<= 1: accept), the step-size factor it
    proposes, the half-step sample of step doubling, the bonds' energy residual, the step's end."""

    err: float
    fac: float
    samples: list[tuple[float, np.ndarray]]
    de: np.ndarray
    end: Any
    signed: np.ndarray | None = None  # prediction errors with their signs, in tolerances


@dataclass
class _StabilityCap:
    """The stability guard's state (module docstring): the last accepted step's largest
    prediction error (index and signed value), the run of sign changes, the cap."""

    k: int = -1
    e: float = 0.0
    count: int = 0
    cap: float = float("inf")
    caps: int = 0

    def limit(self, h: float, signed: np.ndarray, h_next: float, h_min: float) -> float:
        """The next step after an accepted step of h proposing h_next."""
        k = int(np.argmax(np.abs(signed)))
        ek = float(signed[k])
        alternating = (k == self.k and ek * self.e < 0.0 and abs(ek) >= ALT_MIN
                       and abs(self.e) >= ALT_MIN)
        self.count = self.count + 1 if alternating else 0
        self.k, self.e = k, ek
        if self.count >= ALT_STEPS - 1:
            self.cap = CAP_SHRINK * h
            self.count = 0
            self.caps += 1
        else:
            self.cap = self.cap * CAP_RELAX
        return max(h_min, min(h_next, self.cap))


def _try_doubling(c: Coupler, h: float, step: StepFn, rec: Recorder, v: _Views, bonds: list,
                  y_scale: np.ndarray, st: Settings, snap: Any) -> _Trial:
    """One step of h against two of h/2 from the same snapshot; the half steps are kept."""
    step(c, h)
    y_full = v.y_all()
    c.restore(snap)
    de = np.zeros(len(bonds))
    hh = 0.5 * h
    end = step(c, hh)
    de += energy_residual(c, bonds, end, hh) if bonds else 0.0
    samples = [(c.t, rec.row(c.y))]
    end = step(c, h - hh)
    de += energy_residual(c, bonds, end, h - hh) if bonds else 0.0
    y_half = v.y_all()
    scale = st.atol + st.rtol * np.maximum(y_scale, np.abs(y_half))
    err = float(np.max(np.abs(y_full - y_half) / scale)) if y_half.size else 0.0
    return _Trial(err, 0.9 * max(err, 1e-10) ** (-1.0 / (2.0 + c.order)), samples, de, end)


def _try_single(c: Coupler, h: float, step: StepFn, v: _Views, bonds: list,
                u_scale: np.ndarray, st: Settings, prediction: bool) -> _Trial:
    """One step of h; with `prediction`, the inputs used at its end against those exchanged
    there (extrapolation of order p is off by O(h^(p+1)))."""
    end = step(c, h)
    de = np.zeros(len(bonds))
    if bonds:
        de += energy_residual(c, bonds, end, h)
    err, fac, signed = 0.0, 5.0, None
    if prediction:
        u_new = v.u_all()
        scale = st.atol + st.rtol * np.maximum(u_scale, np.abs(u_new))
        if u_new.size:
            signed = (v.u_end(end) - u_new) / scale
            err = float(np.max(np.abs(signed)))
        fac = 0.9 * max(err, 1e-10) ** (-1.0 / (1.0 + c.order))
    return _Trial(err, fac, [], de, end, signed)


def _with_energy(c: Coupler, t: _Trial, bonds: list, h: float, p_scale: float,
                 st: Settings) -> float:
    """The bonds' mean power mismatch over the step folded into the trial's error and factor
    (it shrinks one order less than the coupled values); returns the largest bond power."""
    powers = [abs(x) for b in bonds for x in c.bond_power(b, t.end.u, t.end.y)]
    p_now = max(powers) if powers else 0.0
    err_e = float(np.max(np.abs(t.de))) / h / (st.power_atol + st.rtol * max(p_scale, p_now))
    t.fac = min(t.fac, 0.9 * max(err_e, 1e-10) ** (-1.0 / (1.0 + c.order)))
    t.err = max(t.err, err_e)
    return p_now


def _next_step(remaining: float, h: float, st: Settings) -> float:
    h = min(h, st.h_max)
    return remaining if h >= remaining or remaining - h < 1e-3 * h else h


class PulseTrigger:
    """Fires once per pulse of a recorded signal: at the first accepted communication point
    where it reaches `threshold`, re-armed once it has fallen below half of it."""

    def __init__(self, column: int, threshold: float) -> None:
        self.column, self.threshold, self.armed = column, threshold, True

    def fires(self, value: float) -> bool:
        if self.armed and value >= self.threshold:
            self.armed = False
            return True
        if not self.armed and value < 0.5 * self.threshold:
            self.armed = True
        return False


# called where a PulseTrigger fires: (time, the inputs' running magnitudes of the tolerance)
OnPulse = Callable[[float, np.ndarray], None]


def run_adaptive(c: Coupler, rec: Recorder, t1: float, st: Settings, step: StepFn,
                 progress: Progress, u_scale0: np.ndarray | None = None,
                 trigger: PulseTrigger | None = None,
                 on_pulse: OnPulse | None = None) -> dict[str, Any]:
    """The adaptive loop from the coupler's state to t1. `u_scale0`: the inputs' magnitudes so
    far (a run continued from a snapshot), default their magnitudes now; `trigger`/`on_pulse`:
    called after the accepted step where a pulse starts."""
    use_doubling = st.error_estimate in ("doubling", "both")
    bonds = st.power_bonds if st.error_estimate in ("energy", "both") else []
    if st.error_estimate == "energy" and not bonds:
        raise ValueError("error_estimate='energy' needs settings.power_bonds")
    v = _views(c)
    y_scale, u_scale, p_scale = np.abs(v.y_all()), np.abs(v.u_all()), 0.0
    if u_scale0 is not None:
        u_scale = u_scale0.copy()
    h = min(st.step, st.h_max)
    stop = rec.sample(c.t, c.y)
    accepted = rejected = 0
    sizes: list[float] = []
    errors: list[float] = []
    e_sum = np.zeros(len(st.power_bonds))
    guard = _StabilityCap() if st.stability_guard else None
    bond_index = [st.power_bonds.index(b) for b in bonds]
    while not stop and c.t < t1 * (1 - 1e-14) - 1e-300:
        h = _next_step(t1 - c.t, h, st)
        t_start, snap = c.t, c.save()
        trial = (_try_doubling(c, h, step, rec, v, bonds, y_scale, st, snap) if use_doubling else
                 _try_single(c, h, step, v, bonds, u_scale, st, st.error_estimate == "prediction"))
        p_now = _with_energy(c, trial, bonds, h, p_scale, st) if bonds else 0.0
        if not (trial.err <= 1.0 or h <= st.h_min * (1 + 1e-9)):  # a NaN estimate is rejected
            c.restore(snap)
            c.discard(snap)
            rejected += 1
            h = max(st.h_min, h * min(0.9, max(0.1, trial.fac)))
            continue
        c.discard(snap)
        c.t = t_start + h
        # a stop condition met at the half step ends the run there: that is a communication
        # point the slaves have passed through
        stop = any(rec.append(ts, row) for ts, row in trial.samples) or rec.sample(c.t, c.y)
        np.maximum(y_scale, np.abs(c.Y if isinstance(c, FlatCoupler) else v.y_all()), out=y_scale)
        np.maximum(u_scale, np.abs(v.u_all()), out=u_scale)
        if bonds:
            p_scale = max(p_scale, p_now)
            e_sum[bond_index] += np.abs(trial.de)
        accepted += 1
        sizes.append(h)
        errors.append(trial.err)
        if trigger is not None and trigger.fires(float(rec.rows[-1][trigger.column])):
            on_pulse(c.t, u_scale)
        progress.to(c.t)
        h_next = max(st.h_min, h * min(2.0, max(0.2, trial.fac)))
        h = (guard.limit(h, trial.signed, h_next, st.h_min)
             if guard is not None and trial.signed is not None and np.isfinite(trial.err)
             else h_next)
    return {"macro_steps": accepted, "rejected_steps": rejected, "step_sizes": np.array(sizes),
            "error_estimates": np.array(errors), "stability_caps": guard.caps if guard else 0,
            "energy_residual": {bond_label(b): float(e)
                                for b, e in zip(st.power_bonds, e_sum, strict=True)}}
