"""System specs and exact solutions shared by the master tests."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.linalg import expm

from impactsim.master import Connection, Result, Settings, SystemSpec

# two-mass oscillator (MassA defaults): J1, k1, c, d | J2, k2 (MassB defaults)
J1, K1, C, D, J2, K2 = 1.0, 100.0, 400.0, 2.0, 0.5, 50.0
PHI0 = 0.1


def two_mass(fmus: dict[str, Path], algorithm: str, fmi: int = 2, stop_time: float = 1.0,
             b: str = "MassB", **settings: object) -> SystemSpec:
    kinds = settings.pop("kinds", {})
    # the default h_max is sized for impacts; this oscillator's dynamics are smooth
    settings.setdefault("h_max", 0.1)
    return SystemSpec(
        fmus={"a": fmus[f"MassA{fmi}"], "b": fmus[f"{b}{fmi}"]}, kinds=kinds,
        connections=[Connection.of("a.port_tau", "b.tau"), Connection.of("b.phi", "a.port_phi"),
                     Connection.of("b.w", "a.port_w")],
        algorithm=algorithm, stop_time=stop_time, settings=Settings(**settings),
        outputs=["a.phi", "b.phi", "a.port_tau"])


def exact_two_mass(t: np.ndarray) -> np.ndarray:
    """Exact solution [phi1, w1, phi2, w2](t) of the linear two-mass oscillator."""
    a = np.array([[0, 1, 0, 0],
                  [-(K1 + C) / J1, -D / J1, C / J1, D / J1],
                  [0, 0, 0, 1],
                  [C / J2, D / J2, -(C + K2) / J2, -D / J2]])
    x0 = np.array([PHI0, 0, 0, 0])
    # expm per point is slow on long grids: use one expm per distinct step of the grid
    t = np.asarray(t, dtype=float)
    out = np.empty((t.size, 4))
    x, tp, cache = x0.copy(), 0.0, {}
    for k, ti in enumerate(t):
        dt = ti - tp
        key = round(dt, 15)
        if key not in cache:
            cache[key] = expm(a * dt)
        x = cache[key] @ x
        out[k], tp = x, ti
    return out


def error_vs_exact(res: Result) -> float:
    x = exact_two_mass(res.time)
    return float(max(np.max(np.abs(res["a.phi"] - x[:, 0])),
                     np.max(np.abs(res["b.phi"] - x[:, 2]))))


def hammer_socket(fmus: dict[str, Path], algorithm: str, stop_time: float = 0.1,
                  **settings: object) -> SystemSpec:
    return SystemSpec(
        fmus={"h": fmus["Hammer2"], "s": fmus["Socket2"]},
        connections=HAMMER_CONNECTIONS, algorithm=algorithm, stop_time=stop_time,
        settings=Settings(**settings), outputs=["h.socket_tau", "s.measured_torque"])


HAMMER_CONNECTIONS = [Connection.of("h.socket_tau", "s.drive_tau"),
                      Connection.of("s.drive_phi", "h.socket_phi"),
                      Connection.of("s.drive_w", "h.socket_w")]
