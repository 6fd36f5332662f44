"""Identifiability first: before any fit, can a candidate change the case's own bundles at all?

Each candidate is simulated once at a plausible magnitude, its parameters' nominal values
(effects.EFFECTS: the nominal effect of modelica/README.md, e.g. a hand of 15 N·m/rad), with the
calibrated base parameters, on every bundle of the rigs it acts on; beside it the base once more
with its parameters changed by REDRAW of themselves (what the impacts' chaos alone moves, as in
stability.py). A row (bundle, state, feature) of the candidate's signature (effects.
SIGNATURE_ROWS, the rows the ranking would credit it on) is *changed* if the candidate moves its
value by more than THRESHOLD measured scatters of that row (features.py: the cycle-to-cycle
standard deviation of a per-cycle feature, the standard error of a per-bundle one) and by more
than twice what the redraw moves it. A candidate without a changed row is not identifiable from
these signals: it is not fitted, is listed in the ranking with "identifiable": false and the
reason, and is never the verdict. Only simulated values and the measured scatter enter, no
measured value: the check fits nothing, so it may look at the holdout bundles too (a candidate
that cannot move them cannot be judged there).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING

import numpy as np

from .effects import EFFECTS, SIGNATURE_ROWS
from .features import Features
from .pipeline import simulated_bundle
from .progress import FitProgress
from .stability import perturbed

if TYPE_CHECKING:
    from ..measurement.case import Case
    from .base import BaseRun

THRESHOLD = 1.0  # measured scatters a plausible effect must move one of its signature rows by
REDRAW = 1e-5


@dataclass
class Identifiability:
    effect: str
    identifiable: bool
    reason: str
    changed_rows: int  # signature rows moved beyond the scatter and the redraw
    largest: dict  # the signature row it moves most: bundle, state, feature, shift, redraw_shift

    def as_dict(self) -> dict:
        return asdict(self)


def _shifts(measured: Mapping[str, Features], base: Mapping[str, Features], other: Mapping[str, Features],
            rows: frozenset[tuple[str, str]]) -> list[tuple[str, str, str, float]]:
    """|other - base| / measured scatter on `rows` of every bundle all three have."""
    out = []
    for b, fm in measured.items():
        if b not in base or b not in other:
            continue
        sb, so, sm = base[b].summary, other[b].summary, fm.summary
        for key in rows:
            if key in sm.index and key in sb.index and key in so.index:
                sc = float(sm.at[key, "scatter"])
                d = abs(float(so.at[key, "value"]) - float(sb.at[key, "value"]))
                if np.isfinite(sc) and sc > 0 and np.isfinite(d):
                    out.append((b, key[0], key[1], d / sc))
    return out


def _verdict(name: str, shifts: list[tuple[str, str, str, float]], redraw: Mapping[tuple, float]
             ) -> Identifiability:
    magnitude = ", ".join(f"{p} {v[0]:g}" for p, v in EFFECTS[name].parameters.items())
    if not shifts:
        return Identifiability(name, False, f"{name} at {magnitude}: none of the rows where it would "
                               "show is measured in these bundles", 0, {})
    changed = [s for s in shifts if s[3] > THRESHOLD and s[3] > 2 * redraw.get(s[:3], 0.0)]
    top = max(changed or shifts, key=lambda s: s[3])
    largest = {"bundle": top[0], "state": top[1], "feature": top[2], "shift": top[3],
               "redraw_shift": redraw.get(top[:3], 0.0)}
    if changed:
        return Identifiability(name, True, "", len(changed), largest)
    return Identifiability(name, False, (
        f"{name} at {magnitude} changes no feature of these bundles where it would show by more than "
        f"{THRESHOLD:g} measured scatter and twice a redraw of the base: at most {top[3]:.2f} scatters "
        f"({top[0]}, {top[1]}, {top[2]}; the redraw moves it {largest['redraw_shift']:.2f})"), 0, largest)


def check(names: Sequence[str], simulate: Callable, base_params: Mapping[str, float],
          base: Mapping[str, Features], measured: Mapping[str, Features], metas: Mapping,
          noise: Mapping[str, Mapping[str, float]], bundles: Sequence[str]) -> dict[str, Identifiability]:
    """The identifiability of each candidate `names` on `bundles` (module docstring). `simulate
    (params, bundles)` runs the base model with FMU parameters `params` (effect flags as 1)."""
    def features(params: Mapping[str, float], on: list[str]) -> dict[str, Features]:
        return {b: simulated_bundle(out, metas[b], noise_abs=noise[b])[1]
                for b, out in simulate(params, on).items()}

    redrawn = features(perturbed(base_params, REDRAW), list(bundles))
    all_rows = frozenset().union(*SIGNATURE_ROWS.values())
    redraw = {s[:3]: s[3] for s in _shifts(measured, base, redrawn, all_rows)}
    out = {}
    for name in names:
        effect = EFFECTS[name]
        on = [b for b in bundles if metas[b].rig in effect.rigs]
        params = effect.on(base_params, {p: v[0] for p, v in effect.parameters.items()})
        sim = features(params, on)
        out[name] = _verdict(name, _shifts(measured, base, sim, SIGNATURE_ROWS[name]), redraw)
    return out


def checked(case: Case, names: list[str], base: BaseRun, measured: Mapping[str, Features],
            metas: Mapping, noise: Mapping, status: FitProgress) -> dict[str, Identifiability]:
    """`check` of every candidate on every measured bundle, checkpointed; only the
    identifiable are fitted."""
    saved = base.ckpt.load("identifiability") if base.ckpt is not None else None
    if saved is not None and set(saved) >= set(names):
        return {n: saved[n] for n in names}
    out = check(names, status.counting(base.simulate), base.parameters, base.features, measured,
                metas, noise, [b for b in case.names() if b in measured])
    if base.ckpt is not None:
        base.ckpt.save("identifiability", out)
    return out
