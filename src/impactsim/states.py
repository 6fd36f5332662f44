"""C&C²-Sequence states of the activated hammer mechanism, sample by sample (paper Sect. 3.2.1,
Fig. 11; `../shared/notes/physics.md`).

The model has no discrete states (as in the paper, the states come out of a continuous model), so
they are recovered from the FMU outputs. Inputs per sample: relative hammer speed
`w = hammer_w - anvil_w`, engagement depth `dz = h - travel`, jaw contact torque `tau`, anvil-top
force `f_top`, and the angle `e` of the hammer jaw face past the nearest anvil jaw face (the
`jaw_angle` signal, `hammer.jaws.e`; if it is not recorded it is rebuilt by integrating `w` with
the jaw geometry of `JawContact` and re-anchored to e = 0 at every impact onset, where the faces
touch). Parameters: jaw height `jaws.h`, overlap angle `jaws.beta`, `jaws.phi_gap0` (FMU start
values, see `jaw_parameters`) and the thresholds of `DEFAULTS`.

Events first, then the states between them:

- **Face contact**: `tau > tau_contact` with `dz > 0` and no top contact (`f_top <= f_top`).
  An **impact** is a run of face-contact samples whose peak reaches `tau_impact`. State 3 lasts
  from the contact onset to the end of the main lobe (torque back below 10 % of the impact's peak,
  the pulse rule of `impactsim.pulses`); its kind is the engagement fraction `dz/h` at the onset:
  < `edge` (0.3) -> **3a** edge hit, < `partial` (0.8) -> **3b** partial, else **3c** full impact.
- **Jump-over (6)**: the hammer jaw is angularly over the anvil jaw (`0 < e < beta`) without face
  contact, above the jaw height (`dz <= 0`) or on the anvil top (`f_top > f_top`), and it leaves
  the overlap forwards (`e >= beta`; a stretch still open at the end of the data counts too).
  It starts at the first such sample after the stretch's last face contact and ends when the
  hammer has passed the anvil jaw. **6a** if the anvil-top force exceeds `f_top` anywhere in it
  (friction contact on the top), else **6b** (free jump-over). The whole jump-over gets one label.
- After an impact, until the next impact or jump-over: **4** recoil (WSP disbanded, hammer
  moving back or held against the anvil, `w <= 0`) up to the last sample with `w <= 0`, then
  **5** (the hammer accelerated forwards again while the spring is still compressed).
  A further impact from 5 is a new 3x in the same cycle (the paper's 5 -> 3b).
- After a jump-over, until the next event: **1** spring relaxation (the spring drives the hammer
  back into engagement through the ball cam and accelerates it), then **2**: the trailing stretch
  before the next impact over which `w` stays within `speed_tol` (3 %) of its value just
  before the impact onset (acceleration finished, approximately constant speed). No impact next -> all 1.
- Before the first event the hammer only turns the joint (labelled "2", transmission at about
  constant speed).
- **Phase**: "hammer" from the start of the first jump-over, when the torque has reached the
  threshold at which the ball cam pushes the hammer out of engagement and the mechanism is
  activated (paper Sect. 3.2); "run-down" before (the tool works like a screwdriver; a first hit
  from spinning up, and its recoil, are run-down). Without any jump-over, from the first impact.
- **Cycles**: the sequence is finished after 6a/6b, so a cycle runs from the end of one
  jump-over to the end of the next (1 -> 2 -> 3x -> 4 -> 5 [-> 3x -> 4 -> 5] -> 6x); cycle 0
  is the first jump-over, -1 the run-down; only cycles with both ends inside the data are
  `complete`.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

STATES = ("1", "2", "3a", "3b", "3c", "4", "5", "6a", "6b")
IMPACTS = ("3a", "3b", "3c")
JUMPS = ("6a", "6b")
REQUIRED_ROLES = ("hammer_w", "anvil_w", "engagement", "jaw_torque", "top_force")
JAW_PARAMETERS = ("jaws.h", "jaws.beta", "jaws.phi_gap0", "hammer.phi_start", "anvil.phi_start")
DEFAULTS: dict[str, float] = {
    "tau_contact": 1.0,  # N.m: face contact (top friction alone stays below 0.05 N.m at f_top)
    "tau_impact": 20.0,  # N.m: a contact is an impact if its peak reaches this (pulse threshold)
    "f_top": 20.0,  # N: anvil-top contact
    "edge": 0.3,  # engagement fraction at onset: < edge -> 3a
    "partial": 0.8,  # < partial -> 3b, else 3c
    "speed_tol": 0.03,  # state 2: relative speed within 3 % of the speed at impact
    "lobe": 0.1,  # end of the impact's main lobe: torque below 10 % of its peak
}
# the paper's order within one cycle (Fig. 11): 1, 2, impacts with recoil/re-acceleration, 6
PAPER_ORDER = re.compile(r"^(1-)?(2-)?(3[abc]-(4-)?(5-)?)*(6[ab]-)?$")


def jaw_parameters(fmu: Path, overrides: Mapping[str, float] | None = None,
                   names: Sequence[str] = JAW_PARAMETERS) -> dict[str, float]:
    """The classifier's geometry parameters (or other `names`): start values of the hammer
    FMU's modelDescription, with `overrides` (the run's parameter values, FMU names) applied."""
    from fmpy import read_model_description

    md = read_model_description(str(fmu))
    start = {v.name: v.start for v in md.modelVariables}
    out: dict[str, float] = {}
    for name in names:
        if overrides is not None and name in overrides:
            out[name] = float(overrides[name])
        elif start.get(name) is not None:
            out[name] = float(start[name])
        elif name.startswith("jaws."):
            raise ValueError(f"{fmu}: no parameter {name!r} (needed to classify C&C² states); "
                             "pass it in params")
    return out


def _wrap(u: np.ndarray, beta: float) -> np.ndarray:
    """JawContact's nearest-face offset: e in (e_w - pi, e_w], e_w = (beta + pi)/2."""
    e_w = 0.5 * (beta + np.pi)
    return u - np.pi * np.floor((u - e_w) / np.pi + 1.0)


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """Inclusive [start, end] index pairs of the True runs of `mask`."""
    m = np.concatenate([[False], mask, [False]]).astype(np.int8)
    d = np.diff(m)
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1) - 1, strict=True))


