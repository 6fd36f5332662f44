"""The symbolic DAE: a flattened model's variables and equations as CasADi SX.

Parameters are split here: those with a literal value are tunable (`p`), those bound to an
expression of other parameters are calculated (`pc`, recomputed by the FMU whenever a tunable one
changes), constants are folded into numbers.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import casadi as ca

from .errors import CompilerError, ModelError
from .expressions import Relations, Translator
from .frontend import FlatModel, FlatVariable

# stateSelect ordered from "never a state" to "always a state"
STATE_SELECT_RANK = {"never": 0, "avoid": 1, "default": 2, "prefer": 3, "always": 4}


@dataclass
class Parameter:
    name: str
    sym: ca.SX
    info: FlatVariable
    default: float | None = None  # tunable parameters
    expr: ca.SX | None = None  # calculated parameters, in terms of tunable ones


@dataclass
class Unknown:
    """A time-varying variable (algebraic, state candidate or input)."""

    name: str
    sym: ca.SX
    info: FlatVariable
    start: ca.SX | None = None  # in terms of parameters


@dataclass
class Dae:
    name: str
    description: str
    time: ca.SX
    tunable: list[Parameter]
    calculated: list[Parameter]
    inputs: list[Unknown]
    variables: dict[str, Unknown]  # non-input time-varying variables
    der: dict[str, ca.SX]  # variable name -> symbol of its derivative
    equations: list[ca.SX]
    equation_text: list[str]
    relations: Relations
    # every time-varying variable of the flat model (inputs included), in declaration order
    info: dict[str, FlatVariable] = field(default_factory=dict)
    # variables removed by alias elimination, name -> expression in remaining symbols
    aliases: dict[str, ca.SX] = field(default_factory=dict)

    @property
    def outputs(self) -> list[str]:
        """Top-level outputs: the model's interface (outputs of components are locals)."""
        return [n for n, v in self.info.items() if v.causality == "output" and "." not in n]

    def der_symbol(self, name: str) -> ca.SX:
        if name not in self.der:
            if name not in self.variables:
                raise ModelError(f"{self.name}: der({name}) of something that is not a variable")
            self.der[name] = ca.SX.sym(f"der({name})")
        return self.der[name]

    def chain_rule(self, e: ca.SX) -> ca.SX:
        """d/dt of an expression: time and variables vary, parameters and modes do not."""
        out = ca.jacobian(e, self.time) if ca.depends_on(e, self.time) else ca.SX.zeros(e.shape)
        input_names = {u.name for u in self.inputs}
        for s in ca.symvar(e):
            name = s.name()
            if name in input_names:
                raise ModelError(f"{self.name}: the model needs der({name}) of input {name}; "
                                 "inputs cannot be differentiated (add an inertia or filter)")
            if name in self.variables:
                out = out + ca.jacobian(e, s) * self.der_symbol(name)
            elif name.startswith("der(") and name[4:-1] in self.der and \
                    ca.is_equal(s, self.der[name[4:-1]]):
                raise ModelError(f"{self.name}: second derivative of {name[4:-1]} needed")
        return out

    def continuous_symbols(self) -> ca.SX:
        syms = [self.time] + [u.sym for u in self.inputs]
        syms += [v.sym for v in self.variables.values()] + list(self.der.values())
        return ca.vertcat(*syms)


def _numeric(e: ca.SX) -> float | None:
    e = ca.SX(e)
    if e.is_constant():
        return float(ca.DM(e))
    return None


