"""Recorded signals of a run, and the recorder that samples them at communication points."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from .errors import CoSimulationError
from .spec import StopCondition, split_ref

if TYPE_CHECKING:
    import pandas as pd


@dataclass
class Result:
    """Signals by 'instance.variable' on the common time grid `time`."""

    time: np.ndarray
    signals: dict[str, np.ndarray]
    algorithm: str
    macro_steps: int
    wall_time: float
    rejected_steps: int = 0
    step_sizes: np.ndarray = field(default_factory=lambda: np.zeros(0))
    # adaptive: normalized error estimate of each accepted step (<= 1)
    error_estimates: np.ndarray = field(default_factory=lambda: np.zeros(0))
    # energy residual summed over the run, per power bond ("effort src -> dst": J)
    energy_residual: dict[str, float] = field(default_factory=dict)
    info: dict[str, Any] = field(default_factory=dict)

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.signals[name]
        except KeyError:
            raise KeyError(f"no signal {name!r}; recorded: {sorted(self.signals)}") from None

    def at(self, name: str, t: np.ndarray | float) -> np.ndarray:
        """Linear interpolation of a signal, for comparisons on another grid."""
        return np.interp(t, self.time, self[name])

    def to_dataframe(self) -> pd.DataFrame:
        import pandas as pd

        return pd.DataFrame({"time": self.time, **self.signals})


class StopClock:
    """Whether a run has reached its end by its stop condition: `after` seconds past the first
    point where the condition holds (it need not hold any longer)."""

    def __init__(self, stop: StopCondition | None) -> None:
        self.stop = stop
        self.held_at: float | None = None

    def reached(self, t: float, value: float) -> bool:
        if self.stop is None:
            return False
        if self.held_at is None and self.stop.holds(value):
            self.held_at = t
        return self.held_at is not None and t >= self.held_at + self.stop.after


class Recorder:
    """Samples signals; outputs come from the exchanged (consistent) values, any other variable
    is read from the FMU. With a stop condition, `sample` returns True once it holds (the
    condition's signal is recorded too) and `stopped_at` is that sample's time."""

    def __init__(self, refs: Sequence[str], outputs_of: Mapping[str, Sequence[str]],
                 read: Callable[[str, list[int]], list[float]],
                 vr_of: Callable[[str, str], int], stop: StopCondition | None = None) -> None:
        self.refs = list(refs)
        self.stop = stop
        self.clock = StopClock(stop)
        self.stopped_at: float | None = None
        if stop is not None and stop.signal not in self.refs:
            self.refs.append(stop.signal)
        self._stop_k = self.refs.index(stop.signal) if stop is not None else -1
        self._from_y: list[tuple[int, str, int]] = []
        self._from_fmu: dict[str, tuple[list[int], list[int]]] = {}
        for k, ref in enumerate(self.refs):
            inst, var = split_ref(ref)
            if inst not in outputs_of:
                raise CoSimulationError(None, None, f"output signal {ref!r}: unknown instance")
            if var in outputs_of[inst]:
                self._from_y.append((k, inst, list(outputs_of[inst]).index(var)))
            else:
                ks, vrs = self._from_fmu.setdefault(inst, ([], []))
                ks.append(k)
                vrs.append(vr_of(inst, var))
        self._read = read
        self.t: list[float] = []
        self.rows: list[np.ndarray] = []

    def row(self, y: Mapping[str, np.ndarray]) -> np.ndarray:
        """The signals now: exchanged outputs `y`, other variables as the FMUs hold them."""
        row = np.empty(len(self.refs))
        for k, inst, i in self._from_y:
            row[k] = y[inst][i]
        for inst, (ks, vrs) in self._from_fmu.items():
            row[ks] = self._read(inst, vrs)
        return row

    def sample(self, t: float, y: Mapping[str, np.ndarray]) -> bool:
        return self.append(t, self.row(y))

    def append(self, t: float, row: np.ndarray) -> bool:
        self.t.append(t)
        self.rows.append(row)
        if self.stop is not None and self.clock.reached(t, float(row[self._stop_k])):
            self.stopped_at = t
            return True
        return False

    def stop_info(self, t_end: float) -> dict[str, object]:
        if self.stopped_at is not None:
            return {"stop_reason": "condition", "stopped_at": self.stopped_at}
        return {"stop_reason": "stop_time", "stopped_at": t_end}

    def truncate(self, n: int) -> None:
        del self.t[n:]
        del self.rows[n:]

    def arrays(self) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        data = np.array(self.rows).reshape(len(self.rows), len(self.refs))
        return np.array(self.t), {r: data[:, k].copy() for k, r in enumerate(self.refs)}
