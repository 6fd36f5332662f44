"""Translate pymoca AST expressions into CasADi SX, with events made explicit.

Every relation inside the condition of an if-expression (outside `noEvent`/`smooth`) becomes an
event indicator `z` and a mode symbol `m`: the if-expression then reads `m`, which the runtime
keeps constant between events, so the right-hand side the integrator sees is smooth and a
switching point is located as a root of `z` instead of being stepped over.

A relation inside a branch that a parameter condition selects (`if socket_backlash then ...`)
carries that condition as its guard: while the branch cannot be taken, its indicator is held at
a constant and raises no event (a switched-off effect costs the integrator nothing).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
from pymoca import ast

from .errors import CompilerError


@dataclass
class Relation:
    """One event-generating relation: mode = z > 0 (kind 0) or z >= 0 (kind 1). `guard` (a
    parameter expression, None = always) is true where the relation's mode can matter."""

    z: ca.SX
    kind: int
    mode: ca.SX
    text: str
    guard: ca.SX | None = None


@dataclass
class Relations:
    """Registry of event-generating relations; identical relations share one mode."""

    items: list[Relation] = field(default_factory=list)
    _index: dict[tuple[str, int], int] = field(default_factory=dict)

    def mode_for(self, z: ca.SX, kind: int, text: str, guard: ca.SX | None = None) -> ca.SX:
        key = (str(z), kind)
        if key not in self._index:
            self._index[key] = len(self.items)
            mode = ca.SX.sym(f"$m{len(self.items)}")
            self.items.append(Relation(z=z, kind=kind, mode=mode, text=text, guard=guard))
            return mode
        r = self.items[self._index[key]]
        # used in several places: active where any of them is
        r.guard = None if r.guard is None or guard is None else ca.logic_or(r.guard, guard)
        return r.mode

    @property
    def modes(self) -> list[ca.SX]:
        return [r.mode for r in self.items]


_UNARY = {
    "sin": ca.sin, "cos": ca.cos, "tan": ca.tan, "asin": ca.asin, "acos": ca.acos,
    "atan": ca.atan, "sinh": ca.sinh, "cosh": ca.cosh, "tanh": ca.tanh, "exp": ca.exp,
    "log": ca.log, "log10": ca.log10, "sqrt": ca.sqrt, "abs": ca.fabs, "sign": ca.sign,
    "floor": ca.floor, "ceil": ca.ceil, "integer": ca.floor,
}


def _div(a: ca.SX, b: ca.SX) -> ca.SX:
    q = a / b
    return ca.if_else(q >= 0, ca.floor(q), ca.ceil(q))


_BINARY: dict[str, Callable[[ca.SX, ca.SX], ca.SX]] = {
    "atan2": ca.atan2,
    "min": ca.fmin,
    "max": ca.fmax,
    "mod": lambda a, b: a - ca.floor(a / b) * b,
    "rem": lambda a, b: a - _div(a, b) * b,
    "div": _div,
}

_RELATIONS = {">": (0, 1), ">=": (1, 1), "<": (0, -1), "<=": (1, -1)}