def _column(df: pd.DataFrame, signals: Mapping[str, str], role: str) -> np.ndarray:
    if role not in signals:
        raise KeyError(f"classify: no signal for role {role!r} (roles needed: "
                       f"{list(REQUIRED_ROLES)}; given: {sorted(signals)})")
    name = signals[role]
    if name not in df.columns:
        raise KeyError(f"classify: column {name!r} (role {role!r}) not in the data; columns: "
                       f"{list(df.columns)}")
    return df[name].to_numpy(dtype=float)


def _impacts(tau: np.ndarray, dz: np.ndarray, face: np.ndarray, h: float,
             p: Mapping[str, float]) -> list[tuple[int, int, str]]:
    """(onset, end of main lobe (exclusive), kind) of each impact."""
    out = []
    for a, b in _runs(face):
        ip = a + int(np.argmax(tau[a:b + 1]))
        peak = tau[ip]
        if peak < p["tau_impact"]:
            continue
        below = np.flatnonzero(tau[ip:b + 1] < p["lobe"] * peak)
        end = ip + int(below[0]) if below.size else b + 1
        frac = dz[a] / h
        kind = "3a" if frac < p["edge"] else "3b" if frac < p["partial"] else "3c"
        out.append((int(a), int(end), kind))
    return out


def _jaw_angle(t: np.ndarray, w: np.ndarray, onsets: Sequence[int], beta: float,
               theta0: float, phi_gap0: float) -> np.ndarray:
    """e from the integrated relative speed; the offset is reset at each impact onset, where the
    faces touch (e = 0), so integration errors do not accumulate over cycles."""
    # the trapezoidal integral of w from t[0] (scipy's cumulative_trapezoid, operation by operation)
    theta = np.concatenate(([0.0], np.cumsum(np.diff(t) * (w[1:] + w[:-1]) / 2.0)))
    e = _wrap(theta0 + theta - phi_gap0, beta)
    bounds = [*onsets, len(t)]
    for a, b in zip(bounds[:-1], bounds[1:], strict=True):
        off = -(((e[a] + 0.5 * np.pi) % np.pi) - 0.5 * np.pi)  # nearest face: e[a] -> 0
        e[a:b] = _wrap(e[a:b] + off, beta)
    return e