def build_dae(flat: FlatModel) -> Dae:
    """Translate the flat model's variables and equations into SX."""
    time = ca.SX.sym("time")
    symbols: dict[str, ca.SX] = {}
    constants: dict[str, FlatVariable] = {}
    params: dict[str, FlatVariable] = {}
    inputs: list[Unknown] = []
    variables: dict[str, Unknown] = {}
    for name, v in flat.variables.items():
        symbols[name] = ca.SX.sym(name)
        if v.variability == "constant":
            constants[name] = v
        elif v.variability == "parameter":
            params[name] = v
        elif v.variability == "discrete" or v.type != "Real":
            raise CompilerError(f"{flat.name}: {v.type} variable '{name}' is not supported "
                                "(only Real variables may vary in time)")
        elif v.causality == "input" and "." not in name:
            inputs.append(Unknown(name, symbols[name], v))
        else:
            variables[name] = Unknown(name, symbols[name], v)

    relations = Relations()
    var_syms = ca.vertcat(time, *[symbols[n] for n in list(variables) + [u.name for u in inputs]])
    dae = Dae(flat.name, flat.description, time, [], [], inputs, variables, {}, [], [], relations)
    dae.info = {n: u.info for n, u in list(variables.items()) + [(u.name, u) for u in inputs]}

    def is_continuous(e: ca.SX) -> bool:
        return bool(ca.depends_on(e, var_syms)) or any(
            ca.depends_on(e, d) for d in dae.der.values()
        )

    def translator(context: str) -> Translator:
        return Translator(symbols, dae.der_symbol, dae.chain_rule, time, relations,
                          is_continuous, context)

    # constants fold to numbers, in dependency order
    const_vals: dict[str, float] = {}
    pending = dict(constants)
    while pending:
        progress = False
        for name, v in list(pending.items()):
            if v.value is None:
                raise CompilerError(f"{flat.name}: constant '{name}' has no value")
            e = translator(f"constant {name}")(v.value)
            e = ca.substitute(e, ca.vertcat(*[symbols[c] for c in const_vals]),
                              ca.vertcat(*const_vals.values())) if const_vals else e
            val = _numeric(e)
            if val is not None:
                const_vals[name] = val
                del pending[name]
                progress = True
        if not progress:
            raise CompilerError(f"{flat.name}: constants {sorted(pending)} are not constant")
    const_from = ca.vertcat(*[symbols[c] for c in const_vals]) if const_vals else None
    const_to = ca.vertcat(*const_vals.values()) if const_vals else None

    def fold(e: ca.SX) -> ca.SX:
        return ca.substitute(e, const_from, const_to) if const_from is not None else e

    # parameters: literal -> tunable; expression of parameters -> calculated
    param_syms = ca.vertcat(*[symbols[n] for n in params]) if params else ca.SX(0, 1)
    for name, v in params.items():
        node = v.value if v.value is not None else v.start
        if node is None:
            raise CompilerError(f"{flat.name}: parameter '{name}' has no value")
        e = fold(translator(f"parameter {name}")(node))
        if ca.depends_on(e, var_syms):
            raise CompilerError(f"{flat.name}: parameter '{name}' depends on a time-varying variable")
        val = _numeric(e)
        if val is not None:
            dae.tunable.append(Parameter(name, symbols[name], v, default=val))
        else:
            dae.calculated.append(Parameter(name, symbols[name], v, expr=e))
    _resolve_calculated(dae, param_syms)

    for u in list(variables.values()) + inputs:
        if u.info.start is not None:
            s = fold(translator(f"start of {u.name}")(u.info.start))
            if ca.depends_on(s, var_syms):
                raise CompilerError(f"{flat.name}: start value of '{u.name}' is not a parameter "
                                    "expression")
            u.start = s

    for i, (left, right) in enumerate(flat.equations):
        t = translator(f"{flat.name}, equation {i + 1}")
        res = fold(t(left) - t(right))
        dae.equations.append(res)
        dae.equation_text.append(f"{_short(res)}")
    for r in relations.items:
        r.z = fold(r.z)
        r.guard = None if r.guard is None else fold(r.guard)
    return dae


def _resolve_calculated(dae: Dae, param_syms: ca.SX) -> None:
    """Express calculated parameters in tunable ones only (they may chain)."""
    calc = {p.name: p for p in dae.calculated}
    for _ in range(len(calc) + 1):
        changed = False
        for p in calc.values():
            assert p.expr is not None
            deps = [q for q in calc.values() if q is not p and ca.depends_on(p.expr, q.sym)]
            if deps:
                p.expr = ca.substitute(p.expr, ca.vertcat(*[q.sym for q in deps]),
                                       ca.vertcat(*[q.expr for q in deps]))
                changed = True
        if not changed:
            return
    raise CompilerError(f"{dae.name}: calculated parameters depend on each other in a cycle")


def _short(e: Any, n: int = 120) -> str:
    s = str(e)
    return s if len(s) <= n else s[: n - 3] + "..."
