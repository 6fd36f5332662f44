"""What the calibrated base model still misses on the bundles it was calibrated on. The base
calibration fits the key elements of each C&C² state on the features those states produce
(calibration.steps); a feature of a calibrate bundle that stays more than Z_STRUCTURE scatter
units off afterwards is not a parameter value the calibration could find but structure the base
model lacks: a law of one of the key elements acting in that state that the model does not
have. The report names them, with those key elements and what the calibration fitted for the
state, so that a gap there is read as structure and not credited to a candidate as evidence
of the base being right elsewhere.

The ranking holds every candidate to that (`unexplained`): a (state, feature) that is structure
on a calibrate bundle is credited to a candidate on the other bundles only if the candidate's
fit, which saw the calibrate bundles, accounts for it there too: brings it within Z_STRUCTURE,
or moves it at least half way towards the measurement without leaving it further off than it
was (a fit of a few evaluations overshoots: the end-to-end test's torsion mode took two ringing
rows from -20.9 to +6.5 and from -14.0 to +7.1 scatter units). An effect is one
mechanism in every bundle of its rig: where it is the cause of such a row, it removes it where
the calibration found it (the foreign tuning set's anvil, sag and backlash truths did, |z| 8.0 -> 1.0,
2.9 -> 0.3, 2.5 -> 0.3); a candidate that improves the row on the holdout but leaves it on the
calibrate bundle is moving its parameters to absorb a law the base model does not have (the
anvil's torsion mode on a no-effect case whose jaw contact follows another law: 3c hf_energy
3.94 -> 3.93 on the calibrate bundle, its holdout credit from that row). A candidate that cannot
act on the calibrate bundle's rig cannot explain what is structure there either."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from functools import lru_cache
from pathlib import Path

import numpy as np
import pandas as pd

from ..calibration.features import FEATURE_STATES
from ..config.schema import Cc2File, parse_doc
from ..config.yamlio import read_yaml
from ..paths import CONFIGS

Z_STRUCTURE = 2.0  # the calibrate bundle's features must come within this many scatter units
# feature rows that describe the whole run rather than one state
RUN_STATES = ("cycle", "run")
# what such a row shows, so that the report can name what the base lacks there: the states whose
# key elements produce it, and in words
RUN_FEATURES: dict[str, tuple[tuple[str, ...], str]] = {
    "peak_cv": ((), "the peaks' scatter from one passage to the next (the base model is "
                    "simulated without per-passage scatter, so its own is that of its impact "
                    "dynamics alone; `--jaw-scatter` adds the jaw contact's)"),
    "weak_per_cycle": (("4", "5", "3b"), "the partial re-impacts after the recoil"),
    "impact_interval": (FEATURE_STATES["interval_mean"], "the cycle's timing"),
    "peak_trend": ((), "a drift of the peaks over the run (the motor and battery act in every "
                       "state)"),
    "interval_trend": ((), "a drift of the impact interval over the run (the motor and battery "
                           "act in every state)"),
}


@lru_cache(maxsize=8)
def key_elements_by_state(joint: str | None = None, cc2_file: str = str(CONFIGS / "cc2.yaml")
                          ) -> dict[str, tuple[str, ...]]:
    """C&C² state -> the key elements of configs/cc2.yaml acting in it on the joint preset
    `joint` (None: all), without those acting in every state (the motor, the gear and the
    shafts would name every state alike)."""
    cfg = parse_doc(read_yaml(Path(cc2_file)), Cc2File)
    here = [ke for ke in cfg.key_elements if joint is None or ke.joints is None or joint in ke.joints]
    n_states = len(set().union(*(set(ke.states) for ke in here))) if here else 0
    out: dict[str, list[str]] = {}
    for ke in here:
        if len(set(ke.states)) < n_states:
            for state in ke.states:
                out.setdefault(state, []).append(f"{ke.kind} {ke.name}")
    return {state: tuple(v) for state, v in out.items()}


def structure_left(loc: pd.DataFrame, calibrated_on: Sequence[str],
                   steps: Sequence[Mapping], joints: Mapping[str, str | None]) -> list[dict]:
    """Every feature of a calibrate bundle more than Z_STRUCTURE off after the calibration,
    largest first: its state, z, the key elements acting there on the bundle's joint
    (`joints`: bundle -> joint preset) and the parameters the calibration fitted for that
    state (`steps`: base.per_state)."""
    if loc is None or not len(loc) or not calibrated_on:
        return []
    rows = _beyond(loc, calibrated_on)
    out = []
    for r in rows.reindex(rows.z.abs().sort_values(ascending=False).index).itertuples():
        state = str(r.state)
        whole_run = state in RUN_STATES
        fitted = sorted({p for s in steps for p in s.get("fitted", [])
                         if whole_run or state in s.get("states", [])})
        elements = key_elements_by_state(joints.get(r.bundle))
        states, reading = RUN_FEATURES.get(str(r.feature), ((), "")) if whole_run else ((state,), "")
        out.append({"bundle": r.bundle, "state": state, "feature": r.feature, "z": float(r.z),
                    "key_elements": list(dict.fromkeys(k for st in states for k in elements.get(st, ()))),
                    "calibrated": fitted, **({"reading": reading} if reading else {})})
    return out


def structure_sentence(left: Sequence[Mapping]) -> str:
    """The report's words for structure_left ('' when nothing is left)."""
    if not left:
        return (f"After the base calibration every feature of the calibrate bundles is within "
                f"{Z_STRUCTURE:g} scatter units.")
    shown = "; ".join(f"{x['bundle']} {x['state']} {x['feature']} (z {x['z']:+.1f})" for x in left[:6])
    firsts = {x["state"]: x["key_elements"] for x in reversed(left) if x["state"] not in RUN_STATES}
    where = "; ".join(f"{s}: {', '.join(ke) or 'no key element of its own'}"
                      for s, ke in sorted(firsts.items()))
    return (f"After the base calibration {len(left)} feature(s) of the calibrate bundles stay more "
            f"than {Z_STRUCTURE:g} scatter units off: {shown}. The calibration fitted "
            f"{', '.join(sorted({p for x in left for p in x['calibrated']})) or 'nothing'} for "
            f"these states and could not bring them in: this is structure the base model lacks"
            + (f" at the key elements of those states ({where})" if where else "")
            + _run_words(left)
            + ", not a parameter value; a candidate that absorbs it is not shown to be the "
            "effect by that.")