def _jumps(e: np.ndarray, dz: np.ndarray, ftop: np.ndarray, face: np.ndarray, beta: float,
           p: Mapping[str, float]) -> list[tuple[int, int, str]]:
    """(start, end (exclusive), kind) of each jump-over."""
    n = len(e)
    out = []
    for s, q in _runs((e > 0) & (e < beta)):
        if q + 1 < n and e[q + 1] < beta:
            continue  # left the overlap backwards (recoil): no jump-over
        faces = np.flatnonzero(face[s:q + 1])
        lo = s + (int(faces[-1]) + 1 if faces.size else 0)
        cand = np.flatnonzero((dz[lo:q + 1] <= 0) | (ftop[lo:q + 1] > p["f_top"]))
        if cand.size == 0:
            continue
        j0 = lo + int(cand[0])
        kind = "6a" if np.any(ftop[j0:q + 1] > p["f_top"]) else "6b"
        out.append((j0, q + 1, kind))
    return out


def classify(df: pd.DataFrame, signals: Mapping[str, str], params: Mapping[str, Any]
             ) -> pd.DataFrame:
    """State of every sample of `df` (a Result.to_dataframe(): column "time" plus signals).
    `signals` maps roles (hammer_w, anvil_w, engagement, jaw_torque, top_force, optional
    jaw_angle) to columns; `params` holds jaws.h, jaws.beta, jaws.phi_gap0 (see
    `jaw_parameters`) and optionally thresholds overriding `DEFAULTS`.
    Returns a DataFrame on df's index: `state` (labels of STATES), `phase` ("run-down" or
    "hammer") and `cycle` (-1 in run-down). Rules: module docstring."""
    p = {**DEFAULTS, **{k: float(v) for k, v in params.items() if k in DEFAULTS}}
    try:
        h, beta = float(params["jaws.h"]), float(params["jaws.beta"])
    except KeyError as e:
        raise KeyError(f"classify: parameter {e.args[0]!r} missing (needed: jaws.h, jaws.beta, "
                       "jaws.phi_gap0; see jaw_parameters)") from None
    t = df["time"].to_numpy(dtype=float)
    w = _column(df, signals, "hammer_w") - _column(df, signals, "anvil_w")
    dz = _column(df, signals, "engagement")
    tau = _column(df, signals, "jaw_torque")
    ftop = _column(df, signals, "top_force")
    n = len(t)
    face = (tau > p["tau_contact"]) & (dz > 0) & (ftop <= p["f_top"])
    impacts = _impacts(tau, dz, face, h, p)
    if "jaw_angle" in signals and signals["jaw_angle"] in df.columns:
        e = df[signals["jaw_angle"]].to_numpy(dtype=float)
    else:
        theta0 = float(params.get("hammer.phi_start", 0.0)) - float(params.get("anvil.phi_start",
                                                                               0.0))
        e = _jaw_angle(t, w, [a for a, _, _ in impacts], beta, theta0,
                       float(params["jaws.phi_gap0"]))
    jumps = _jumps(e, dz, ftop, face, beta, p)

    state = np.full(n, "2", dtype="<U2")
    phase = np.full(n, "run-down", dtype="<U8")
    cycle = np.full(n, -1, dtype=int)
    events = sorted(impacts + jumps)
    bounds = [*(a for a, _, _ in events), n]
    for (a, b, kind), nxt in zip(events, bounds[1:], strict=True):
        b = min(b, nxt)
        state[a:b] = kind
        if nxt <= b:
            continue
        if kind in IMPACTS:  # 4 up to the last sample moving back, then 5
            back = np.flatnonzero(w[b:nxt] <= 0)
            k = b + int(back[-1]) + 1 if back.size else b
            state[b:k], state[k:nxt] = "4", "5"
        else:  # 1, then 2 on the trailing constant-speed stretch before an impact
            m = nxt
            if nxt < n and _impact_at(events, nxt):
                w_on = w[nxt - 1]  # the last sample before the faces touch
                off = np.flatnonzero(np.abs(w[b:nxt] - w_on) > p["speed_tol"] * abs(w_on))
                m = b + int(off[-1]) + 1 if off.size else b
            state[b:m], state[m:nxt] = "1", "2"
    start = jumps[0][0] if jumps else impacts[0][0] if impacts else n
    phase[start:] = "hammer"
    cycle[start:] = 0
    for _, end, _ in jumps:
        if end < n:
            cycle[end:] += 1
    return pd.DataFrame({"state": state, "phase": phase, "cycle": cycle}, index=df.index)


