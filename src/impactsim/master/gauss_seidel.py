"""Gauss-Seidel macro step: slaves step one after another; a slave whose sources have already
stepped gets their end-of-step outputs (held, or with order 1 interpolated linearly across the
step), the others get values extrapolated from the communication point as in Jacobi."""

from __future__ import annotations

import numpy as np

from .coupling import Coupler, StepEnd


def gauss_seidel_step(c: Coupler, h: float) -> StepEnd:
    t = c.t
    stepped: dict[str, np.ndarray] = {}
    u_end = {}
    for n in c.w.gs_order:
        s = c.slaves[n]
        du = c.slope(n)
        u0 = c.u[n]
        if c.w.links[n]:
            known = {**c.y, **stepped}
            target = c.gather(n, known)
            if any(lk.src in stepped for lk in c.w.links[n]):
                fresh = np.zeros(len(u0), dtype=bool)
                for lk in c.w.links[n]:
                    if lk.src in stepped:
                        fresh[lk.dst_idx] = True
                if c.order >= 1 and s.can_extrapolate:
                    slope = du if du is not None else np.zeros(len(u0))
                    slope = np.where(fresh, (target - u0) / h, slope)
                    s.set_inputs(u0, slope)
                    u_end[n] = u0 + slope * h
                else:
                    ue = np.where(fresh, target, u0)
                    s.set_inputs(ue)
                    u_end[n] = ue
            else:
                s.set_inputs(u0, du)
                u_end[n] = u0 if du is None else u0 + du * h
        else:
            u_end[n] = u0
        s.do_step(t, h)
        stepped[n] = s.get_outputs()
    # the step ends with the fresh inputs as the new exchanged values for the ZOH variant
    c.advance(h, stepped)
    return StepEnd(u_end, stepped)
