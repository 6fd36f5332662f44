"""Measurement chain: what the rig's amplifier and DAQ do to a signal, applied to simulated
signals so that simulation and measurement are compared alike (same filter lag, same smoothing of
the pulse peak, same sample grid, comparable noise floor).

Choice of discretisation (documented because it sets the accuracy): the simulated signals are
linearly interpolated onto a uniform internal grid at an integer multiple of the bundle's sample
rate (>= 1 MHz, i.e. >= 50 samples per period at the 20 kHz cut-off), the analog Bessel low-pass
is realised there as a digital filter by the bilinear transform with the cut-off pre-warped
(scipy.signal.bessel(..., norm="mag", fs=...)), run causally (lfilter, started in steady state
on the first value, as a rig at rest would be), and every m-th internal sample is kept. The
transfer-function form is used instead of second-order sections because it is ~10x faster here
and, for this mild filter (cut-off at 2 % of the internal rate), agrees with sosfilt to 1e-11
of full scale. At 1 MHz
the bilinear transform changes the gain and group delay below the cut-off by < 0.2 %, and
picking samples after the low-pass is exactly what a DAQ behind an analog anti-noise filter does.
`norm="mag"` puts the -3 dB point at `cutoff_hz`, the usual meaning of an amplifier's cut-off.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
from scipy import signal as sps

DEFAULT_FILTER = {"kind": "bessel", "order": 5, "cutoff_hz": 20000.0}
# the interval every simulated signal is recorded at before it goes through a chain: the chain
# interpolates linearly between the recorded points, so the recording must resolve the pulse,
# not the DAQ's rate. Recorded at the bar DAQ's 20 us, a main pulse (rise about 45 us, width
# 280 us) came out of the chain 5.1 standard errors wider, 7.8 slower to rise and 3.2 off in
# impulse against the same model's pulse recorded at 4 us (the first benchmark set's no-effect
# case at its truth); at 4 us the difference to 1 us is below the feature resolution
SIMULATED_OUTPUT_INTERVAL = 4e-6
MIN_INTERNAL_RATE_HZ = 1.0e6
# a rig's sensor noise [signal unit] from the record itself: 1.4826 MAD of the first differences
# over sqrt 2, robust to the pulses (a few percent of the samples); exact for white noise
MAD_TO_SIGMA = 1.4826


def noise_floor(y: np.ndarray) -> float:
    """The standard deviation of a recorded signal's white sensor noise, from its first
    differences (the pulses are a few percent of the samples and do not move the median; the
    example bundles' noise is white after the filter, lag-1 autocorrelation < 0.05)."""
    d = np.diff(np.asarray(y, dtype=float))
    if d.size == 0:
        return 0.0
    return float(MAD_TO_SIGMA * np.median(np.abs(d - np.median(d))) / np.sqrt(2.0))


def bessel_group_delay(order: int, cutoff_hz: float) -> float:
    """Group delay at DC [s] of the analog Bessel low-pass (magnitude-normalised): for
    H = b0 / (a0 s^n + ... + a_{n-1} s + a_n) it is a_{n-1} / a_n."""
    _, a = sps.bessel(order, 2 * np.pi * cutoff_hz, btype="low", analog=True, norm="mag")
    return float(a[-2] / a[-1])


def _filter_spec(filter: Mapping | object | None) -> tuple[int, float] | None:
    if filter is None:
        return None
    spec = filter if isinstance(filter, Mapping) else filter.model_dump()
    if spec.get("kind", "bessel") != "bessel":
        raise ValueError(f"filter kind {spec.get('kind')!r} not supported; expected 'bessel'")
    return int(spec["order"]), float(spec["cutoff_hz"])


def measurement_chain(t: np.ndarray, signals: Mapping[str, np.ndarray], sample_rate_hz: float,
                      filter: Mapping | object | None = DEFAULT_FILTER,
                      noise: float | Mapping[str, float] = 0.0,
                      seed: int | None = None, *,
                      noise_abs: Mapping[str, float] | None = None
                      ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Filter, sample and add sensor noise to simulated `signals(t)`.

    `filter`: {"kind": "bessel", "order": n, "cutoff_hz": fc} (or a bundle's FilterSpec), or None
    for unfiltered data. `noise`: white Gaussian sensor noise, as a fraction of each signal's full
    scale (max |value| after filtering); a float for all signals, or a dict per signal name (missing
    names get none). `noise_abs`: per signal, an absolute noise standard deviation in the
    signal's unit instead (used to give a simulation the noise floor measured on the rig; it
    takes precedence over `noise` for the signals it names). Returns the sample times
    (t[0] + k / sample_rate_hz up to t[-1]) and the sampled signals."""
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 2:
        raise ValueError(f"time must be 1-D with at least 2 points, got shape {t.shape}")
    if sample_rate_hz <= 0:
        raise ValueError(f"sample_rate_hz must be > 0, got {sample_rate_hz}")
    if np.any(np.diff(t) < 0):
        raise ValueError("time must be non-decreasing")
    # event instants can appear twice in simulation output; keep the value after the event
    keep = np.append(np.diff(t) > 0, True)
    t = t[keep]
    m = max(1, int(np.ceil(MIN_INTERNAL_RATE_HZ / sample_rate_hz)))
    fs_int = m * sample_rate_hz
    n_out = int(np.floor((t[-1] - t[0]) * sample_rate_hz * (1 + 1e-12))) + 1
    t_int = t[0] + np.arange((n_out - 1) * m + 1) / fs_int
    spec = _filter_spec(filter)
    ba = sos = None
    if spec is not None:
        order, fc = spec
        if fc >= fs_int / 2:
            raise ValueError(f"cut-off {fc} Hz is above the internal Nyquist frequency {fs_int / 2} Hz")
        ba = sps.bessel(order, fc, btype="low", norm="mag", fs=fs_int)
        sos = sps.bessel(order, fc, btype="low", norm="mag", fs=fs_int, output="sos") if order > 6 else None
    rng = np.random.default_rng(seed)
    out: dict[str, np.ndarray] = {}
    for name, y in signals.items():
        y = np.asarray(y, dtype=float)
        if y.shape != keep.shape:
            raise ValueError(f"signal {name!r} has shape {y.shape}, time has {keep.shape}")
        yi = np.interp(t_int, t, y[keep])
        if ba is not None and sos is not None:  # high orders: sections keep the poles accurate
            yi, _ = sps.sosfilt(sos, yi, zi=sps.sosfilt_zi(sos) * yi[0])
        elif ba is not None:
            yi, _ = sps.lfilter(ba[0], ba[1], yi, zi=sps.lfilter_zi(*ba) * yi[0])
        ys = yi[::m].copy()
        level = noise.get(name, 0.0) if isinstance(noise, Mapping) else float(noise)
        sigma = level * float(np.max(np.abs(ys)))
        if noise_abs is not None and name in noise_abs:
            sigma = float(noise_abs[name])
        if sigma:
            ys += rng.normal(0.0, sigma, ys.size)
        out[name] = ys
    return t_int[::m].copy(), out


@dataclass(frozen=True)
class MeasurementChain:
    """One rig's chain for one signal, as settings: `measurement_chain` with the bundle's sample
    rate and filter and its measured noise floor `noise_abs` [signal unit] (or a relative
    `noise`), so a simulated signal is compared with the measured one alike."""

    sample_rate_hz: float
    filter: Mapping | None = field(default_factory=lambda: dict(DEFAULT_FILTER))
    noise: float = 0.0
    noise_abs: float | None = None

    def apply(self, t: np.ndarray, y: np.ndarray, seed: int | None = None
              ) -> tuple[np.ndarray, np.ndarray]:
        """(sample times, the signal after filter, sampling and noise)."""
        ts, out = measurement_chain(t, {"y": y}, self.sample_rate_hz, self.filter, self.noise, seed,
                                    noise_abs=None if self.noise_abs is None else {"y": self.noise_abs})
        return ts, out["y"]
