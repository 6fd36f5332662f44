"""The exchanged values of a running co-simulation: current outputs and inputs of every slave,
making them consistent at a communication point, input extrapolation from past communication
points, and a snapshot (slaves + exchanged values) for rollback."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from .connections import Wiring, input_starts
from .fmu_slave import Slave
from .spec import PowerBond


@dataclass
class StepEnd:
    """What the slaves saw at the end of a macro step, before the new exchange: inputs as
    applied at t+h (held or extrapolated) and the outputs computed with them."""

    u: dict[str, np.ndarray]
    y: dict[str, np.ndarray]


@dataclass
class Snapshot:
    slave_states: dict[str, Any]
    y: dict[str, np.ndarray]
    u: dict[str, np.ndarray]
    u_prev: dict[str, np.ndarray] | None
    t: float
    t_prev: float | None


class Coupler:
    def __init__(self, slaves: Mapping[str, Slave], wiring: Wiring, t0: float,
                 extrapolation: int = 0, consistent: bool = True) -> None:
        self.slaves = dict(slaves)
        self.w = wiring
        self.t = t0
        self.order = extrapolation
        self.consistent = consistent
        self.u = {n: input_starts(s) for n, s in self.slaves.items()}
        self.y = {n: np.zeros(len(s.outputs)) for n, s in self.slaves.items()}
        self.u_prev: dict[str, np.ndarray] | None = None
        self.t_prev: float | None = None
        self.resolve()

    def gather(self, dst: str, y: Mapping[str, np.ndarray] | None = None) -> np.ndarray:
        """Inputs of `dst` from outputs `y` (default: current); unconnected inputs unchanged."""
        y = self.y if y is None else y
        u = self.u[dst].copy()
        for lk in self.w.links[dst]:
            u[lk.dst_idx] = y[lk.src][lk.src_idx]
        return u

    def resolve(self) -> None:
        """Consistent outputs at the current time: in feedthrough order, every slave gets its
        inputs from outputs already consistent, then its outputs are read."""
        for n in self.w.resolve_order:
            s = self.slaves[n]
            if self.w.links[n]:
                self.u[n] = self.gather(n)
                s.set_inputs(self.u[n])
            self.y[n] = s.get_outputs()
        # a slave evaluated early (no feedthrough) still holds inputs from outputs that were
        # updated after it: its derivatives need the final ones
        for n in self.w.resolve_order:
            if self.w.links[n]:
                u = self.gather(n)
                if not np.array_equal(u, self.u[n]):
                    self.u[n] = u
                    self.slaves[n].set_inputs(u)
                    if self.w.feeds_through.get(n, True):
                        # outputs no one reads may depend on these inputs: record them right
                        self.y[n] = self.slaves[n].get_outputs()

    def slope(self, n: str) -> np.ndarray | None:
        """Input derivative for order-1 extrapolation, from the last two communication points."""
        if self.order < 1 or self.u_prev is None or self.t_prev is None or self.t <= self.t_prev:
            return None
        if not self.slaves[n].can_extrapolate:
            return None
        return (self.u[n] - self.u_prev[n]) / (self.t - self.t_prev)

    def advance(self, h: float, y_end: dict[str, np.ndarray]) -> None:
        """Bookkeeping after all slaves stepped to t+h: the old inputs become history; the
        exchange either makes outputs consistent with the new inputs, or (as libcosim and most
        masters do) passes on the outputs read right after the step."""
        self.u_prev = {n: u.copy() for n, u in self.u.items()}
        self.t_prev = self.t
        self.t = self.t + h
        if self.consistent:
            self.resolve()
        else:
            self.y = {n: v.copy() for n, v in y_end.items()}
            for n in self.w.names:
                if self.w.links[n]:
                    self.u[n] = self.gather(n)

    # ---- rollback ----------------------------------------------------------------------------
    def save(self) -> Snapshot:
        return Snapshot({n: s.get_state() for n, s in self.slaves.items()},
                        {n: v.copy() for n, v in self.y.items()},
                        {n: v.copy() for n, v in self.u.items()},
                        None if self.u_prev is None else {n: v.copy()
                                                          for n, v in self.u_prev.items()},
                        self.t, self.t_prev)

    def restore(self, snap: Snapshot) -> None:
        for n, s in self.slaves.items():
            s.set_state(snap.slave_states[n])
        self.y = {n: v.copy() for n, v in snap.y.items()}
        self.u = {n: v.copy() for n, v in snap.u.items()}
        self.u_prev = None if snap.u_prev is None else {n: v.copy()
                                                        for n, v in snap.u_prev.items()}
        self.t, self.t_prev = snap.t, snap.t_prev

    def discard(self, snap: Snapshot) -> None:
        for n, s in self.slaves.items():
            s.free_state(snap.slave_states[n])

    # ---- energy ------------------------------------------------------------------------------
    def bond_power(self, bond: PowerBond, u: Mapping[str, np.ndarray],
                   y: Mapping[str, np.ndarray]) -> tuple[float, float]:
        """Power through a bond as each side computes it: (effort source, effort destination)."""
        e, f = bond.effort, bond.flow
        a, b = self.slaves[e.src_fmu], self.slaves[e.dst_fmu]
        p_a = y[e.src_fmu][a.outputs.index(e.src_var)] * u[f.dst_fmu][a.inputs.index(f.dst_var)]
        p_b = u[e.dst_fmu][b.inputs.index(e.dst_var)] * y[f.src_fmu][b.outputs.index(f.src_var)]
        return float(p_a), float(p_b)
