"""The bounded grid search of the candidate fits: a few expensive evaluations, in the unit box."""

from __future__ import annotations

import numpy as np
import pytest

from impactsim.diagnosis.search import NEAR, grid_search


@pytest.mark.parametrize("m", [0.07, 0.33, 0.58, 0.96])
def test_grid_search_finds_the_minimum_of_a_smooth_objective(m: float) -> None:
    calls = []

    def f(x: np.ndarray) -> float:  # smooth, not a parabola, flat far from the minimum
        calls.append(float(x[0]))
        return float(1.0 - np.exp(-((x[0] - m) / 0.3) ** 2) + 0.2 * (x[0] - m) ** 4)

    x, v, n = grid_search(f, [0.2], 6)
    grid = calls[:5]
    assert n == len(calls) <= 6 and grid == pytest.approx([0, 0.25, 0.5, 0.75, 1.0])
    best_grid = grid[int(np.argmin([f(np.array([g])) for g in grid]))]
    assert abs(x[0] - m) < 0.25 and abs(x[0] - m) <= abs(best_grid - m) + 1e-12
    x, _, n = grid_search(f, [0.2], 12)
    assert abs(x[0] - m) < 0.03 and n <= 12


def test_grid_search_two_parameters_within_budget_and_pinned_start() -> None:
    seen = []

    def f(x: np.ndarray) -> float:
        seen.append(tuple(x))
        return float((x[0] - 0.7) ** 2 + 0.5 * (x[1] - 0.2) ** 2)

    x, v, n = grid_search(f, [0.1, 0.5], 8)
    assert n == len(seen) == 8 and abs(x[0] - 0.7) <= 0.125 and abs(x[1] - 0.2) < 0.2
    seen.clear()
    grid_search(f, [0.37, 0.5], 5, pinned=[True, False])
    assert seen[0][0] == pytest.approx(0.37) or any(p[0] == pytest.approx(0.37) for p in seen[:5])


def test_grid_search_follows_a_diagonal_valley() -> None:
    """Two parameters that trade one against the other: the minimum (0.62, 0.35) lies in a valley
    along (1, 1), 60x steeper across it. One-parameter steps from the grid's best point zigzag
    and end 0.18-0.2 away with 12 or 18 evaluations; the quadratic surrogate step of the plane
    lands on it."""
    def f(x: np.ndarray) -> float:
        a, b = x[0] - 0.62, x[1] - 0.35
        return float((a + b) ** 2 + 60 * (a - b) ** 2 + 0.5 * a ** 4)

    for budget in (12, 18):
        x, v, n = grid_search(f, [0.2, 0.5], budget)
        assert n <= budget and np.linalg.norm(x - [0.62, 0.35]) < 0.01 and v < 1e-3


def test_grid_search_refines_a_square_root_scale_in_the_value() -> None:
    """A magnitude on a square-root scale (value = u²) whose chi² is quadratic in the value, steep
    beyond the minimum (v* = 0.16, u* = 0.4): the grid's best is u = 0.5 between a worse and a
    much worse neighbour. A parabola in u puts the vertex near the grid point; in the value it
    lands on the minimum. The same budget without `power` ends further away."""
    def f(x: np.ndarray) -> float:
        return float(1.0 + 400.0 * (x[0] ** 2 - 0.16) ** 2)

    x2, v2, n2 = grid_search(f, [0.2], 7, power=[2.0])
    x1, v1, _ = grid_search(f, [0.2], 7)
    assert n2 <= 7 and abs(x2[0] - 0.4) < 0.01 and v2 < 1.01
    assert abs(x1[0] - 0.4) > 2 * abs(x2[0] - 0.4)


def test_golden_step_of_a_square_root_scale_goes_to_the_larger_side_in_the_value() -> None:
    """The fourth benchmark set's clearance: value = u², best grid point u = 0.25 between 0 and
    0.5, the parabola's vertex next to it (a cliff at u = 0.5), the minimum at u ~ 0.38 (value
    0.15, a third of the way into the upper side in the value). The golden step must go there,
    not down into [0, 0.0625]: even in u, that side is 1/3 of the upper one in the value."""
    seen = []

    def f(x: np.ndarray) -> float:
        v = x[0] ** 2
        seen.append(float(x[0]))
        # through that case's chi²/N at b = 0, 0.00625, 0.025 (in u² of its range): 2.82, 2.24,
        # 13.57; the vertex at u 0.22, within a tenth of the bracket of the best; and a valley
        return float(2.82 - 26.7 * v + 278.8 * v * v - (3.0 if 0.1 < v < 0.2 else 0.0))

    x, v, n = grid_search(f, [0.2], 6, power=[2.0])
    assert seen[:5] == pytest.approx([0, 0.25, 0.5, 0.75, 1.0])
    assert seen[5] ** 2 == pytest.approx(0.0625 + 0.382 * (0.25 - 0.0625), rel=1e-4)
    assert 0.1 < x[0] ** 2 < 0.2 and v < f(np.array([0.25]))


