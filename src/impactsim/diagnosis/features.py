"""Features per C&C²-Sequence state and impact cycle, with their measured scatter.

Two kinds of features (both in one table keyed by (state, feature)):

- per-cycle features: one value per main impact (or per weak impact for 3a/3b). Their scatter is
  the standard deviation over cycles; the bootstrap standard error of their mean is reported too.
- per-bundle features (trends, time to a preload level): one value per bundle. Their scatter is a
  bootstrap standard error over impacts: the cycle table is resampled with replacement (kept in
  time order) and the feature recomputed, i.e. how much it would move if the same tool produced
  another set of impacts with the same cycle-to-cycle scatter.

Time and impacts to 25 kN are *censored* in a bundle whose record ends before the preload gets
there: the summary then holds the bound instead of a value (`censored` True: the true value is
larger than `value`, i.e. later than the last main impact, or more impacts than it has), and the
localisation turns it into a bounded z (localisation.py) instead of dropping the row.

Every scatter is floored (`floor`) at 2 % of the feature's magnitude and at the time resolution
(half a sample period) for times, so a feature that happens not to scatter (an impact interval
locked to the drive) does not turn a negligible difference into a large normalised one.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from scipy import signal as sps

from .segmentation import Segmentation

HF_CUTOFF_HZ = 5000.0  # above the main-lobe content of a 0.2-0.3 ms pulse, below the 20 kHz filter
PRELOAD_LEVEL_N = 25000.0  # the paper's target preload
THREAD_TAIL_S = 1e-3  # thread torque keeps turning the bolt after the torque lobe (slip phase)
STATIC_MIN_SAMPLES = 20  # a state-5 stretch shorter than this gives no usable median
N_BOOT = 200
START_IMPACTS = 3  # the start of the preload rise (start_gain_ratio)
MIN_SAMPLES = 3  # fewer per-cycle values give no usable scatter: no z for that feature
MIN_REL_SCATTER = 0.02
TIME_FEATURES = {"pulse_duration", "rise_time", "decay_time", "impact_interval", "time_to_preload",
                 "thread_rise_time", "thread_width"}
# counts: one event more or less in the whole bundle is the resolution
COUNT_FEATURES = {"weak_per_cycle", "impacts_to_preload"}

# (state, feature): (unit, description) for the report
DESCRIPTIONS: dict[tuple[str, str], tuple[str, str]] = {
    ("3c", "peak_torque"): ("N·m", "peak of the main impact torque pulse"),
    ("3c", "pulse_duration"): ("s", "width of the main lobe above 10 % of the peak"),
    ("3c", "rise_time"): ("s", "10 % to 90 % of the peak on the rising flank"),
    ("3c", "impulse"): ("N·m·s", "torque integral over the main lobe"),
    ("3c", "hf_energy"): ("N²·m²·s", f"torque energy above {HF_CUTOFF_HZ / 1e3:g} kHz within the lobe"),
    ("3c", "thread_peak"): ("N·m", "thread-torque maximum during the impact"),
    ("3c", "thread_ratio"): ("-", "thread-torque maximum / impact torque peak"),
    ("3c", "thread_rise_time"): ("s", "lobe start to thread torque at 50 % of its maximum"),
    ("3c", "thread_width"): ("s", "thread-torque integral over the impact and 1 ms after / its maximum"),
    ("3a", "weak_peak"): ("N·m", "peak of weak impacts not following a main impact closely (edge hits)"),
    ("3b", "weak_peak"): ("N·m", "peak of weak re-impacts shortly after a main impact"),
    ("4", "abatement_rms"): ("N·m", "RMS torque in the 2 ms after the lobe (ringing, recoil)"),
    ("4", "undershoot"): ("N·m", "most negative torque in the 2 ms after the lobe"),
    ("4", "decay_time"): ("s", "lobe start to 95 % of the torque energy of lobe + abatement"),
    ("4", "hf_energy"): ("N²·m²·s", f"energy of the torque above {HF_CUTOFF_HZ / 1e3:g} kHz after the lobe"),
    ("5", "quiet_rms"): ("N·m", "RMS torque between abatement and the next impact"),
    ("5", "static_thread_slope"): ("m", "slope of the static thread torque (median between impacts) vs "
                                        "the preload there, over the tightening"),
    ("5", "static_ratio_trend"): ("-", "change of the static thread torque per newton of preload from 0 "
                                       "to 25 kN, relative (fit T = aF + bF²: b/a x 25 kN)"),
    ("cycle", "impact_interval"): ("s", "time between consecutive main impacts"),
    ("cycle", "weak_per_cycle"): ("-", "weak impacts (3a, 3b) per cycle"),
    ("cycle", "peak_trend"): ("1/s", "slope of the main peaks over time / mean peak"),
    ("cycle", "interval_trend"): ("1/s", "slope of the impact interval over time / mean interval"),
    ("cycle", "peak_cv"): ("-", "coefficient of variation of the main peaks"),
    ("cycle", "reaction_mean"): ("N·m", "mean reaction torque on the holder over the cycle"),
    ("cycle", "reaction_swing"): ("N·m", "maximum - minimum of the reaction torque on the holder over "
                                         "the cycle"),
    ("tightening", "preload_gain"): ("N", "preload rise per main impact"),
    ("tightening", "gain_trend"): ("-", "slope of preload gain vs preload / mean gain x 25 kN"),
    ("tightening", "thread_peak_trend"): ("-", "slope of thread-torque maxima vs impact number / mean x n"),
    ("tightening", "start_gain_ratio"): ("-", f"mean preload gain per unit impulse of the first "
                                               f"{START_IMPACTS} main impacts / of the next "
                                               f"{2 * START_IMPACTS}"),
    ("tightening", "time_to_preload"): ("s", f"first main impact to preload {PRELOAD_LEVEL_N / 1e3:g} kN"),
    ("tightening", "impacts_to_preload"): ("-", f"main impacts until preload {PRELOAD_LEVEL_N / 1e3:g} kN"),
}


@dataclass
class Features:
    """`samples`: long table (state, feature, cycle, value) of per-cycle values; `cycles`: the wide
    per-main-impact table the per-bundle features are computed from; `summary`: one row per
    (state, feature) with value (mean or per-bundle value), std, se, n, scatter, kind."""
    samples: pd.DataFrame
    cycles: pd.DataFrame
    summary: pd.DataFrame
    sample_rate_hz: float
    bundle_functions: dict[tuple[str, str], Callable] = field(default_factory=dict)

    def replicate(self, rng: np.random.Generator) -> np.ndarray:
        """Feature values (aligned to `summary.index`) recomputed on one bootstrap resample of
        the impact cycles: the same cycles are drawn for every feature, so correlations between
        features (a high peak has a large impulse) are kept."""
        n = len(self.cycles)
        keys = list(self.summary.index)
        if n == 0:
            return np.full(len(keys), np.nan)
        if not hasattr(self, "_matrix"):
            wide = self.samples.groupby(["cycle", "state", "feature"]).value.mean().unstack([1, 2])
            wide = wide.reindex(index=self.cycles.cycle.to_numpy())
            pos = {k: i for i, k in enumerate(keys)}
            self._matrix = wide.to_numpy(dtype=float)
            self._mpos = np.array([pos.get(tuple(k), -1) for k in wide.columns], dtype=int)
            self._cols = _Cols({k: self.cycles[k].to_numpy(dtype=float) for k in self.cycles.columns})
            self._fpos = [(pos[k], fn) for k, fn in self.bundle_functions.items() if k in pos]
        idx = np.sort(rng.integers(0, n, n))
        out = np.full(len(keys), np.nan)
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            means = np.nanmean(self._matrix[idx], axis=0)
            ok = self._mpos >= 0
            out[self._mpos[ok]] = means[ok]
            sub = self._cols.take(idx)
            for i, fn in self._fpos:
                out[i] = fn(sub)
        return out


def _energy(t: np.ndarray, y: np.ndarray) -> float:
    return float(np.trapezoid(y * y, t)) if t.size > 1 else 0.0


def _slope(x: np.ndarray, y: np.ndarray) -> float:
    ok = np.isfinite(x) & np.isfinite(y)
    if ok.sum() < 3:
        return np.nan
    dx = x[ok] - x[ok].mean()
    sxx = float(dx @ dx)
    return float(dx @ (y[ok] - y[ok].mean()) / sxx) if sxx > 0 else np.nan


def _cycle_table(seg: Segmentation, hf: np.ndarray) -> pd.DataFrame:
    t, y = seg.t, seg.signals["torque_Nm"]
    imp = seg.impacts
    iv = seg.intervals
    thr = seg.signals.get("thread_torque_Nm")
    pre = seg.signals.get("preload_N")
    rea = seg.signals.get("reaction_torque_Nm")
    rows = []
    # numpy columns and span arrays, not pandas rows: a diagnosis builds this table for every
    # simulated bundle, and row access made it a tenth of a bundle's evaluation
    grouped: dict[tuple[int, str], tuple[list[float], list[float]]] = {}
    for k, s, a, b in zip(iv.cycle.to_numpy(), iv.state.to_numpy(), iv.t0.to_numpy(), iv.t1.to_numpy()):
        ends = grouped.setdefault((int(k), str(s)), ([], []))  # in row order, as groupby
        ends[0].append(a)
        ends[1].append(b)
    spans = {key: (np.array(a0), np.array(a1)) for key, (a0, a1) in grouped.items()}
    weak_count = imp[imp.kind == "weak"].groupby("cycle").size().to_dict()
    main = imp[imp.kind == "main"]
    col = {name: main[name].to_numpy() for name in main.columns}
    nan = np.full(len(main), np.nan)
    for i in range(len(main)):
        k = int(col["cycle"][i])
        lobe_start, lobe_end = col["lobe_start"][i], col["lobe_end"][i]
        peak, impulse = col["peak"][i], col["impulse"][i]
        row: dict[str, float] = {"cycle": k, "t_peak": col["t_peak"][i], "peak_torque": peak,
                                 "pulse_duration": col["width"][i], "rise_time": col["rise_time"][i],
                                 "impulse": impulse}
        w = seg.window(lobe_start, lobe_end)
        row["hf_energy_3c"] = _energy(t[w], hf[w])
        s4 = spans.get((k, "4"))
        if s4 is not None:  # a span exists only where a row put one
            w4 = seg.window(float(s4[0][0]), float(s4[1][0]))
            seg4 = y[w4]
            row["abatement_rms"] = float(np.sqrt(np.mean(seg4 ** 2))) if seg4.size else np.nan
            row["undershoot"] = float(seg4.min()) if seg4.size else np.nan
            row["hf_energy_4"] = _energy(t[w4], hf[w4])
            wa = seg.window(lobe_start, float(s4[1][0]))
            e = np.concatenate([[0.0], np.cumsum(0.5 * (y[wa][1:] ** 2 + y[wa][:-1] ** 2) * np.diff(t[wa]))])
            row["decay_time"] = (float(np.interp(0.95 * e[-1], e, t[wa]) - lobe_start)
                                 if e[-1] > 0 else np.nan)
        s5 = spans.get((k, "5"))
        if s5 is not None:
            vals = np.concatenate([y[seg.window(a, b)] for a, b in zip(*s5)])
            row["quiet_rms"] = float(np.sqrt(np.mean(vals ** 2))) if vals.size else np.nan
            if seg.rig == "bolted_joint" and thr is not None and pre is not None:
                idx = np.concatenate([np.arange(w.start, w.stop) for w in
                                      (seg.window(a, b) for a, b in zip(*s5))])
                if idx.size >= STATIC_MIN_SAMPLES:
                    row["static_thread"] = float(np.median(thr[idx]))
                    row["static_preload"] = float(np.median(pre[idx]))
        row["weak_per_cycle"] = float(weak_count.get(k, 0))
        if rea is not None and i + 1 < len(main):  # the cycle: this lobe's start to the next one's
            wr = seg.window(lobe_start, col["lobe_start"][i + 1])
            if wr.stop - wr.start > 1:
                row["reaction_mean"] = float(np.mean(rea[wr]))
                row["reaction_swing"] = float(np.max(rea[wr]) - np.min(rea[wr]))
        if seg.rig == "bolted_joint":
            before, after = col.get("preload_before", nan)[i], col.get("preload_after", nan)[i]
            row["preload_before"] = before
            row["preload_gain"] = after - before
            row["gain_per_impulse"] = row["preload_gain"] / impulse if impulse > 0 else np.nan
            if thr is not None:
                tp = col.get("thread_peak", nan)[i]
                row["thread_peak"] = tp
                row["thread_ratio"] = tp / peak
                wt = seg.window(lobe_start - 0.5e-3, lobe_end + 0.5e-3)
                above = np.flatnonzero(thr[wt] >= 0.5 * tp)
                row["thread_rise_time"] = float(t[wt][above[0]] - lobe_start) if above.size else np.nan
                ww = seg.window(lobe_start - 0.1e-3, lobe_end + THREAD_TAIL_S)
                row["thread_width"] = float(np.trapezoid(thr[ww], t[ww]) / tp) if tp > 0 else np.nan
        rows.append(row)
    c = pd.DataFrame(rows)
    if len(c):
        c["impact_interval"] = np.append(np.diff(c.t_peak.to_numpy()), np.nan)  # cycle k: k -> k+1
    return c


CYCLE_FEATURES = [("3c", "peak_torque"), ("3c", "pulse_duration"), ("3c", "rise_time"), ("3c", "impulse"),
                  ("3c", "hf_energy_3c"), ("4", "abatement_rms"), ("4", "undershoot"), ("4", "decay_time"),
                  ("4", "hf_energy_4"), ("5", "quiet_rms"), ("cycle", "impact_interval"),
                  ("cycle", "weak_per_cycle")]
# with a reaction-torque sensor at the grip (bundle column reaction_torque_Nm)
REACTION_CYCLE_FEATURES = [("cycle", "reaction_mean"), ("cycle", "reaction_swing")]
BOLTED_CYCLE_FEATURES = [("3c", "thread_peak"), ("3c", "thread_ratio"), ("3c", "thread_rise_time"),
                         ("3c", "thread_width"),
                         ("tightening", "preload_gain")]


class _Cols(dict):
    """Columns of the cycle table as numpy arrays: the bootstrap recomputes per-bundle features
    hundreds of times, which pandas indexing would make the slowest part of a diagnosis."""

    def __len__(self) -> int:
        return len(next(iter(self.values()))) if dict.__len__(self) else 0

    def take(self, idx: np.ndarray) -> _Cols:
        return _Cols({k: v[idx] for k, v in self.items()})


def _time_to_preload(c: _Cols) -> float:
    """From the first main impact to the main impact after which the preload reaches the level."""
    after = c["preload_before"] + c["preload_gain"]
    hit = np.flatnonzero(np.nan_to_num(after, nan=-np.inf) >= PRELOAD_LEVEL_N)
    return float(c["t_peak"][hit[0]] - c["t_peak"][0]) if hit.size else np.nan


def _time_to_preload_boot(c: _Cols) -> float:
    """Resampling-friendly version: preload built up from the first impact's start by the
    (resampled) gains, time from the (resampled) intervals."""
    g = np.nan_to_num(c["preload_gain"])
    dt = c["impact_interval"]
    dt = np.where(np.isfinite(dt), dt, np.nanmean(dt))
    hit = np.flatnonzero(c["preload_before"][0] + np.cumsum(g) >= PRELOAD_LEVEL_N)
    return float(np.sum(dt[:hit[0]])) if hit.size else np.nan


def _impacts_to_preload(c: _Cols) -> float:
    after = c["preload_before"] + c["preload_gain"]
    hit = np.flatnonzero(np.nan_to_num(after, nan=-np.inf) >= PRELOAD_LEVEL_N)
    return float(hit[0] + 1) if hit.size else np.nan


def _impacts_to_preload_boot(c: _Cols) -> float:
    f = c["preload_before"][0] + np.cumsum(np.nan_to_num(c["preload_gain"]))
    hit = np.flatnonzero(f >= PRELOAD_LEVEL_N)
    return float(hit[0] + 1) if hit.size else np.nan


def _time_bound(c: _Cols) -> float:
    """Censored time to preload: the impact that reaches the level comes after the last one
    recorded, so the time exceeds first to last main impact."""
    return float(c["t_peak"][-1] - c["t_peak"][0])


def _time_bound_boot(c: _Cols) -> float:
    """How much that bound would move with another set of impacts: the (resampled) intervals
    spanning the same number of impacts."""
    dt = c["impact_interval"]
    dt = np.where(np.isfinite(dt), dt, np.nanmean(dt))
    return float(np.sum(dt[:-1]))


def _impacts_bound(c: _Cols) -> float:
    return float(len(c) + 1)  # at least one impact more than recorded


# (state, feature) -> (bound, bootstrap of the bound) when the feature's value is censored
CENSORED: dict[tuple[str, str], tuple[Callable, Callable]] = {
    ("tightening", "time_to_preload"): (_time_bound, _time_bound_boot),
    ("tightening", "impacts_to_preload"): (_impacts_bound, _impacts_bound),
}


def _rel_slope(x: str, y: str, scale: Callable[[_Cols], float]) -> Callable[[_Cols], float]:
    def f(c: _Cols) -> float:
        if y not in c or not np.isfinite(c[y]).any():
            return np.nan
        m = np.nanmean(c[y])
        return _slope(c[x], c[y]) / m * scale(c) if m else np.nan
    return f


def _static_thread_slope(c: _Cols) -> float:
    """Between impacts the bolt does not turn forward: the pitch torque F P / 2 pi that tries to
    loosen it is held by thread and head friction together, so the thread torque measured on the
    nut side is the share of it the head does not take. That share is set by the ratio of the two
    friction torques at (near) zero sliding speed, i.e. by the static/breakaway friction of the
    thread, which the impacts themselves (bolt at 100+ rad/s, torque dominated by the viscous
    term) hardly show. The slope over the tightening is free of a constant offset of the sensor."""
    return _slope(c["static_preload"], c["static_thread"])


def _static_ratio_trend(c: _Cols) -> float:
    """How the static thread torque per newton of preload changes over the tightening. Its share
    of the pitch torque is set by the ratio of head to thread friction (_static_thread_slope), so
    a thread friction that rises with preload makes the share fall as the preload grows, while a
    friction that depends on sliding speed alone (Stribeck) changes the share by the same factor
    at every preload. A curvature of torque against preload would say the same but is free to
    absorb a sensor offset: on the own benchmark cases it told TFP from no effect by about one
    standard error, this fit through the origin (where the static torque is at zero preload) by
    three to four."""
    F, T = c["static_preload"] / PRELOAD_LEVEL_N, c["static_thread"]
    ok = np.isfinite(F) & np.isfinite(T)
    if ok.sum() < 4:
        return np.nan
    (a, b), *_ = np.linalg.lstsq(np.c_[F[ok], F[ok] ** 2], T[ok], rcond=None)
    return float(b / a) if a > 0 else np.nan


def _start_gain_ratio(c: _Cols) -> float:
    """How the preload rise starts against how it goes on. A bearing face not square to the axis
    makes the first impacts gain little preload and the following ones the base slope (a soft,
    smooth start), while the base joint gains most at the start and less as the preload grows.
    The gain trend over the whole tightening hardly sees it: three low gains among twenty.
    Per unit of the blow's torque impulse: a weak blow gains little preload wherever it falls,
    and on the fast bolted bundles such blows among the first made the plain gain ratio scatter
    three times more (own head-misalignment case, holdout bj_fast: z of the control 2.4 as a
    gain ratio, 6.7 per unit impulse, the truth within 0.3 either way)."""
    g = c["gain_per_impulse"]
    n = START_IMPACTS
    if len(g) < 3 * n or not (np.isfinite(g[:n]).any() and np.isfinite(g[n:3 * n]).any()):
        return np.nan
    later = np.nanmean(g[n:3 * n])
    return float(np.nanmean(g[:n]) / later) if later > 0 else np.nan


def _in_order_boot(full: _Cols, fn: Callable[[_Cols], float], column: str) -> Callable[[_Cols], float]:
    """Bootstrap of a feature of the *order* of `column` over the tightening (where it starts):
    resampling whole cycles would put any cycle first, so it resamples the cycle-to-cycle
    scatter instead, the residuals about a smooth trend (local quadratic over 5 impacts, each
    residual scaled to the scatter's variance), keeping the trend in place. A resample of the
    cycle table picks the residuals (placed in an order fixed by a permutation), so it stays
    paired with the other features."""
    y = full[column]
    ok = np.isfinite(y)
    if ok.sum() < 5:
        return lambda sub: np.nan
    n = int(ok.sum())
    smoother = sps.savgol_filter(np.eye(n), 5, 2, axis=0, mode="interp")
    trend = smoother @ y[ok]
    res = np.full(y.size, np.nan)
    # residual k has variance sigma² |row k of (I - S)|² for a linear smoother S
    res[ok] = (y[ok] - trend) / np.clip(np.linalg.norm(np.eye(n) - smoother, axis=1), 0.2, None)
    pos = {int(k): i for i, k in enumerate(full["cycle"])}
    # the draws come sorted, a cycle drawn twice twice in a row: spread them over the tightening
    spread = np.random.default_rng(len(y)).permutation(len(y))

    def boot(sub: _Cols) -> float:
        r = res[[pos.get(int(k), 0) for k in sub["cycle"]]]
        r = r[spread[:r.size]] if r.size == spread.size else r
        r = r[np.isfinite(r)]
        if r.size == 0:
            return np.nan
        return fn(_Cols({column: trend + np.resize(r, n)}))
    return boot


def _peak_cv(c: _Cols) -> float:
    p = c["peak_torque"]
    return float(np.std(p, ddof=1) / np.mean(p))  # main peaks are always finite


@dataclass(frozen=True)
class BundleFeature:
    """A per-bundle feature: its value on a cycle table, the cycle-table column it is computed
    from (a bolted bundle without that signal has no such column, and no such feature), and its
    bootstrap on a resampled table: `boot`, or the value function itself. `in_order`: the value
    depends on the order of `column` over the tightening (where it starts), so the bootstrap is
    `_in_order_boot` on that column of the bundle's own table."""
    value: Callable[[_Cols], float]
    column: str
    boot: Callable[[_Cols], float] | None = None
    in_order: bool = False


BUNDLE_FEATURES: dict[tuple[str, str], BundleFeature] = {
    ("cycle", "peak_trend"): BundleFeature(_rel_slope("t_peak", "peak_torque", lambda c: 1.0), "peak_torque"),
    ("cycle", "interval_trend"):
        BundleFeature(_rel_slope("t_peak", "impact_interval", lambda c: 1.0), "impact_interval"),
    ("cycle", "peak_cv"): BundleFeature(_peak_cv, "peak_torque"),
}
BOLTED_BUNDLE_FEATURES: dict[tuple[str, str], BundleFeature] = {
    ("tightening", "gain_trend"):
        BundleFeature(_rel_slope("preload_before", "preload_gain", lambda c: PRELOAD_LEVEL_N),
                      "preload_gain"),
    ("tightening", "thread_peak_trend"):
        BundleFeature(_rel_slope("cycle", "thread_peak", lambda c: float(len(c))), "thread_peak"),
    ("tightening", "start_gain_ratio"): BundleFeature(_start_gain_ratio, "gain_per_impulse", in_order=True),
    ("tightening", "time_to_preload"): BundleFeature(_time_to_preload, "preload_gain", _time_to_preload_boot),
    ("tightening", "impacts_to_preload"):
        BundleFeature(_impacts_to_preload, "preload_gain", _impacts_to_preload_boot),
    ("5", "static_thread_slope"): BundleFeature(_static_thread_slope, "static_thread"),
    ("5", "static_ratio_trend"): BundleFeature(_static_ratio_trend, "static_thread"),
}


def _public(feature: str) -> str:
    return feature.removesuffix("_3c").removesuffix("_4")


def resolution(feature: str, fs: float, n: int) -> float:
    """What the data cannot resolve: half a sample period for times, one event in the bundle for
    counts (per cycle: 1/n), 0 otherwise."""
    if feature in TIME_FEATURES:
        return 0.5 / fs
    if feature in COUNT_FEATURES:
        return 1.0 / max(n, 1) if feature == "weak_per_cycle" else 1.0
    return 0.0


def _floor(feature: str, value: float, fs: float, n: int) -> float:
    f = MIN_REL_SCATTER * abs(value) if np.isfinite(value) else 0.0
    return max(f, resolution(feature, fs, n))


def compute_features(seg: Segmentation, sample_rate_hz: float, *, seed: int = 0,
                     n_boot: int = N_BOOT) -> Features:
    """All features of one segmented signal set; see the module docstring for the scatter.
    `n_boot=0` skips the bootstrap standard errors (se = NaN; per-bundle scatter then only the
    floor): for simulated sides, whose scatter is never used as a normaliser."""
    rng = np.random.default_rng(seed)
    y = seg.signals["torque_Nm"]
    nyq = 0.5 * sample_rate_hz
    sos = sps.butter(4, min(HF_CUTOFF_HZ, 0.8 * nyq) / nyq, btype="high", output="sos")
    hf = sps.sosfiltfilt(sos, y)
    c = _cycle_table(seg, hf)
    wanted = list(CYCLE_FEATURES)
    bundle_feats = dict(BUNDLE_FEATURES)
    wanted += [f for f in REACTION_CYCLE_FEATURES if f[1] in c.columns]
    if seg.rig == "bolted_joint":
        wanted += [f for f in BOLTED_CYCLE_FEATURES if f[1] in c.columns]
        bundle_feats.update(BOLTED_BUNDLE_FEATURES)
    bundle_feats = {k: f for k, f in bundle_feats.items() if f.column in c.columns}
    samples = []
    for state, col in wanted:
        if col not in c.columns:
            continue
        for k, v in zip(c.cycle, c[col]):
            if np.isfinite(v):
                samples.append((state, _public(col), int(k), float(v)))
    weak = seg.impacts[seg.impacts.kind == "weak"]
    for state in ("3a", "3b"):
        for k, v in zip(weak[weak.state == state].cycle, weak[weak.state == state].peak):
            samples.append((state, "weak_peak", int(k), float(v)))
    s = pd.DataFrame(samples, columns=["state", "feature", "cycle", "value"])
    rows = []
    for (state, feat), g in s.groupby(["state", "feature"], sort=False):
        v = g.value.to_numpy()
        boot = rng.choice(v, size=(n_boot, v.size)).mean(axis=1) if v.size > 1 and n_boot else np.array([])
        std = float(np.std(v, ddof=1)) if v.size > 1 else np.nan
        mean = float(v.mean())
        rows.append({"state": state, "feature": feat, "kind": "cycle", "value": mean, "std": std,
                     "se": float(np.std(boot, ddof=1)) if boot.size > 1 else np.nan, "n": int(v.size),
                     "scatter": max(np.nan_to_num(std), _floor(feat, mean, sample_rate_hz, v.size))
                     if v.size >= MIN_SAMPLES else np.nan, "censored": False})
    cols = _Cols({k: c[k].to_numpy(dtype=float) for k in c.columns})
    functions = {k: (f.value, _in_order_boot(cols, f.value, f.column) if f.in_order else (f.boot or f.value))
                 for k, f in bundle_feats.items()}
    for (state, feat), (fn, fboot) in functions.items():
        val = float(fn(cols)) if len(c) >= 3 else np.nan
        censored = False
        if not np.isfinite(val) and len(c) >= 3 and (state, feat) in CENSORED \
                and np.isfinite(cols["preload_gain"]).any():
            # the record ends below the level: keep the bound (and its scatter), not nothing
            fn, fboot = CENSORED[(state, feat)]
            val, censored = float(fn(cols)), True
        if not np.isfinite(val):
            continue
        idx = np.sort(rng.integers(0, len(c), size=(n_boot, len(c))), axis=1)
        with np.errstate(all="ignore"):
            boot = np.array([fboot(cols.take(i)) for i in idx], dtype=float)
        se = float(np.nanstd(boot, ddof=1)) if boot.size and np.isfinite(boot).sum() > 2 else np.nan
        rows.append({"state": state, "feature": feat, "kind": "bundle", "value": val, "std": np.nan,
                     "se": se, "n": int(len(c)),
                     "scatter": max(np.nan_to_num(se), _floor(feat, val, sample_rate_hz, len(c))),
                     "censored": censored})
    summary = pd.DataFrame(rows).set_index(["state", "feature"])
    return Features(samples=s, cycles=c, summary=summary, sample_rate_hz=sample_rate_hz,
                    bundle_functions={k: v[1] for k, v in functions.items()})
