"""detect_pulses against pulses whose peak, width, rise time and impulse are known in closed form."""

from __future__ import annotations

import numpy as np
import pytest

from impactsim.pulses import detect_pulses


def half_sine(t: np.ndarray, t0: float, dur: float, amp: float) -> np.ndarray:
    s = (t - t0) / dur
    return np.where((s > 0) & (s < 1), amp * np.sin(np.pi * np.clip(s, 0, 1)), 0.0)


@pytest.fixture
def train() -> tuple[np.ndarray, np.ndarray, list[tuple[float, float, float]]]:
    t = np.arange(0.0, 0.2, 2e-6)
    spec = [(0.02, 3e-4, 150.0), (0.046, 2.5e-4, 200.0), (0.072, 3.5e-4, 180.0)]
    y = sum(half_sine(t, *p) for p in spec)
    return t, y, spec


def test_half_sine_figures_are_exact(train) -> None:
    t, y, spec = train
    df = detect_pulses(t, y)
    assert len(df) == 3
    for (t0, dur, amp), row in zip(spec, df.itertuples()):
        # above 10 % of a half sine: from asin(0.1)/pi to 1 - that, of the duration
        frac = 1 - 2 * np.arcsin(0.1) / np.pi
        rise = (np.arcsin(0.9) - np.arcsin(0.1)) / np.pi
        # impulse over the lobe above 10 %: amp*dur/pi * 2*cos(asin(0.1))
        impulse = amp * dur / np.pi * 2 * np.cos(np.arcsin(0.1))
        assert row.peak == pytest.approx(amp, rel=1e-4)
        assert row.t_peak == pytest.approx(t0 + dur / 2, abs=2e-6)
        assert row.width == pytest.approx(frac * dur, rel=1e-3)
        assert row.rise_time == pytest.approx(rise * dur, rel=2e-3)
        assert row.impulse == pytest.approx(impulse, rel=1e-3)
    assert np.isnan(df.interval.iloc[0])
    assert df.interval.iloc[1] == pytest.approx(0.026 - 0.25e-4, abs=4e-6)


def test_width_does_not_depend_on_the_sample_grid() -> None:
    widths = []
    for dt in (2e-5, 1e-5, 1e-6):
        t = np.arange(0.0, 0.01, dt)
        widths.append(detect_pulses(t, half_sine(t, 0.003, 3e-4, 150.0)).width.iloc[0])
    assert np.ptp(widths) < 0.02 * widths[-1]


def test_chattering_contact_is_one_impact() -> None:
    t = np.arange(0.0, 0.05, 1e-6)
    y = half_sine(t, 0.01, 3e-4, 180.0) + half_sine(t, 0.0104, 1e-4, 40.0)
    df = detect_pulses(t, y)
    assert len(df) == 1
    assert df.peak.iloc[0] == pytest.approx(180.0, rel=1e-3)


def test_pulses_cut_by_the_window_are_dropped(train) -> None:
    t, y, _ = train
    m = (t > 0.0202) & (t < 0.0721)  # cuts the first and last pulse
    df = detect_pulses(t[m], y[m])
    assert len(df) == 1 and df.peak.iloc[0] == pytest.approx(200.0, rel=1e-4)


def test_bad_signals_are_named() -> None:
    t = np.linspace(0, 1, 10)
    y = np.zeros(10)
    y[4] = np.nan
    with pytest.raises(ValueError, match="sample 4"):
        detect_pulses(t, y)
    t2 = t.copy()
    t2[6] = t2[5]
    with pytest.raises(ValueError, match="not strictly increasing at sample 6"):
        detect_pulses(t2, np.zeros(10))
