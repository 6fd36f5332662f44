"""The eight unmodelled effects (../shared/specs/diagnosis.md): switched off, the FMU computes
exactly the floats of a build without the effect code; switched on, it changes the signals where
the spec says the effect shows.

"Without the effect code" = the package copy of conftest.strip_effects, where every effect
switch is a `constant Boolean ... = false` (and every scatter amplitude a `constant Real ... = 0`),
so the compiler folds the branches away. The states an effect adds (anvil square-drive end,
housing, battery energy) exist in both builds: they are driven but not fed back when the effect
is off, so they change no other variable."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description

from impactsim.pulses import detect_pulses

from .conftest import EFFECTS
from .fmu_runs import MEProbe, run_cs

HAMMER_OUT = ["measured_torque", "socket_tau", "jaw_torque", "top_force", "engagement", "motor_speed",
              "hammer_speed", "anvil_speed", "hammer_travel", "spring_force"]
BOLT_OUT = ["preload", "thread_torque", "measured_torque", "socket_tau"]
SWITCH = {"battery_sag": "motor.battery_sag", "socket_backlash": "socket.socket_backlash",
          "jaw_edge_contact": "jaws.jaw_edge_contact", "anvil_torsion_mode": "anvil.anvil_torsion_mode",
          "hand_reaction": "housing.hand_reaction", "thread_friction_preload": "bolt.thread_friction_preload",
          "stribeck_thread": "bolt.stribeck_thread", "head_misalignment": "bolt.head_misalignment"}
T0 = 0.15  # s, start-up excluded from pulse statistics


def test_every_effect_of_the_vocabulary_has_a_switch() -> None:
    assert set(SWITCH) == set(EFFECTS)


@pytest.mark.parametrize(("model", "with_bolt"), [("HammerOnBar", False), ("HammerOnBoltedJoint", True)])
def test_effects_off_equal_a_build_without_effect_code(manifest_fmus: Path, test_fmus: dict[str, Path],
                                                       model: str, with_bolt: bool) -> None:
    stop = 0.15
    fmu, base = manifest_fmus / f"{model}.fmu", test_fmus[f"{model}_base"]
    md, md_base = read_model_description(str(fmu)), read_model_description(str(base))
    switches = [s for s in SWITCH.values() if with_bolt or not s.startswith("bolt.")]
    switches += ["motor.ripple", "jaws.scatter_k", "jaws.scatter_c", "jaws.scatter_mu", "spring.scatter_mu",
                 "cam.scatter_mu"]
    names = {v.name for v in md.modelVariables}
    base_names = {v.name for v in md_base.modelVariables}
    assert set(switches) <= names and not set(switches) & base_names
    states = [d.variable.derivative.name for d in md.derivatives]
    assert states == [d.variable.derivative.name for d in md_base.derivatives]
    outputs = [v.name for v in md.modelVariables if v.causality == "output"] + states
    off = {s: (0.0 if "scatter" in s or "ripple" in s else False) for s in switches}
    r, r_base = run_cs(fmu, stop, outputs), run_cs(base, stop, outputs)
    r_off = run_cs(fmu, stop, outputs, off)
    for name in outputs:
        assert np.array_equal(r[name], r_base[name]), \
            f"{name}: max diff {np.abs(r[name] - r_base[name]).max()}"
        assert np.array_equal(r[name], r_off[name]), name


# ---------------------------------------------------------------- hammer effects (HammerOnBar)

_runs: dict[tuple[str, float, float], np.ndarray] = {}


def _hammer(fmus: Path, effect: str | None, n0: float = 12000.0,
            extra: dict | None = None, stop: float = 0.4) -> np.ndarray:
    key = (f"{effect}{sorted((extra or {}).items())}", n0, stop)
    if key not in _runs:
        values = {"motor.n0_rpm": n0, **({SWITCH[effect]: True} if effect else {}), **(extra or {})}
        _runs[key] = run_cs(fmus / "HammerOnBar.fmu", stop, HAMMER_OUT, values)
    return _runs[key]


def _pulses(r: np.ndarray):  # noqa: ANN202
    return detect_pulses(r["time"], r["measured_torque"], t_min=T0)


def _band_fraction(t: np.ndarray, y: np.ndarray, f1: float, f2: float) -> float:
    """Share of the signal's (mean-free, Hann-windowed) power in [f1, f2) Hz."""
    y = (y - y.mean()) * np.hanning(len(y))
    power = np.abs(np.fft.rfft(y)) ** 2
    f = np.fft.rfftfreq(len(y), t[1] - t[0])
    return float(power[(f >= f1) & (f < f2)].sum() / power.sum())


