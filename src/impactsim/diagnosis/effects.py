"""Which unmodelled effect: the candidate vocabulary, fitting a candidate's own parameters through
a `simulate` callable, and the ranking with its significance rule.

Fitting interface. The diagnosis does not know how simulations are run; it is given

    simulate(params: Mapping[str, float]) -> Mapping[str, tuple[t, signals]]

which runs the (calibrated) base model with the FMU parameters `params` (effect flags as 0/1 and
the effect's own parameters, names as in modelica/README.md) for every bundle it is asked about
and returns per bundle name the time vector and the signals named like the bundle's columns
(torque_Nm, preload_N, thread_torque_Nm). `fit_effect` turns the simulated signals into features
with the same measurement chain and rules as the measurement and minimises the gap over the
fitting bundles (calibrate + diagnose), never looking at the holdout bundles.

Significance rule (`rank_candidates`, statistics in stats.py). Every row's sigma comes from the
measurement and the *base* simulation, fixed for all candidates. "Before" is the base model, or,
when base parameters are re-fitted (BASE_REFIT), the control that re-fits only those. A candidate
is credited only where its physics is expected to show: delta chi² = chi²_before - chi²_after
over the holdout rows of its SIGNATURE_ROWS (the spec's "where it should show", as features),
finite on both sides, with its sampling distribution by a bootstrap over the measured impacts
only (simulations fixed; a censored row keeps its bounded point z). A candidate is *significant*
if the lower `alpha` quantile (5 %) of that credited delta chi² is at least MIN_DELTA_CHI2 and at
least MIN_FRACTION of the before-model's chi² on those rows (the spec's "explains a significant
part of the gap": a real effect explains much of the gap where it acts, a candidate nibbling at
a structural mismatch 2 % of it), the before-model's chi² on those rows exceeds the upper
`alpha` quantile of chi² with N degrees of freedom (there is a gap beyond noise where it acts),
and it does not make the holdout as a whole worse (delta chi² over all holdout rows > 0).

Why credit only the signature: data from another simulator or a real tool never fit the base
exactly (examples: chi²/N of 35-50 on the holdout), and any candidate with a free parameter
absorbs some of that structural mismatch somewhere, e.g. the anvil's torsion mode narrowing
the bolted joint's thread-torque pulse. Counting that as evidence names an effect for a case
without one; scaling the threshold with the misfit (the Birge ratio, tried) also hides a real
effect, whose own signal is part of the misfit. An effect that is really there improves the
rows where its physics acts.

The ranking lists significant candidates first, each group by credited delta chi²; the verdict
is the first candidate if it is significant, else `none`. A runner-up is *within the margin* of
the best if the lower `alpha` quantile of the paired bootstrap difference of their chi² over
the holdout rows of both signatures together is <= 0 (`_margin`: both on the same rows); the
report flags such ambiguity. The reported gaps are the excess gap G of
stats.py over all rows and reduction = 1 - G_after / G_before.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from scipy import stats

from ..measurement.bundle import BundleMeta
from .features import Features
from .localisation import gap, localise
from .pipeline import simulated_features
from .search import grid_search
from .stats import delta_chi2, excess_gap, measured_replicates, reduction, sigmas


@dataclass(frozen=True)
class Effect:
    name: str
    key_element: str
    flag: str  # Boolean FMU parameter that switches it on
    parameters: dict[str, tuple[float, float, float]]  # name -> (default, lower, upper)
    rigs: tuple[str, ...]  # rigs on which it can act at all
    # calibrated base parameter the base calibration bends to absorb this effect on the
    # `calibrate` bundles; profiled (re-fitted for every value of the effect's own parameters)
    profile: str | None = None


# names and key elements: ../shared/specs/diagnosis.md; flags and parameters: modelica/README.md
EFFECTS: dict[str, Effect] = {e.name: e for e in [
    Effect("thread_friction_preload", "WSP thread", "bolt.thread_friction_preload",
           {"bolt.tfp_rise": (0.3, 0.0, 1.5), "bolt.tfp_F": (1e4, 1e3, 5e4)}, ("bolted_joint",)),
    Effect("battery_sag", "C motor / battery", "motor.battery_sag",
           {"motor.sag_V_per_kJ": (20.0, 0.0, 200.0)}, ("hopkinson_bar", "bolted_joint"), "motor.d_m"),
    Effect("socket_backlash", "WSP socket drive", "socket.socket_backlash",
           {"socket.b": (0.02, 0.0, 0.1)}, ("hopkinson_bar", "bolted_joint"), "socket.k"),
    Effect("jaw_edge_contact", "WSP hammer-anvil jaws", "jaws.jaw_edge_contact",
           {"jaws.edge_chamfer": (8e-4, 0.0, 2e-3)},
           ("hopkinson_bar", "bolted_joint"), "jaws.c"),
    Effect("stribeck_thread", "WSP thread / head", "bolt.stribeck_thread",
           {"bolt.stribeck_peak": (0.6, 0.0, 2.0), "bolt.stribeck_w": (3.0, 0.3, 20.0)}, ("bolted_joint",)),
    Effect("anvil_torsion_mode", "CSS anvil / output shaft", "anvil.anvil_torsion_mode",
           {"anvil.k_t": (3e4, 5e3, 2e5), "anvil.jaw_fraction": (0.6, 0.2, 0.9)},
           ("hopkinson_bar", "bolted_joint")),
    Effect("head_misalignment", "WSP bolt head / washer", "bolt.head_misalignment",
           # mis_phi = 0 divides by zero in the model (phi / mis_phi): keep it strictly positive
           {"bolt.mis_phi": (0.1, 0.005, 0.5)}, ("bolted_joint",)),
    Effect("hand_reaction", "C user / housing", "housing.hand_reaction",
           {"housing.k_hand": (150.0, 20.0, 1000.0), "housing.d_hand": (2.0, 0.1, 20.0)},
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
# is a stiff mode of rate ~ (friction slope) / J, and the FMU's explicit solver then takes 6x
# longer at 1e-5 than at 3e-5 (16 s instead of 2.5 s per bolted bundle): one such corner of the
# control's grid, inherited by every candidate, doubled a whole diagnosis
CONTROL = "base_refit"

# Why profile: a sagging battery slows the motor over the calibrate bundle as a stronger motor
# droop does, and the calibration, which has no sag, took the droop (motor.d_m 0.00067 against
# the true 0.0012 on the project's own sag case); a socket clearance lowers and widens the pulse
# as a softer socket does (socket.k 12600 against 15000); an edge contact takes energy out of
# the jaw impact as more jaw damping does (jaws.c 0.43 against 0.30). With the calibrated value
# held, the true magnitude then overshoots and the candidate loses to the base. A grid over the
# magnitude with the parameter held, then over the parameter, only walks along one side of that
# diagonal valley; re-fitting the parameter at every magnitude (profile) follows it.
PROFILE_FACTOR = 1.5  # profile points: calibrated value x {1/f, 1, f}, then the parabola's vertex
PROFILE_RANGE = 4.0  # the vertex stays within calibrated value x [1/r, r]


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

# ... and as the (state, feature) rows a candidate is credited with (significance rule above).
# TFP: the trends over the tightening, and the static thread torque per newton of preload, which
# a friction rising with preload raises (on the project's own TFP case that row carries nearly
# all of the effect; the trends stay within 1.1 standard errors). Stribeck acts where the bolt
# starts to turn and creeps: the thread-torque shape of the impact and the same static row. The
# two share that row; what tells them apart is the rest of each signature (a TFP fit to Stribeck
# data is credited 125 against Stribeck's 172 on ex_stribeck). A feature for the friction while
# the bolt slides fast (Stribeck: base value, TFP: raised) would separate them cleanly.
# Backlash: "delayed torque rise" includes how the rise ends: the clearance closes at speed, a
# secondary impact that steps the torque up, which shows as energy above 5 kHz within the pulse
# (on the project's own backlash case that row carries 121 of its 163 holdout delta chi²; the
# 10-90 % rise time alone barely moves).
SIGNATURE_ROWS: dict[str, frozenset[tuple[str, str]]] = {k: frozenset(v) for k, v in {
    "thread_friction_preload": [("tightening", "thread_peak_trend"), ("tightening", "gain_trend"),
                                ("5", "static_thread_slope")],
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
                      ("cycle", "peak_cv"), ("cycle", "impact_interval")],
}.items()}


def signature_mask(table: pd.DataFrame, name: str) -> np.ndarray:
    """Rows of a localisation table in `name`'s SIGNATURE_ROWS (every row for a name without
    one, e.g. a test's stand-in candidate)."""
    rows = SIGNATURE_ROWS.get(name)
    if rows is None:
        return np.ones(len(table), dtype=bool)
    return np.array([(s, f) in rows for s, f in zip(table.state, table.feature)], dtype=bool)


