"""Initial values of the states from the `fixed` start values of the model.

A state's own `start` (with `fixed = true`) is its initial value. Index reduction and stateSelect
may however pick states the modeller gave no fixed start, e.g. the deflection `phi_rel` of a
spring whose two flanges' absolute angles are the ones declared `fixed`. Those states are then
solved from the fixed non-state variables: each such variable is, after BLT, an expression of the
states; when it is linear in them (angles and speeds of mechanical networks are), the fixed starts
give a linear system for the free states, solved symbolically so the initial values follow
changed parameters.

Only states picked by stateSelect (prefer/always) are solved this way: another state without a
fixed start keeps its start attribute (or 0) as before, so models without stateSelect compile
exactly as they did.
"""

from __future__ import annotations

from collections.abc import Callable

import casadi as ca
import numpy as np

from .dae import Dae


def state_starts(dae: Dae, names: list[str], x: list[ca.SX], value: Callable[[ca.SX], ca.SX],
                 forbidden: list[ca.SX], p_defaults: dict[str, float]) -> list[ca.SX]:
    """Initial value of each state (in terms of parameters and time).

    `value` maps a variable to its expression in the knowns; conditions whose expression involves
    any of `forbidden` (inputs, modes, Newton unknowns) are not used.
    """
    starts: list[ca.SX | None] = []
    free = []
    for k, n in enumerate(names):
        v = dae.variables.get(n)
        given = v is not None and v.start is not None and bool(v.info.fixed)
        selected = v is not None and v.info.state_select in ("prefer", "always")
        if given or not selected:  # its start attribute or 0
            starts.append(v.start if v is not None and v.start is not None else ca.SX(0))
        else:
            starts.append(None)
            free.append(k)
    if free:
        _solve_free(dae, names, x, value, forbidden, p_defaults, starts, free)
    out = []
    for n, s in zip(names, starts):
        if s is None:  # no fixed start determines it
            v = dae.variables.get(n)
            s = v.start if v is not None and v.start is not None else ca.SX(0)
        out.append(s)
    return out


def _solve_free(dae: Dae, names: list[str], x: list[ca.SX], value: Callable[[ca.SX], ca.SX],
                forbidden: list[ca.SX], p_defaults: dict[str, float],
                starts: list[ca.SX | None], free: list[int]) -> None:
    known = [k for k in range(len(names)) if k not in free]
    xf = ca.vertcat(*[x[k] for k in free])
    rows, rhs = [], []
    for n, v in dae.variables.items():
        if n in names or v.start is None or not v.info.fixed:
            continue
        e = value(v.sym)
        if any(ca.depends_on(e, f) for f in forbidden):
            continue
        if known:
            e = ca.substitute(e, ca.vertcat(*[x[k] for k in known]),
                              ca.vertcat(*[starts[k] for k in known]))
        a = ca.jacobian(e, xf)
        if a.nnz() == 0 or ca.depends_on(a, xf):
            continue
        rows.append(a)
        rhs.append(v.start - ca.substitute(e, xf, ca.DM.zeros(xf.shape[0])))
    if not rows:
        return
    # keep the first independent conditions at the default parameters (the model's own order)
    jac = ca.vertcat(*rows)
    syms = ca.symvar(jac)
    if syms:
        f = ca.Function("init_jac", [ca.vertcat(*syms)], [jac])
        num = np.array(f([p_defaults.get(s.name(), 1.0) for s in syms]).full())
    else:
        num = np.array(ca.DM(jac).full())
    chosen: list[int] = []
    for r in range(num.shape[0]):
        if np.linalg.matrix_rank(num[chosen + [r]]) == len(chosen) + 1:
            chosen.append(r)
    cols = [c for c in range(len(free)) if np.any(num[chosen, c] != 0)] if chosen else []
    if not chosen or len(cols) != len(chosen):
        return  # fewer conditions than the states they involve: nothing is determined uniquely
    a = ca.vertcat(*[rows[r] for r in chosen])[:, cols]
    b = ca.vertcat(*[rhs[r] for r in chosen])
    sol = b / a if len(cols) == 1 else ca.solve(a, b)
    for i, c in enumerate(cols):
        starts[free[c]] = sol[i]