def _run_words(left: Sequence[Mapping]) -> str:
    """The whole-run rows in words: what each shows, or that the impacts vary over the run
    otherwise."""
    run = [x for x in left if x["state"] in RUN_STATES]
    if not run:
        return ""
    said = dict.fromkeys(x.get("reading") or f"how {x['feature']} varies over the run" for x in run)
    ke = dict.fromkeys(k for x in run for k in x["key_elements"])
    return (" and in " + "; ".join(said)
            + (f" (key elements {', '.join(ke)})" if ke else ""))


def flagged(table: pd.DataFrame, calibrate: Sequence[str]) -> dict[tuple[str, str], list[str]]:
    """(state, feature) -> the calibrate bundles on which the localisation `table` has it more
    than Z_STRUCTURE off: the structure the base calibration left."""
    rows = _beyond(table, calibrate)
    out: dict[tuple[str, str], list[str]] = {}
    for b, s, f in zip(rows.bundle, rows.state, rows.feature):
        out.setdefault((str(s), str(f)), []).append(str(b))
    return out


def unexplained(before: pd.DataFrame, after: pd.DataFrame, calibrate: Sequence[str]
                ) -> frozenset[tuple[str, str]]:
    """The structure rows of `before` (the model every candidate is judged against) that a
    candidate with the localisation table `after` leaves: on some calibrate bundle where
    `before` has the row more than Z_STRUCTURE off, `after` does not account for it (`accounts`)."""
    z0 = before.set_index(["bundle", "state", "feature"]).z
    z1 = after.set_index(["bundle", "state", "feature"]).z
    left = set()
    for row, bundles in flagged(before, calibrate).items():
        for b in bundles:
            if not accounts(float(z0[(b, *row)]), float(z1.get((b, *row), np.nan))):
                left.add(row)
    return frozenset(left)


def accounts(z_before: float, z_after: float) -> bool:
    """A row z_before scatter units off is accounted for at z_after: within Z_STRUCTURE, or
    moved at least half way towards the measurement (z = 0) and no further off than before."""
    if not np.isfinite(z_after):
        return False
    if abs(z_after) <= Z_STRUCTURE:
        return True
    return z_before * (z_before - z_after) >= 0.5 * z_before**2 and abs(z_after) < abs(z_before)


def _beyond(table: pd.DataFrame, calibrate: Sequence[str]) -> pd.DataFrame:
    """The rows of the calibrate bundles more than Z_STRUCTURE scatter units off."""
    return table[table.bundle.isin(list(calibrate)) & (table.z.abs() > Z_STRUCTURE)]
