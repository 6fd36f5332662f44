"""Jacobi macro step: every slave steps from the same communication point with the inputs
exchanged there (held, or extrapolated to order 1); the slaves could run in parallel."""

from __future__ import annotations

from .coupling import Coupler, StepEnd


def jacobi_step(c: Coupler, h: float) -> StepEnd:
    t = c.t
    u_end, y_end = {}, {}
    for n in c.w.names:
        s = c.slaves[n]
        du = c.slope(n)
        if c.w.links[n]:
            s.set_inputs(c.u[n], du)
        s.do_step(t, h)
        u_end[n] = c.u[n] if du is None else c.u[n] + du * h
        y_end[n] = s.get_outputs()
    c.advance(h, y_end)
    return StepEnd(u_end, y_end)
