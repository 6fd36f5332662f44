"""Synthetic impact trains whose features are known in closed form (half-sine pulses)."""

from __future__ import annotations

import numpy as np


def half_sine(t: np.ndarray, t0: float, dur: float, amp: float) -> np.ndarray:
    s = (t - t0) / dur
    return np.where((s > 0) & (s < 1), amp * np.sin(np.pi * np.clip(s, 0, 1)), 0.0)


def train(n: int = 20, interval: float = 0.025, dur: float = 3e-4, fs: float = 50000.0,
          peaks: np.ndarray | None = None, weak: dict[int, tuple[float, float]] | None = None,
          gain: float | np.ndarray | None = None, thread: np.ndarray | None = None, ring: float = 0.0,
          t0: float = 0.01, ring_delay: float = 4e-4) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """n main pulses every `interval`; `weak` = {cycle: (delay after the main pulse, peak)};
    `gain`: preload step per main impact (a smooth step over the pulse; one value or one per
    impact); `thread`: thread-torque peak per impact (half sine over the pulse); `ring`: amplitude
    of a 12 kHz ringing decaying over 0.5 ms, starting `ring_delay` after each pulse (so its
    high-frequency energy does not mix with that of the pulse's own end)."""
    t = np.arange(0.0, t0 + n * interval + 0.01, 1 / fs)
    peaks = np.full(n, 200.0) if peaks is None else np.asarray(peaks, dtype=float)
    y = np.zeros_like(t)
    pre = np.zeros_like(t)
    thr = np.zeros_like(t)
    gains = None if gain is None else np.broadcast_to(np.asarray(gain, dtype=float), (n,))
    for k in range(n):
        ts = t0 + k * interval
        y += half_sine(t, ts, dur, peaks[k])
        if ring:
            s = t - (ts + dur + ring_delay)
            decay = np.exp(-np.clip(s, 0, None) / 5e-4)
            y += np.where(s > 0, ring * np.sin(2 * np.pi * 12000 * s) * decay, 0.0)
        if weak and k in weak:
            d, a = weak[k]
            y += half_sine(t, ts + d, dur, a)
        if gains is not None:
            pre += gains[k] * np.clip((t - ts) / dur, 0, 1)
        if thread is not None:
            thr += half_sine(t, ts, dur, thread[k])
    sig = {"torque_Nm": y}
    if gain is not None:
        sig["preload_N"] = pre
    if thread is not None:
        sig["thread_torque_Nm"] = thr
    return t, sig
