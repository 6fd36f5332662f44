"""Independent reference for the contact oscillator: the equations written out in Python,
integrated with scipy's DOP853 at rtol 1e-12, contact switches located as events."""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
from scipy.integrate import solve_ivp

DEFAULTS = {"J1": 2e-4, "J2": 1e-4, "J3": 3e-4, "k": 50.0, "d12": 1e-3, "kc": 1e5,
            "zeta_c": 0.2, "k3": 20.0, "d3": 1e-2, "gap": 0.01, "tau_in": 0.5}
NAMES = ["phi1", "w1", "phi2", "w2", "phi3", "w3", "contact.tau", "J3.phi", "J3.w"]


def _rhs(p: Mapping[str, float], on: bool):
    jeff = p["J2"] * p["J3"] / (p["J2"] + p["J3"])
    dc = 2 * p["zeta_c"] * math.sqrt(p["kc"] * jeff)

    def tau_c(x: np.ndarray) -> float:
        d = x[2] - x[4] - p["gap"]
        return p["kc"] * d + dc * (x[3] - x[5]) if on else 0.0

    def f(_t: float, x: np.ndarray) -> np.ndarray:
        ts = p["k"] * (x[0] - x[2]) + p["d12"] * (x[1] - x[3])
        tc = tau_c(x)
        return np.array([x[1], (p["tau_in"] - ts) / p["J1"], x[3], (ts - tc) / p["J2"], x[5],
                         (tc - p["k3"] * x[4] - p["d3"] * x[5]) / p["J3"]])

    return f, tau_c


def reference(times: np.ndarray, params: Mapping[str, float] | None = None) -> dict[str, np.ndarray]:
    """States and outputs at `times` (which must not straddle ambiguities at switch instants)."""
    p = {**DEFAULTS, **(params or {})}
    x = np.zeros(6)
    t, t_end = 0.0, float(times[-1])
    on = x[2] - x[4] - p["gap"] > 0
    out = np.full((len(times), 9), np.nan)
    while t < t_end:
        f, tau_c = _rhs(p, on)

        def switch(_t: float, y: np.ndarray) -> float:
            return y[2] - y[4] - p["gap"]

        switch.terminal = True  # type: ignore[attr-defined]
        switch.direction = -1.0 if on else 1.0  # type: ignore[attr-defined]
        # max_step: a free-flight dip between two contacts must not fit into one step, or the
        # endpoint sign test would not see the crossings
        sol = solve_ivp(f, (t, t_end), x, method="DOP853", rtol=1e-12, atol=1e-15,
                        events=switch, dense_output=True, max_step=1e-5)
        t_stop = float(sol.t[-1])
        if t_stop <= t:
            raise RuntimeError(f"reference made no progress at t={t} (contact chattering)")
        mask = (times >= t) & (times <= t_stop)
        for i in np.nonzero(mask)[0]:
            xi = sol.sol(times[i])
            out[i, :6] = xi
            out[i, 6:] = [tau_c(xi), xi[4], xi[5]]
        x = sol.y[:, -1]
        if sol.status == 1:  # switch
            on = not on
        t = t_stop
    return {name: out[:, i] for i, name in enumerate(NAMES)}


def max_rel_error(result: np.ndarray, ref: Mapping[str, np.ndarray], names=NAMES) -> dict[str, float]:
    """max|result - ref| / max|ref| per variable, on the rows where the result's time is unique."""
    times = result["time"]
    unique = np.ones(len(times), dtype=bool)
    same = np.nonzero(np.diff(times) == 0)[0]
    unique[same] = False
    unique[same + 1] = False
    err = {}
    for name in names:
        r = ref[name][unique]
        err[name] = float(np.max(np.abs(result[name][unique] - r)) / np.max(np.abs(r)))
    return err
