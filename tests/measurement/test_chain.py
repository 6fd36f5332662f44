"""Measurement chain against the analog 5th-order Bessel low-pass it realises."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal as sps

from impactsim.measurement import bessel_group_delay, measurement_chain

FC = 20000.0


def test_group_delay_formula_matches_scipy_analog_response() -> None:
    b, a = sps.bessel(5, 2 * np.pi * FC, analog=True, norm="mag")
    w = 2 * np.pi * np.array([10.0, 20.0])
    _, h = sps.freqs(b, a, worN=w)
    tau = -np.diff(np.unwrap(np.angle(h))) / np.diff(w)
    assert bessel_group_delay(5, FC) == pytest.approx(tau[0], rel=1e-4)
    assert 1.9e-5 < bessel_group_delay(5, FC) < 2.0e-5  # 5th order, 20 kHz: 19.3 us


@pytest.mark.parametrize("fs", [50000.0, 150000.0])
def test_ramp_lag_equals_group_delay_and_step_settles(fs: float) -> None:
    t = np.arange(0.0, 2e-3, 2e-6)
    ramp = np.clip(t - 2e-4, 0, None) * 1e3
    step = (t > 2e-4).astype(float)
    ts, out = measurement_chain(t, {"ramp": ramp, "step": step}, fs)
    assert ts[1] - ts[0] == pytest.approx(1 / fs) and ts[-1] <= t[-1]
    late = ts > 1e-3
    lag = (np.interp(ts[late], t, ramp) - out["ramp"][late]) / 1e3
    assert lag == pytest.approx(np.full(lag.size, bessel_group_delay(5, FC)), rel=0.01)
    assert out["step"][late] == pytest.approx(1.0, abs=1e-3)
    assert out["step"].max() < 1.01  # Bessel: < 1 % overshoot
    assert np.all(out["step"][ts < 2e-4] == pytest.approx(0.0, abs=1e-12))  # causal


# in the stop band the bilinear transform attenuates a little more than the analog filter
# (at 3x the cut-off, 4 % of a gain that is itself 4 %), hence the looser tolerance there
@pytest.mark.parametrize("f,gain,rel", [(FC, 1 / np.sqrt(2), 0.01), (2000.0, None, 0.01),
                                        (60000.0, None, 0.06)])
def test_gain_at_cutoff_is_minus_3_db(f: float, gain: float | None, rel: float) -> None:
    t = np.arange(0.0, 3e-3, 2e-7)
    ts, out = measurement_chain(t, {"y": np.sin(2 * np.pi * f * t)}, 150000.0)
    late = ts > 1e-3
    basis = np.column_stack([np.sin(2 * np.pi * f * ts[late]), np.cos(2 * np.pi * f * ts[late])])
    amp = np.hypot(*np.linalg.lstsq(basis, out["y"][late], rcond=None)[0])
    b, a = sps.bessel(5, 2 * np.pi * FC, analog=True, norm="mag")
    expect = abs(sps.freqs(b, a, worN=[2 * np.pi * f])[1][0]) if gain is None else gain
    assert amp == pytest.approx(expect, rel=rel)


def test_no_filter_samples_and_noise_is_relative_to_full_scale() -> None:
    t = np.linspace(0.0, 0.1, 100001)
    y = 200.0 * np.sin(2 * np.pi * 10 * t)
    ts, out = measurement_chain(t, {"y": y, "z": y}, 50000.0, filter=None, noise={"y": 0.01}, seed=3)
    assert ts.size == 5001
    assert out["z"] == pytest.approx(200.0 * np.sin(2 * np.pi * 10 * ts), abs=1e-9)
    resid = out["y"] - out["z"]
    assert resid.std() == pytest.approx(0.01 * 200.0, rel=0.05)
    _, again = measurement_chain(t, {"y": y}, 50000.0, filter=None, noise={"y": 0.01}, seed=3)
    assert np.array_equal(again["y"], out["y"])
    _, absn = measurement_chain(t, {"y": y}, 50000.0, filter=None, noise=0.5, noise_abs={"y": 3.0}, seed=4)
    assert (absn["y"] - out["z"]).std() == pytest.approx(3.0, rel=0.05)


def test_bad_arguments() -> None:
    t = np.linspace(0, 1e-3, 11)
    with pytest.raises(ValueError, match="shape"):
        measurement_chain(t, {"y": np.zeros(5)}, 5e4)
    with pytest.raises(ValueError, match="kind"):
        measurement_chain(t, {"y": np.zeros(11)}, 5e4,
                          filter={"kind": "butter", "order": 2, "cutoff_hz": 1e3})


def test_noise_floor_recovers_white_noise_under_a_pulse_train() -> None:
    """A 50 kHz record: half-sine pulses of 300 N·m, 1 ms long every 25 ms (4 % of the samples,
    as on the bar), plus white noise of 0.8 N·m: the floor is the noise, not the pulses."""
    from impactsim.measurement.chain import noise_floor

    t = np.arange(0.0, 1.0, 2e-5)
    phase = np.mod(t, 0.025)
    y = np.where(phase < 1e-3, 300.0 * np.sin(np.pi * phase / 1e-3), 0.0)
    noisy = y + np.random.default_rng(3).normal(0.0, 0.8, t.size)
    assert noise_floor(noisy) == pytest.approx(0.8, rel=0.05)
    assert noise_floor(y) < 0.05  # the pulses alone are not noise


def test_the_chain_object_is_the_chain_function() -> None:
    """MeasurementChain (the calibration's) gives measurement_chain's samples, bit for bit."""
    from impactsim.measurement.chain import MeasurementChain

    t = np.linspace(0.0, 0.01, 4001)
    y = np.sin(2 * np.pi * 3000 * t) ** 8 * 200.0
    ts, ys = MeasurementChain(50e3, noise_abs=0.5).apply(t, y, seed=4)
    tr, yr = measurement_chain(t, {"torque_Nm": y}, 50e3, noise_abs={"torque_Nm": 0.5}, seed=4)
    np.testing.assert_array_equal(ts, tr)
    np.testing.assert_array_equal(ys, yr["torque_Nm"])
