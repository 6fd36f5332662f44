"""PNG figures of a run (matplotlib, Agg backend): torque pulses with the C&C² states shaded,
hammer speed and axial travel, preload and thread torque of the bolted joint. `drawing.py`
draws them in worker processes; `run_page.py` puts them on the run's HTML page."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

from .atomic import save_figure  # noqa: E402
from .states import STATES  # noqa: E402

COLORS = {"1": "#a6cee3", "2": "#1f78b4", "3a": "#fdbf6f", "3b": "#ff7f00", "3c": "#e31a1c",
          "4": "#b2df8a", "5": "#33a02c", "6a": "#cab2d6", "6b": "#6a3d9a"}
NAMES = {"1": "1 spring relaxation", "2": "2 constant speed", "3a": "3a edge impact",
         "3b": "3b partial impact", "3c": "3c full impact", "4": "4 recoil",
         "5": "5 re-acceleration", "6a": "6a jump-over, top contact", "6b": "6b free jump-over"}


def shade_states(ax: Axes, t: np.ndarray, states: np.ndarray, alpha: float = 0.35) -> None:
    """Background colour per state over the time axis (a sample holds until the next)."""
    for s in STATES:
        on = states == s
        if on.any():
            ax.fill_between(t, 0, 1, where=on, step="post", color=COLORS[s], alpha=alpha, lw=0,
                            transform=ax.get_xaxis_transform())


def _legend(fig: plt.Figure, states: np.ndarray) -> None:
    present = [s for s in STATES if np.any(states == s)]
    fig.legend([Patch(color=COLORS[s], alpha=0.5) for s in present], [NAMES[s] for s in present],
               loc="lower center", ncol=min(5, max(1, len(present))), fontsize=8, frameon=False)


def envelope(t: np.ndarray, y: np.ndarray, max_points: int = 20000
             ) -> tuple[np.ndarray, np.ndarray]:
    """At most `max_points` samples that keep every bucket's minimum and maximum, so an
    overview of a long run still shows each pulse's full height."""
    t, y = np.asarray(t), np.asarray(y)
    if t.size <= max_points:
        return t, y
    k = -(-t.size // (max_points // 2))
    m = (t.size // k) * k
    yb = y[:m].reshape(-1, k)
    i_lo = np.argmin(yb, axis=1) + np.arange(0, m, k)
    i_hi = np.argmax(yb, axis=1) + np.arange(0, m, k)
    idx = np.sort(np.concatenate([i_lo, i_hi, np.arange(m, t.size)]))
    return t[idx], y[idx]


def zoom_window(t: np.ndarray, labels: pd.DataFrame, n_cycles: int = 3) -> tuple[float, float]:
    """A few complete impact cycles in the middle of the run (else the whole run)."""
    cyc = labels["cycle"].to_numpy()
    last = int(cyc.max()) if cyc.size else -1
    if last < 2:
        return float(t[0]), float(t[-1])
    mid = max(1, min(last - n_cycles, last // 2))
    sel = (cyc >= mid) & (cyc < min(last, mid + n_cycles))
    return float(t[sel][0]), float(t[sel][-1])


def plot_torque(path: Path, df: pd.DataFrame, signals: Mapping[str, str], labels: pd.DataFrame,
                pulses: pd.DataFrame | None = None) -> Path:
    """Measured (and jaw contact) torque with states shaded: overview and a zoom."""
    t = df["time"].to_numpy()
    st = labels["state"].to_numpy()
    tq = df[signals["torque"]].to_numpy()
    jaw = df[signals["jaw_torque"]].to_numpy() if signals.get("jaw_torque") in df else None
    a, b = zoom_window(t, labels)
    fig, (ax0, ax1) = plt.subplots(2, 1, figsize=(12, 8))
    z = (t >= a) & (t <= b)
    for ax, sel in ((ax0, slice(None)), (ax1, z)):
        shade_states(ax, t[sel], st[sel])
        thin = (lambda x, y: envelope(x, y)) if ax is ax0 else (lambda x, y: (x, y))
        ax.plot(*thin(t[sel], tq[sel]), lw=0.7, color="k", label="measured torque")
        if jaw is not None:
            ax.plot(*thin(t[sel], jaw[sel]), lw=0.5, color="tab:red", alpha=0.7,
                    label="jaw contact torque")
        ax.set_ylabel("torque [N·m]")
        ax.grid(alpha=0.3)
    if pulses is not None and len(pulses):
        ax0.plot(pulses["t_peak"], pulses["peak"], "v", color="tab:blue", ms=4,
                 label=f"pulse peaks ({len(pulses)})")
    ax0.set_title("torque pulses, C&C²-Sequence states shaded (overview)")
    ax0.legend(loc="upper right", fontsize=8)
    ax1.set_xlim(a, b)
    ax1.set_title("zoom on a few impact cycles")
    ax1.set_xlabel("time [s]")
    _legend(fig, st)
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    return save_figure(fig, path, dpi=110)


def plot_hammer(path: Path, df: pd.DataFrame, signals: Mapping[str, str], labels: pd.DataFrame,
                jaw_height: float | None = None, gear_ratio: float | None = None) -> Path:
    """Hammer and anvil speed and axial hammer travel (states shaded in the zoom)."""
    t = df["time"].to_numpy()
    st = labels["state"].to_numpy()
    a, b = zoom_window(t, labels)
    fig, axes = plt.subplots(2, 2, figsize=(14, 7), sharex="col")
    col_of = {r: df[signals[r]].to_numpy() for r in ("hammer_w", "anvil_w", "travel", "motor_w")
              if signals.get(r) in df}
    for col, zoom in enumerate((False, True)):
        ax_w, ax_x = axes[0, col], axes[1, col]
        sel = (t >= a) & (t <= b) if zoom else slice(None)

        def line(ax: Axes, y: np.ndarray, zoom: bool = zoom, sel: object = sel, **kw: object
                 ) -> None:
            x, v = (t[sel], y[sel]) if zoom else envelope(t, y)
            ax.plot(x, v, **kw)

        if zoom:
            shade_states(ax_w, t[sel], st[sel])
            shade_states(ax_x, t[sel], st[sel])
        line(ax_w, col_of["hammer_w"], lw=0.8, label="hammer")
        line(ax_w, col_of["anvil_w"], lw=0.8, label="anvil")
        if gear_ratio and "motor_w" in col_of:
            line(ax_w, col_of["motor_w"] / gear_ratio, lw=0.8, ls="--", label="motor / gear ratio")
        ax_w.set_ylabel("angular speed [rad/s]")
        line(ax_x, 1e3 * col_of["travel"], lw=0.8, color="tab:purple")
        if jaw_height:
            ax_x.axhline(1e3 * jaw_height, color="k", ls=":", lw=1, label="jaw height")
            ax_x.legend(loc="upper right", fontsize=8)
        ax_x.set_ylabel("axial travel [mm]")
        ax_x.set_xlabel("time [s]")
        for ax in (ax_w, ax_x):
            ax.grid(alpha=0.3)
        if zoom:
            ax_x.set_xlim(a, b)
    axes[0, 0].legend(loc="lower right", fontsize=8)
    axes[0, 0].set_title("hammer speed and axial travel (whole run)")
    axes[0, 1].set_title("zoom on a few impact cycles")
    _legend(fig, st)
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    return save_figure(fig, path, dpi=110)


def plot_joint(path: Path, df: pd.DataFrame, signals: Mapping[str, str],
               target: float | None = None, t_target: float | None = None) -> Path:
    """Preload and thread (and head) torque of the bolted joint vs time."""
    t = df["time"].to_numpy()
    fig, (ax0, ax1) = plt.subplots(2, 1, figsize=(12, 7), sharex=True)
    ax0.plot(*envelope(t, df[signals["preload"]].to_numpy() / 1e3), color="tab:blue")
    if target is not None:
        ax0.axhline(target / 1e3, color="k", ls=":", lw=1, label=f"{target / 1e3:g} kN")
    if t_target is not None:
        ax0.axvline(t_target, color="tab:red", ls="--", lw=1, label=f"reached at {t_target:.3f} s")
    if target is not None or t_target is not None:
        ax0.legend(loc="upper left", fontsize=8)
    ax0.set_ylabel("preload [kN]")
    ax0.set_title("bolted joint: preload, thread and head torque")
    for role, color in (("thread_torque", "tab:orange"), ("head_torque", "tab:green")):
        if role in signals and signals[role] in df:
            ax1.plot(*envelope(t, df[signals[role]].to_numpy()), lw=0.7, color=color,
                     label=role.replace("_", " "))
    ax1.set_ylabel("torque [N·m]")
    ax1.set_xlabel("time [s]")
    ax1.legend(loc="upper left", fontsize=8)
    for ax in (ax0, ax1):
        ax.grid(alpha=0.3)
    fig.tight_layout()
    return save_figure(fig, path, dpi=110)
