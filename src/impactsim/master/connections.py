"""Static wiring of a coupled system: which output feeds which input (as index arrays), the order
in which outputs can be made consistent at a communication point (direct feedthrough), and the
default Gauss-Seidel order."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from .errors import CoSimulationError
from .fmu_slave import Slave
from .spec import Connection


@dataclass
class Link:
    """All connections into one instance: u[dst_idx] = y[src][src_idx]."""

    src: str
    src_idx: np.ndarray
    dst_idx: np.ndarray


@dataclass
class Wiring:
    names: list[str]
    links: dict[str, list[Link]]  # by destination instance
    resolve_order: list[str]  # evaluation order that makes feedthrough outputs consistent
    gs_order: list[str]
    feeds_through: dict[str, bool] = field(default_factory=dict)

    def sources(self, dst: str) -> set[str]:
        return {lk.src for lk in self.links[dst]}


def _input_start(slave: Slave, var: str) -> float:
    v = getattr(slave, "variables", {}).get(var)
    try:
        return float(v.start) if v is not None and v.start is not None else 0.0
    except (TypeError, ValueError):
        return 0.0


def input_starts(slave: Slave) -> np.ndarray:
    """Start values of the inputs: unconnected inputs keep them for the whole run."""
    return np.array([_input_start(slave, n) for n in slave.inputs], dtype=float)


def _toposort(names: Sequence[str], deps: Mapping[str, set[str]]) -> list[str]:
    """Order `names` so every instance comes after the ones in deps[name]; keeps the given order
    where free. A cycle is an algebraic loop through direct feedthrough."""
    done: list[str] = []
    state: dict[str, int] = {}

    def visit(n: str, path: list[str]) -> None:
        if state.get(n) == 2:
            return
        if state.get(n) == 1:
            loop = " -> ".join([*path[path.index(n):], n])
            raise CoSimulationError(None, None, f"algebraic loop through direct feedthrough: "
                                    f"{loop}; break it with a state (e.g. an inertia) in one FMU")
        state[n] = 1
        for d in sorted(deps.get(n, ()), key=list(names).index):
            visit(d, [*path, n])
        state[n] = 2
        done.append(n)

    for n in names:
        visit(n, [])
    return done


def build_wiring(slaves: Mapping[str, Slave], connections: Sequence[Connection],
                 gs_order: Sequence[str] | None = None) -> Wiring:
    names = list(slaves)
    per_dst: dict[str, dict[str, tuple[list[int], list[int]]]] = {n: {} for n in names}
    for c in connections:
        src, dst = slaves[c.src_fmu], slaves[c.dst_fmu]
        if c.src_var not in src.outputs:
            raise CoSimulationError(c.src_fmu, None, f"connection {c.src} -> {c.dst}: "
                                    f"{c.src_var!r} is not an output (outputs: {src.outputs})")
        if c.dst_var not in dst.inputs:
            raise CoSimulationError(c.dst_fmu, None, f"connection {c.src} -> {c.dst}: "
                                    f"{c.dst_var!r} is not an input (inputs: {dst.inputs})")
        si, di = per_dst[c.dst_fmu].setdefault(c.src_fmu, ([], []))
        si.append(src.outputs.index(c.src_var))
        di.append(dst.inputs.index(c.dst_var))
    links = {d: [Link(s, np.array(si, dtype=int), np.array(di, dtype=int))
                 for s, (si, di) in by_src.items()] for d, by_src in per_dst.items()}
    # dst needs src's outputs first if a CONNECTED output of dst depends directly on an input
    # from src (an output nobody reads, e.g. a joint's measured torque = drive torque, makes no
    # loop; it is re-read once the inputs are final, see Coupler.resolve)
    used = {(c.src_fmu, c.src_var) for c in connections}
    deps: dict[str, set[str]] = {n: set() for n in names}
    feeds: dict[str, bool] = {}
    feeds_used: dict[str, bool] = {}
    for d in names:
        ft = slaves[d].feedthrough
        feeds[d] = any(ft.values())
        direct = set().union(*[v for o, v in ft.items() if (d, o) in used])
        feeds_used[d] = bool(direct)
        for lk in links[d]:
            if any(slaves[d].inputs[i] in direct for i in lk.dst_idx):
                deps[d].add(lk.src)
    order = _toposort(names, deps)
    if gs_order is None:
        # slaves whose exchanged outputs depend only on their states first: the later ones
        # then get exact end-of-step values to interpolate their inputs with
        gs = sorted(names, key=lambda n: (feeds_used[n], names.index(n)))
    else:
        if sorted(gs_order) != sorted(names):
            raise CoSimulationError(None, None, f"Gauss-Seidel order {list(gs_order)} must list "
                                    f"every instance once: {names}")
        gs = list(gs_order)
    return Wiring(names, links, order, gs, feeds)