def test_battery_sag_slows_the_motor_lowers_peaks_lengthens_intervals(manifest_fmus: Path) -> None:
    base, sag = _hammer(manifest_fmus, None), _hammer(manifest_fmus, "battery_sag")
    t = base["time"]
    early, late = (t > T0) & (t < 0.25), t > 0.3
    drift_base = base["motor_speed"][late].mean() / base["motor_speed"][early].mean() - 1
    drift_sag = sag["motor_speed"][late].mean() / sag["motor_speed"][early].mean() - 1
    assert abs(drift_base) < 0.005 and drift_sag < -0.02, (drift_base, drift_sag)
    pb, ps = _pulses(base), _pulses(sag)
    assert ps["peak"].mean() < 0.95 * pb["peak"].mean()
    assert ps["interval"].mean() > 1.02 * pb["interval"].mean()


def test_socket_backlash_delays_rise_lowers_and_widens_pulses(manifest_fmus: Path) -> None:
    def rise_delay(r: np.ndarray) -> float:
        """Mean time from the jaw torque exceeding 20 N m to the bar torque exceeding 20 N m."""
        t, delays = r["time"], []
        for t_start in _pulses(r)["t_start"]:
            a, b = np.searchsorted(t, t_start - 1e-3), np.searchsorted(t, t_start)
            j = np.flatnonzero(r["jaw_torque"][a:b + 1] > 20.0)
            delays.append(t_start - t[a + j[0]])
        return float(np.mean(delays))

    base, bl = _hammer(manifest_fmus, None), _hammer(manifest_fmus, "socket_backlash")
    pb, pl = _pulses(base), _pulses(bl)
    assert rise_delay(bl) > 2 * rise_delay(base)
    assert pl["peak"].mean() < 0.95 * pb["peak"].mean()
    assert pl["width"].mean() > pb["width"].mean()
    # the clearance sits in the socket: the hammer cycle (impact rate) is not affected
    assert pl["interval"].mean() == pytest.approx(pb["interval"].mean(), rel=0.01)


def test_socket_backlash_rings_after_the_pulse(manifest_fmus: Path) -> None:
    """The unilateral flank contact lets the anvil rebound across the clearance and hit the back and
    front flanks again (rattle): torque in the bar 0.5-2 ms after the peak, where the base pulse has
    decayed (measured 0.04 N m rms base, 2.1 N m with backlash, medium)."""
    def after_rms(r: np.ndarray) -> float:
        t, y = r["time"], r["measured_torque"]
        e = [np.mean(y[(t > tp + 5e-4) & (t < tp + 2e-3)] ** 2) for tp in _pulses(r)["t_peak"]]
        return float(np.sqrt(np.mean(e)))

    base, bl = after_rms(_hammer(manifest_fmus, None)), after_rms(_hammer(manifest_fmus, "socket_backlash"))
    assert bl > 10 * base and bl > 1.0, (base, bl)