Signals = tuple[np.ndarray, Mapping[str, np.ndarray]]
Simulate = Callable[[Mapping[str, float]], Mapping[str, Signals]]


@dataclass
class FitResult:
    effect: str
    parameters: dict[str, float]
    gap_fit: float  # excess gap G (stats.py) on the fitting bundles
    evaluations: int
    features: dict[str, Features] = field(default_factory=dict)
    chi2_per_row: float = float("nan")  # the minimised objective


def fit_effect(effect: Effect | None, simulate: Simulate, measured: Mapping[str, Features],
               metas: Mapping[str, BundleMeta], fit_bundles: Sequence[str], base: Mapping[str, float],
               *, max_evaluations: int = 8, noise_abs: Mapping[str, Mapping[str, float]] | None = None,
               seed: int = 0, refit: Mapping[str, tuple[float, float, float]] | None = None,
               sigma: Mapping[str, pd.Series] | None = None,
               profile: tuple[str, float] | None = None,
               profile_bundles: Sequence[str] | None = None) -> FitResult:
    """Fit `effect`'s own parameters on `fit_bundles` by minimising chi² / N (stats.py) with the
    bounded grid search of search.py (first parameter = the effect's magnitude: a grid over its
    range, then the second, then parabolic refinements); `effect=None` evaluates the base model
    once. `refit` = {name: (start, lower, upper)}: base parameters (log scale) fitted too, held at
    `start` (the control's values) while the effect's own parameters are gridded and refined
    only with budget left; with `effect=None` that is the control fit (CONTROL), gridded from the
    start (the base value is one of the grid points). `sigma`: the per-row sigma, from the base
    simulation (stats.sigmas) so that no candidate is judged by its own noise; None: from the
    measurement alone. `simulate` must return at least the fitting bundles; `noise_abs[bundle]`
    gives the simulated signals the measured noise floor (see measurement_chain). `profile` =
    (name, calibrated value): a base parameter re-fitted (PROFILE_FACTOR points and a parabola's
    vertex) at every point the search evaluates, on `profile_bundles` (the calibrate bundles: it
    re-does the base calibration of that parameter with the effect on; None: all fitting
    bundles), after which the other fitting bundles run once with the chosen value; `simulate`
    is then also called as simulate(params, bundles)."""
    sig = sigma if sigma is not None else sigmas(measured, {})

    def features_for(params: Mapping[str, float], bundles: Sequence[str] | None = None
                     ) -> dict[str, Features]:
        out = simulate(params) if bundles is None else simulate(params, bundles)
        return {b: simulated_features(*out[b], metas[b], seed=seed,
                                      noise_abs=(noise_abs or {}).get(b))[1]
                for b in (fit_bundles if bundles is None else bundles) if b in out}

    def score(f: Mapping[str, Features], bundles: Sequence[str] | None = None) -> tuple[float, float]:
        t = localise({b: measured[b] for b in (bundles or fit_bundles) if b in measured}, f, sig)
        z = t.z_se.to_numpy(dtype=float)
        z = z[np.isfinite(z)]
        return (float(np.mean(z * z)) if z.size else np.nan), excess_gap(z)

    refit = dict(refit or {})
    if effect is None and not refit:
        f = features_for(dict(base))
        q, g = score(f)
        return FitResult("base", {}, g, 1, f, q)
    own = dict(effect.parameters) if effect is not None else {}
    names = list(own) + list(refit)
    # a scale-like parameter (positive range spanning a decade or more: stiffnesses, widths,
    # forces) and the re-fitted base parameters in log; a magnitude from 0 (rise, sag, clearance,
    # peak factor) on a square-root scale, value = lower + (upper - lower) u²: its range reaches
    # 5-10x the typical value, so a linear 5-point grid put its first non-zero point at 2-4x a
    # true sag (12.9 V/kJ against a grid step of 50) and the fit stayed at 0
    is_log = np.array([lo_ > 0 and hi_ >= 10 * lo_ for _, lo_, hi_ in own.values()] + [True] * len(refit))
    is_sq = np.array([lo_ == 0 for _, lo_, _ in own.values()] + [False] * len(refit))
    bounds = [own[n] for n in own] + [refit[n] for n in refit]
    lo = np.array([np.log(b[1]) if lg else b[1] for b, lg in zip(bounds, is_log)])
    hi = np.array([np.log(b[2]) if lg else b[2] for b, lg in zip(bounds, is_log)])
    start = np.array([np.log(b[0]) if lg else b[0] for b, lg in zip(bounds, is_log)])
    x0 = (start - lo) / (hi - lo)
    x0 = np.where(is_sq, np.sqrt(np.clip(x0, 0, 1)), x0)
    cache: dict[tuple[float, ...], tuple[float, float, dict[str, Features]]] = {}
    failures: list[str] = []

    def params_of(u: np.ndarray) -> dict[str, float]:
        p = dict(base)
        if effect is not None:
            p[effect.flag] = 1.0
        uc = np.clip(u, 0, 1)
        v = lo + np.where(is_sq, uc * uc, uc) * (hi - lo)
        p.update({n: float(np.exp(x) if lg else x) for n, x, lg in zip(names, v, is_log)})
        return p

    profiled: dict[tuple[float, ...], float] = {}  # search point -> best profile value

    def run(p: dict[str, float], bundles: Sequence[str] | None = None
            ) -> tuple[float, float, dict[str, Features]]:
        try:
            f = features_for(p, bundles)
        except (RuntimeError, ValueError) as e:  # a corner of the box the model cannot run
            failures.append(f"{p}: {e}")
            return FAILED, FAILED, {}
        q, g = score(f, bundles)
        return (q if np.isfinite(q) else FAILED), g, f

    on = [b for b in (profile_bundles or []) if b in fit_bundles] or None  # the profile's bundles
    rest = [b for b in fit_bundles if on and b not in on]

    def profile_run(p: dict[str, float]) -> tuple[float, tuple[float, float, dict[str, Features]]]:
        """The profile parameter's best value at p and that run (comment at PROFILE_FACTOR):
        three points, then the vertex of the parabola through the best three, once more if the
        first vertex lay outside the points (the calibration's value can be 2x off)."""
        name, v0 = profile
        x = [v0 / PROFILE_FACTOR, v0, v0 * PROFILE_FACTOR]
        runs = [run({**p, name: xi}, on) for xi in x]
        for _ in range(2):
            order = np.argsort([r[0] for r in runs])[:3]
            xs, qs = np.array(x)[order], np.array([runs[i][0] for i in order])
            if np.any(qs >= FAILED) or np.ptp(xs) <= 0:
                break
            a, b, _ = np.polyfit(xs, qs, 2)  # chi² is near quadratic in the value, not its log
            xv = float(np.clip(-b / (2 * a), v0 / PROFILE_RANGE, v0 * PROFILE_RANGE)) if a > 0 else np.nan
            if not np.isfinite(xv) or np.min(np.abs(np.array(x) - xv)) < 1e-3 * v0:
                break
            x.append(xv)
            runs.append(run({**p, name: xv}, on))
            if xs.min() <= xv <= xs.max():
                break
        i = int(np.argmin([r[0] for r in runs]))
        if not rest or runs[i][0] >= FAILED:
            return float(x[i]), runs[i]
        # the value chosen on the profile's bundles, the other fitting bundles run once with it
        best_p = {**p, name: float(x[i])}
        try:
            f = {**runs[i][2], **features_for(best_p, rest)}
        except (RuntimeError, ValueError) as e:
            failures.append(f"{best_p}: {e}")
            return float(x[i]), (FAILED, FAILED, {})
        q, g = score(f)
        return float(x[i]), ((q if np.isfinite(q) else FAILED), g, f)

    def objective(u: np.ndarray) -> float:
        key = tuple(np.round(np.clip(u, 0, 1), 6))
        if key not in cache:
            if profile is None:
                cache[key] = run(params_of(np.array(key)))
            else:
                profiled[key], cache[key] = profile_run(params_of(np.array(key)))
        return cache[key][0]

    # the control grids its base parameters; a candidate its own, the base ones held at the
    # control's values unless budget is left
    _, _, nfev = grid_search(objective, x0, max(1, max_evaluations), pinned=[False] * len(own)
                             + [True] * len(refit), grid_dims=len(own) or len(refit))
    best = min(cache.items(), key=lambda kv: kv[1][0])
    label = effect.name if effect is not None else CONTROL
    if best[1][0] >= FAILED:
        raise ValueError(f"{label}: every fit evaluation failed, e.g. {failures[0]}")
    u = np.array(best[0])
    p = params_of(u)
    out = {n: p[n] for n in names}
    if profile is not None:
        out[profile[0]] = profiled[best[0]]
    return FitResult(label, out, best[1][1], int(nfev), best[1][2], best[1][0])


