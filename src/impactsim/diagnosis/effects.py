"""The candidate unmodelled effects: their vocabulary (names and key elements from
../shared/specs/diagnosis.md, flags and parameters from modelica/README.md), the base parameters a
candidate may re-fit, and where each one's physics should show (SIGNATURE_ROWS, which the
ranking credits it on: ranking.py). Fitting a candidate: fit.py."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pandas as pd


@dataclass(frozen=True)
class Effect:
    name: str
    key_element: str
    flag: str  # Boolean FMU parameter that switches it on
    parameters: dict[str, tuple[float, float, float]]  # name -> (default, lower, upper)
    rigs: tuple[str, ...]  # rigs on which it can act at all
    # calibrated base parameters the base calibration bends to absorb this effect on the
    # `calibrate` bundles; profiled (re-fitted for every value of the effect's own parameters)
    profile: tuple[str, ...] = ()

    def on(self, base: Mapping[str, float], values: Mapping[str, float]) -> dict[str, float]:
        """The parameters of a run with this effect switched on at `values` over `base`."""
        return {**base, self.flag: 1.0, **values}


# names and key elements: ../shared/specs/diagnosis.md; flags and parameters: modelica/README.md
EFFECTS: dict[str, Effect] = {e.name: e for e in [
    Effect("thread_friction_preload", "WSP thread", "bolt.thread_friction_preload",
           {"bolt.tfp_rise": (0.3, 0.0, 1.5), "bolt.tfp_F": (1e4, 1e3, 5e4)}, ("bolted_joint",)),
    Effect("battery_sag", "C motor / battery", "motor.battery_sag",
           {"motor.sag_V_per_kJ": (20.0, 0.0, 200.0)}, ("hopkinson_bar", "bolted_joint"), ("motor.d_m",)),
    # a clearance softens the socket's pulse and takes energy out at its take-up impact: the
    # calibration absorbed it into the socket stiffness on the first benchmark set (socket.k 12600
    # against 15000) and into the jaw damping on the second (jaws.c 0.64 against 0.30)
    Effect("socket_backlash", "WSP socket drive", "socket.socket_backlash",
           {"socket.b": (0.02, 0.0, 0.1)}, ("hopkinson_bar", "bolted_joint"), ("socket.k", "jaws.c")),
    Effect("jaw_edge_contact", "WSP hammer-anvil jaws", "jaws.jaw_edge_contact",
           {"jaws.edge_chamfer": (8e-4, 0.0, 2e-3)},
           ("hopkinson_bar", "bolted_joint"), ("jaws.c",)),
    Effect("stribeck_thread", "WSP thread / head", "bolt.stribeck_thread",
           {"bolt.stribeck_peak": (0.6, 0.0, 2.0), "bolt.stribeck_w": (3.0, 0.3, 20.0)}, ("bolted_joint",)),
    Effect("anvil_torsion_mode", "CSS anvil / output shaft", "anvil.anvil_torsion_mode",
           {"anvil.k_t": (3e4, 5e3, 2e5), "anvil.jaw_fraction": (0.6, 0.2, 0.9)},
           ("hopkinson_bar", "bolted_joint")),
    Effect("head_misalignment", "WSP bolt head / washer", "bolt.head_misalignment",
           # mis_phi = 0 divides by zero in the model (phi / mis_phi): keep it strictly positive
           {"bolt.mis_phi": (0.1, 0.005, 0.5)}, ("bolted_joint",)),
    # a hand, not a mount: operator stiffness at a pistol grip is 12-17 N·m/rad, damping about
    # 0.4 N·m·s/rad (modelica/README.md, Lin, Radwin & Richard 2003); the bounds allow a grip
    # 12x stiffer. At the former bound of 1000 N·m/rad the housing (0.02 kg·m²) resonates at 36 Hz,
    # on the impact rate itself: a fit there moved the impact interval and ranked within the margin
    # of the jaw-edge contact on its case, as something no hand does
    Effect("hand_reaction", "C user / housing", "housing.hand_reaction",
           {"housing.k_hand": (15.0, 5.0, 200.0), "housing.d_hand": (0.4, 0.05, 10.0)},
           ("hopkinson_bar", "bolted_joint")),
]}

# Base parameters a candidate may re-fit (spec: "and, if the report says so, re-fit base
# parameters"), per rig: the structure of the rig that the `calibrate` bundles (the bar) cannot
# determine. On the bolted joint the bolt-head inertia and the socket-to-head stiffness set the
# width and height of the thread-torque pulse (the examples' pulses are narrower and higher than
# the base's); they are not any candidate's physics. Names are "rig:parameter" (simulation.py
# applies them to that rig's runs only); (lower, upper), fitted in log scale from the base value.
# The control candidate CONTROL re-fits exactly these and nothing else; every candidate gets the
# same freedom plus its own parameters, and is judged against the control.
BASE_REFIT: dict[str, dict[str, tuple[float, float]]] = {
    "bolted_joint": {"boltHead.J": (3e-5, 1e-3), "socket.k": (3e3, 1e5)},
}
# boltHead.J from 3e-5, not lower: the sticking thread and head friction (regularised Coulomb)
# is a stiff mode of rate ~ (friction slope) / J, and the FMU's explicit solver took 6x longer
# at 1e-5 than at 3e-5 (16 s instead of 2.5 s per bolted bundle): one such corner of the
# control's grid, inherited by every candidate, doubled a whole diagnosis. Since the runtime
# takes RODAS4 steps while stiff (runtime/README.md), a 0.59 s bolted run costs 3.1 s at 3e-5
# and 3.5 s at 1e-5. Tried at 1e-5 (benchmarks/README.md): the examples' control left this
# bound for socket.k's upper one, and on ex_stribeck the thread friction rising with preload
# came within the margin of Stribeck: kept
CONTROL = "base_refit"

def refit_space(rigs: set[str], base: Mapping[str, float], defaults: Mapping[str, float]
                ) -> dict[str, tuple[float, float, float]]:
    """The re-fit parameters of the given rigs as {"rig:name": (start, lower, upper)}, started at
    the calibrated base value of the name if it has one, else at the FMU default `defaults`."""
    out = {}
    for rig in sorted(rigs):
        for name, (lo, hi) in BASE_REFIT.get(rig, {}).items():
            start = float(base.get(name, defaults.get(name, np.sqrt(lo * hi))))
            out[f"{rig}:{name}"] = (float(np.clip(start, lo, hi)), lo, hi)
    return out


# "where it should show", ../shared/specs/diagnosis.md: shown next to the ranking in the report
SIGNATURES = {
    "thread_friction_preload": "thread-torque maxima rising over the tightening; preload gain per impact "
                               "falling faster than the base model",
    "battery_sag": "peak torque trending down, impact interval growing",
    "socket_backlash": "delayed torque rise, lower and wider pulses, ringing after the pulse",
    "jaw_edge_contact": "bimodal or wider peak distribution, weak pulses, speed dependence of peaks",
    "stribeck_thread": "start of each bolt rotation, stick-slip, thread-torque shape",
    "anvil_torsion_mode": "high-frequency vibration during the pulse and in the abatement after it",
    "head_misalignment": "soft, smooth start of the preload rise, then the base slope",
    "hand_reaction": "recoil and re-acceleration phases (states 4-5), low-frequency modulation of peaks",
}

# ... and as the (state, feature) rows a candidate is credited with (significance rule in
# ranking.py): the spec's words as features, and where the effect's physics puts it beyond them.
# Stribeck acts where the bolt starts to turn and where it sticks and creeps ("stick-slip"): the
# thread-torque shape of the impact and the static thread torque per newton of preload between
# impacts (state 5). TFP: the two trends over the tightening the spec names, and the static
# thread torque too, since a friction that rises with preload is also the friction that holds
# the bolt between impacts: its level (static_thread_slope, shared with Stribeck) and how it
# changes with preload (static_ratio_trend: it falls as the preload grows, where a speed-only
# Stribeck friction scales it alike at every preload). On the own TFP case's holdout bj_fast
# the trends the spec names stay within the measured scatter (the maxima scatter with the
# blows), and the static level carries 74 of its 81 delta chi². Sharing that row made the two
# tie on it when TFP raised the Coulomb coefficient alone: ex_stribeck then went to TFP (135.5
# against 135.1, ranked by credited delta chi²). TFP now raises the viscous part as well, so it
# cannot mimic a breakaway peak without moving the thread-torque maxima, and significant
# candidates are ranked by their delta chi² over the whole holdout.
# Backlash: "delayed torque rise" includes how the rise ends: the clearance closes at speed, a
# secondary impact that steps the torque up, which shows as energy above 5 kHz within the pulse
# (on the project's own backlash case that row carries 121 of its 163 holdout delta chi²; the
# 10-90 % rise time alone barely moves).
SIGNATURE_ROWS: dict[str, frozenset[tuple[str, str]]] = {k: frozenset(v) for k, v in {
    "thread_friction_preload": [("tightening", "thread_peak_trend"), ("tightening", "gain_trend"),
                                ("5", "static_ratio_trend"), ("5", "static_thread_slope")],
    "battery_sag": [("cycle", "peak_trend"), ("cycle", "interval_trend"), ("3c", "peak_torque"),
                    ("cycle", "impact_interval")],
    "socket_backlash": [("3c", "rise_time"), ("3c", "peak_torque"), ("3c", "pulse_duration"),
                        ("3c", "hf_energy"), ("4", "abatement_rms"), ("4", "undershoot"), ("4", "hf_energy"),
                        ("4", "decay_time")],
    "jaw_edge_contact": [("cycle", "peak_cv"), ("cycle", "weak_per_cycle"), ("3a", "weak_peak"),
                         ("3b", "weak_peak"), ("3c", "peak_torque")],
    "stribeck_thread": [("3c", "thread_rise_time"), ("3c", "thread_width"), ("3c", "thread_ratio"),
                        ("3c", "thread_peak"), ("5", "static_thread_slope")],
    "anvil_torsion_mode": [("3c", "hf_energy"), ("4", "hf_energy"), ("4", "abatement_rms"),
                           ("4", "undershoot")],
    "head_misalignment": [("tightening", "start_gain_ratio"), ("tightening", "preload_gain"),
                          ("tightening", "gain_trend"), ("tightening", "time_to_preload"),
                          ("tightening", "impacts_to_preload")],
    "hand_reaction": [("4", "abatement_rms"), ("4", "undershoot"), ("5", "quiet_rms"),
                      ("cycle", "peak_cv"), ("cycle", "impact_interval"), ("cycle", "reaction_mean"),
                      ("cycle", "reaction_swing")],
}.items()}


def signature_mask(table: pd.DataFrame, name: str) -> np.ndarray:
    """Rows of a localisation table in `name`'s SIGNATURE_ROWS (every row for a name without
    one, e.g. a test's stand-in candidate)."""
    rows = SIGNATURE_ROWS.get(name)
    if rows is None:
        return np.ones(len(table), dtype=bool)
    return rows_mask(table, rows)


def rows_mask(table: pd.DataFrame, rows: frozenset[tuple[str, str]]) -> np.ndarray:
    """Rows of a localisation table whose (state, feature) is in `rows`."""
    return np.array([(s, f) in rows for s, f in zip(table.state, table.feature)], dtype=bool)
