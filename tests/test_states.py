"""C&C²-Sequence classifier: synthetic cycles whose states are known by construction, and a
short real hammer + bar co-simulation checked against the physics of each state."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from impactsim.states import (
    IMPACTS,
    classify,
    follows_paper_order,
    jaw_parameters,
    runs_of,
    state_durations,
)

H, BETA, DT = 4e-3, 1.75, 1e-5
ROLES = {"hammer_w": "w_h", "anvil_w": "w_a", "engagement": "dz", "jaw_torque": "tau",
         "top_force": "ftop", "jaw_angle": "e"}
PARAMS = {"jaws.h": H, "jaws.beta": BETA, "jaws.phi_gap0": 1.0}


def _segments() -> list[tuple]:
    """(label, phase, angle change [rad], final relative speed [rad/s], final engagement
    [m], jaw-torque peak [N.m], anvil-top force peak [N]). The angle changes close each
    recoil (3 + 4 + 5 = 0) and each passage (6: beta; 1 + 2: pi - beta), so e crosses 0 and
    beta exactly at the segment ends, as the rules require."""
    seq: list[tuple] = []
    w = 100.0  # relative speed at the end of the run-down

    def impact(frac: float, peak: float, again: float | None = None) -> None:
        """`again`: engagement fraction of a re-impact that follows (the hammer stays engaged)."""
        nonlocal w
        de = 0.03 * w / 250.0  # the faces yield while the hammer's speed reverses
        kind = "3a" if frac < 0.3 else "3b" if frac < 0.8 else "3c"
        dz4, dz5 = (-0.2 * H, -0.4 * H) if again is None else (again * H, again * H)
        seq.extend([(kind, de, -0.16 * w, frac * H, peak, 0),
                    ("4", -2 * de, 0.0, dz4, 0, 0),
                    ("5", de, 0.08 * w, dz5, 0, 0)])
        w = 0.08 * w

    def jump(top: bool) -> None:
        nonlocal w
        seq.append(("6a" if top else "6b", BETA, 200.0, -0.1 * H, 0, 800.0 if top else 0))
        w = 200.0

    def approach(frac: float) -> None:
        nonlocal w
        seq.extend([("1", np.pi - BETA - 0.25, 235.0, frac * H, 0, 0),
                    ("2", 0.25, 250.0, frac * H, 0, 0)])
        w = 250.0

    impact(0.95, 300.0)  # start-up hit from the run-down and its recoil
    jump(True)  # the first jump-over activates the hammer mechanism
    approach(0.9)
    impact(0.9, 250.0)
    jump(False)
    approach(0.95)
    impact(0.95, 260.0, again=0.6)
    impact(0.6, 120.0)  # re-impact from state 5
    jump(True)
    approach(0.2)
    impact(0.2, 60.0)
    jump(False)
    approach(0.5)
    impact(0.5, 150.0)
    out: list[tuple] = [("2", "run-down", 1.0, 100.0, 0.9 * H, 0, 0)]
    phase = "run-down"
    for lab, *rest in seq:
        if lab.startswith("6"):
            phase = "hammer"
        out.append((lab, phase, *rest))
    return out


def synthetic() -> tuple[pd.DataFrame, np.ndarray, np.ndarray, list[tuple[str, float]]]:
    """Samples every DT of the segments; returns data, true states, true phases and the
    (label, duration) list."""
    t_parts, cols = [], {k: [] for k in ("w_h", "dz", "tau", "ftop", "e")}
    truth, phases, durations = [], [], []
    t0, w0, dz0, e0 = 0.0, 100.0, 0.9 * H, -1.0
    first = True
    for lab, phase, de, w1, dz1, peak, top in _segments():
        if lab == "2" and not first:
            w0 = w1  # the last ball-cam kick: speed steps up, then stays constant
        first = False
        d = 2.0 * de / (w0 + w1)  # linear speed from w0 to w1 turns the hammer by de
        n = max(1, int(round(d / DT)))
        s = (np.arange(n) + 0.5) / n
        t_parts.append(t0 + s * d)
        w = w0 + (w1 - w0) * s
        cols["w_h"].append(w)
        cols["e"].append(e0 + w0 * s * d + 0.5 * (w1 - w0) * s ** 2 * d)
        if lab in IMPACTS:
            dz0 = dz1  # the engagement hardly changes during the short contact
        cols["dz"].append(dz0 + (dz1 - dz0) * s)
        # impact torque: flat-topped lobe; anvil-top force: a landing near the passage's end
        cols["tau"].append(peak * np.clip(np.minimum(s, 1 - s) * 50, 0, 1) if peak else 0 * s)
        f = top * ((s > 0.8) & (s < 0.9)) if top else 0 * s
        cols["ftop"].append(f)
        if top:
            cols["dz"][-1] = np.where(f > 0, 1e-5, cols["dz"][-1])  # resting on the top
        truth += [lab] * n
        phases += [phase] * n
        durations.append((lab, n * DT))
        t0, w0, dz0, e0 = t0 + d, w1, dz1, e0 + de
    df = pd.DataFrame({"time": np.concatenate(t_parts),
                       **{k: np.concatenate(v) for k, v in cols.items()}})
    df["w_a"] = 0.0
    e_w = 0.5 * (BETA + np.pi)
    df["e"] = df["e"] - np.pi * np.floor((df["e"] - e_w) / np.pi + 1.0)
    return df, np.array(truth), np.array(phases), durations


def test_synthetic_cycles_are_labelled_as_constructed() -> None:
    df, truth, phases, _ = synthetic()
    lab = classify(df, ROLES, PARAMS)
    agree = np.mean(lab["state"].to_numpy() == truth)
    assert agree > 0.995, f"only {agree:.4f} of the samples agree"
    assert runs_of(list(lab["state"])) == runs_of(list(truth))
    assert np.mean(lab["phase"].to_numpy() == phases) > 0.999


def test_jaw_angle_is_rebuilt_from_the_speeds() -> None:
    df, truth, _, _ = synthetic()
    roles = {k: v for k, v in ROLES.items() if k != "jaw_angle"}
    lab = classify(df.drop(columns="e"), roles, {**PARAMS, "hammer.phi_start": 0.0})
    assert np.mean(lab["state"].to_numpy() == truth) > 0.995
    assert runs_of(list(lab["state"])) == runs_of(list(truth))


def test_state_durations_per_cycle() -> None:
    df, _, _, segs = synthetic()
    lab = classify(df, ROLES, PARAMS)
    tab = state_durations(df["time"], lab)
    # cycles: the first jump-over, then one per passage; the last is cut by the data end
    assert list(tab["sequence"]) == ["6a", "1-2-3c-4-5-6b", "1-2-3c-4-5-3b-4-5-6a",
                                     "1-2-3a-4-5-6b", "1-2-3b-4-5"]
    assert list(tab["complete"]) == [False, True, True, True, False]
    assert list(tab["kinds"]) == ["", "3c", "3c+3b", "3a", "3b"]
    assert list(tab["jump"]) == ["6a", "6b", "6a", "6b", ""]
    assert tab["follows_order"].all()
    # durations equal the constructed ones (within two samples for the lobe/contact edges)
    i_first_jump = next(i for i, (lab_, _) in enumerate(segs) if lab_.startswith("6"))
    cyc = segs[i_first_jump + 1:i_first_jump + 7]  # 1, 2, 3c, 4, 5, 6b
    row = tab.iloc[1]
    for lab_, d in cyc:
        assert row[lab_] == pytest.approx(d, abs=2.5 * DT), lab_
    assert row["t_end"] - row["t_start"] == pytest.approx(sum(d for _, d in cyc), abs=2 * DT)
    # the bare label array gives the same table
    bare = state_durations(df["time"].to_numpy(), lab["state"].to_numpy())
    pd.testing.assert_frame_equal(bare, tab)


def test_paper_order() -> None:
    assert follows_paper_order(["1", "2", "3c", "4", "5", "3b", "4", "5", "6a"])
    assert follows_paper_order(["1", "3a", "6b"])
    assert not follows_paper_order(["2", "1", "3c", "4", "5", "6a"])
    assert not follows_paper_order(["1", "2", "3c", "6a", "4"])
    assert not follows_paper_order(["1", "2", "4", "3c", "6a"])


def test_missing_signal_or_parameter_is_named() -> None:
    df, _, _, _ = synthetic()
    with pytest.raises(KeyError, match="top_force"):
        classify(df, {k: v for k, v in ROLES.items() if k != "top_force"}, PARAMS)
    with pytest.raises(KeyError, match="'ftop'.*not in the data"):
        classify(df.drop(columns="ftop"), ROLES, PARAMS)
    with pytest.raises(KeyError, match="jaws.beta"):
        classify(df, ROLES, {"jaws.h": H})


# ---------------------------------------------------------------- real co-simulation
FMUS = Path(__file__).resolve().parents[1] / "fmus"


@pytest.fixture(scope="module")
def bar_run() -> tuple[pd.DataFrame, dict[str, str], dict[str, float]]:
    from impactsim.master import Connection, Settings, SystemSpec, run

    hammer = FMUS / "HammerMechanism.fmu"
    out = ["socket_tau", "hammer_speed", "anvil_speed", "hammer_travel", "engagement",
           "jaw_torque", "top_force", "jaws.e"]
    spec = SystemSpec(
        fmus={"hammer": hammer, "joint": FMUS / "HopkinsonBar.fmu"},
        connections=[Connection.of("hammer.socket_tau", "joint.drive_tau"),
                     Connection.of("joint.drive_phi", "hammer.socket_phi"),
                     Connection.of("joint.drive_w", "hammer.socket_w")],
        algorithm="jacobi", stop_time=0.13, settings=Settings(step=1e-5, extrapolation=1),
        outputs=[f"hammer.{v}" for v in out] + ["joint.measured_torque"])
    df = run(spec).to_dataframe()
    signals = {"hammer_w": "hammer.hammer_speed", "anvil_w": "hammer.anvil_speed",
               "engagement": "hammer.engagement", "jaw_torque": "hammer.jaw_torque",
               "top_force": "hammer.top_force", "jaw_angle": "hammer.jaws.e",
               "travel": "hammer.hammer_travel", "torque": "joint.measured_torque"}
    return df, signals, jaw_parameters(hammer)


def test_real_cycles_follow_the_paper(bar_run) -> None:
    df, sig, p = bar_run
    lab = classify(df, sig, p)
    tab = state_durations(df["time"], lab)
    done = tab[tab["complete"]]
    assert len(done) >= 3
    assert done["follows_order"].all(), done["sequence"].tolist()
    assert (done["impacts"] >= 1).all() and (done["jump"] != "").all()
    # impact kinds are the engagement fraction at contact onset
    st = lab["state"].to_numpy()
    dz = df[sig["engagement"]].to_numpy()
    onsets = [i for i in range(1, st.size) if st[i] in IMPACTS and st[i - 1] != st[i]]
    assert len(onsets) >= 4
    for i in onsets:
        frac = dz[i] / p["jaws.h"]
        assert st[i] == ("3a" if frac < 0.3 else "3b" if frac < 0.8 else "3c")


def test_real_states_match_their_physics(bar_run) -> None:
    from impactsim.pulses import detect_pulses

    df, sig, p = bar_run
    lab = classify(df, sig, p)
    t = df["time"].to_numpy()
    st = lab["state"].to_numpy()
    tau, top = df[sig["jaw_torque"]].to_numpy(), df[sig["top_force"]].to_numpy()
    e, dz = df[sig["jaw_angle"]].to_numpy(), df[sig["engagement"]].to_numpy()
    x = df[sig["travel"]].to_numpy()
    w = (df[sig["hammer_w"]] - df[sig["anvil_w"]]).to_numpy()
    hammer = lab["phase"].to_numpy() == "hammer"
    # impacts: the jaw faces are in contact
    assert np.all(tau[np.isin(st, IMPACTS)] > 1.0)
    # jump-over: hammer jaw over the anvil jaw, above it or on its top, no face torque
    six = np.isin(st, ("6a", "6b"))
    assert np.all((e[six] >= 0) & (e[six] <= p["jaws.beta"]))
    assert np.all((dz[six] <= 0) | (top[six] > 0) | (np.abs(tau[six]) < 1.0))
    assert np.mean(dz[six] <= 0) > 0.5
    # spring relaxation: the hammer falls back into engagement and speeds up; recoil starts
    # with the hammer moving back
    bounds = np.flatnonzero(st[1:] != st[:-1]) + 1
    for a, b in zip(np.r_[0, bounds], np.r_[bounds, st.size], strict=True):
        if st[a] == "1" and hammer[a] and b < st.size:
            assert x[b - 1] < x[a] - 0.5 * p["jaws.h"] and w[b - 1] > w[a]
        if st[a] == "4" and hammer[a]:
            assert w[a] <= 0
        if st[a] == "6a":
            assert top[a:b].max() > 20.0
        if st[a] == "6b":
            assert top[a:b].max() <= 20.0
    # every measured torque pulse of the hammer phase comes from a labelled impact
    pulses = detect_pulses(t, df[sig["torque"]].to_numpy(), t_min=t[hammer][0])
    t_imp = t[np.isin(st, IMPACTS)]
    assert len(pulses) >= 3
    for tp in pulses["t_peak"]:
        assert np.min(np.abs(t_imp - tp)) < 5e-4


def test_real_run_without_jaw_angle(bar_run) -> None:
    df, sig, p = bar_run
    exact = classify(df, sig, p)["state"].to_numpy()
    rebuilt = classify(df.drop(columns=sig["jaw_angle"]),
                       {k: v for k, v in sig.items() if k != "jaw_angle"}, p)["state"].to_numpy()
    assert np.mean(exact == rebuilt) > 0.99