def test_jaw_edge_contact_changes_peaks_and_their_speed_dependence(manifest_fmus: Path) -> None:
    """Chamfered jaw edges: partly overlapping jaws meet on the short chamfer strip or on a face
    shortened by the chamfer. At fast, where the hammer rarely falls back to full engagement, edge
    hits become glancing weak pulses: measured (1.0 s, pulses after 0.15 s) weak share 0.31 -> 0.60,
    std/mean 0.55 -> 0.68, fast/medium mean peak 0.76 -> 0.52; medium (full impacts) stays narrow."""
    stats = {}
    for effect in (None, "jaw_edge_contact"):
        for n0 in (12000.0, 16000.0):
            r = _hammer(manifest_fmus, effect, n0, stop=1.0)
            p, t = _pulses(r), r["time"]
            pk = p["peak"].to_numpy()
            weak = pk < 0.5 * pk.max()
            onset = []  # engagement fraction where the jaw torque first exceeds 5 N m before the pulse
            for t_start in p["t_start"]:
                a, b = np.searchsorted(t, t_start - 1e-3), np.searchsorted(t, t_start)
                j = np.flatnonzero(r["jaw_torque"][a:b + 1] > 5.0)
                onset.append(r["engagement"][a + j[0]] / 4.0e-3)
            stats[effect, n0] = (pk.mean(), pk.std() / pk.mean(), weak.mean(), np.array(onset)[weak])
    b_med, b_fast = stats[None, 12000.0], stats[None, 16000.0]
    e_med, e_fast = stats["jaw_edge_contact", 12000.0], stats["jaw_edge_contact", 16000.0]
    assert e_fast[1] > b_fast[1] + 0.05, (b_fast[1], e_fast[1])  # wider distribution
    assert e_fast[2] > b_fast[2] + 0.15, (b_fast[2], e_fast[2])  # more weak pulses (bimodal)
    # the weak pulses are edge hits: mostly the jaws overlapped by less than the 3a limit at contact
    assert np.mean(e_fast[3] < 0.3) > 0.8, e_fast[3]
    ratio_base, ratio_edge = b_fast[0] / b_med[0], e_fast[0] / e_med[0]
    assert abs(ratio_edge - ratio_base) > 0.1, (ratio_base, ratio_edge)  # speed dependence of the peaks
    assert e_med[1] < 0.05 and e_med[2] == 0  # full impacts at medium: one narrow mode, no edge hits


def test_anvil_torsion_mode_adds_high_frequency_vibration(manifest_fmus: Path) -> None:
    """Mode of the split anvil: sqrt(k_t (1/J1 + 1/J2)) / 2 pi = 12.6 kHz."""
    fractions = {}
    for effect in (None, "anvil_torsion_mode"):
        r = _hammer(manifest_fmus, effect)
        t, during, after = r["time"], [], []
        for _, q in _pulses(r).iterrows():
            a, b = np.searchsorted(t, q.t_start), np.searchsorted(t, q.t_start + 1e-3)
            during.append(_band_fraction(t[a:b], r["socket_tau"][a:b], 8e3, 25e3))
            a, b = np.searchsorted(t, q.t_end), np.searchsorted(t, q.t_end + 1e-3)
            after.append(_band_fraction(t[a:b], r["anvil_speed"][a:b], 8e3, 25e3))
        fractions[effect] = (np.mean(during), np.mean(after))
    assert fractions["anvil_torsion_mode"][0] > 3 * fractions[None][0], fractions
    assert fractions["anvil_torsion_mode"][1] > 2 * fractions[None][1], fractions


def test_hand_reaction_modulates_peaks_without_shifting_them(manifest_fmus: Path) -> None:
    base, hand = _pulses(_hammer(manifest_fmus, None)), _pulses(_hammer(manifest_fmus, "hand_reaction"))
    n = min(len(base), len(hand))
    assert np.sqrt(np.mean((hand["peak"][:n].values - base["peak"][:n].values) ** 2)) > 1.0
    assert hand["peak"].mean() == pytest.approx(base["peak"].mean(), rel=0.03)


# ---------------------------------------------------------------- bolted-joint effects

@pytest.fixture(scope="module")
def bolt_probes(manifest_fmus: Path):  # noqa: ANN201
    fmu = manifest_fmus / "BoltedJoint.fmu"
    probes = {e: MEProbe(fmu, {SWITCH[e]: True} if e else None)
              for e in (None, "thread_friction_preload", "stribeck_thread", "head_misalignment")}
    yield probes
    for p in probes.values():
        p.close()


def _bolt_eval(probe: MEProbe, phi: float, w: float) -> dict[str, float]:
    return probe.eval({"bolt.phi": phi, "drive.w": w}, ["preload", "thread_torque", "head_torque"])


