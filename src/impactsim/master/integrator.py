"""Integration of an ODE whose right-hand side is smooth between state events, on scipy's
OdeSolver steppers (RK45, DOP853, ...), with event location on the dense output.

Used by Model Exchange slaves (one FMU per communication step) and by strong coupling (all FMUs
as one ODE). The FMU convention is kept: modes are frozen during a step, an event is a step
where an event indicator's sign no longer matches the sign it had when the modes were last
updated, and `on_event` is called just past the crossing so the FMU sees the new sign.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

METHODS = ("RK45", "DOP853", "RK23")  # scipy.integrate steppers (imported where one is used)

Rhs = Callable[[float, np.ndarray], np.ndarray]


@dataclass
class Problem:
    rhs: Rhs
    indicators: Rhs | None = None  # z(t, y) with the current modes
    on_event: Callable[[float, np.ndarray], np.ndarray] | None = None  # -> y after the event
    # called on accepted steps with the dense output, so callers can sample a grid
    on_step: Callable[[float, float, Callable[[float], np.ndarray]], None] | None = None


@dataclass
class Outcome:
    y: np.ndarray
    h_last: float  # last natural step size, to start the next call with
    n_steps: int
    n_events: int


def _locate(indicators: Rhs, sign_ref: np.ndarray, dense: Callable[[float], np.ndarray],
            ta: float, tb: float) -> float:
    """Bisection for the earliest point past which some indicator has left its reference sign.
    Returns a point on the far side, within a few ulps of the crossing: there the FMU's relation
    already has its new value, so the event iteration switches the mode."""
    tol = 4.0 * np.finfo(float).eps * max(abs(ta), abs(tb), 1e-300) + 1e-15 * (tb - ta)
    while tb - ta > tol:
        tm = 0.5 * (ta + tb)
        if tm <= ta or tm >= tb:
            break
        if np.any((indicators(tm, dense(tm)) > 0) != sign_ref):
            tb = tm
        else:
            ta = tm
    return tb


def integrate(problem: Problem, t0: float, y0: np.ndarray, t1: float, *, method: str = "RK45",
              rtol: float = 1e-8, atol: float | np.ndarray = 1e-10, max_step: float = np.inf,
              first_step: float | None = None, max_events: int = 10_000) -> Outcome:
    """Integrate from t0 to t1. The modes must be consistent with y0 at t0 (caller's job)."""
    import scipy.integrate  # only Model Exchange slaves and strong coupling integrate here

    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; expected one of {METHODS}")
    cls = getattr(scipy.integrate, method)
    t, y = t0, np.asarray(y0, dtype=float).copy()
    ind = problem.indicators
    sign_ref = ind(t, y) > 0 if ind is not None else None
    h_last = first_step if first_step else 0.0
    n_steps = n_events = 0
    if y.size == 0:
        return Outcome(y, h_last, 0, 0)
    while t < t1:
        hs = min(h_last, t1 - t) if h_last > 0 else None
        solver = cls(problem.rhs, t, y, t1, rtol=rtol, atol=atol, max_step=max_step,
                     first_step=hs)
        restarted = False
        while solver.status == "running":
            msg = solver.step()
            if solver.status == "failed":
                raise FloatingPointError(f"integration failed at t={solver.t:.17g}: {msg}")
            n_steps += 1
            ta, tb = solver.t_old, solver.t
            # the proposed next step, but not after a step clipped to t1 (it shrinks it)
            if tb < t1 and getattr(solver, "h_abs", 0.0) > 0:
                h_last = float(solver.h_abs)
            if ind is not None and sign_ref is not None and sign_ref.size:
                zb = ind(tb, solver.y)
                if np.any((zb > 0) != sign_ref):
                    dense = solver.dense_output()
                    te = _locate(ind, sign_ref, dense, ta, tb)
                    ye = dense(te) if te < tb else solver.y.copy()
                    if problem.on_step is not None:
                        problem.on_step(ta, te, dense)
                    n_events += 1
                    if n_events > max_events:
                        raise FloatingPointError(f"more than {max_events} events (chattering?) "
                                                 f"at t={te:.17g}")
                    y = problem.on_event(te, ye) if problem.on_event is not None else ye
                    t = te
                    sign_ref = ind(t, y) > 0
                    h_last = 0.0  # the dynamics may change scale (contact): estimate afresh
                    restarted = True
                    break
            if problem.on_step is not None:
                problem.on_step(ta, tb, solver.dense_output())
        if not restarted:
            t, y = solver.t, solver.y.copy()
    return Outcome(y, h_last, n_steps, n_events)
