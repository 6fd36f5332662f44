"""Coupling-error certificate: how far the reported peak torques of a co-simulation are from
what the coupled model itself gives, i.e. the error due to co-simulation alone (coupling and
sampling at communication points), estimated against
- 'reference': strong coupling of the same FMUs (one ODE, tight tolerance), or
- 'doubling': the same algorithm with half the step (fixed step; Richardson extrapolation with
  the method's order) or with a ten times tighter tolerance (adaptive)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .result import Result
from .spec import SystemSpec


@dataclass(frozen=True)
class PeakError:
    time: float
    value: float  # reported by the co-simulation
    reference: float  # reference or extrapolated value
    error: float  # value - reference


@dataclass(frozen=True)
class Certificate:
    signal: str
    method: str
    n_peaks: int
    max_abs_error: float
    max_rel_error: float
    peaks: tuple[PeakError, ...] = field(repr=False)
    unmatched: int = 0  # peaks present in only one of the two runs: a missed or extra impact
    reference_wall_time: float = 0.0

    def holds(self, rel_tol: float) -> bool:
        return self.n_peaks > 0 and self.unmatched == 0 and self.max_rel_error <= rel_tol


def find_peaks(t: np.ndarray, y: np.ndarray, threshold: float, separation: float) -> np.ndarray:
    """Indices of pulse maxima: local maxima above `threshold`; within `separation` only the
    largest counts (one pulse, one peak; the grid can be nonuniform)."""
    if y.size < 3:
        return np.zeros(0, dtype=int)
    k = np.flatnonzero((y[1:-1] >= y[:-2]) & (y[1:-1] > y[2:]) & (y[1:-1] > threshold)) + 1
    keep: list[int] = []
    for i in k:
        if keep and t[i] - t[keep[-1]] < separation:
            if y[i] > y[keep[-1]]:
                keep[-1] = int(i)
        else:
            keep.append(int(i))
    return np.array(keep, dtype=int)


def compare_peaks(res: Result, ref: Result, signal: str, threshold: float, window: float,
                  separation: float = 5e-4, richardson: float | None = None
                  ) -> tuple[list[PeakError], int]:
    """Each peak of `res` against the nearest peak of `ref` within `window` in time (impact
    times drift a little between runs, so peaks are paired, not sampled at the same time).
    With `richardson` = 2^p the reference is extrapolated: P* = P_ref + (P_ref - P)/(2^p - 1).
    Returns the pairs and the number of peaks on either side without a partner."""
    t, y = res.time, res[signal]
    tr, yr = ref.time, ref[signal]
    pk, pr = find_peaks(t, y, threshold, separation), find_peaks(tr, yr, threshold, separation)
    out, used = [], set()
    for i in pk:
        if pr.size == 0:
            break
        j = int(pr[np.argmin(np.abs(tr[pr] - t[i]))])
        if abs(tr[j] - t[i]) > window or j in used:
            continue
        used.add(j)
        p_ref = float(yr[j])
        if richardson is not None:
            p_ref = p_ref + (p_ref - float(y[i])) / (richardson - 1.0)
        out.append(PeakError(float(t[i]), float(y[i]), p_ref, float(y[i]) - p_ref))
    unmatched = (len(pk) - len(out)) + (len(pr) - len(used))
    return out, unmatched


def certify(system: SystemSpec, result: Result, signal: str, method: str = "reference",
            threshold: float | None = None, window: float = 2e-3, separation: float = 5e-4,
            reference_interval: float = 2e-6) -> Certificate:
    """Certificate for `result` (a run of `system`). `threshold` defaults to half the largest
    value of the signal; peaks closer than `separation` are one pulse; a peak's partner in the
    reference must lie within `window`. The reference is sampled every `reference_interval`,
    which bounds its own sampling error of a peak (about (pi*dt/pulse)^2/2)."""
    from . import run

    y = result[signal]
    thr = 0.5 * float(np.max(y)) if threshold is None else threshold
    st = system.settings
    if method == "reference":
        ref_sys = system.model_copy(update={
            "algorithm": "strong", "outputs": [signal],
            "settings": st.model_copy(update={"output_interval": reference_interval,
                                              "solver_rtol": min(st.solver_rtol, 1e-10)})})
        ref = run(ref_sys)
        peaks, unmatched = compare_peaks(result, ref, signal, thr, window, separation)
        label = "strong-coupling reference (all FMUs as one ODE, DOP853)"
    elif method == "doubling":
        if system.algorithm == "adaptive":
            upd = {"rtol": st.rtol / 10, "step": st.step / 10}
            label = "adaptive run at rtol/10 (difference)"
            rich = None
        else:
            upd = {"step": st.step / 2}
            p = 1 + st.extrapolation
            rich = 2.0 ** p
            label = f"step doubling, Richardson with order {p}"
        ref = run(system.model_copy(update={"outputs": [signal],
                                            "settings": st.model_copy(update=upd)}))
        peaks, unmatched = compare_peaks(result, ref, signal, thr, window, separation, rich)
    else:
        raise ValueError(f"method must be 'reference' or 'doubling', not {method!r}")
    errs = np.array([abs(p.error) for p in peaks])
    rel = np.array([abs(p.error) / max(abs(p.reference), 1e-300) for p in peaks])
    return Certificate(signal, label, len(peaks), float(errs.max()) if errs.size else np.nan,
                       float(rel.max()) if rel.size else np.nan, tuple(peaks), unmatched,
                       ref.wall_time)
