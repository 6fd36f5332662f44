"""Coupling-error certificate: how far the reported peak torques of a co-simulation are from
what the coupled model itself gives, i.e. the error due to co-simulation alone (coupling and
sampling at communication points).

API (for run metadata and summaries)::

    from impactsim.master import certify
    cert = certify(spec, result, "joint.measured_torque", method="doubling", horizon=0.1)
    cert.max_rel_error, cert.max_abs_error, cert.n_peaks, cert.unmatched, cert.holds(0.005)
    cert.to_dict()  # JSON-serialisable, for metadata.json

`certify(system, result, signal, method=..., threshold=20.0, horizon=None, reference=None)`:

- method 'reference': against strong coupling of the same FMUs (all as one ODE, DOP853,
  rtol <= 1e-10, sampled every `reference_interval`). Exact but slow (~100 s per simulated
  second for the hammer + bar system); pass `reference=` to reuse a strong run.
- method 'doubling': the same algorithm rerun with half the step (fixed step: Richardson
  extrapolation with the method's order) or a ten times tighter tolerance (adaptive): about
  2-3x the cost of the run over the horizon.
- `horizon` [s]: certify only the impacts in the first `horizon` seconds (the reruns stop
  there), which bounds the cost for long runs (a tightening to 25 kN lasts seconds); the
  coupling error of an impact depends on the local dynamics, so the first impacts are
  representative of the rest at the same settings.

Peaks are the pulse maxima of `impactsim.pulses.detect_pulses` (same rules as everywhere in
the project); each peak is paired with the reference peak nearest in time within `window`.

The impacts are chaotic: two correct runs that differ by a rounding drift apart within a few
impacts, so comparing whole runs peak by peak measures that drift, not the coupling. The local
certificate (`run(system, local=LocalCheck(...))`, adaptive runs) measures what chaos leaves
well defined: at the start of each pulse (its signal rising through `threshold`) the run keeps
the state of every FMU and of the master; after the run each impact is simulated again from
that state until its pulse ends (the signal below `threshold` again, at most `window`), once at
the run's settings and once at rtol times `rtol_factor`, and the two peaks are compared. Their
difference is the coupling error of that impact alone; the replay at the run's own settings is
also compared with the run (a restart from a kept state reproduces it up to the step-size
controller's history).
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from impactsim.pulses import detect_pulses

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

    horizon: float | None = None

    def holds(self, rel_tol: float) -> bool:
        return self.n_peaks > 0 and self.unmatched == 0 and self.max_rel_error <= rel_tol

    def to_dict(self) -> dict[str, object]:
        return {"signal": self.signal, "method": self.method, "n_peaks": self.n_peaks,
                "max_abs_error": self.max_abs_error, "max_rel_error": self.max_rel_error,
                "unmatched_peaks": self.unmatched, "horizon_s": self.horizon,
                "reference_wall_time_s": self.reference_wall_time,
                "peaks": [{"time": p.time, "value": p.value, "reference": p.reference,
                           "error": p.error} for p in self.peaks]}


def find_peaks(t: np.ndarray, y: np.ndarray, threshold: float, separation: float) -> np.ndarray:
    """Indices of the pulse maxima (detect_pulses: pulses above `threshold`, crossings within
    `separation` of the previous pulse are the same impact)."""
    if y.size < 3:
        return np.zeros(0, dtype=int)
    p = detect_pulses(t, y, threshold=threshold, merge_gap=separation)
    return np.searchsorted(t, p.t_peak.to_numpy()).astype(int)


def compare_peaks(res: Result, ref: Result, signal: str, threshold: float, window: float,
                  separation: float = 2e-3, richardson: float | None = None
                  ) -> tuple[list[PeakError], int]:
    """Each peak of `res` against the nearest peak of `ref` within `window` in time (impact
    times drift a little between runs, so peaks are paired, not sampled at the same time).
    With `richardson` = 2^p the reference is extrapolated: P* = P_ref + (P_ref - P)/(2^p - 1).
    Returns the pairs and the number of peaks on either side without a partner."""
    t, y = res.time, res[signal]
    tr, yr = ref.time, ref[signal]
    pk, pr = find_peaks(t, y, threshold, separation), find_peaks(tr, yr, threshold, separation)
    # only the reference peaks inside the interval both runs cover
    t_end = min(t[-1], tr[-1])
    pk = pk[t[pk] <= t_end]
    pr = pr[(tr[pr] >= t[0]) & (tr[pr] <= t_end)]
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
            threshold: float | None = 20.0, window: float = 2e-3, separation: float = 2e-3,
            reference_interval: float = 5e-6, horizon: float | None = None,
            reference: Result | None = None) -> Certificate:
    """Certificate for `result` (a run of `system`), see the module docstring. `threshold`
    None means half the largest value of the signal; peaks closer than `separation` are one
    pulse; a peak's partner must lie within `window`. The reference is sampled every
    `reference_interval`, which bounds its own sampling error of a peak (about
    (pi*dt/pulse)^2/2)."""
    from . import run

    y = result[signal]
    thr = 0.5 * float(np.max(y)) if threshold is None else threshold
    st = system.settings
    t_end = float(result.time[-1]) if horizon is None else min(float(result.time[-1]),
                                                               system.start_time + horizon)
    res = result
    if horizon is not None:
        keep = result.time <= t_end * (1 + 1e-12)
        res = Result(result.time[keep], {signal: y[keep]}, result.algorithm,
                     result.macro_steps, result.wall_time)
    base = system.model_copy(update={"stop_time": t_end, "outputs": [signal]})
    if method == "reference":
        if reference is None:
            reference = run(base.model_copy(update={
                "algorithm": "strong",
                "settings": st.model_copy(update={"output_interval": reference_interval,
                                                  "solver_rtol": min(st.solver_rtol, 1e-10)})}))
        peaks, unmatched = compare_peaks(res, reference, signal, thr, window, separation)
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
        reference = run(base.model_copy(update={"settings": st.model_copy(update=upd)}))
        peaks, unmatched = compare_peaks(res, reference, signal, thr, window, separation, rich)
    else:
        raise ValueError(f"method must be 'reference' or 'doubling', not {method!r}")
    errs = np.array([abs(p.error) for p in peaks])
    rel = np.array([abs(p.error) / max(abs(p.reference), 1e-300) for p in peaks])
    return Certificate(signal, label, len(peaks), float(errs.max()) if errs.size else np.nan,
                       float(rel.max()) if rel.size else np.nan, tuple(peaks), unmatched,
                       reference.wall_time, horizon)


@dataclass(frozen=True)
class LocalCheck:
    """Which impacts the local certificate re-runs (see the module docstring)."""

    signal: str  # recorded signal 'instance.variable' whose pulses are certified
    threshold: float = 20.0  # a pulse starts where the signal rises through this
    window: float = 1e-3  # each impact is simulated again until its pulse ends, at most this long [s]
    rtol_factor: float = 0.1  # the reference: the run's coupling tolerance times this
    max_impacts: int | None = None  # keep the states of the first so many pulses (None: all)


@dataclass(frozen=True)
class LocalImpact:
    start: float  # the pulse's start (where the state was kept)
    peak: float  # the window simulated again at the run's settings
    reference: float  # ... at rtol * rtol_factor
    run_peak: float  # the run's own peak in the window

    @property
    def error(self) -> float:
        return self.peak - self.reference


# (coupler state kept at a pulse's start, window end, settings, u_scale) -> the window's signal
WindowRun = Callable[[Any, float, Any, np.ndarray], tuple[np.ndarray, np.ndarray]]


def certify_local(check: LocalCheck, kept: list[tuple[float, Any, np.ndarray]],
                  settings: Any, run_window: WindowRun, t: np.ndarray, y: np.ndarray,
                  run_wall: float) -> dict[str, Any]:
    """The local certificate from the states kept at the pulses' starts: (time, snapshot,
    the tolerance's input magnitudes there). `t`, `y`: the run's recorded signal."""
    wall0 = time.perf_counter()
    fine = settings.model_copy(update={"rtol": settings.rtol * check.rtol_factor})
    impacts = []
    for t0, snap, u_scale in kept:
        t1 = t0 + check.window
        if t1 > t[-1]:  # a pulse the run stopped in: nothing of the run to compare with
            continue
        peak = float(np.max(run_window(snap, t1, settings, u_scale)[1]))
        ref = float(np.max(run_window(snap, t1, fine, u_scale)[1]))
        sel = (t >= t0) & (t <= t1)
        impacts.append(LocalImpact(t0, peak, ref, float(np.max(y[sel])) if sel.any() else np.nan))
    wall = time.perf_counter() - wall0
    rel = np.array([abs(i.error) / max(abs(i.reference), 1e-300) for i in impacts])
    replay = np.array([abs(i.peak - i.run_peak) / max(abs(i.run_peak), 1e-300)
                       for i in impacts])
    return {"method": f"local: each impact again from its kept state, rtol against "
                      f"rtol*{check.rtol_factor:g}",
            "signal": check.signal, "n_impacts": len(impacts),
            "max_abs_error": max((abs(i.error) for i in impacts), default=float("nan")),
            "max_rel_error": float(rel.max()) if rel.size else float("nan"),
            "mean_rel_error": float(rel.mean()) if rel.size else float("nan"),
            "max_rel_replay_difference": float(replay.max()) if replay.size else float("nan"),
            "wall_time": wall, "run_wall_time": run_wall,
            "impacts": [{"start": i.start, "peak": i.peak, "reference": i.reference,
                         "error": i.error, "run_peak": i.run_peak} for i in impacts]}


def _error_stats(err: np.ndarray, rel: np.ndarray) -> dict[str, float]:
    """The largest absolute and the largest and mean relative error of the reported peaks."""
    nan = float("nan")
    return {"max_abs_error": float(err.max()) if err.size else nan,
            "max_rel_error": float(rel.max()) if rel.size else nan,
            "mean_rel_error": float(rel.mean()) if rel.size else nan}


def summarise_local(local: dict[str, Any], t_min: float = 0.0,
                    tolerance: float = 5e-3) -> dict[str, Any]:
    """Headline numbers of a local certificate (`certify_local`'s dict) for the impacts that
    start at or after `t_min` (the reported ones, after the run-up); the whole list is kept.
    `holds_<tolerance>` is true when every reported impact's coupling error is within it."""
    rep = [i for i in local["impacts"] if i["start"] >= t_min]
    rel = np.array([abs(i["error"]) / max(abs(i["reference"]), 1e-300) for i in rep])
    replay = np.array([abs(i["peak"] - i["run_peak"]) / max(abs(i["run_peak"]), 1e-300)
                       for i in rep])
    out = {"signal": local["signal"], "method": local["method"], "n_peaks": len(rep),
           **_error_stats(np.array([abs(i["error"]) for i in rep]), rel),
           "max_rel_replay_difference": float(replay.max()) if replay.size else float("nan"),
           "reference_wall_time": local["wall_time"],
           "all_peaks": {"n_peaks": local["n_impacts"], "max_abs_error": local["max_abs_error"],
                         "max_rel_error": local["max_rel_error"]},
           "peaks": local["impacts"]}
    out[f"holds_{100 * tolerance:g}%"] = bool(rel.size and rel.max() <= tolerance)
    return out


def summarise(system: SystemSpec, result: Result, signal: str, method: str = "local",
              t_min: float = 0.0, progress: bool = False, tolerance: float = 5e-3
              ) -> dict[str, Any]:
    """The certificate of a run as reported beside its results: `method` "local" reads the
    run's own local certificate (no re-run); a run that kept no states (not adaptive over
    Co-Simulation FMUs) falls back to "doubling", the re-run at rtol/10 or half the step;
    "reference" is strong coupling. Headline numbers for the pulses from `t_min` on (after the
    run-up), the full list kept."""
    if method == "local" and "local_certificate" in result.info:
        return summarise_local(result.info["local_certificate"], t_min, tolerance)
    method = "doubling" if method == "local" else method
    if progress:  # the certificate's re-run has no progress bar of its own
        what = ("strong-coupling reference" if method == "reference" else
                "re-run at rtol/10" if system.algorithm == "adaptive" else "step-doubling re-run")
        print(f"coupling-error certificate: {what} ...", file=sys.stderr, flush=True)
    cert = certify(system, result, signal, method=method)
    rep = [p for p in cert.peaks if p.time >= t_min]
    err = np.array([abs(p.error) for p in rep])
    rel = np.array([abs(p.error) / max(abs(p.reference), 1e-300) for p in rep])
    out = {"signal": cert.signal, "method": cert.method, "n_peaks": len(rep),
           **_error_stats(err, rel), "unmatched": cert.unmatched,
           "reference_wall_time": cert.reference_wall_time,
           "all_peaks": {"n_peaks": cert.n_peaks, "max_abs_error": cert.max_abs_error,
                         "max_rel_error": cert.max_rel_error},
           "peaks": [asdict(p) for p in cert.peaks]}
    out[f"holds_{100 * tolerance:g}%"] = bool(rel.size and out["unmatched"] == 0
                                             and rel.max() <= tolerance)
    return out
