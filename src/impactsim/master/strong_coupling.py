"""Strong coupling: all FMUs as Model Exchange, integrated as ONE ODE. The couplings are
resolved inside the right-hand side (in feedthrough order), the event indicators of all FMUs
are the events of the whole system. With a tight tolerance this is the reference that the
co-simulation algorithms are checked against: it has no coupling error at all."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from .connections import Wiring, input_starts
from .fixed_step import Progress
from .integrator import Problem, integrate
from .me_model import MeModel
from .result import Recorder


class StrongSystem:
    def __init__(self, models: dict[str, MeModel], wiring: Wiring) -> None:
        self.models = models
        self.w = wiring
        self.u = {n: input_starts(m) for n, m in models.items()}
        self.y = {n: np.zeros(len(m.outputs)) for n, m in models.items()}
        off = np.cumsum([0] + [m.nx for m in models.values()])
        self.sl = {n: slice(int(off[k]), int(off[k + 1])) for k, n in enumerate(models)}
        self.nx = int(off[-1])
        w = wiring
        pos = {n: k for k, n in enumerate(w.resolve_order)}
        self._first = [(n, bool(w.links[n]) and w.feeds_through.get(n, True))
                       for n in w.resolve_order]
        self._late = [n for n in w.resolve_order if w.links[n] and (
            not w.feeds_through.get(n, True) or any(pos[lk.src] > pos[n] for lk in w.links[n]))]

    def x0(self) -> np.ndarray:
        return np.concatenate([m.get_x() for m in self.models.values()]) if self.nx \
            else np.zeros(0)

    def _gather(self, n: str) -> np.ndarray:
        u = self.u[n].copy()
        for lk in self.w.links[n]:
            u[lk.dst_idx] = self.y[lk.src][lk.src_idx]
        return u

    def _resolve(self) -> None:
        # in feedthrough order: a model whose outputs depend on its inputs gets them before
        # its outputs are read; models evaluated before all their sources (no feedthrough,
        # so their outputs stand) get their final inputs afterwards, for their derivatives
        for n, set_first in self._first:
            m = self.models[n]
            if set_first:
                self.u[n] = self._gather(n)
                m.set_inputs(self.u[n])
            self.y[n] = m.get_outputs()
        for n in self._late:
            self.u[n] = self._gather(n)
            self.models[n].set_inputs(self.u[n])
            if self.w.feeds_through.get(n, True):
                self.y[n] = self.models[n].get_outputs()

    def at(self, t: float, x: np.ndarray) -> None:
        for n, m in self.models.items():
            m.set_time(t)
            m.set_x(x[self.sl[n]])
        self._resolve()

    def rhs(self, t: float, x: np.ndarray) -> np.ndarray:
        self.at(t, x)
        return np.concatenate([m.get_dx() for m in self.models.values()])

    def indicators(self, t: float, x: np.ndarray) -> np.ndarray:
        self.at(t, x)
        zs = [m.get_z() for m in self.models.values() if m.nz]
        return np.concatenate(zs) if zs else np.zeros(0)

    def on_event(self, t: float, x: np.ndarray, max_iter: int = 100) -> np.ndarray:
        """Event iteration of the whole system: a mode change in one FMU can change an output
        that moves an indicator of another, so iterate until no FMU changes any more."""
        self.at(t, x)
        for m in self.models.values():
            m.enter_event_mode()
        for _ in range(max_iter):
            changed = False
            for n in self.w.resolve_order:
                changed |= self.models[n].update_discrete()
            self._resolve()
            if not changed:
                break
        else:
            raise next(iter(self.models.values())).fail(
                f"system event iteration did not converge in {max_iter} iterations", time=t)
        for m in self.models.values():
            m.enter_continuous()
        return self.x0()


class _Stop(Exception):
    """Raised from the step callback to end the integration at a met stop condition."""


def run_strong(system: StrongSystem, rec: Recorder, t0: float, t1: float, dt_out: float,
               method: str, rtol: float, atol: float, progress: Progress) -> dict[str, Any]:
    x = system.x0()
    nominal = np.maximum(np.abs(x), 1.0)
    x = system.on_event(t0, x)  # modes consistent with the coupled start values
    system.at(t0, x)
    if rec.sample(t0, system.y):
        return {"macro_steps": 0, "solver_steps": 0, "events": 0}
    n_out = max(1, int(round((t1 - t0) / dt_out)))
    grid = t0 + (t1 - t0) * np.arange(1, n_out + 1) / n_out
    nxt = [0]

    def on_step(ta: float, tb: float, dense: Callable[[float], np.ndarray]) -> None:
        while nxt[0] < n_out and grid[nxt[0]] <= tb * (1 + 1e-15):
            tg = grid[nxt[0]]
            system.at(tg, dense(tg))
            nxt[0] += 1
            if rec.sample(tg, system.y):
                progress.to(tg)
                raise _Stop
        progress.to(tb)

    problem = Problem(system.rhs, system.indicators if system.indicators(t0, x).size else None,
                      system.on_event, on_step)
    try:
        out = integrate(problem, t0, x, t1, method=method, rtol=rtol, atol=atol * nominal)
    except _Stop:
        return {"macro_steps": 0, "solver_steps": None, "events": None}
    while nxt[0] < n_out:  # the last grid point can sit a rounding error beyond the last step
        system.at(grid[nxt[0]], out.y)
        nxt[0] += 1
        if rec.sample(grid[nxt[0] - 1], system.y):
            break
    return {"macro_steps": 0, "solver_steps": out.n_steps, "events": out.n_events}
