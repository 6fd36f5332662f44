"""From the index-reduced DAE to the explicit ODE functions the FMU evaluates.

Each BLT block is solved in order: symbolically when it is linear in its unknowns (the usual case
for mechanical networks, whose torques enter linearly), otherwise by a code-generated Newton
iteration (CasADi `fast_newton`). The result is one function
`eval(t, x, u, p, pc, m) -> (der(x), y, z, w)` plus parameter, start-value and directional-
derivative functions, and `deriv`, the part of `eval` the integrator's stages need (der(x), z).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from .aliases import eliminate_aliases
from .blt import blt, check_matching, match
from .dae import STATE_SELECT_RANK, Dae
from .errors import ModelError
from .index_reduction import Structure, build_structure, pantelides, select_dummy_derivatives
from .initial import state_starts


@dataclass
class Ode:
    dae: Dae
    states: list[str]  # names of state variables
    state_syms: list[ca.SX]
    der_names: list[str]
    outputs: list[str]
    locals: list[str]
    eval: ca.Function  # (t, x, u, p, pc, m) -> (xdot, y, z, w)
    deriv: ca.Function  # (t, x, u, p, pc, m) -> (xdot, z): eval without outputs and locals
    jvp: ca.Function  # (t, x, u, p, pc, m, dx, du) -> (dxdot, dy)
    jac: ca.Function  # (t, x, u, p, pc, m) -> (fx dense [nx x nx] column-major, ft [nx])
    calc_params: ca.Function  # (p) -> pc
    start: ca.Function  # (t, p, pc) -> x0
    n_blocks: int
    n_nonlinear: int
    n_aliases: int
    dependencies: list[list[int]]  # per [xdot; y] row: indices into [x; u]


def _vec(syms: list[ca.SX]) -> ca.SX:
    return ca.vertcat(*syms) if syms else ca.SX(0, 1)


def to_ode(dae: Dae) -> Ode:
    n_aliases = eliminate_aliases(dae)
    st = build_structure(dae)
    pantelides(st, dae)
    p_defaults = {q.name: float(q.default) for q in dae.tunable if q.default is not None}
    if dae.calculated:
        pc0 = ca.Function("pc0", [_vec([q.sym for q in dae.tunable])],
                          [_vec([q.expr for q in dae.calculated])])(list(p_defaults.values()))
        p_defaults.update(zip([q.name for q in dae.calculated],
                              [float(v) for v in ca.DM(pc0).full().ravel()]))
    rank = {n: STATE_SELECT_RANK[dae.info[n].state_select] for n in dae.variables}
    dummies = select_dummy_derivatives(st, p_defaults, state_select=rank)
    state_idx = [j for j in range(len(st.syms)) if st.deriv[j] >= 0 and st.deriv[j] not in dummies]
    _check_state_select(dae, st, state_idx)
    unknown_idx = [j for j in range(len(st.syms)) if j not in set(state_idx)]
    pos = {j: k for k, j in enumerate(unknown_idx)}
    incidence = [[pos[j] for j in inc if j in pos] for inc in st.incidence]
    var_of_eq = match(incidence, len(unknown_idx))
    check_matching(var_of_eq, st.eq_text, [st.names[j] for j in unknown_idx])
    blocks = blt(incidence, var_of_eq)

    t = dae.time
    x = [st.syms[j] for j in state_idx]
    u = [v.sym for v in dae.inputs]
    p = [q.sym for q in dae.tunable]
    pc = [q.sym for q in dae.calculated]
    m = dae.relations.modes
    knowns = [t] + x + u + p + pc + m

    values, n_nonlinear = _solve_blocks(st, blocks, var_of_eq, unknown_idx, knowns, dae)

    def value(e: ca.SX) -> ca.SX:
        return ca.substitute(e, ca.vertcat(*values.keys_sx), ca.vertcat(*values.vals)) \
            if values.vals else e

    xdot = [value(st.syms[st.deriv[j]]) for j in state_idx]
    all_expr = {n: v.sym for n, v in dae.variables.items()}
    all_expr.update(dae.aliases)
    all_expr.update({v.name: v.sym for v in dae.inputs})
    outputs = dae.outputs
    y = [value(all_expr[n]) for n in outputs]
    # a relation whose guard is false is held at +1: no event, mode fixed
    z = [value(r.z if r.guard is None else ca.if_else(r.guard, r.z, 1.0))
         for r in dae.relations.items]
    state_names = [st.names[j] for j in state_idx]
    locals_ = [n for n in dae.info if n not in set(state_names) | set(outputs)
               and n not in {v.name for v in dae.inputs}]
    # dummy derivatives and other derivative unknowns are worth reporting too
    locals_ += [st.names[j] for j in unknown_idx if st.base[j] >= 0
                and st.base[st.deriv[st.base[j]]] not in state_idx]
    local_expr = {**all_expr, **{st.names[j]: st.syms[j] for j in unknown_idx}}
    w = [value(local_expr[n]) for n in locals_]

    args = [t, _vec(x), _vec(u), _vec(p), _vec(pc), _vec(m)]
    names_in = ["t", "x", "u", "p", "pc", "m"]
    outs_sx = [_vec(xdot), _vec(y), _vec(z), _vec(w)]
    # Common subexpressions are merged: the same operations on the same operands, so the values
    # are bit for bit those of the unmerged graph (the models repeat e.g. the jaw law's powers).
    if n_nonlinear:
        f_sx = ca.Function("mdl_eval_sx", args + [vs for vs, _, _ in values.newton], outs_sx,
                           {"cse": True})
        f = _with_newton(f_sx, knowns, values, args, names_in)
        sym, opts = ca.MX.sym, {}
    else:
        f = ca.Function("mdl_eval", args, outs_sx, names_in, ["xdot", "y", "z", "w"],
                        {"cse": True})
        sym, opts = ca.SX.sym, {"cse": True}
    a = [sym(n, arg.shape[0]) for n, arg in zip(names_in, args)]
    dx, du = sym("dx", len(x)), sym("du", len(u))
    outs = f(*a)
    # the integrator's stages need neither outputs nor locals: a third of the operations
    deriv = ca.Function("mdl_deriv", a, [outs[0], outs[2]], names_in, ["xdot", "z"], opts)
    xu, seed = ca.vertcat(a[1], a[2]), ca.vertcat(dx, du)
    jvp = ca.Function("mdl_jvp", a + [dx, du],
                      [ca.jtimes(outs[0], xu, seed), ca.jtimes(outs[1], xu, seed)],
                      names_in + ["dx", "du"], ["dxdot", "dy"])
    # the stiff solver's Jacobian at frozen modes: dense, as its LU works on it in place; the
    # time column is the explicit time dependence a Rosenbrock stage needs
    jac = ca.Function("mdl_jac", a, [ca.densify(ca.jacobian(outs[0], a[1])),
                                     ca.densify(ca.jacobian(outs[0], a[0]))],
                      names_in, ["fx", "ft"], opts)
    sparsity = ca.jacobian(ca.vertcat(outs[0], outs[1]), xu).sparsity()
    dependencies: list[list[int]] = [[] for _ in range(sparsity.size1())]
    for r, c in zip(*sparsity.get_triplet()):
        dependencies[r].append(c)

    calc = ca.Function("mdl_calc_params", [_vec(p)],
                       [_vec([q.expr for q in dae.calculated])], ["p"], ["pc"])
    newton_syms = [vs[k] for vs, _, _ in values.newton for k in range(vs.shape[0])]
    starts = state_starts(dae, state_names, x, value, u + m + newton_syms, p_defaults)
    start = ca.Function("mdl_start", [t, _vec(p), _vec(pc)], [_vec(starts)],
                        ["t", "p", "pc"], ["x0"])
    return Ode(dae, state_names, x, [f"der({n})" for n in state_names], outputs, locals_, f, deriv,
               jvp, jac, calc, start, len(blocks), n_nonlinear, n_aliases, dependencies)


def _check_state_select(dae: Dae, st: Structure, state_idx: list[int]) -> None:
    """stateSelect = always / never are requirements, not hints: say when they cannot hold."""
    states = {st.names[j] for j in state_idx}
    for name in dae.variables:
        select = dae.info[name].state_select
        if select == "always" and name not in states:
            why = ("its derivative is fixed by constraints on other states" if name in dae.der
                   else f"der({name}) appears in no equation")
            raise ModelError(f"{dae.name}: {name} has stateSelect = StateSelect.always but cannot "
                             f"be a state: {why} (states: {sorted(states)})")
        if select == "never" and name in states:
            raise ModelError(f"{dae.name}: {name} has stateSelect = StateSelect.never but must be "
                             f"a state: no other variable can take its place (states: "
                             f"{sorted(states)})")


class _Values:
    """Solved unknowns as SX expressions of the knowns and of the unknowns of Newton blocks."""

    def __init__(self) -> None:
        self.keys_sx: list[ca.SX] = []
        self.vals: list[ca.SX] = []
        # nonlinear blocks in solving order: (unknowns, residuals, start guess)
        self.newton: list[tuple[ca.SX, ca.SX, ca.SX]] = []


def _solve_blocks(st: Structure, blocks: list[list[int]], var_of_eq: list[int],
                  unknown_idx: list[int], knowns: list[ca.SX], dae: Dae) -> tuple[_Values, int]:
    values = _Values()
    for block in blocks:
        eqs = ca.vertcat(*[st.eqs[i] for i in block])
        vs = ca.vertcat(*[st.syms[unknown_idx[var_of_eq[i]]] for i in block])
        if values.vals:
            eqs = ca.substitute(eqs, ca.vertcat(*values.keys_sx), ca.vertcat(*values.vals))
        jac = ca.jacobian(eqs, vs)
        if ca.depends_on(jac, vs):
            # stays symbolic here; solved by Newton in the MX wrapper (see _with_newton)
            values.newton.append((vs, eqs, _guess(vs, dae)))
            continue
        r0 = ca.substitute(eqs, vs, ca.DM.zeros(vs.shape[0]))
        sol = -r0 / jac if vs.shape[0] == 1 else ca.solve(jac, -r0)
        for k in range(vs.shape[0]):
            values.keys_sx.append(vs[k])
            values.vals.append(sol[k])
    return values, len(values.newton)


def _guess(vs: ca.SX, dae: Dae) -> ca.SX:
    guess = []
    for k in range(vs.shape[0]):
        v = dae.variables.get(vs[k].name())
        guess.append(v.start if v is not None and v.start is not None else ca.SX(0))
    return ca.vertcat(*guess)


def _with_newton(f_sx: ca.Function, knowns: list[ca.SX], values: _Values,
                 args: list[ca.SX], names_in: list[str]) -> ca.Function:
    """Wrap the SX model function (which takes the Newton-block unknowns as extra inputs) in an
    MX function that solves each nonlinear block with a code-generated `fast_newton`."""
    mx_args = [ca.MX.sym(n, a.shape[0]) for n, a in zip(names_in, args)]
    known_sx = ca.vertcat(*knowns)
    known_mx = ca.vertcat(*mx_args)  # same order as knowns: t, x, u, p, pc, m
    ctx_sx, ctx_mx = [known_sx], [known_mx]
    solved = []
    for k, (vs, res, guess) in enumerate(values.newton):
        g = ca.Function(f"nl{k}_res", [vs, ca.vertcat(*ctx_sx)], [res])
        rf = ca.rootfinder(f"nl{k}", "fast_newton", g, {"abstol": 1e-13, "max_iter": 60})
        guess_f = ca.Function(f"nl{k}_guess", [known_sx], [guess])
        v = rf(guess_f(known_mx), ca.vertcat(*ctx_mx))
        solved.append(v)
        ctx_sx.append(vs)
        ctx_mx.append(v)
    outs = f_sx(*mx_args, *solved)
    return ca.Function("mdl_eval", mx_args, list(outs), names_in, ["xdot", "y", "z", "w"])