def test_thread_friction_rises_with_preload(bolt_probes: dict) -> None:
    """Both components of the thread friction, the coefficient and the viscous part (the paper's
    two), scale by 1 + tfp_rise (1 - exp(-F / tfp_F)) at any sliding speed: from 1 at low
    preload towards 1.3. The head friction is untouched."""
    base, tfp = bolt_probes[None], bolt_probes["thread_friction_preload"]

    def friction(probe: MEProbe, phi: float, w: float) -> tuple[float, float, float]:
        y = _bolt_eval(probe, phi, w)
        return y["thread_torque"] - y["preload"] * 1.5e-3 / (2 * math.pi), y["head_torque"], y["preload"]

    for w in (1.0, 150.0):  # mostly Coulomb, mostly viscous (0.6 N·m·s/rad)
        for phi in (0.03, 0.6):
            (fb, hb, f), (fe, he, _) = friction(base, phi, w), friction(tfp, phi, w)
            assert fe / fb == pytest.approx(1 + 0.3 * (1 - math.exp(-f / 1e4)), rel=1e-9)
            assert he == hb
    assert friction(tfp, 0.6, 150.0)[0] / friction(base, 0.6, 150.0)[0] > 1.2
    assert friction(tfp, 0.03, 150.0)[0] / friction(base, 0.03, 150.0)[0] < 1.05


def test_stribeck_peak_only_at_low_sliding_speed(bolt_probes: dict) -> None:
    base, st = bolt_probes[None], bolt_probes["stribeck_thread"]
    slow_b, slow_s = _bolt_eval(base, 0.3, 0.5), _bolt_eval(st, 0.3, 0.5)
    fast_b, fast_s = _bolt_eval(base, 0.3, 40.0), _bolt_eval(st, 0.3, 40.0)
    assert slow_s["thread_torque"] > 1.15 * slow_b["thread_torque"]
    assert fast_s["thread_torque"] == pytest.approx(fast_b["thread_torque"], rel=1e-12)
    assert slow_s["head_torque"] == slow_b["head_torque"] and slow_s["preload"] == slow_b["preload"]


def test_stribeck_law_is_the_breakaway_peak_of_the_thread_coefficient(bolt_probes: dict) -> None:
    """mu_G(w) = mu_G (1 + a exp(-(w / w_s)^2)), a = 0.6, w_s = 3 rad/s (the example data's law),
    recovered from the thread torque minus its pitch and viscous parts."""
    for w in (0.5, 3.0, 6.0):
        y = _bolt_eval(bolt_probes["stribeck_thread"], 0.3, w)
        coulomb = y["thread_torque"] - y["preload"] * 1.5e-3 / (2 * math.pi) - 0.6 * w
        mu = coulomb / (y["preload"] * 0.58 * 9.026e-3 * math.tanh(w / 0.1))
        assert mu == pytest.approx(0.0923 * (1 + 0.6 * math.exp(-(w / 3.0) ** 2)), rel=1e-9), w


def test_head_misalignment_tends_to_the_base_law_as_its_angle_vanishes(
        manifest_fmus: Path, bolt_probes: dict) -> None:
    fmu = manifest_fmus / "BoltedJoint.fmu"
    for mis_phi, rel in ((0.0, 1e-15), (1e-9, 1e-6)):
        probe = MEProbe(fmu, {"bolt.head_misalignment": True, "bolt.mis_phi": mis_phi})
        try:
            for phi in (0.01, 0.3):
                assert _bolt_eval(probe, phi, 1.0)["preload"] == pytest.approx(
                    _bolt_eval(bolt_probes[None], phi, 1.0)["preload"], rel=rel), (mis_phi, phi)
        finally:
            probe.close()


def test_head_misalignment_softens_the_start_of_the_preload_rise(bolt_probes: dict) -> None:
    base, mis = bolt_probes[None], bolt_probes["head_misalignment"]

    def slope(probe: MEProbe, phi: float, h: float = 1e-5) -> float:
        hi, lo = _bolt_eval(probe, phi + h, 1.0), _bolt_eval(probe, phi - h, 1.0)
        return (hi["preload"] - lo["preload"]) / (2 * h)

    assert slope(mis, 2e-4) < 0.01 * slope(base, 2e-4)  # soft, smooth start
    assert slope(mis, 1.5) == pytest.approx(slope(base, 1.5), rel=1e-4)  # then the base slope
    # the torque-preload relation itself is unchanged (thread torque minus its viscous part per N)
    y_b, y_m = _bolt_eval(base, 0.2, 1.0), _bolt_eval(mis, 0.3, 1.0)
    assert (y_m["thread_torque"] - 0.6) / y_m["preload"] == pytest.approx(
        (y_b["thread_torque"] - 0.6) / y_b["preload"], rel=1e-9)


