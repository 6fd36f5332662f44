"""An analytic stand-in for the FMU engine (fast, exactly known): a rigid hammer of speed w hits
a linear contact of stiffness k into an impedance Z, peak = Z·w·(1 − exp(−k/(Z·ω))) is replaced
by the simpler power laws below; only the structure matters for the solver tests."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd


@dataclass
class FakeEngine:
    fail_if: dict[str, float] = field(default_factory=dict)
    calls: list[dict[str, float]] = field(default_factory=list)
    defaults: dict[str, float] = field(default_factory=lambda: {"k": 1.0, "m": 1.0, "c": 1.0})

    def parameters(self) -> dict[str, float]:
        return dict(self.defaults)

    def evaluate(self, params, speed, duration, seed):  # noqa: ANN001, ANN201
        p = {**self.defaults, **params}
        self.calls.append(dict(p))
        for name, bad in self.fail_if.items():
            if abs(p[name] - bad) < 1e-12 * max(1.0, abs(bad)):
                raise RuntimeError(f"simulated FMU crash at {name}={bad}")
        n = 10
        rng = np.random.default_rng(seed if seed is not None else 0)
        # peak ∝ sqrt(k·m)·c, width ∝ sqrt(m/k): k and m are determined by peak and width, and
        # c only enters as the product with sqrt(k·m) (collinear with it)
        peak = 100.0 * np.sqrt(p["k"] * p["m"]) * p["c"] * (1 + 0.01 * rng.standard_normal(n))
        width = 3e-4 * np.sqrt(p["m"] / p["k"]) * np.ones(n)
        t = np.arange(n) * 0.025
        df = pd.DataFrame({"t_start": t, "t_peak": t, "t_end": t + width, "peak": peak, "width": width,
                           "rise_time": width / 3, "impulse": peak * width / 2,
                           "interval": np.r_[np.nan, np.diff(t)]})
        return df, {"n_impacts": float(n), "peak_mean": float(peak.mean()),
                    "peak_std": float(peak.std(ddof=1)), "width_mean": float(width.mean())}
