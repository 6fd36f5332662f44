"""Report figures (matplotlib, Agg, PNG written atomically)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from ..atomic import save_figure  # noqa: E402
from .segmentation import Segmentation  # noqa: E402

STATE_COLOURS = {"3a": "#f4a582", "3b": "#fddbc7", "3c": "#d6604d", "4": "#92c5de", "5": "#f7f7f7",
                 "run-down": "#e0e0e0"}


def signals_figure(path: Path, measured: Mapping[str, Segmentation],
                   simulated: Mapping[str, Mapping[str, Segmentation]], *, window_s: float = 0.06) -> Path:
    """Per bundle: measured torque over `window_s` from the first main impact after a third of the
    record, C&C² states shaded, simulated curves (aligned on their own first main impact there)."""
    bundles = list(measured)
    fig, axes = plt.subplots(len(bundles), 1, figsize=(11, 2.3 * len(bundles)), squeeze=False,
                             layout="constrained")
    for ax, b in zip(axes[:, 0], bundles):
        seg = measured[b]
        t0 = _anchor(seg)
        for r in seg.intervals.itertuples():
            if r.t1 > t0 and r.t0 < t0 + window_s and r.state in STATE_COLOURS and r.state != "5":
                ax.axvspan((max(r.t0, t0) - t0) * 1e3, (min(r.t1, t0 + window_s) - t0) * 1e3,
                           color=STATE_COLOURS[r.state], alpha=0.6, lw=0)
        w = seg.window(t0 - 1e-3, t0 + window_s)
        ax.plot((seg.t[w] - t0) * 1e3, seg.signals["torque_Nm"][w], "k", lw=0.8, label="measured")
        for (label, segs), colour in zip(simulated.items(), ["tab:blue", "tab:green", "tab:purple"]):
            if b in segs:
                s = segs[b]
                a = _anchor(s)
                ws = s.window(a - 1e-3, a + window_s)
                ax.plot((s.t[ws] - a) * 1e3, s.signals["torque_Nm"][ws], color=colour, lw=0.8, label=label)
        ax.set_ylabel(f"{b}\ntorque [N·m]")
        ax.set_xlim(-1, window_s * 1e3)
    axes[0, 0].legend(loc="upper right", fontsize=8)
    axes[-1, 0].set_xlabel("time from a main impact [ms] (shaded: measured 3a/3b/3c impact, 4 abatement)")
    return save_figure(fig, path, dpi=80)


def _anchor(seg: Segmentation) -> float:
    m = seg.main
    later = m[m.lobe_start > seg.t[0] + (seg.t[-1] - seg.t[0]) / 3]
    row = later.iloc[0] if len(later) else m.iloc[0]
    return float(row.lobe_start) - 0.5e-3


def z_by_state_figure(path: Path, tables: Mapping[str, pd.DataFrame], bundles: Sequence[str],
                      roles: Mapping[str, str] | None = None) -> Path:
    """Measured (z = 0, ±1 = measurement scatter) vs base vs base + effect: z per state and feature,
    one panel per bundle, titled with its role (calibrate / diagnose / holdout) where given."""
    fig, axes = plt.subplots(1, len(bundles), figsize=(4.2 * len(bundles), 7), squeeze=False,
                             layout="constrained")
    for ax, b in zip(axes[0], bundles):
        first = next(iter(tables.values()))
        keys = first[first.bundle == b][["state", "feature"]].drop_duplicates()
        keys = keys.sort_values(["state", "feature"])
        labels = [f"{s} {f}" for s, f in zip(keys.state, keys.feature)]
        y = np.arange(len(labels))
        ax.axvspan(-1, 1, color="#dddddd", label="measured ± scatter")
        for k, ((name, tab), mk) in enumerate(zip(tables.items(), ["o", "s", "^"])):
            zz = tab[tab.bundle == b].set_index(["state", "feature"]).z
            vals = [zz.get((s, f), np.nan) for s, f in zip(keys.state, keys.feature)]
            ax.plot(np.clip(vals, -8, 8), y + 0.15 * (k - 0.5), mk, label=name, ms=5)
        ax.set_yticks(y, labels, fontsize=7)
        ax.set_xlim(-8.5, 8.5)
        ax.axvline(0, color="k", lw=0.5)
        ax.set_title(f"{b} ({roles[b]})" if roles and b in roles else b)
        ax.set_xlabel("z (clipped at ±8)")
    axes[0, 0].legend(fontsize=7, loc="lower left")
    return save_figure(fig, path, dpi=80)


def gap_figure(path: Path, ranking: pd.DataFrame, before: str = "base") -> Path:
    """Holdout and diagnose gap before and after each candidate; `before` names what the
    "before" gaps are (the base, or the base re-fit control); significant candidates bold."""
    fig, ax = plt.subplots(figsize=(9, 0.45 * len(ranking) + 1.5), layout="constrained")
    y = np.arange(len(ranking))
    for dy, col, label, color in [(-0.2, "gap_holdout_after", "holdout, with effect", "tab:green"),
                                  (0.2, "gap_diagnose_after", "diagnose, with effect", "tab:olive")]:
        vals = ranking[col].to_numpy(float)
        bars = ax.barh(y + dy, np.nan_to_num(vals), 0.4, label=label, color=color)
        # the number at every bar: a gap of 0 (the best outcome) has no bar to see
        ax.bar_label(bars, [f"{v:.2f}" if np.isfinite(v) else "n/a" for v in vals], fontsize=7,
                     padding=2)
    gh0, gd0 = float(ranking.gap_holdout_before.iloc[0]), float(ranking.gap_diagnose_before.iloc[0])
    ax.axvline(gh0, color="tab:green", ls="--", label=f"holdout, {before} ({gh0:.2f})")
    ax.axvline(gd0, color="tab:olive", ls=":", label=f"diagnose, {before} ({gd0:.2f})")
    sig = ranking.significant.to_numpy(bool) if "significant" in ranking else np.zeros(len(ranking), bool)
    ax.set_yticks(y, [f"{e} (significant)" if s else e for e, s in zip(ranking.effect, sig)])
    for label, s in zip(ax.get_yticklabels(), sig):
        label.set_fontweight("bold" if s else "normal")
    ax.invert_yaxis()
    ax.margins(x=0.12)  # room for the labels
    ax.set_xlabel("gap (excess chi² per row, sqrt; 0 = within sampling noise)")
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1))  # beside the bars, never on them
    return save_figure(fig, path, dpi=80)


def feature_gap_figure(path: Path, per_feature: Sequence[Mapping], effect: str, before: str,
                       top: int = 12) -> Path:
    """Per bundle set (diagnose, holdout): the excess gap of the `top` features with the largest
    gap before, before and after `effect` (how_far.py)."""
    sets = ["diagnose", "holdout"]
    fig, axes = plt.subplots(1, 2, figsize=(12, 0.32 * top + 1.8), layout="constrained", squeeze=False)
    for ax, s in zip(axes[0], sets):
        # features within noise both before and after are left out
        rows = [r for r in per_feature
                if r["set"] == s and max(r["gap_before"] or 0, r["gap_after"] or 0) > 0][:top]
        y = np.arange(len(rows))
        g = {k: [np.nan if r[k] is None else r[k] for r in rows] for k in ("gap_before", "gap_after")}
        ax.barh(y - 0.2, g["gap_before"], 0.4, label=before, color="#bbbbbb")
        ax.barh(y + 0.2, g["gap_after"], 0.4, label=f"with {effect}", color="tab:green")
        ax.set_yticks(y, [f"{r['state']} {r['feature']}" for r in rows], fontsize=8)
        ax.invert_yaxis()
        ax.set_title(f"{s} bundles")
        ax.set_xlabel("gap G over the set's rows of the feature")
    axes[0, 0].legend(fontsize=8, loc="lower right")
    return save_figure(fig, path, dpi=80)