FAILED = 1e12  # objective of a simulation that failed: worse than any real chi² / N


@dataclass
class Ranking:
    table: pd.DataFrame  # one row per candidate, best first
    verdict: str
    rule: str
    boot: pd.DataFrame  # bootstrap reductions, one column per candidate


MIN_DELTA_CHI2 = 10.0  # a real effect explains at least this much chi² beyond resampling ...
MIN_FRACTION = 0.1  # ... and at least this part of the chi² on its signature rows


def rank_candidates(measured: Mapping[str, Features], base: Mapping[str, Features],
                    candidates: Mapping[str, Mapping[str, Features]], *, diagnose: Sequence[str],
                    holdout: Sequence[str], parameters: Mapping[str, Mapping[str, float]] | None = None,
                    n_boot: int = 200, alpha: float = 0.05, min_delta_chi2: float = MIN_DELTA_CHI2,
                    min_fraction: float = MIN_FRACTION, seed: int = 0,
                    control: Mapping[str, Features] | None = None,
                    sigma: Mapping[str, pd.Series] | None = None) -> Ranking:
    """Rank candidate effects by their credited holdout delta chi²; see the module docstring for
    the rule. `base` and every `candidates[name]` map bundle names (diagnose + holdout) to the
    simulated features of the base model and of the base model + that effect (fitted).
    `control`: the features of the base-re-fit-only control (BASE_REFIT); when given it replaces
    `base` as the "before" of every gap, chi² and reduction, so a candidate is credited only for
    what its own physics adds to the same re-fit freedom. `sigma`: per-row sigma (stats.sigmas);
    None: from `base` (never from a candidate or the control)."""
    sig = sigma if sigma is not None else sigmas(measured, base)
    ref = control if control is not None else base
    holdout = [b for b in holdout if b in measured and b in ref]
    t0 = localise(measured, ref, sig)
    gd0, gh0 = gap(t0, diagnose), gap(t0, holdout)
    # one set of measured resamples for every candidate: paired replicates
    reps = {b: measured_replicates(measured[b], seed, n_boot) for b in holdout}
    rows, boots, tables = [], {}, {}
    for name, feats in candidates.items():
        t1 = tables[name] = localise(measured, feats, sig)
        gh1, gd1 = gap(t1, holdout), gap(t1, diagnose)
        total = delta_chi2(measured, t0, t1, reps, holdout)
        dc = delta_chi2(measured, t0[signature_mask(t0, name)], t1[signature_mask(t1, name)], reps, holdout)
        boots[name] = dc["boot"]
        lower = float(np.quantile(dc["boot"], alpha)) if n_boot and dc["n_rows"] else np.nan
        crit = float(stats.chi2.ppf(1 - alpha, dc["n_rows"])) if dc["n_rows"] else np.inf
        threshold = max(min_delta_chi2, min_fraction * dc["chi2_before"])
        eff = EFFECTS.get(name)
        rows.append({"effect": name, "key_element": eff.key_element if eff else "",
                     "parameters": dict((parameters or {}).get(name, {})),
                     "gap_diagnose_before": gd0, "gap_diagnose_after": gd1,
                     "gap_holdout_before": gh0, "gap_holdout_after": gh1, "reduction": reduction(gh0, gh1),
                     "chi2_holdout_before": total["chi2_before"], "chi2_holdout_after": total["chi2_after"],
                     "n_rows_holdout": total["n_rows"], "delta_chi2": total["delta_chi2"],
                     "n_rows_signature": dc["n_rows"], "chi2_signature_before": dc["chi2_before"],
                     "chi2_critical": crit, "delta_chi2_signature": dc["delta_chi2"],
                     "delta_chi2_lower": lower, "delta_chi2_threshold": threshold,
                     "significant": bool(lower >= threshold and dc["chi2_before"] > crit
                                         and total["delta_chi2"] > 0)})
    table = pd.DataFrame(rows)
    boot = pd.DataFrame(boots)
    rule = RULE.format(alpha=alpha, min_delta_chi2=min_delta_chi2, min_fraction=min_fraction)
    if table.empty:
        return Ranking(table, "none", rule, boot)
    # significant candidates first, each group by credited delta chi²: the first row is "the best"
    table = table.sort_values(["significant", "delta_chi2_signature"], ascending=[False, False],
                              na_position="last").reset_index(drop=True)
    best = table.effect.iloc[0]
    # ambiguity is about the verdict: with none significant there is no best to be close to
    table["within_margin"] = [bool(n != best and bool(table.significant.iloc[0])
                                   and _margin(measured, tables[best], tables[n], best, n, reps, holdout,
                                               alpha) <= 0) for n in table.effect]
    verdict = str(best) if bool(table.significant.iloc[0]) else "none"
    return Ranking(table, verdict, rule, boot)

