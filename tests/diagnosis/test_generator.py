"""Benchmark-case generator: the case it writes is a valid impact-diagnosis-case/2 with the
standard split, the measurement chain applied, and the answer outside the case folder. The FMU
simulation is replaced by synthetic trains (the FMU runs belong to the benchmark)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from impactsim.diagnosis.generator import LAYOUT, generate_case
from impactsim.measurement import read_case

from .synth import train


def fake_simulator(params):
    out = {}
    for name, (rig, _, _, _) in LAYOUT.items():
        if rig == "bolted_joint":
            t, sig = train(n=12, interval=0.02, fs=2e5, gain=2500.0, thread=np.full(12, 150.0))
        else:
            t, sig = train(n=10, interval=0.025, fs=2e5, peaks=np.full(10, 180.0))
        out[name] = (t, sig)
    return out


def test_generated_case_reads_and_hides_the_answer(tmp_path) -> None:
    path = generate_case(tmp_path / "cases" / "c1", "stribeck_thread", seed=3, simulator=fake_simulator)
    case = read_case(path)
    assert case.calibrate == ["hb_medium"] and case.diagnose == ["hb_fast", "bj_medium"]
    assert case.holdout == ["hb_slow", "bj_fast"]
    assert sorted(p.name for p in path.iterdir()) == sorted([*LAYOUT, "case.yaml"])
    answer = json.loads((tmp_path / "cases" / "c1.answer.json").read_text())
    assert answer["effect"] == "stribeck_thread" and answer["parameters"]["bolt.stribeck_thread"] == 1.0
    assert not any("stribeck" in p.read_text() for p in path.rglob("*.yaml"))
    hb, bj = case.bundles["hb_medium"], case.bundles["bj_medium"]
    assert hb.meta.sample_rate_hz == 50000 and bj.meta.sample_rate_hz == 150000
    assert hb.meta.filter.cutoff_hz == 20000 and hb.meta.n_impacts == 10
    # 1 % noise of full scale on the quiet torque, Bessel-smoothed peak (0.3 ms half sine: ~3 % lower)
    quiet = hb.data.torque_Nm[hb.data.time_s < 0.009]
    assert quiet.std() == pytest.approx(0.01 * hb.data.torque_Nm.abs().max(), rel=0.2)
    assert 0.9 * 180 < hb.data.torque_Nm.max() < 180 * 1.05
    # the rig stops 15 ms after the preload settles at the 25 kN target (test below)
    from impactsim.diagnosis.generator import settled_crossing

    t, pre = bj.data.time_s.to_numpy(), bj.data.preload_N.to_numpy()
    assert t[-1] == pytest.approx(t[settled_crossing(t, pre)] + 0.015, abs=1e-5)
    assert np.median(pre[t > t[-1] - 0.01]) >= 25000


def test_the_rig_stops_on_the_settled_preload_not_on_a_pulse_lifting_it() -> None:
    """The impact before the target lifts the preload over 25 kN for 0.3 ms, and it settles at
    24.4 kN; the next impact settles it at 25.6 kN. The rig stops after that one: stopping on the
    transient censored time and impacts to the target in nine of ten bolted bundles."""
    from impactsim.diagnosis.generator import settled_crossing

    fs = 150000.0
    t = np.arange(0.0, 0.08, 1 / fs)
    pre = np.where(t < 0.02, 23400.0, np.where(t < 0.045, 24400.0, 25600.0))
    pre = pre + np.where((t > 0.02) & (t < 0.0203), 1500.0, 0.0)  # the pulse's lift
    pre = pre + np.random.default_rng(0).normal(0.0, 150.0, t.size)  # sensor noise
    i = settled_crossing(t, pre)
    assert t[np.argmax(pre >= 25000)] < 0.021  # a plain threshold takes the transient ...
    assert 0.045 <= t[i] < 0.0465  # ... the settled preload the step after it
    assert settled_crossing(t, np.minimum(pre, 24900.0)) is None


def test_bolted_runs_last_until_the_target_preload() -> None:
    """A tightening slowed by an effect runs past the base model's time (here: thread friction
    rising with preload, 25 kN only after ~0.64 s at fast speed, beyond the base's ~0.45 s) and
    stops shortly after the target, so the time to 25 kN is measured, not censored."""
    from impactsim.diagnosis.generator import STOP_AFTER_PRELOAD_N, _runs
    from impactsim.diagnosis.simulation import FmuSimulator

    run = _runs(0, 1.0)["bj_fast"]
    assert run.stop_preload_N == STOP_AFTER_PRELOAD_N and run.duration_s >= 1.0
    t, sig = FmuSimulator({"bj_fast": run}).run_one(
        "bj_fast", {"bolt.thread_friction_preload": 1.0, "bolt.tfp_rise": 0.5})
    t25 = t[np.argmax(sig["preload_N"] >= STOP_AFTER_PRELOAD_N)]
    assert sig["preload_N"].max() >= STOP_AFTER_PRELOAD_N and t25 > 0.55
    assert t[-1] == pytest.approx(t25 + run.stop_margin_s, abs=1e-4)


def test_rig_scoped_parameters_act_on_their_rig_only() -> None:
    from impactsim.diagnosis.simulation import BundleRun, FmuSimulator

    sim = FmuSimulator({"hb": BundleRun("hopkinson_bar", "medium", 0.03)})
    _, plain = sim.run_one("hb", {})
    _, other = sim.run_one("hb", {"bolted_joint:socket.k": 4e4})
    _, own = sim.run_one("hb", {"hopkinson_bar:socket.k": 4e4})
    assert np.array_equal(plain["torque_Nm"], other["torque_Nm"])
    assert not np.allclose(plain["torque_Nm"], own["torque_Nm"])


def test_the_reaction_column_only_on_request(tmp_path) -> None:
    """The simulator records the reaction torque on the holder always; a case carries it only
    where asked (a rig with a sensor at the grip), through the same chain as the torque."""
    def with_reaction(params):
        out = fake_simulator(params)
        for t, sig in out.values():
            sig["reaction_torque_Nm"] = np.full(t.size, -1.5)
        return out

    plain = read_case(generate_case(tmp_path / "a", None, seed=1, simulator=with_reaction))
    assert all("reaction_torque_Nm" not in b.data.columns for b in plain.bundles.values())
    sensed = read_case(generate_case(tmp_path / "b", None, seed=1, simulator=with_reaction, reaction=True))
    hb = sensed.bundles["hb_medium"]
    assert "reaction_torque_Nm" in hb.meta.columns and "reaction_torque_Nm" in hb.data.columns
    assert hb.data.reaction_torque_Nm.median() == pytest.approx(-1.5, abs=0.05)


def test_a_foreign_case_has_laws_the_diagnosis_can_neither_switch_nor_fit(tmp_path) -> None:
    """The foreign structure (STRUCTURES["foreign"]) changes parameters that no candidate
    switches, no base calibration or re-fit moves and no effect fits, so what it does to the
    records is structural error for the diagnosis; and it does something: the foreign control's
    medium-speed main peaks differ from the own control's by many standard errors."""
    from impactsim.calibration.bundles import DEFAULT_PARAMETERS
    from impactsim.calibration.features import main_impacts
    from impactsim.diagnosis.effects import BASE_REFIT, EFFECTS
    from impactsim.diagnosis.generator import STRUCTURES, answer_path
    from impactsim.pulses import detect_pulses

    foreign = set(STRUCTURES["foreign"])
    fitted = set(DEFAULT_PARAMETERS) | {k for r in BASE_REFIT.values() for k in r}
    for e in EFFECTS.values():
        fitted |= {e.flag, *e.parameters, *e.profile}
    assert foreign and not foreign & fitted
    peaks = {}
    for structure in ("own", "foreign"):
        case = generate_case(tmp_path / structure, None, seed=11, duration_scale=0.5,
                             bundles=["hb_medium"], structure=structure)
        answer = json.loads(answer_path(case).read_text())
        assert answer["structure"] == structure
        assert {k: answer["parameters"][k] for k in foreign & set(answer["parameters"])} == \
            ({} if structure == "own" else STRUCTURES["foreign"])
        b = read_case(case).bundles["hb_medium"]
        p = main_impacts(detect_pulses(b.data.time_s.to_numpy(), b.data.torque_Nm.to_numpy(),
                                       t_min=0.15))
        peaks[structure] = p.peak.to_numpy()
    own, other = peaks["own"], peaks["foreign"]
    se = np.hypot(own.std(ddof=1) / np.sqrt(own.size), other.std(ddof=1) / np.sqrt(other.size))
    assert own.size >= 5 and other.size >= 5
    assert abs(own.mean() - other.mean()) > 5 * se
