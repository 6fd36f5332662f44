"""Alias and constant elimination.

Connections leave chains of equations `a = b`, `a = -b` (flow sums of two) and `a = 0`
(unconnected flows). Each such equation removes one variable, which is kept as an expression of
the remaining ones so the FMU can still report it. Signs matter: `a.tau + b.tau = 0` makes
`a.tau = -b.tau`, and a derivative follows its variable (`der(a) = -der(b)`).
"""

from __future__ import annotations

import casadi as ca

from .dae import STATE_SELECT_RANK, Dae


def _priority(dae: Dae, name: str) -> tuple[int, int, int, int, int]:
    """Higher = kept as representative: inputs, stateSelect, differentiated variables, short
    paths."""
    is_input = any(u.name == name for u in dae.inputs)
    select = STATE_SELECT_RANK[dae.info[name].state_select] if name in dae.info else 2
    return (int(is_input), select, int(name in dae.der), -name.count("."), -len(name))


def eliminate_aliases(dae: Dae) -> int:
    """Eliminate alias and constant equations in place; return how many were removed."""
    names = {**{n: v.sym for n, v in dae.variables.items()}, **{u.name: u.sym for u in dae.inputs}}
    param_syms = [p.sym for p in dae.tunable + dae.calculated]
    removed = 0
    changed = True
    while changed:
        changed = False
        for i in range(len(dae.equations)):
            res = dae.equations[i]  # re-read: every elimination rewrites the list
            if res is None or any(ca.depends_on(res, d) for d in dae.der.values()):
                continue
            found = _match_alias(dae, res, names, param_syms)
            if found is None:
                continue
            victim, expr = found
            _substitute(dae, victim, expr)
            dae.equations[i] = None  # type: ignore[call-overload]
            removed += 1
            changed = True
    keep = [(e, t) for e, t in zip(dae.equations, dae.equation_text) if e is not None]
    keep = [(e, t) for e, t in keep if not (ca.SX(e).is_zero())]
    dae.equations = [e for e, _ in keep]
    dae.equation_text = [t for _, t in keep]
    return removed


def _match_alias(
    dae: Dae, res: ca.SX, names: dict[str, ca.SX], param_syms: list[ca.SX]
) -> tuple[str, ca.SX] | None:
    vs = [s for s in ca.symvar(res) if s.name() in names and s.name() not in dae.aliases]
    others = [s for s in ca.symvar(res) if s.name() not in names]
    if not 1 <= len(vs) <= 2:
        return None
    v = ca.vertcat(*vs)
    jac = ca.jacobian(res, v)
    if not jac.is_constant():
        return None
    coef = [float(c) for c in ca.DM(jac).full().ravel()]
    rest = ca.substitute(res, v, ca.DM.zeros(len(vs)))
    if len(vs) == 2:
        if sorted(abs(c) for c in coef) != [1.0, 1.0] or not ca.SX(rest).is_zero():
            return None
        a, b = sorted(range(2), key=lambda k: _priority(dae, vs[k].name()))
        if any(u.name == vs[a].name() for u in dae.inputs):
            return None
        return vs[a].name(), -coef[b] / coef[a] * vs[b]
    # one variable: a = constant or parameter expression
    if coef[0] == 0 or any(not any(ca.is_equal(o, p) for p in param_syms) for o in others):
        return None
    if any(u.name == vs[0].name() for u in dae.inputs):
        return None
    return vs[0].name(), -rest / coef[0]


def _substitute(dae: Dae, victim: str, expr: ca.SX) -> None:
    unk = dae.variables.pop(victim)
    sym = unk.sym
    frm, to = [sym], [expr]
    if victim in dae.der:
        frm.append(dae.der.pop(victim))
        to.append(dae.chain_rule(expr))
    # a start value moves to the representative when that has none
    rep = [s.name() for s in ca.symvar(expr) if s.name() in dae.variables]
    if unk.start is not None and len(rep) == 1 and dae.variables[rep[0]].start is None:
        k = float(ca.DM(ca.jacobian(expr, dae.variables[rep[0]].sym)))
        dae.variables[rep[0]].start = unk.start / k
        if unk.info.fixed and not dae.variables[rep[0]].info.fixed:
            dae.variables[rep[0]].info.fixed = True
    f, t = ca.vertcat(*frm), ca.vertcat(*to)
    dae.equations = [None if e is None else ca.substitute(e, f, t) for e in dae.equations]
    for r in dae.relations.items:
        r.z = ca.substitute(r.z, f, t)
    for k, e in dae.aliases.items():
        dae.aliases[k] = ca.substitute(e, f, t)
    dae.aliases[victim] = expr