def _margin(measured: Mapping[str, Features], t_best: pd.DataFrame, t_other: pd.DataFrame, best: str,
            other: str, reps: Mapping[str, np.ndarray], holdout: Sequence[str], alpha: float) -> float:
    """Lower `alpha` quantile of chi²(other) - chi²(best) over the holdout rows in the union of
    both signatures, paired bootstrap. Both are judged on the same rows: comparing each one's own
    credited delta chi² let a Stribeck fit to friction-rising-with-preload data tie with the
    truth by improving the one row the two signatures share, while it did nothing on the
    truth's other rows."""
    rows = SIGNATURE_ROWS.get(best, frozenset()) | SIGNATURE_ROWS.get(other, frozenset())

    def on(t: pd.DataFrame) -> pd.DataFrame:
        return t[[(s, f) in rows for s, f in zip(t.state, t.feature)]] if rows else t

    d = delta_chi2(measured, on(t_other), on(t_best), reps, holdout)
    return float(np.quantile(d["boot"], alpha)) if d["n_rows"] and len(d["boot"]) else np.nan


RULE = ("credited delta chi² = chi²_before - chi²_after over the holdout rows where the candidate's "
        "physics is expected to show (its signature features, listed with the ranking; z in standard "
        "errors, sigma from the base simulation), bootstrap over the measured impacts only (impact "
        "cycles of every holdout bundle resampled with replacement, simulations fixed): a candidate is "
        "significant if the {alpha:.0%} quantile of its credited delta chi² is at least "
        "{min_delta_chi2:g} and at least {min_fraction:.0%} of chi²_before on those rows (it explains a "
        "significant part of the gap where it acts), chi²_before on those rows exceeds the {alpha:.0%} "
        "upper quantile of chi² with N (rows) degrees of freedom (a gap beyond noise where it acts) and "
        "its delta chi² over all holdout rows is positive (it does not make the holdout worse); "
        "candidates ranked by credited delta chi², the verdict is the best significant one, else none; "
        "a runner-up is within the margin of the best if the {alpha:.0%} quantile of the paired "
        "difference of their chi² over the holdout rows of both signatures together is <= 0")
