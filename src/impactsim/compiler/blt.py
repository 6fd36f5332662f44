"""Bipartite matching and BLT ordering (Tarjan's strongly connected components).

After index reduction the system is square in its unknowns. A maximum matching assigns each
equation the unknown it is solved for; Tarjan's algorithm on the resulting dependency graph
yields the blocks (algebraic loops) in the order they can be solved.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import maximum_bipartite_matching

from .errors import ModelError


def match(incidence: list[list[int]], n_unknowns: int) -> list[int]:
    """Return var_of_eq: for each equation the index of the unknown it is matched to."""
    rows = [i for i, inc in enumerate(incidence) for _ in inc]
    cols = [j for inc in incidence for j in inc]
    graph = csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(len(incidence), n_unknowns))
    return [int(j) for j in maximum_bipartite_matching(graph, perm_type="column")]


def check_matching(var_of_eq: list[int], eq_text: list[str], names: list[str]) -> None:
    unmatched_eqs = [eq_text[i] for i, j in enumerate(var_of_eq) if j < 0]
    matched = {j for j in var_of_eq if j >= 0}
    unmatched_vars = [n for j, n in enumerate(names) if j not in matched]
    if unmatched_eqs or unmatched_vars:
        lines = [f"  equation: {e}" for e in unmatched_eqs] + [f"  unknown: {n}"
                                                               for n in unmatched_vars]
        raise ModelError("the model is structurally singular or unbalanced: "
                         f"{len(var_of_eq)} equations, {len(names)} unknowns; not matched:\n"
                         + "\n".join(lines))


def tarjan(successors: list[list[int]]) -> list[list[int]]:
    """Strongly connected components, each listed after every component it depends on.

    `successors[i]` are the nodes that node i depends on. Iterative, so deep chains of
    connector equations cannot overflow Python's recursion limit.
    """
    n = len(successors)
    index = [-1] * n
    low = [0] * n
    on_stack = [False] * n
    stack: list[int] = []
    out: list[list[int]] = []
    counter = 0
    for root in range(n):
        if index[root] >= 0:
            continue
        work = [(root, 0)]
        while work:
            v, k = work.pop()
            if k == 0:
                index[v] = low[v] = counter
                counter += 1
                stack.append(v)
                on_stack[v] = True
            recurse = False
            succ = successors[v]
            while k < len(succ):
                w = succ[k]
                k += 1
                if index[w] < 0:
                    work.append((v, k))
                    work.append((w, 0))
                    recurse = True
                    break
                if on_stack[w]:
                    low[v] = min(low[v], index[w])
            if recurse:
                continue
            if low[v] == index[v]:
                comp = []
                while True:
                    w = stack.pop()
                    on_stack[w] = False
                    comp.append(w)
                    if w == v:
                        break
                out.append(sorted(comp))
            if work:
                parent = work[-1][0]
                low[parent] = min(low[parent], low[v])
    return out


def blt(incidence: list[list[int]], var_of_eq: list[int]) -> list[list[int]]:
    """Blocks of equation indices in solving order."""
    eq_of_var = {j: i for i, j in enumerate(var_of_eq)}
    successors = [sorted({eq_of_var[j] for j in inc if j in eq_of_var and eq_of_var[j] != i})
                  for i, inc in enumerate(incidence)]
    return tarjan(successors)
