"""Features against trains whose values are known in closed form, and the scatter rules."""

from __future__ import annotations

import numpy as np
import pytest

from impactsim.diagnosis.features import PRELOAD_LEVEL_N, compute_features
from impactsim.diagnosis.segmentation import segment

from .synth import train

FS = 150000.0


def feats(rig: str = "hopkinson_bar", **kw):
    t, sig = train(fs=FS, **kw)
    return compute_features(segment(t, sig, rig), FS).summary


def test_pulse_features_and_scatter() -> None:
    rng = np.random.default_rng(0)
    peaks = 200.0 + 15.0 * rng.standard_normal(30)
    s = feats(n=30, peaks=peaks)
    assert s.at[("3c", "peak_torque"), "value"] == pytest.approx(peaks.mean(), rel=1e-3)
    assert s.at[("3c", "peak_torque"), "std"] == pytest.approx(peaks.std(ddof=1), rel=2e-2)
    assert s.at[("3c", "peak_torque"), "scatter"] == s.at[("3c", "peak_torque"), "std"]
    # bootstrap SE of the mean ~ std / sqrt(n)
    assert s.at[("3c", "peak_torque"), "se"] == pytest.approx(peaks.std(ddof=1) / np.sqrt(30), rel=0.25)
    frac = 1 - 2 * np.arcsin(0.1) / np.pi
    assert s.at[("3c", "pulse_duration"), "value"] == pytest.approx(frac * 3e-4, rel=5e-3)
    assert s.at[("cycle", "impact_interval"), "value"] == pytest.approx(0.025, abs=1e-6)
    # a perfectly regular interval does not scatter: the floor (2 % of the value) applies
    assert s.at[("cycle", "impact_interval"), "scatter"] == pytest.approx(0.02 * 0.025, rel=1e-3)
    assert abs(s.at[("cycle", "peak_trend"), "value"]) < 3 * s.at[("cycle", "peak_trend"), "se"]


def test_peak_trend_is_the_relative_slope() -> None:
    n, dt = 30, 0.025
    peaks = 200.0 * (1 - 0.4 * np.arange(n) * dt)  # -40 %/s
    s = feats(n=n, peaks=peaks)
    slope = -0.4 * 200.0 / peaks.mean()
    assert s.at[("cycle", "peak_trend"), "value"] == pytest.approx(slope, rel=1e-3)


def test_hf_energy_sees_ringing_after_the_pulse() -> None:
    quiet, ringing = feats(n=10), feats(n=10, ring=20.0)
    # 12 kHz, amplitude 20, decay 0.5 ms: energy 20^2/2 * tau/2 = 0.05 N^2 m^2 s (most inside 2 ms)
    gain = ringing.at[("4", "hf_energy"), "value"] - quiet.at[("4", "hf_energy"), "value"]
    assert gain == pytest.approx(20.0 ** 2 / 2 * 5e-4 / 2, rel=0.15)
    assert ringing.at[("4", "abatement_rms"), "value"] > 5 * quiet.at[("4", "abatement_rms"), "value"]


def test_tightening_features() -> None:
    thread = 120.0 + 2.0 * np.arange(24)
    s = feats("bolted_joint", n=24, gain=1250.0, thread=thread)
    assert s.at[("tightening", "preload_gain"), "value"] == pytest.approx(1250.0, rel=1e-6)
    # 20 impacts of 1250 N reach 25 kN: from impact 1 to impact 20 = 19 intervals
    assert s.at[("tightening", "impacts_to_preload"), "value"] == PRELOAD_LEVEL_N / 1250.0
    assert s.at[("tightening", "time_to_preload"), "value"] == pytest.approx(19 * 0.025, abs=1e-5)
    # slope 2 N m per impact over mean 143 N m, times 24 impacts
    trend = s.at[("tightening", "thread_peak_trend"), "value"]
    assert trend == pytest.approx(2.0 / thread.mean() * 24, rel=1e-2)
    assert s.at[("3c", "thread_ratio"), "value"] == pytest.approx(np.mean(thread / 200.0), rel=3e-3)
    assert ("tightening", "gain_trend") in s.index


def test_a_soft_start_of_the_preload_rise_and_its_scatter_in_order() -> None:
    """Gains falling from 1.8 to 0.6 kN (the base joint) against the same with the first three
    impacts soft (0.2, 0.9, 1.3 kN, a misaligned bearing face), 40 N of cycle-to-cycle scatter.
    The ratio of the first three gains to the next six tells them apart; its standard error is
    that of the scatter (analytic: 40 N on means of 3 and 6), not of shuffling the order of the
    tightening, which a whole-cycle resampling does (it puts any impact first)."""
    rng = np.random.default_rng(3)
    base = np.linspace(1800.0, 600.0, 20)
    soft = base.copy()
    soft[:3] = [200.0, 900.0, 1300.0]
    noise = 40.0 * rng.standard_normal(20)
    f = {}
    for name, g in {"base": base, "soft": soft}.items():
        f[name] = feats("bolted_joint", n=20, gain=g + noise, thread=np.full(20, 120.0))
    key = ("tightening", "start_gain_ratio")
    want = {n: np.mean(g[:3]) / np.mean(g[3:9]) for n, g in {"base": base, "soft": soft}.items()}
    assert f["base"].at[key, "value"] == pytest.approx(want["base"], abs=0.03) and want["base"] > 1.1
    assert f["soft"].at[key, "value"] == pytest.approx(want["soft"], abs=0.03) and want["soft"] < 0.6
    r, m1, m2 = want["base"], np.mean(base[:3]), np.mean(base[3:9])
    sd = noise.std(ddof=1)
    analytic = r * np.hypot(sd / np.sqrt(3) / m1, sd / np.sqrt(6) / m2)
    assert 0.7 * analytic < f["base"].at[key, "se"] < 1.4 * analytic
    shuffled = np.std([np.mean(x[:3]) / np.mean(x[3:9]) for x in
                       (np.sort(rng.integers(0, 20, 20)) for _ in range(200)) for x in [base[x]]])
    assert shuffled > 2.5 * analytic