class Translator:
    """Turns AST nodes into SX given a name -> symbol map.

    `der(name)` returns the derivative symbol of a variable (created on demand by `der_symbol`);
    `der(expr)` is expanded by the chain rule over the variables of `expr`.
    `is_continuous(expr)` tells whether an expression can change between events (depends on
    time or a variable); relations on parameters only need no event.
    """

    def __init__(
        self,
        symbols: dict[str, ca.SX],
        der_symbol: Callable[[str], ca.SX],
        chain_rule: Callable[[ca.SX], ca.SX],
        time: ca.SX,
        relations: Relations,
        is_continuous: Callable[[ca.SX], bool],
        context: str,
    ) -> None:
        self.symbols = symbols
        self.der_symbol = der_symbol
        self.chain_rule = chain_rule
        self.time = time
        self.relations = relations
        self.is_continuous = is_continuous
        self.context = context
        self.guard: ca.SX | None = None  # parameter condition of the branch being translated

    def __call__(self, node: Any, events: bool = True, in_condition: bool = False) -> ca.SX:
        if isinstance(node, ast.Primary):
            v = node.value
            if isinstance(v, bool):
                return ca.SX(1.0 if v else 0.0)
            if isinstance(v, (int, float)):
                return ca.SX(float(v))
            raise CompilerError(f"{self.context}: unsupported literal {v!r}")
        if isinstance(node, ast.ComponentRef):
            return self._ref(node)
        if isinstance(node, ast.IfExpression):
            return self._if(node, events)
        if isinstance(node, ast.Expression):
            return self._expr(node, events, in_condition)
        if isinstance(node, (int, float)):
            return ca.SX(float(node))
        raise CompilerError(f"{self.context}: unsupported expression {type(node).__name__}")

    def _ref(self, node: ast.ComponentRef) -> ca.SX:
        name = _ref_name(node)
        if name == "time":
            return self.time
        if name in ("true", "false"):
            return ca.SX(1.0 if name == "true" else 0.0)
        if name not in self.symbols:
            raise CompilerError(f"{self.context}: unknown name '{name}'")
        return self.symbols[name]

    def _if(self, node: ast.IfExpression, events: bool) -> ca.SX:
        conds = node.conditions
        fixed = [self._parametric(c) for c in conds]
        result = self._guarded(_branch_guard(fixed, len(conds)), node.expressions[-1], events)
        for i in reversed(range(len(conds))):
            c = self._guarded(_branch_guard(fixed, i, own=False), conds[i], events, True)
            e = self._guarded(_branch_guard(fixed, i), node.expressions[i], events)
            result = ca.if_else(c, e, result)
        return result

    def _parametric(self, cond: Any) -> ca.SX | None:
        """The condition when it depends on parameters only (it selects a branch for the whole
        run), else None. Translated without events, so no relation is registered twice."""
        c = self(cond, events=False, in_condition=True)
        return None if self.is_continuous(c) else c

    def _guarded(self, guard: ca.SX | None, node: Any, events: bool,
                 in_condition: bool = False) -> ca.SX:
        outer = self.guard
        self.guard = _and(outer, guard)
        try:
            return self(node, events, in_condition)
        finally:
            self.guard = outer

    def _expr(self, node: ast.Expression, events: bool, in_condition: bool) -> ca.SX:
        op = node.operator
        if isinstance(op, ast.ComponentRef):
            return self._call(_ref_name(op), node.operands, events, in_condition)
        args = node.operands
        if op == "der":
            return self._der(args[0])
        if op in _RELATIONS:
            return self._relation(op, args, events and in_condition)
        if op in ("and", "or"):
            a, b = (self(x, events, in_condition) for x in args)
            return ca.logic_and(a, b) if op == "and" else ca.logic_or(a, b)
        if op == "not":
            return ca.logic_not(self(args[0], events, in_condition))
        if op in ("==", "<>"):
            a, b = (self(x, events) for x in args)
            return a == b if op == "==" else a != b
        vals = [self(x, events) for x in args]
        if op in ("-", ".-") and len(vals) == 1:
            return -vals[0]
        if op in ("+", ".+") and len(vals) == 1:
            return vals[0]
        binary = {"+": ca.plus, "-": ca.minus, "*": ca.times, "/": ca.rdivide, "^": ca.power}
        key = op.lstrip(".") if isinstance(op, str) else op
        if key in binary and len(vals) == 2:
            return binary[key](vals[0], vals[1])
        raise CompilerError(f"{self.context}: unsupported operator {op!r}")

    def _relation(self, op: str, args: list[Any], make_event: bool) -> ca.SX:
        a, b = (self(x, events=make_event) for x in args)
        diff = a - b
        if not make_event or not self.is_continuous(diff):
            return {">": a > b, ">=": a >= b, "<": a < b, "<=": a <= b}[op]
        kind, sign = _RELATIONS[op]
        z = diff if sign > 0 else -diff
        return self.relations.mode_for(z, kind, f"{self.context}: {op}", self.guard)

    def _call(self, name: str, args: list[Any], events: bool, in_condition: bool) -> ca.SX:
        if name in ("noEvent", "smooth"):
            return self(args[-1], events=False, in_condition=in_condition)
        if name == "homotopy":
            return self(args[0], events)
        if name == "der":
            return self._der(args[0])
        vals = [self(x, events) for x in args]
        if name in _UNARY and len(vals) == 1:
            return _UNARY[name](vals[0])
        if name in _BINARY and len(vals) == 2:
            return _BINARY[name](vals[0], vals[1])
        if name == "semiLinear" and len(vals) == 3:
            x, pos, neg = vals
            return ca.if_else(x >= 0, pos * x, neg * x)
        raise CompilerError(f"{self.context}: unsupported function {name}() with {len(vals)} args")

    def _der(self, arg: Any) -> ca.SX:
        if isinstance(arg, ast.ComponentRef):
            name = _ref_name(arg)
            if name == "time":
                return ca.SX(1.0)
            sym = self._ref(arg)
            if not self.is_continuous(sym):
                return ca.SX(0.0)
            return self.der_symbol(name)
        return self.chain_rule(self(arg, events=False))


def _and(a: ca.SX | None, b: ca.SX | None) -> ca.SX | None:
    if a is None or b is None:
        return b if a is None else a
    return ca.logic_and(a, b)


def _branch_guard(fixed: list[ca.SX | None], i: int, own: bool = True) -> ca.SX | None:
    """A necessary condition (parameters only) for branch i of an if-expression to be taken:
    every earlier parameter condition false and, with `own`, its own true (i = len: the else
    branch). Conditions that vary in time say nothing. None: no such condition."""
    guard = None
    for c in fixed[:i]:
        if c is not None:
            guard = _and(guard, ca.logic_not(c))
    if own and i < len(fixed) and fixed[i] is not None:
        guard = _and(guard, fixed[i])
    return guard


def _ref_name(node: ast.ComponentRef) -> str:
    name = node.name
    child = node.child
    while child:
        name += "." + child[0].name
        child = child[0].child
    return name
