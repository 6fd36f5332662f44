"""A bounded search for a handful of expensive evaluations (one evaluation = simulating every
fitting bundle), in the unit box of the parameter ranges.

A local simplex started near the default wastes such a budget: its first steps (+-0.4 of a
range) jump to one side, and a minimiser at the far side gets clipped at the edge. Instead:

1. a grid of 5 points over the range of the first ("magnitude") parameter, the others at their
   start values (a `pinned` start value replaces the grid point nearest to it, so the start, e.g.
   the base value, is always among the points);
2. 3 points on the second parameter, the first at its best grid value;
3. with two parameters gridded and budget left: one probe off both lines (a quarter range from
   the best towards the lower side of each line), then a step to the minimum of a quadratic
   fitted to the best points of the plane (`_Search.surrogate`). Effects with two parameters
   trade one against the other (a thread friction rising by less, but reaching its level at a
   lower preload): their minimum lies in a diagonal valley, along which one-parameter steps
   only zigzag (a TFP fit stalled at chi²/N 0.70 that way and reaches 0.47 with it, 0.46 at the
   truth; from other start values it still stalls: the valley is curved);
4. with budget left: parabolic refinements, one parameter at a time, all of them in turn (the
   vertex of the parabola through the best point and its neighbours on that line, kept inside
   their bracket; past the best point if it is the line's end); a parameter without points on
   the line first gets two probes a quarter range either side (or as far as the nearest value
   tried elsewhere; `NEAR` for one that was not gridded);
   with two gridded parameters each round starts with a surrogate step.
   The not-gridded ones (base parameters re-fitted at the control's values) take their turn
   from the first round, not after the gridded ones have converged: fitted without the
   effect, the control's values have absorbed some of it (the second set's anvil case: its
   bolt-head inertia 0.68 of the truth), and in a chi² as rugged as these the gridded
   parameters took every evaluation left creeping by 1-4 % of their range (holdout reduction
   0.48; refined in turn 0.62).

Parabola and quadratic are fitted in the parameter's own value, not in the unit box: a
magnitude searched on a square-root scale (`power` 2: value ~ u²) has a chi² about quadratic in
its value (a small effect adds linearly to the features), i.e. quartic in u, and a parabola in u
put its vertex at the grid point between two equal neighbours. On the own TFP case the grid
(rise 0, 0.094, 0.375 at chi²/N 5.6, 1.6, 5.5) has its vertex at 0.094 in u, 0.19 in value
(truth 0.22), and the fit went from chi²/N 1.53 to 0.44 in the same 18 evaluations.

With fewer evaluations the grids shrink (at least 2 points on the first parameter).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

Objective = Callable[[np.ndarray], float]
TOL = 0.02  # a bracket this narrow (of the unit range) is converged
# first probes of a coordinate held at an optimum of its own (a re-fitted base parameter at the
# control's value): a quarter range, in log scale a factor 2.4 in the bolt-head inertia, raised a
# TFP fit's chi²/N from 0.44 to 28-105 with three of its 18 evaluations
NEAR = 0.05
GOLDEN = 1.618  # outward step past the best point at the end of its line, x the last spacing


def _grid(n: int, start: float, pinned: bool) -> np.ndarray:
    g = np.linspace(0.0, 1.0, n) if n > 1 else np.array([start])
    if pinned and n > 1:
        g[int(np.argmin(np.abs(g - start)))] = start
    return np.unique(np.clip(g, 0.0, 1.0))


class _Search:
    def __init__(self, f: Objective, x0: np.ndarray, budget: int, power: np.ndarray | None = None) -> None:
        self.f, self.budget = f, budget
        self.power = np.ones(np.size(x0)) if power is None else np.asarray(power, dtype=float)
        self.best = np.clip(np.asarray(x0, dtype=float), 0, 1)
        self.seen: dict[tuple[float, ...], float] = {}

    def left(self) -> int:
        return self.budget - len(self.seen)

    def eval(self, x: np.ndarray) -> float:
        key = tuple(np.round(np.clip(x, 0, 1), 6))
        if key not in self.seen:
            if self.left() <= 0:
                return np.inf
            self.seen[key] = float(self.f(np.array(key)))
            bk = tuple(np.round(self.best, 6))
            if bk not in self.seen or self.seen[key] < self.seen[bk]:
                self.best = np.array(key)
        return self.seen[key]

    def line(self, d: int) -> tuple[np.ndarray, np.ndarray]:
        """Evaluated points differing from the best only in coordinate d, sorted."""
        b = np.round(self.best, 6)
        pts = [(k[d], v) for k, v in self.seen.items()
               if all(k[i] == b[i] for i in range(b.size) if i != d) and np.isfinite(v)]
        pts.sort()
        return np.array([p[0] for p in pts]), np.array([p[1] for p in pts])

    def off_axis(self, dims: tuple[int, int]) -> None:
        """One point off both lines through the best: a quarter range towards the lower side of
        each line (the side of its better neighbour), so that a quadratic fit sees the cross term."""
        x = self.best.copy()
        for d in dims:
            u, v = self.line(d)
            j = int(np.argmin(np.abs(u - x[d]))) if u.size else 0
            nb = [k for k in (j - 1, j + 1) if 0 <= k < u.size]
            side = np.sign(u[min(nb, key=lambda k: v[k])] - u[j]) if nb else (1.0 if x[d] < 0.5 else -1.0)
            x[d] = np.clip(x[d] + 0.25 * (side or 1.0), 0, 1)
        self.eval(x)

    def surrogate(self, dims: tuple[int, int]) -> bool:
        """One step to the minimum of a quadratic in `dims` fitted to the (up to 8) best points
        that agree with the best in the other coordinates, at most 0.3 of the range long; False
        if the fit is not identifiable or not convex, or proposes a point already seen."""
        b = np.round(self.best, 6)
        same = [i for i in range(b.size) if i not in dims]
        pts = sorted(((k, v) for k, v in self.seen.items()
                      if np.isfinite(v) and all(k[i] == b[i] for i in same)), key=lambda kv: kv[1])[:8]
        if len(pts) < 6:
            return False
        pw = self.power[list(dims)]
        tb = b[list(dims)] ** pw
        du = np.array([[k[d] for d in dims] for k, _ in pts]) ** pw - tb
        y = np.array([v for _, v in pts])
        a = np.column_stack([np.ones(len(pts)), du[:, 0], du[:, 1], du[:, 0] ** 2, du[:, 1] ** 2,
                             du[:, 0] * du[:, 1]])
        if np.linalg.matrix_rank(a) < 6:
            return False
        c = np.linalg.lstsq(a, y, rcond=None)[0]
        hess = np.array([[2 * c[3], c[5]], [c[5], 2 * c[4]]])
        if np.any(np.linalg.eigvalsh(hess) <= 0):
            return False
        t_new = np.clip(tb - np.linalg.solve(hess, c[1:3]), 0, 1)
        step = t_new ** (1 / pw) - b[list(dims)]
        if np.linalg.norm(step) > 0.3:
            step *= 0.3 / np.linalg.norm(step)
        x = self.best.copy()
        x[list(dims)] = np.clip(b[list(dims)] + step, 0, 1)
        near = min(np.linalg.norm(np.array(k)[list(dims)] - x[list(dims)]) for k in self.seen)
        if tuple(np.round(x, 6)) in self.seen or near < 1e-3:
            return False
        self.eval(x)
        return True

    def refine(self, d: int, probe: float = 0.25) -> bool:
        """One parabolic step on coordinate d (first probes `probe` either side if the line has
        fewer than 3 points); False if it proposes nothing new."""
        u, v = self.line(d)
        if u.size < 3:
            # no further than the nearest value this coordinate was tried at anywhere: after a
            # surrogate step the best lies between earlier points, and a quarter range either
            # side of it probes where the grid already showed a high chi²
            tried = [abs(k[d] - self.best[d]) for k in self.seen if abs(k[d] - self.best[d]) > 1e-6]
            probe = min(probe, max(NEAR, min(tried))) if tried else probe
            for step in (-probe, probe):
                x = self.best.copy()
                x[d] = np.clip(x[d] + step, 0, 1)
                self.eval(x)
            u, v = self.line(d)
            if u.size < 3:
                return False
        j = int(np.argmin(v))
        i = int(np.clip(j, 1, u.size - 2))
        (a, b, c), (fa, fb, fc) = u[i - 1:i + 2], v[i - 1:i + 2]
        pw = self.power[d]
        ta, tb, tc = a ** pw, b ** pw, c ** pw  # the parabola in the parameter's value
        curv = ((fc - fb) / (tc - tb) - (fb - fa) / (tb - ta)) / (tc - ta)
        x_new = np.nan
        if curv > 0:
            t_new = tb - 0.5 * ((tb - ta) ** 2 * (fb - fc) - (tb - tc) ** 2 * (fb - fa)) / (
                (tb - ta) * (fb - fc) - (tb - tc) * (fb - fa))
            x_new = t_new ** (1 / pw) if t_new >= 0 else np.nan
        end = j in (0, u.size - 1) and 0.0 < u[j] < 1.0
        if end and not (np.isfinite(x_new) and a <= x_new <= c):
            # the best at the end of its line, inside the box: the minimum lies beyond it. Step
            # outwards (the last spacing x golden ratio, or to the vertex if nearer); halving back
            # inwards only creeps towards where the line started (test_search.py)
            step = GOLDEN * (u[j] - (u[1] if j == 0 else u[-2]))
            if np.isfinite(x_new) and 0 < (x_new - u[j]) / step < 1:
                step = x_new - u[j]
            x_new = float(np.clip(u[j] + step, 0.0, 1.0))
        elif not (np.isfinite(x_new) and a <= x_new <= c):
            # not convex or vertex outside: halve the step from the best towards its better neighbour
            nb = [k for k in (j - 1, j + 1) if 0 <= k < u.size]
            x_new = 0.5 * (u[j] + u[min(nb, key=lambda k: v[k])])
        if abs(x_new - b) < 0.1 * (c - a) and c - a > TOL:
            # a vertex next to the best point of a lopsided bracket only creeps (a sharply
            # curved objective): a golden-section step into the larger side instead, in the
            # value, as the parabola. In u, the square-root grid's [0, 0.25, 0.5] is even and
            # the tie went down, into the side 1/3 as large in the value: the fourth benchmark
            # set's clearance fit stepped from b = 0.00625 to 0.0024 (chi²/N 2.24 -> 9.46),
            # where 0.0134 has 1.41 (truth 0.0150)
            t_new = tb + 0.382 * (tc - tb) if tc - tb > tb - ta else tb - 0.382 * (tb - ta)
            x_new = t_new ** (1 / pw)
        if np.min(np.abs(u - x_new)) < 1e-4 or c - a <= TOL:
            return False
        x = self.best.copy()
        x[d] = x_new
        self.eval(x)
        return True


def grid_search(f: Objective, x0: Sequence[float], budget: int,
                pinned: Sequence[bool] | None = None, grid_dims: int = 2,
                power: Sequence[float] | None = None,
                prefetch: Callable[[list[np.ndarray]], None] | None = None) -> tuple[np.ndarray, float, int]:
    """Minimise `f` over the unit box with at most `budget` evaluations (module docstring).
    Coordinates from `grid_dims` on (e.g. base parameters held at a control's values) are only
    refined with the budget left. `power`: per coordinate, the parameter's value goes as u**power
    (2 for a magnitude on a square-root scale; default 1). `prefetch(points)`: called with each
    grid's points before they are evaluated one by one, so that a caller whose `f` caches can
    run them in parallel; the search is the same with or without it. Returns (best point, its
    value, evaluations)."""
    x0 = np.clip(np.asarray(x0, dtype=float), 0, 1)
    pinned = list(pinned) if pinned is not None else [False] * x0.size
    s = _Search(f, x0, budget, None if power is None else np.asarray(power, dtype=float))
    if x0.size == 0:
        s.eval(x0)
    else:
        n_grid = min(x0.size, grid_dims)
        n_main = 5 if n_grid == 1 else min(5, max(3, budget - 3))

        def along(d: int, values: Sequence[float]) -> None:
            """A grid over coordinate d from the best point (the best can only move along it, so
            all its points are known before the first is evaluated: `prefetch` gets them)."""
            grid = [s.best.copy() for _ in values]
            for x, u in zip(grid, values):
                x[d] = u
            if prefetch:
                prefetch(grid)
            for x in grid:
                s.eval(x)

        along(0, _grid(max(2, min(n_main, budget)), x0[0], pinned[0]))
        if n_grid > 1 and s.left() > 0:
            n_sec = min(3, s.left())
            g = _grid(n_sec + 1, x0[1], True)  # the start is already evaluated (at the best first)
            along(1, [v for v in g if v != x0[1]][:n_sec])
        plane = (0, 1) if n_grid > 1 else None
        if plane and s.left() > 1:
            s.off_axis(plane)
        # then all coordinates in turn (module docstring, 4.); the not-gridded ones start at an
        # optimum of their own (the control's) and are probed close by
        stalled, k = 0, 0
        while s.left() > 0 and stalled < x0.size:
            d = k % x0.size
            if plane and d == 0 and s.surrogate(plane):
                stalled = 0
                continue
            stalled = 0 if s.refine(d, 0.25 if d < n_grid else NEAR) else stalled + 1
            k += 1
    bk = tuple(np.round(s.best, 6))
    return s.best, s.seen.get(bk, np.inf), len(s.seen)