def test_grid_search_probes_a_held_coordinate_close_by() -> None:
    """A second, not gridded coordinate (a base parameter at the control's optimum 0.5) is probed
    NEAR either side, not a quarter range: a quarter range away the chi² is 100x worse."""
    seen = []

    def f(x: np.ndarray) -> float:
        seen.append(tuple(x))
        return float((x[0] - 0.3) ** 2 + 1000 * (x[1] - 0.5) ** 2)

    grid_search(f, [0.2, 0.5], 16, pinned=[False, True], grid_dims=1)
    held = {round(p[1], 6) for p in seen}
    assert {0.5 - NEAR, 0.5 + NEAR} <= held and max(abs(h - 0.5) for h in held) <= NEAR + 1e-9
    assert all(p[1] == 0.5 for p in seen[:5])  # the gridded coordinate first


def test_grid_search_refits_a_held_coordinate_while_the_gridded_ones_are_rugged() -> None:
    """The control's value of a re-fitted base parameter (0.35) has absorbed part of the effect:
    its optimum with the effect on is 0.45. The effect's own two parameters have a rugged chi²
    (ripples of 5 % of the range), which parabolic steps could refine for ever. With the held
    coordinate in the turn from the first round it is re-fitted within the budget."""
    def f(x: np.ndarray) -> float:
        ripple = 0.4 * np.sin(40 * x[0]) ** 2 + 0.4 * np.sin(37 * x[1]) ** 2
        return float(10 * (x[0] - 0.5) ** 2 + 5 * (x[1] - 0.3) ** 2 + ripple + 200 * (x[2] - 0.45) ** 2)

    x, v, n = grid_search(f, [0.6, 0.6, 0.35], 24, pinned=[False, False, True], grid_dims=2)
    assert n <= 24 and abs(x[2] - 0.45) < 0.03


def test_grid_search_steps_past_the_best_point_at_the_end_of_its_line() -> None:
    """A held coordinate started 0.25 below its optimum: its probes NEAR either side leave the
    best at the upper end of the line, with the vertex beyond it. Stepping outwards reaches the
    optimum; halving back towards the start would only creep."""
    def f(x: np.ndarray) -> float:
        return float((x[0] - 0.5) ** 2 + 4 * (x[1] - 0.55) ** 2)

    x, v, n = grid_search(f, [0.5, 0.3], 14, pinned=[True, True], grid_dims=1)
    assert n <= 14 and abs(x[1] - 0.55) < 0.02


def test_prefetched_grids_leave_the_search_unchanged() -> None:
    """`prefetch` only gets each grid's points first (a caller runs them in parallel): the
    points it is given are the ones then evaluated, and the search is the same without it."""
    def f(x: np.ndarray) -> float:
        return float((x[0] - 0.3) ** 2 + 2 * (x[1] - 0.7) ** 2 + 5 * (x[2] - 0.4) ** 2)

    def run(prefetch: bool) -> tuple[list[tuple[float, ...]], list[tuple[float, ...]], np.ndarray]:
        seen, fetched = [], []

        def g(x: np.ndarray) -> float:
            seen.append(tuple(np.round(x, 6)))
            return f(x)

        def pre(points: list[np.ndarray]) -> None:
            fetched.extend(tuple(np.round(p, 6)) for p in points)

        x, _, _ = grid_search(g, [0.5, 0.5, 0.45], 14, pinned=[False, False, True], grid_dims=2,
                              prefetch=pre if prefetch else None)
        return seen, fetched, x

    seen, fetched, x = run(True)
    seen0, _, x0 = run(False)
    assert seen == seen0 and np.array_equal(x, x0)
    assert len(fetched) == 8 and fetched == seen[:8]