def test_bolt_effects_on_the_tightening(manifest_fmus: Path) -> None:
    """HammerOnBoltedJoint, 0.3 s, where diagnosis.md says the effects show:
    thread_friction_preload makes the thread-torque maxima rise over the tightening (paper,
    Fig. 18; the base's stay nearly constant) and the preload gain per impact fall faster;
    head_misalignment makes the first impacts gain little preload."""
    fmu = manifest_fmus / "HammerOnBoltedJoint.fmu"

    def per_impact(values: dict) -> tuple[np.ndarray, np.ndarray]:
        r = run_cs(fmu, 0.3, BOLT_OUT, values)
        t, F, gain, peak = r["time"], r["preload"], [], []
        for _, q in detect_pulses(t, r["socket_tau"]).iterrows():
            a, b = np.searchsorted(t, q.t_start) - 1, min(np.searchsorted(t, q.t_end + 1e-3), len(t) - 1)
            gain.append(F[b] - F[max(a, 0)])
            peak.append(r["thread_torque"][max(a, 0):b].max())
        return np.array(gain), np.array(peak)

    (g_base, m_base), (g_tfp, m_tfp) = per_impact({}), per_impact({"bolt.thread_friction_preload": True})
    g_mis, _ = per_impact({"bolt.head_misalignment": True})
    assert len(g_base) >= 8 and len(g_tfp) == len(g_base)
    assert g_tfp[-1] / g_tfp[2] < g_base[-1] / g_base[2] - 0.03
    # measured 0.6 s: base maxima 81 -> 87 N·m, with the effect 86 -> 102 N·m
    assert m_tfp[-1] / m_tfp[2] > m_base[-1] / m_base[2] + 0.05
    assert g_mis[0] < 0.3 * g_base[0] and g_mis[-1] > 0.9 * g_base[-1]


def test_stribeck_lowers_the_static_thread_share_between_impacts(manifest_fmus: Path) -> None:
    """HammerOnBoltedJoint, 0.2 s. During an impact the bolt turns at 100+ rad/s, where the
    Stribeck peak is gone; between impacts it creeps back at ~0.02 rad/s under the pitch torque
    F P / 2 pi, which thread and head friction hold together. Their shares follow the friction
    coefficients at that speed, so the thread's static torque per preload falls from
    p b / (a + b) to p b / (a (1 + peak) + b) (p = P / 2 pi, a = 0.58 d2 mu_G, b = mu_K D_Km / 2):
    the breakaway friction shows in a tightening between the impacts, not during them."""
    fmu = manifest_fmus / "HammerOnBoltedJoint.fmu"

    def share(values: dict) -> float:
        r = run_cs(fmu, 0.2, BOLT_OUT, values)
        t, F, thr = r["time"], r["preload"], r["thread_torque"]
        q = detect_pulses(t, r["socket_tau"])
        vals = []
        for end, nxt in zip(q.t_end.to_numpy()[:-1], q.t_start.to_numpy()[1:]):
            w = (t > end + 3e-3) & (t < nxt - 1e-3)  # bolt at rest, away from both impacts
            if F[w].mean() > 3000.0:
                vals.append(np.median(thr[w] / F[w]))
        assert len(vals) >= 3
        return float(np.mean(vals))

    p, a, b = 1.5e-3 / (2 * math.pi), 0.58 * 9.026e-3 * 0.0923, 0.12 * 12.8e-3 / 2
    base, st = share({}), share({"bolt.stribeck_thread": True})
    assert base == pytest.approx(p * b / (a + b), rel=0.03)
    assert st / base == pytest.approx((a + b) / (1.6 * a + b), rel=0.02)
