"""Index reduction: Pantelides' algorithm and dummy derivatives (Mattsson–Söderlind).

Rigidly connected inertias or a contact law using `der()` of a relative angle leave constraints
between would-be states. Pantelides differentiates the equations of every structurally singular
subset until each highest derivative can be matched; the dummy-derivative step then picks, level
by level, derivatives to treat as algebraic unknowns so that the remaining states are independent.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from .dae import Dae
from .errors import ModelError


@dataclass
class Structure:
    """Structural view of the DAE: unknown candidates and equations with derivative links."""

    syms: list[ca.SX] = field(default_factory=list)
    names: list[str] = field(default_factory=list)
    base: list[int] = field(default_factory=list)  # var j is der(base[j]), or -1
    deriv: list[int] = field(default_factory=list)  # der(var j) is var deriv[j], or -1
    order: list[int] = field(default_factory=list)
    source_state: list[bool] = field(default_factory=list)  # differentiated in the source
    eqs: list[ca.SX] = field(default_factory=list)
    eq_text: list[str] = field(default_factory=list)
    eq_base: list[int] = field(default_factory=list)
    eq_deriv: list[int] = field(default_factory=list)
    eq_order: list[int] = field(default_factory=list)
    index_of: dict[str, int] = field(default_factory=dict)
    incidence: list[list[int]] = field(default_factory=list)

    def add_var(self, sym: ca.SX, base: int = -1, source_state: bool = False) -> int:
        j = len(self.syms)
        self.syms.append(sym)
        self.names.append(sym.name())
        self.base.append(base)
        self.deriv.append(-1)
        self.order.append(0 if base < 0 else self.order[base] + 1)
        self.source_state.append(source_state)
        self.index_of[sym.name()] = j
        if base >= 0:
            self.deriv[base] = j
        return j

    def add_eq(self, res: ca.SX, text: str, base: int = -1) -> int:
        i = len(self.eqs)
        self.eqs.append(res)
        self.eq_text.append(text)
        self.eq_base.append(base)
        self.eq_deriv.append(-1)
        self.eq_order.append(0 if base < 0 else self.eq_order[base] + 1)
        self.incidence.append(self._incidence(res))
        if base >= 0:
            self.eq_deriv[base] = i
        return i

    def _incidence(self, res: ca.SX) -> list[int]:
        return sorted({self.index_of[s.name()] for s in ca.symvar(res) if s.name() in self.index_of
                       and ca.is_equal(s, self.syms[self.index_of[s.name()]])})

    def derivative_of_var(self, j: int) -> int:
        if self.deriv[j] < 0:
            self.add_var(ca.SX.sym(f"der({self.names[j]})"), base=j)
        return self.deriv[j]

    def differentiate(self, i: int, time: ca.SX, input_syms: list[ca.SX]) -> int:
        res = self.eqs[i]
        if any(ca.depends_on(res, u) for u in input_syms):
            names = [u.name() for u in input_syms if ca.depends_on(res, u)]
            raise ModelError(f"index reduction must differentiate '{self.eq_text[i]}', which "
                             f"contains input(s) {names}: inputs cannot be differentiated")
        d = ca.jacobian(res, time) if ca.depends_on(res, time) else ca.SX(0)
        for j in list(self.incidence[i]):
            d = d + ca.jacobian(res, self.syms[j]) * self.syms[self.derivative_of_var(j)]
        return self.add_eq(d, f"d/dt[{self.eq_text[i]}]", base=i)


def build_structure(dae: Dae) -> Structure:
    st = Structure()
    for name, v in dae.variables.items():
        st.add_var(v.sym, source_state=name in dae.der)
    for name, d in dae.der.items():
        st.add_var(d, base=st.index_of[name])
    for res, text in zip(dae.equations, dae.equation_text):
        st.add_eq(res, text)
    return st


def pantelides(st: Structure, dae: Dae, max_passes: int = 10) -> None:
    """Differentiate structurally singular equation subsets until all can be matched."""
    assign = [-1] * len(st.syms)
    input_syms = [u.sym for u in dae.inputs]

    def augment(i: int, ce: set[int], cv: set[int]) -> bool:
        ce.add(i)
        for j in st.incidence[i]:
            if st.deriv[j] < 0 and assign[j] < 0:
                assign[j] = i
                return True
        for j in st.incidence[i]:
            if st.deriv[j] < 0 and j not in cv:
                cv.add(j)
                if augment(assign[j], ce, cv):
                    assign[j] = i
                    return True
        return False

    n_original = len(st.eqs)
    for k in range(n_original):
        i = k
        for _ in range(max_passes + 1):
            ce: set[int] = set()
            cv: set[int] = set()
            while len(assign) < len(st.syms):
                assign.append(-1)
            if augment(i, ce, cv):
                break
            if not st.incidence[i]:
                raise ModelError(
                    f"{dae.name}: structurally singular: equation '{st.eq_text[i]}' "
                    "has no unknown left to solve for (over-determined or redundant equation)")
            for j in sorted(cv):
                st.derivative_of_var(j)
            while len(assign) < len(st.syms):
                assign.append(-1)
            for e in sorted(ce):
                st.differentiate(e, dae.time, input_syms)
            for j in sorted(cv):
                assign[st.deriv[j]] = st.eq_deriv[assign[j]]
            i = st.eq_deriv[i]
        else:
            raise ModelError(f"{dae.name}: index too high: '{st.eq_text[k]}' still singular "
                             f"after {max_passes} differentiations (variables "
                             f"{[st.names[j] for j in sorted(cv)]})")


def select_dummy_derivatives(st: Structure, params: dict[str, float] | None = None,
                             rng_seed: int = 1,
                             state_select: dict[str, int] | None = None) -> set[int]:
    """Choose dummy derivatives level by level with a numerically nonsingular Jacobian.

    `state_select` ranks variables by their Modelica stateSelect (STATE_SELECT_RANK): the
    derivatives of low-ranked (never/avoid) variables are tried first as dummies, those of
    prefer/always last, so a preferred variable stays a state whenever the constraints allow.
    It outranks the heuristics below: it is the modeller's statement of which coordinates are
    numerically good (e.g. the deflection of a stiff spring rather than two absolute angles).

    The Jacobian is evaluated at the parameters' default values (variables at random values):
    a pivot like `if use_effect then 1 else 0` is singular for the default `use_effect = false`
    even though it is not structurally zero. Pivots independent of parameters are preferred, so
    the choice stays valid when such a parameter is changed in the FMU.
    """
    params = params or {}
    rank = state_select or {}
    dummies: set[int] = set()
    g = [i for i in range(len(st.eqs)) if st.eq_deriv[i] < 0 and st.eq_order[i] >= 1]
    cand = sorted({j for i in g for j in st.incidence[i] if st.deriv[j] < 0 and st.order[j] >= 1})
    rng = np.random.default_rng(rng_seed)
    while g:
        rows = ca.vertcat(*[st.eqs[i] for i in g])

        def constant_pivots(j: int, rows: ca.SX = rows) -> bool:
            return bool(ca.jacobian(rows, st.syms[j]).is_constant())

        # prefer constant pivots, then derivatives of variables the source did not differentiate
        cand.sort(key=lambda j: (rank.get(st.names[st.base[j]], 2), not constant_pivots(j),
                                 st.source_state[st.base[j]], -len(st.names[j])))
        jac = ca.jacobian(rows, ca.vertcat(*[st.syms[j] for j in cand]))
        syms = ca.symvar(jac)
        if syms:  # structural zeros stay zero, generic values of variables are nonsingular
            f = ca.Function("dummy_jacobian", [ca.vertcat(*syms)], [jac])
            point = [params.get(s.name(), rng.uniform(0.5, 1.5)) for s in syms]
            num = np.array(f(point).full())
        else:
            num = np.array(ca.DM(jac).full())
        chosen: list[int] = []
        for c in range(len(cand)):
            trial = chosen + [c]
            if np.linalg.matrix_rank(num[:, trial]) == len(trial):
                chosen = trial
            if len(chosen) == len(g):
                break
        if len(chosen) < len(g):
            raise ModelError("structurally singular constraint: cannot choose dummy derivatives for "
                             f"{[st.eq_text[i] for i in g]}")
        sel = [cand[c] for c in chosen]
        dummies.update(sel)
        g = [st.eq_base[i] for i in g if st.eq_order[st.eq_base[i]] >= 1]
        cand = sorted({st.base[j] for j in sel if st.order[st.base[j]] >= 1})
    return dummies
