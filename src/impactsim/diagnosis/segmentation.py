"""Impact cycles and C&C²-Sequence states from measured signals, as far as those signals allow.

The same rules are applied to measured data and to simulated signals after the bundle's
measurement chain (`impactsim.measurement.measurement_chain`), so both sides are cut alike.

What the measured signals can and cannot show (the rules, in order):

1. Impacts are `impactsim.pulses.detect_pulses` pulses (torque above 20 N·m, parts closer than
   2 ms merged). A pulse is a *main* impact by `impactsim.pulses.is_main` (peak at least 40 % of
   the signal's 90th-percentile peak, the rule calibration counts impacts with), else a *weak*
   impact. The reference is taken per signal, so a simulation that is 20 % low overall is still
   cut the same way.
2. Impact sub-states from torque alone (the jaw engagement is not measured): a main impact is
   labelled `3c`; a weak impact less than `REIMPACT_FRACTION` (30 %) of the median main-impact
   interval after a main impact is a re-impact from re-acceleration, `3b` (paper Sect. 3.2.1: "from
   the fifth state ... another partial impact (state 3b) occurs"); any other weak impact is an
   edge hit after which the hammer slips over, `3a`. The split 3a/3b/3c by engagement depth that
   the model has is therefore replaced by a split by strength and timing.
3. State `4` (recoil) is the abatement after the main lobe: from the end of the lobe (torque back
   below 10 % of the peak) for `ABATEMENT_S` (2 ms) or until the next pulse, whichever is first.
   Ringing of the socket/anvil and the recoil torque show here.
4. State `5` is the quiet remainder of the cycle up to the next main impact. On the measuring
   side the torque is ~0 while the hammer re-accelerates, jumps over (6a/6b) and is driven by the
   spring (1) at about constant speed (2): those states leave no distinguishable torque signature,
   so they are lumped into `5` (their total duration is part of the impact interval).
5. Cycle `k` runs from main impact k to main impact k+1; the last main impact closes no cycle.
6. Bolted joint only: preload before impact k = median over [t_start - 1.2 ms, t_start - 0.2 ms]
   (before the pulse, outside the filter lag), after = median over the first 1 ms after the
   state-4 window (or up to the next pulse); their difference is the preload gain of the impact.
   The thread-torque peak is the maximum of thread torque within the main lobe ± 0.5 ms.
   Preload below the first main impact is the run-down (operational state, tool as screwdriver).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from ..pulses import _lobe, detect_pulses, is_main

THRESHOLD_NM = 20.0
MERGE_GAP_S = 2e-3
REIMPACT_FRACTION = 0.3
ABATEMENT_S = 2e-3
PRELOAD_BEFORE_S = (1.2e-3, 0.2e-3)
PRELOAD_AFTER_S = 1e-3
THREAD_MARGIN_S = 0.5e-3
# the states these rules give, as the report names them: label, and what the rules put there
STATES = {
    "3c": ("main impact (3c)", "main impact"),
    "3b": ("weak re-impact (3b)", "weak re-impact shortly after a main impact"),
    "3a": ("weak edge impact (3a)", "other weak (edge) impact"),
    "4": ("abatement after the pulse (4)",
          f"abatement in the {ABATEMENT_S * 1e3:g} ms after the pulse (ringing, recoil)"),
    "5": ("quiet rest of the cycle (5)", "the quiet rest of the cycle (re-acceleration, jump-over, "
          "spring relaxation are not separable in the measured torque)"),
    "cycle": ("whole cycle", "whole-cycle features"),
    "tightening": ("preload curve", "preload-curve features"),
}


@dataclass
class Segmentation:
    """Per-signal segmentation. `impacts` has one row per detected pulse (the columns of
    detect_pulses plus `kind`, `state`, `cycle`, `lobe_start`, `lobe_end`); `intervals` one row per
    state interval (t0, t1, state, cycle), in time order."""
    t: np.ndarray
    signals: dict[str, np.ndarray]
    impacts: pd.DataFrame
    intervals: pd.DataFrame
    rig: str
    notes: list[str] = field(default_factory=list)

    @property
    def main(self) -> pd.DataFrame:
        return self.impacts[self.impacts.kind == "main"]

    def window(self, t0: float, t1: float) -> slice:
        i0, i1 = np.searchsorted(self.t, [t0, t1])
        return slice(int(i0), int(i1))


def _lobe_bounds(t: np.ndarray, y: np.ndarray, t_peak: float, peak: float) -> tuple[float, float]:
    ip = min(int(np.searchsorted(t, t_peak)), len(y) - 1)
    a, b, _, _ = _lobe(t, y, ip, 0.1 * peak)  # the lobe rule of pulses.py; here bounded by samples
    return float(t[max(a - 1, 0)]), float(t[min(b + 1, len(t) - 1)])


def segment(t: np.ndarray, signals: dict[str, np.ndarray], rig: str) -> Segmentation:
    """Cut `signals` (at least "torque_Nm"; on the bolted joint also "preload_N",
    "thread_torque_Nm" if measured) into impacts, cycles and states; see the module docstring."""
    t = np.asarray(t, dtype=float)
    if "torque_Nm" not in signals:
        raise ValueError("segmentation needs the torque_Nm signal")
    y = np.asarray(signals["torque_Nm"], dtype=float)
    notes: list[str] = []
    p = detect_pulses(t, y, threshold=THRESHOLD_NM, merge_gap=MERGE_GAP_S)
    if p.empty:
        raise ValueError(f"no torque pulse above {THRESHOLD_NM} N·m: nothing to segment")
    p["kind"] = np.where(is_main(p.peak.to_numpy()), "main", "weak")
    main_idx = np.flatnonzero(p.kind.to_numpy() == "main")
    main_t = p.t_peak.to_numpy()[main_idx]
    med_int = float(np.median(np.diff(main_t))) if main_t.size > 1 else np.inf
    states, cycles = [], []
    for tp, kind in zip(p.t_peak, p.kind):
        k = int(np.searchsorted(main_t, tp, side="right")) - 1  # main impact at or before tp
        cycles.append(k)
        if kind == "main":
            states.append("3c")
        elif k >= 0 and tp - main_t[k] < REIMPACT_FRACTION * med_int:
            states.append("3b")
        else:
            states.append("3a")
    p["state"] = states
    p["cycle"] = cycles
    bounds = [_lobe_bounds(t, y, tp, pk) for tp, pk in zip(p.t_peak, p.peak)]
    p["lobe_start"] = [b[0] for b in bounds]
    p["lobe_end"] = [b[1] for b in bounds]
    p = p.reset_index(drop=True)

    rows = []
    starts, ends = p.lobe_start.to_numpy(), p.lobe_end.to_numpy()
    for i, (state, kind, cycle) in enumerate(zip(p.state, p.kind, p.cycle)):
        rows.append((starts[i], ends[i], state, cycle))
        nxt = starts[i + 1] if i + 1 < len(p) else t[-1]
        if kind == "main":
            t4 = min(ends[i] + ABATEMENT_S, nxt)
            rows.append((ends[i], t4, "4", cycle))
            rest_from = t4
        else:
            rest_from = ends[i]
        if nxt > rest_from and cycle >= 0:
            rows.append((rest_from, nxt, "5", cycle))
    if main_idx.size:
        rows.insert(0, (float(t[0]), float(p.lobe_start.iloc[0]), "run-down", -1))
    iv = pd.DataFrame(rows, columns=["t0", "t1", "state", "cycle"])
    if main_idx.size < 3:
        notes.append(f"only {main_idx.size} main impacts: cycle statistics are weak")
    seg = Segmentation(t=t, signals={k: np.asarray(v, dtype=float) for k, v in signals.items()},
                       impacts=p, intervals=iv, rig=rig, notes=notes)
    if rig == "bolted_joint":
        _bolted(seg)
    return seg


def _bolted(seg: Segmentation) -> None:
    """Preload steps and thread-torque maxima per main impact (rule 6)."""
    p = seg.impacts
    n = len(p)
    before = np.full(n, np.nan)
    after = np.full(n, np.nan)
    thread = np.full(n, np.nan)
    starts = p.lobe_start.to_numpy()
    pre = seg.signals.get("preload_N")
    thr = seg.signals.get("thread_torque_Nm")
    if pre is None:
        seg.notes.append("no preload_N column: preload features not available")
    if thr is None:
        seg.notes.append("no thread_torque_Nm column: thread-torque features not available")
    for i, r in p.iterrows():
        if r.kind != "main":
            continue
        if pre is not None:
            w = seg.window(r.lobe_start - PRELOAD_BEFORE_S[0], r.lobe_start - PRELOAD_BEFORE_S[1])
            if w.stop > w.start:
                before[i] = float(np.median(pre[w]))
            t4 = min(r.lobe_end + ABATEMENT_S, starts[i + 1] if i + 1 < n else seg.t[-1])
            t5 = min(t4 + PRELOAD_AFTER_S, starts[i + 1] if i + 1 < n else seg.t[-1])
            w = seg.window(t4, t5)
            if w.stop > w.start:
                after[i] = float(np.median(pre[w]))
        if thr is not None:
            w = seg.window(r.lobe_start - THREAD_MARGIN_S, r.lobe_end + THREAD_MARGIN_S)
            thread[i] = float(np.max(thr[w]))
    p["preload_before"] = before
    p["preload_after"] = after
    p["thread_peak"] = thread