def _impact_at(events: Sequence[tuple[int, int, str]], i: int) -> bool:
    return any(a == i and k in IMPACTS for a, _, k in events)


def _cycle_table(labels: pd.DataFrame | Sequence[str] | np.ndarray) -> pd.DataFrame:
    """state/phase/cycle columns from a classify() result or from bare labels (phase "hammer"
    from the first jump-over, else the first impact; cycles split after each jump-over)."""
    if isinstance(labels, pd.DataFrame):
        return labels.reset_index(drop=True)
    s = np.asarray(labels, dtype=str)
    jump = np.isin(s, JUMPS)
    first = np.flatnonzero(jump if jump.any() else np.isin(s, IMPACTS))
    cyc = np.full(s.size, -1, dtype=int)
    if first.size:
        ends = np.flatnonzero(jump[:-1] & ~jump[1:]) + 1
        cyc[first[0]:] = 0
        for i in ends:
            cyc[i:] += 1
    phase = np.where(cyc >= 0, "hammer", "run-down")
    return pd.DataFrame({"state": s, "phase": phase, "cycle": cyc})


def runs_of(states: Sequence[str]) -> list[str]:
    """Run-length encoding: ['1', '1', '2', '3c'] -> ['1', '2', '3c']."""
    return [s for i, s in enumerate(states) if i == 0 or states[i - 1] != s]


def follows_paper_order(sequence: Sequence[str]) -> bool:
    """True if the state runs of one cycle follow Fig. 11: 1, 2, (3x, 4, 5)*, 6x, any of them
    possibly empty."""
    return PAPER_ORDER.match("".join(f"{s}-" for s in sequence)) is not None


def state_durations(t: np.ndarray | pd.Series, labels: pd.DataFrame | Sequence[str] | np.ndarray
                    ) -> pd.DataFrame:
    """One row per impact cycle of the hammer phase: cycle, t_start, t_end, complete, impacts
    (count), kinds ("3c", "3b+3b"), jump ("6a"/"6b"/""), sequence ("1-2-3c-4-5-6a"),
    follows_order, and the time spent in each state (columns "1" ... "6b", seconds). A sample
    stands for the time to the next sample."""
    t = np.asarray(t, dtype=float)
    tab = _cycle_table(labels)
    if len(tab) != t.size:
        raise ValueError(f"state_durations: {t.size} times but {len(tab)} labels")
    dt = np.append(np.diff(t), 0.0)
    last = int(tab["cycle"].max()) if len(tab) else -1
    rows = []
    for c in range(last + 1):
        idx = np.flatnonzero(tab["cycle"].to_numpy() == c)
        if idx.size == 0:
            continue
        st = tab["state"].to_numpy()[idx]
        seq = runs_of(list(st))
        kinds = [s for s in seq if s in IMPACTS]
        jumps = [s for s in seq if s in JUMPS]
        row: dict[str, Any] = {
            "cycle": c, "t_start": float(t[idx[0]]),
            "t_end": float(t[min(idx[-1] + 1, t.size - 1)]),
            "complete": bool(c > 0 and c < last), "impacts": len(kinds),
            "kinds": "+".join(kinds), "jump": jumps[-1] if jumps else "",
            "sequence": "-".join(seq), "follows_order": follows_paper_order(seq)}
        for s in STATES:
            row[s] = float(dt[idx][st == s].sum())
        rows.append(row)
    cols = ["cycle", "t_start", "t_end", "complete", "impacts", "kinds", "jump", "sequence",
            "follows_order", *STATES]
    return pd.DataFrame(rows, columns=cols)
