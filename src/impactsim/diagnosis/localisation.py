"""Where the gap lies: every (bundle, state, feature) discrepancy between simulation and
measurement, normalised by the measured scatter of that feature, sorted by severity.

    z = (simulated - measured) / measured scatter

with the scatter of `features.py` (cycle-to-cycle standard deviation for per-cycle features,
bootstrap standard error for per-bundle features, both floored). |z| = 1 means "as far off as the
measurement scatters" (the heat map; `scatter_gap` is its RMS). The gap of a bundle set (`gap`)
is not built on this z but on z_se, the discrepancy in standard errors of the compared values
(stats.py): the excess of their chi² over sampling noise, 0 = agreement within noise.

Censored features (time / impacts to 25 kN when a record ends before 25 kN, features.py): only a
bound B is known on that side. Measured censored (true value > B), simulation s:

    z = min(0, (s - B) / scatter)

the simulation reaching the level before the measurement could have is at least that far off,
one that does not reach it before B is consistent (z = 0). Simulation censored, measured m:
z = max(0, (B - m) / scatter). Both are the smallest |z| the data allow, with their sign; the
scatter is the measured one (of the bound if the measured side is censored). Censored on both
sides: no z. Such rows are marked `censored` and count in the gap like any other.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from ..atomic import save_figure  # noqa: E402
from .features import DESCRIPTIONS, Features  # noqa: E402

STATE_ORDER = ["1", "2", "3a", "3b", "3c", "4", "5", "6a", "6b", "cycle", "tightening"]
COLUMNS = ["bundle", "state", "feature", "measured", "simulated", "scatter", "z", "note", "censored",
           "sigma", "z_se"]


def _censored(summary: pd.DataFrame, key: tuple[str, str]) -> bool:
    return bool(summary.at[key, "censored"]) if "censored" in summary.columns else False


def censored_z(m: float, s: float, scatter: float, m_cens: bool, s_cens: bool) -> float:
    """z of a row with a censored side (module docstring); the plain z if neither is."""
    if m_cens and s_cens:
        return np.nan
    if m_cens:
        return min(0.0, (s - m) / scatter)
    if s_cens:
        return max(0.0, (s - m) / scatter)
    return (s - m) / scatter


def localise(measured: Mapping[str, Features], simulated: Mapping[str, Features],
             sigma: Mapping[str, pd.Series] | None = None) -> pd.DataFrame:
    """Localisation table over the bundles present on both sides, sorted by |z| (largest first).
    Features present on one side only (a state that occurs only in the measurement, a column the
    simulation lacks) get z = NaN and a note, and sort last. Besides z (in measured scatter, for
    reading) every row carries z_se = (s - m) / sigma (stats.py, the same censoring rule) with
    `sigma` per bundle, which a comparison of several simulations must take from the base; if
    None, from `simulated` itself."""
    from .stats import sigmas

    sig_all = sigma if sigma is not None else sigmas(measured, simulated)
    rows = []
    for b, fm in measured.items():
        if b not in simulated:
            continue
        ms, ss = fm.summary, simulated[b].summary
        sg = sig_all.get(b, pd.Series(dtype=float))
        for key in ms.index.union(ss.index, sort=False):
            state, feat = key
            if key in ms.index and key in ss.index:
                m, s, sc = ms.at[key, "value"], ss.at[key, "value"], ms.at[key, "scatter"]
                ok = bool(np.isfinite(sc) and sc > 0)
                mc, sc_ = _censored(ms, key), _censored(ss, key)
                note = "" if ok else f"only {int(ms.at[key, 'n'])} measured value(s): no scatter"
                if ok and (mc or sc_):
                    side = "both" if mc and sc_ else ("measurement" if mc else "simulation")
                    note = (f"censored in the {side}: level not reached in the record, value is the "
                            "bound" + (", no z" if mc and sc_ else ", z bounded"))
                sgv = float(sg.get(key, np.nan))
                ok_se = ok and np.isfinite(sgv) and sgv > 0
                rows.append((b, state, feat, m, s, sc, censored_z(m, s, sc, mc, sc_) if ok else np.nan,
                             note, mc or sc_, sgv, censored_z(m, s, sgv, mc, sc_) if ok_se else np.nan))
            elif key in ms.index:
                rows.append((b, state, feat, ms.at[key, "value"], np.nan, ms.at[key, "scatter"], np.nan,
                             "only in the measurement", False, float(sg.get(key, np.nan)), np.nan))
            else:
                rows.append((b, state, feat, np.nan, ss.at[key, "value"], np.nan, np.nan,
                             "only in the simulation", False, np.nan, np.nan))
    df = pd.DataFrame(rows, columns=COLUMNS)
    order = np.argsort(-np.nan_to_num(np.abs(df.z.to_numpy(dtype=float)), nan=-1.0), kind="stable")
    return df.iloc[order].reset_index(drop=True)


def gap(table: pd.DataFrame, bundles: Iterable[str] | None = None) -> float:
    """Excess gap G = sqrt(max(chi² / N - 1, 0)) of the finite z_se over the given bundles (all
    if None), stats.py; NaN if there is none."""
    from .stats import excess_gap

    t = table if bundles is None else table[table.bundle.isin(list(bundles))]
    return excess_gap(t.z_se.to_numpy(dtype=float))


def scatter_gap(table: pd.DataFrame, bundles: Iterable[str] | None = None) -> float:
    """RMS of the finite scatter-normalised z (for reading: 1 = as far off as the measurement
    scatters from impact to impact); NaN if there is none."""
    t = table if bundles is None else table[table.bundle.isin(list(bundles))]
    z = t.z.to_numpy(dtype=float)
    z = z[np.isfinite(z)]
    return float(np.sqrt(np.mean(z * z))) if z.size else float("nan")


def heatmap(table: pd.DataFrame, path: Path, *, title: str = "", bundles: list[str] | None = None,
            roles: Mapping[str, str] | None = None) -> Path:
    """One panel per bundle (labelled with its role where given): rows = C&C² states (and cycle /
    tightening), columns = features, colour = z (diverging, clipped at ±5), the number = z. Saved
    as PNG (atomically)."""
    bundles = [b for b in (bundles or list(dict.fromkeys(table.bundle))) if b in set(table.bundle)]
    order = list(dict.fromkeys(f for _, f in DESCRIPTIONS))  # pulse -> abatement -> cycle -> tightening
    feats = sorted(set(table.feature), key=lambda f: (order.index(f) if f in order else len(order), f))
    states = [s for s in STATE_ORDER if s in set(table.state)]
    fig, axes = plt.subplots(len(bundles), 1, figsize=(max(8, 0.55 * len(feats) + 2),
                                                       1.0 + 0.45 * len(states) * len(bundles) + 0.8),
                             squeeze=False, layout="constrained")
    for ax, b in zip(axes[:, 0], bundles):
        z = np.full((len(states), len(feats)), np.nan)
        for r in table[table.bundle == b].itertuples():
            z[states.index(r.state), feats.index(r.feature)] = r.z
        im = ax.imshow(np.clip(z, -5, 5), cmap="RdBu_r", vmin=-5, vmax=5, aspect="auto")
        for i, j in zip(*np.nonzero(np.isfinite(z))):
            ax.text(j, i, f"{z[i, j]:.1f}", ha="center", va="center", fontsize=7,
                    color="white" if abs(z[i, j]) > 3 else "black")
        ax.set_yticks(range(len(states)), states)
        ax.set_xticks(range(len(feats)), feats if ax is axes[-1, 0] else [""] * len(feats), rotation=60,
                      ha="right", fontsize=8)
        ax.set_ylabel(f"{b}\n({roles[b]})" if roles and b in roles else b)
    fig.colorbar(im, ax=axes[:, 0].tolist(), label="z = (sim - meas) / measured scatter", shrink=0.8)
    if title:
        fig.suptitle(title)
    return save_figure(fig, path, dpi=80)
