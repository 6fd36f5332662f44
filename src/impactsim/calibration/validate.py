"""Validation as in the paper: calibrate on medium (peak mean, std, pulse duration), predict slow
and fast with the same parameters (no refitting), compare with Table 1; plus the bolted joint at
medium (time to 25 kN, preload and thread-torque curves, thread-torque maxima trend)."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..atomic import save_figure, write_text  # noqa: E402
from ..paths import FMUS, RESULTS  # noqa: E402
from .config import CalibrationConfig  # noqa: E402
from .engine import FmuEngine  # noqa: E402
from .execution import Runner, _json_safe  # noqa: E402
from .features import main_impacts  # noqa: E402
from .reference import SPEEDS, Table1, load_table1, table1_targets  # noqa: E402
from .scatter import DRAW, fmu_params_for_seed, monte_carlo  # noqa: E402
from .steps import calibrate, signature  # noqa: E402

# the largest relative deviation of the simulated from the measured Table 1 value that counts
# as a match, per speed (the model is calibrated on medium, so medium is held tighter)
MATCH_TOLERANCE = {"medium": {"mean": 0.02, "std": 0.15}, "slow": {"mean": 0.05, "std": 0.25},
          "fast": {"mean": 0.05, "std": 0.25}}
OUT = RESULTS / "validation"


def compare(speed: str, peaks: np.ndarray, table: Table1) -> dict[str, Any]:
    row = table.speeds[speed]
    mean = float(peaks.mean()) if peaks.size else math.nan
    std = float(peaks.std(ddof=1)) if peaks.size > 1 else math.nan
    dm, ds = (mean - row.mean) / row.mean, (std - row.std) / row.std
    fl = MATCH_TOLERANCE[speed]
    return {"speed": speed, "paper": {"n": row.n_impacts, "mean": row.mean, "std": row.std},
            "simulated": {"n": int(peaks.size), "mean": mean, "std": std},
            "rel_error": {"mean": dm, "std": ds}, "tolerance": fl,
            "pass": {"mean": bool(abs(dm) <= fl["mean"]), "std": bool(abs(ds) <= fl["std"])}}


def plot_speed(speed: str, peaks: np.ndarray, cmp: dict[str, Any], path: Path) -> None:
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    if peaks.size:
        ax.hist(peaks, bins=30, color="tab:blue", alpha=0.7, label=f"simulated ({peaks.size} impacts)")
    p = cmp["paper"]
    ax.axvline(p["mean"], color="k", lw=2, label=f"paper {p['mean']} ± {p['std']} N·m (n={p['n']})")
    ax.axvspan(p["mean"] - p["std"], p["mean"] + p["std"], color="k", alpha=0.12)
    s = cmp["simulated"]
    ax.axvline(s["mean"], color="tab:red", ls="--", label=f"simulated {s['mean']:.1f} ± {s['std']:.1f} N·m")
    ax.set_xlabel("torque peak [N·m]")
    ax.set_ylabel("impacts")
    ax.set_title(f"Hopkinson bar, {speed}: calibrated on medium only")
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)


def bolted_joint(values: dict[str, float], out: Path, duration: float = 0.8) -> dict[str, Any]:
    """HammerOnBoltedJoint.fmu at medium with the calibrated tool parameters."""
    eng = FmuEngine(fmu=FMUS / "HammerOnBoltedJoint.fmu", t_settle=0.0)
    known = eng.parameters()
    params = {k: v for k, v in fmu_params_for_seed(values, None).items() if k in known}
    res = eng.simulate(params, "medium", duration, None, ["preload", "thread_torque", "measured_torque"])
    t, F, tt = res["time"], res["preload"], res["thread_torque"]
    hit = np.flatnonzero(F >= 25e3)
    t25 = float(t[hit[0]]) if hit.size else math.nan
    from ..pulses import detect_pulses

    pulses = main_impacts(detect_pulses(t, res["measured_torque"]))
    maxima = []
    for _, p in pulses.iterrows():
        w = (t >= p["t_start"] - 1e-3) & (t <= p["t_end"] + 1e-3)
        maxima.append(float(tt[w].max()))
    maxima_a = np.array(maxima)
    k = max(3, len(maxima_a) // 4)
    trend = {"first_mean": float(maxima_a[:k].mean()) if maxima_a.size else math.nan,
             "last_mean": float(maxima_a[-k:].mean()) if maxima_a.size else math.nan}
    trend["rise_ratio"] = trend["last_mean"] / trend["first_mean"] if maxima_a.size else math.nan
    r = trend["rise_ratio"]
    trend["verdict"] = ("rises to a level (like the experiment)" if r > 1.15 else
                        "falls over the tightening (neither like the experiment nor the paper's model)"
                        if r < 0.85 else
                        "about constant from the start (like the paper's base model, unlike the experiment)")
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    a1.plot(t, F / 1e3, color="tab:blue")
    a1.axhline(25, color="k", ls=":")
    if hit.size:
        a1.axvline(t25, color="tab:red", ls="--", label=f"25 kN at {t25:.3f} s")
        a1.legend()
    a1.set_ylabel("preload [kN]")
    a2.plot(t, tt, color="tab:green", lw=0.6, label="thread torque")
    if maxima:
        a2.plot(pulses["t_peak"], maxima, "o", color="tab:red", ms=3, label="maxima per impact")
    a2.set_xlabel("time [s]")
    a2.set_ylabel("thread torque [N·m]")
    a2.legend()
    fig.suptitle("Bolted joint (M10 8.8, mu_G 0.0923), medium, calibrated tool")
    fig.tight_layout()
    save_figure(fig, out / "bolted_joint_medium.png", dpi=110)
    data = {"t_25kN_s": t25, "paper": "time to 25 kN nearly the same in simulation and experiment "
            "(Fig. 17); experiment's thread-torque maxima rise smoothly to a steady level, the model's "
            "are constantly high (Fig. 18)", "n_impacts": int(len(pulses)),
            "thread_torque_maxima": maxima, "maxima_trend": trend, "final_preload_N": float(F[-1]),
            "parameters": params}
    write_text(out / "bolted_joint_medium.json", json.dumps(_json_safe(data), indent=2))
    return data


def validate(cfg: CalibrationConfig, *, out: Path = OUT, scheduler: str = "local", workers: int = 2,
             resume: bool = False, prediction_runs: int = 30, progress: bool = True,
             bolted: bool = True) -> dict[str, Any]:
    out.mkdir(parents=True, exist_ok=True)
    table = load_table1()
    targets = table1_targets("medium", table)
    engine = cfg.make_engine()
    sig = signature(cfg, targets, "medium") + f":{prediction_runs}"
    with Runner(engine, checkpoint=out / "checkpoint.json", scheduler=scheduler, workers=workers,
                progress=progress, signature=sig, resume=resume) as runner:
        cal = calibrate(cfg, targets, "medium", runner)
        write_text(out / "calibration_medium.json", json.dumps(_json_safe(cal.as_dict()), indent=2))
        summary: dict[str, Any] = {"calibrated_on": "medium", "values": cal.values, "speeds": {}}
        for speed in SPEEDS:
            peaks, feats, evals = monte_carlo(runner, cal.values, speed, cfg.runs.duration,
                                              prediction_runs, seed0=cfg.runs.seed0 + 50000,
                                              uniform=cfg.uniform())
            cmp = compare(speed, peaks, table)
            cmp.update(state_features=feats, failed_runs=sum(not e.ok for e in evals),
                       runs=len(evals), values=cal.values,
                       scatter={k: v for k, v in cal.values.items() if k.startswith(DRAW)})
            write_text(out / f"{speed}.json", json.dumps(_json_safe(cmp), indent=2))
            plot_speed(speed, peaks, cmp, out / f"{speed}.png")
            summary["speeds"][speed] = cmp
    if bolted:
        summary["bolted_joint"] = bolted_joint({**cfg.engine.fixed, **cal.values}, out)
    write_text(out / "summary.json", json.dumps(_json_safe(summary), indent=2))
    return summary


def table_text(summary: dict[str, Any]) -> str:
    lines = [f"{'speed':<7} {'paper mean±std (n)':<24} {'simulated mean±std (n)':<26} "
             f"{'d mean':>8} {'d std':>8}  within tolerance"]
    for speed in SPEEDS:
        c = summary["speeds"][speed]
        p, s, e = c["paper"], c["simulated"], c["rel_error"]
        ok = " ".join(f"{k} {'ok' if v else 'MISSED'}" for k, v in c["pass"].items())
        lines.append(f"{speed:<7} {p['mean']:6.1f} ± {p['std']:5.1f} ({p['n']:4d})     "
                     f"{s['mean']:6.1f} ± {s['std']:5.1f} ({s['n']:4d})       "
                     f"{100 * e['mean']:+7.1f}% {100 * e['std']:+7.1f}%  {ok}")
    if "bolted_joint" in summary:
        b = summary["bolted_joint"]
        lines.append(f"bolted joint, medium: 25 kN at {b['t_25kN_s']:.3f} s; thread-torque maxima "
                     f"{b['maxima_trend']['first_mean']:.1f} -> {b['maxima_trend']['last_mean']:.1f} N·m: "
                     f"{b['maxima_trend']['verdict']}")
    return "\n".join(lines)