def test_a_weak_blow_at_the_start_is_not_a_soft_start() -> None:
    """Two blows of the first three at 60 % of the torque (impulse) gain 60 % of the preload: the
    tool, not the joint. Per unit impulse the start is that of the base joint; the plain gain
    ratio would read it as a soft start."""
    base = np.linspace(1800.0, 600.0, 20)
    strength = np.ones(20)
    strength[[0, 2]] = 0.6
    s = feats("bolted_joint", n=20, gain=base * strength, peaks=200.0 * strength, thread=np.full(20, 120.0))
    ratio = s.at[("tightening", "start_gain_ratio"), "value"]
    assert ratio == pytest.approx(np.mean(base[:3]) / np.mean(base[3:9]), rel=0.02)
    assert np.mean((base * strength)[:3]) / np.mean(base[3:9]) < 0.8 * ratio


def test_weak_impacts_need_three_samples_for_a_scatter() -> None:
    s = feats(n=12, weak={3: (3e-3, 40.0)})
    assert s.at[("3b", "weak_peak"), "n"] == 1 and np.isnan(s.at[("3b", "weak_peak"), "scatter"])
    assert s.at[("cycle", "weak_per_cycle"), "value"] == pytest.approx(1 / 12)


def test_static_thread_slope_is_the_thread_share_of_the_preload_between_impacts() -> None:
    """Between impacts the thread holds a share s of the preload (the bolt sticks); a constant
    sensor offset must not change the slope, the torque pulses themselves must not enter it."""
    share, offset = 1.2e-4, 0.4
    t, sig = train(fs=FS, n=24, gain=1250.0, thread=np.full(24, 120.0))
    rng = np.random.default_rng(3)
    sig["thread_torque_Nm"] = sig["thread_torque_Nm"] + share * sig["preload_N"] + offset \
        + 0.5 * rng.standard_normal(t.size)
    s = compute_features(segment(t, sig, "bolted_joint"), FS).summary
    row = s.loc[("5", "static_thread_slope")]
    assert row.value == pytest.approx(share, rel=1e-2)
    assert row.kind == "bundle" and row.scatter >= 0.02 * row.value  # the floor
    no_thread = {k: v for k, v in sig.items() if k != "thread_torque_Nm"}
    without = compute_features(segment(t, no_thread, "bolted_joint"), FS).summary
    assert ("5", "static_thread_slope") not in without.index


@pytest.mark.parametrize("fall", [0.0, 0.1])
def test_static_ratio_trend_is_the_fall_of_the_thread_share_with_preload(fall: float) -> None:
    """A thread friction rising with preload makes the static share per newton fall as the
    preload grows (share(F) = s (1 - fall F / 25 kN)); a constant share gives no trend, however
    large. The bootstrap scatter must cover the sensor noise's effect on it."""
    share = 1.2e-4
    t, sig = train(fs=FS, n=24, gain=1250.0, thread=np.full(24, 120.0))
    rng = np.random.default_rng(5)
    f = sig["preload_N"]
    sig["thread_torque_Nm"] = sig["thread_torque_Nm"] + share * f * (1 - fall * f / PRELOAD_LEVEL_N) \
        + 0.5 * rng.standard_normal(t.size)
    row = compute_features(segment(t, sig, "bolted_joint"), FS).summary.loc[("5", "static_ratio_trend")]
    assert row.kind == "bundle" and 0 < row.scatter < 0.02
    assert row.value == pytest.approx(-fall, abs=max(3 * row.scatter, 0.005))


def test_a_tightening_that_ends_below_the_level_is_censored_not_dropped() -> None:
    # 12 impacts of 1250 N end at 15 kN: time and impacts to 25 kN exceed what was recorded
    s = feats("bolted_joint", n=12, gain=1250.0, thread=np.full(12, 120.0))
    t, n = s.loc[("tightening", "time_to_preload")], s.loc[("tightening", "impacts_to_preload")]
    assert bool(t.censored) and bool(n.censored)
    assert t.value == pytest.approx(11 * 0.025, abs=1e-5)  # first to last recorded main impact
    assert n.value == 13.0 and n.scatter == 1.0
    # a regular train: the bound's bootstrap does not move, the floor applies
    assert t.scatter == pytest.approx(0.02 * 11 * 0.025, rel=1e-3)
    reached = feats("bolted_joint", n=24, gain=1250.0, thread=np.full(24, 120.0))
    assert not reached.censored.any()


def test_reaction_features_over_each_cycle() -> None:
    """A reaction torque on the holder that swings sinusoidally once per impact cycle about
    -1.5 N·m with amplitude 0.5: every cycle (lobe start to the next) has mean -1.5 and swing 1.0;
    a bundle without the column has neither feature."""
    t, sig = train(n=20, fs=FS)
    sig["reaction_torque_Nm"] = -1.5 + 0.5 * np.sin(2 * np.pi * t / 0.025)
    s = compute_features(segment(t, sig, "hopkinson_bar"), FS).summary
    assert s.at[("cycle", "reaction_mean"), "value"] == pytest.approx(-1.5, abs=2e-3)
    assert s.at[("cycle", "reaction_swing"), "value"] == pytest.approx(1.0, rel=1e-3)
    assert s.at[("cycle", "reaction_mean"), "n"] == 19  # the last impact has no next one
    plain = feats(n=20)
    assert ("cycle", "reaction_swing") not in plain.index
