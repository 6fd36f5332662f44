"""Validation against Table 1 by two protocols, and the bolted joint.

- medium only (the paper's): calibrate on medium (peak mean, std, pulse duration), predict slow
  and fast with the same parameters (no refitting);
- leave one out: each level predicted from one calibration on the other two (one parameter set
  for both), so a level law that holds only at the calibrated level shows at the held-out one.
Plus the bolted joint at medium (time to 25 kN, preload and thread-torque curves, thread-torque
maxima trend, motor speed while tightening)."""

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
from ..config.presets import DEFAULT_SYSTEM, rig_joints  # noqa: E402
from ..paths import FMUS, RESULTS  # noqa: E402
from .certificate import certificate_line, final_certificates  # noqa: E402
from .config import CalibrationConfig  # noqa: E402
from .engine import FmuEngine, MasterEngine  # noqa: E402
from .execution import Runner, _json_safe  # noqa: E402
from .features import main_impacts  # noqa: E402
from .protocols import PROTOCOLS  # noqa: E402
from .reference import SPEEDS, Table1, load_table1, table1_targets  # noqa: E402
from .scatter import DRAW, fmu_params_for_seed, monte_carlo  # noqa: E402
from .steps import calibrate, calibrate_levels, signature  # noqa: E402

# the largest relative deviation of the simulated from the measured Table 1 value that counts
# as a match, per speed (the model is calibrated on medium, so medium is held tighter)
MATCH_TOLERANCE = {"medium": {"mean": 0.02, "std": 0.15}, "slow": {"mean": 0.05, "std": 0.25},
                   "fast": {"mean": 0.05, "std": 0.25}}
# a held-out level of the leave-one-out protocol: every level is a prediction there
HELD_OUT_TOLERANCE = {"mean": 0.05, "std": 0.25}
OUT = RESULTS / "validation"


def compare(speed: str, peaks: np.ndarray, table: Table1,
            tolerance: dict[str, float] | None = None) -> dict[str, Any]:
    row = table.speeds[speed]
    mean = float(peaks.mean()) if peaks.size else math.nan
    std = float(peaks.std(ddof=1)) if peaks.size > 1 else math.nan
    dm, ds = (mean - row.mean) / row.mean, (std - row.std) / row.std
    fl = tolerance or MATCH_TOLERANCE[speed]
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


def bolted_joint(values: dict[str, float], out: Path, duration: float = 0.8,
                 cfg: CalibrationConfig | None = None) -> dict[str, Any]:
    """The hammer on the bolted joint at medium with the calibrated tool parameters: the
    configured system with the bolted preset through the master (the calibration engine's
    system file), or HammerOnBoltedJoint.fmu with an `fmu` engine."""
    eng: FmuEngine | MasterEngine
    if cfg is not None and cfg.engine.kind == "master":
        joint = rig_joints(cfg.engine.system or DEFAULT_SYSTEM)["bolted_joint"]
        eng = MasterEngine(system=cfg.engine.system, joint=joint, t_settle=0.0)
    else:
        eng = FmuEngine(fmu=FMUS / "HammerOnBoltedJoint.fmu", t_settle=0.0)
    known = eng.parameters()
    params = {k: v for k, v in fmu_params_for_seed(values, None).items() if k in known}
    res, certificate = eng.certified(params, "medium", duration, None,
                                     ["preload", "thread_torque", "measured_torque", "motor_speed"])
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
    tightening = (t > 0.05) & (t <= (t25 if hit.size else t[-1]))
    rpm = (float(np.mean(res["motor_speed"][tightening]) * 60 / (2 * math.pi)) if tightening.any()
           else math.nan)
    data = {"t_25kN_s": t25, "paper": "time to 25 kN nearly the same in simulation and experiment "
            "(Fig. 17); experiment's thread-torque maxima rise smoothly to a steady level, the model's "
            "are constantly high (Fig. 18); the simulated rotation is 25 % slower than the measured one",
            "motor_rpm_tightening": rpm, "n_impacts": int(len(pulses)),
            "thread_torque_maxima": maxima, "maxima_trend": trend, "final_preload_N": float(F[-1]),
            "parameters": params,
            "certificate": certificate}
    write_text(out / "bolted_joint_medium.json", json.dumps(_json_safe(data), indent=2))
    return data


def _predict(runner: Runner, cfg: CalibrationConfig, values: dict[str, float], speed: str,
             table: Table1, runs: int, tolerance: dict[str, float] | None = None
             ) -> tuple[np.ndarray, dict[str, Any]]:
    peaks, feats, evals = monte_carlo(runner, values, speed, cfg.runs.duration, runs,
                                      seed0=cfg.runs.seed0 + 50000, uniform=cfg.uniform())
    cmp = compare(speed, peaks, table, tolerance)
    cmp.update(state_features=feats, failed_runs=sum(not e.ok for e in evals), runs=len(evals),
               values=values, scatter={k: v for k, v in values.items() if k.startswith(DRAW)})
    return peaks, cmp


def _medium_only(runner: Runner, cfg: CalibrationConfig, table: Table1, out: Path,
                 runs: int) -> dict[str, Any]:
    cal = calibrate(cfg, table1_targets("medium", table), "medium", runner)
    write_text(out / "calibration_medium.json", json.dumps(_json_safe(cal.as_dict()), indent=2))
    result: dict[str, Any] = {"calibrated_on": ["medium"], "values": cal.values, "speeds": {},
                              "certificate": final_certificates(cfg, cal.values, SPEEDS)}
    for speed in SPEEDS:
        peaks, cmp = _predict(runner, cfg, cal.values, speed, table, runs)
        write_text(out / f"{speed}.json", json.dumps(_json_safe(cmp), indent=2))
        plot_speed(speed, peaks, cmp, out / f"{speed}.png")
        result["speeds"][speed] = cmp
    return result


def _leave_one_out(runner: Runner, cfg: CalibrationConfig, table: Table1, out: Path,
                   runs: int) -> dict[str, Any]:
    result: dict[str, Any] = {}
    for held in SPEEDS:
        on = [s for s in SPEEDS if s != held]
        cal = calibrate_levels(cfg, {s: table1_targets(s, table) for s in on}, runner)
        write_text(out / f"calibration_without_{held}.json", json.dumps(_json_safe(cal.as_dict()), indent=2))
        _, cmp = _predict(runner, cfg, cal.values, held, table, runs, HELD_OUT_TOLERANCE)
        cmp["calibrated_on"] = on
        cmp["certificate"] = final_certificates(cfg, cal.values, [held])[held]
        result[held] = cmp
    return result


def validate(cfg: CalibrationConfig, *, out: Path = OUT, scheduler: str = "local", workers: int = 2,
             resume: bool = False, prediction_runs: int = 30, progress: bool = True,
             bolted: bool = True, protocols: tuple[str, ...] = PROTOCOLS) -> dict[str, Any]:
    """Both protocols (or those named), the comparison figure, the bolted joint; every result
    JSON written atomically, finished evaluations checkpointed (`resume`)."""
    out.mkdir(parents=True, exist_ok=True)
    table = load_table1()
    targets = [t for s in SPEEDS for t in table1_targets(s, table)]
    engine = cfg.make_engine()
    sig = signature(cfg, targets, "+".join(protocols)) + f":{prediction_runs}"
    summary: dict[str, Any] = {"engine": cfg.engine_meta()}
    with Runner(engine, checkpoint=out / "checkpoint.json", scheduler=scheduler, workers=workers,
                progress=progress, signature=sig, resume=resume) as runner:
        if "medium" in protocols:
            summary.update(_medium_only(runner, cfg, table, out, prediction_runs))
        if "leave-one-out" in protocols:
            summary["leave_one_out"] = _leave_one_out(runner, cfg, table, out, prediction_runs)
    plot_levels(summary, table, out / "levels.png")
    if bolted and "values" in summary:
        summary["bolted_joint"] = bolted_joint({**cfg.engine.fixed, **summary["values"]}, out,
                                               cfg=cfg)
    write_text(out / "summary.json", json.dumps(_json_safe(summary), indent=2))
    return summary


def plot_levels(summary: dict[str, Any], table: Table1, path: Path) -> None:
    """Paper and simulated peak mean with std error bars per level, for each protocol."""
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    x = np.arange(len(SPEEDS))
    rows = [table.speeds[s] for s in SPEEDS]
    ax.errorbar(x - 0.15, [r.mean for r in rows], [r.std for r in rows], fmt="o", color="k", capsize=4,
                label="paper, Table 1 (measured)")
    series = [("speeds", "calibrated on medium only", "tab:blue", 0.0),
              ("leave_one_out", "each level from the other two", "tab:red", 0.15)]
    for key, label, colour, dx in series:
        if key not in summary:
            continue
        sim = [summary[key][s]["simulated"] for s in SPEEDS]
        ax.errorbar(x + dx, [c["mean"] for c in sim], [c["std"] for c in sim], fmt="s", color=colour,
                    capsize=4, label=label)
    ax.set_xticks(x, [f"{s}\n{table.speeds[s].motor_speed_rpm:.0f} rpm" for s in SPEEDS])
    ax.set_ylabel("torque peak, mean ± std [N·m]")
    ax.set_title("Hopkinson bar: measured and predicted peaks per power level")
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)


def _rows(title: str, cmps: dict[str, Any]) -> list[str]:
    lines = [title, f"{'speed':<7} {'paper mean±std (n)':<24} {'simulated mean±std (n)':<26} "
             f"{'d mean':>8} {'d std':>8}  within tolerance"]
    for speed in SPEEDS:
        c = cmps[speed]
        p, s, e = c["paper"], c["simulated"], c["rel_error"]
        ok = " ".join(f"{k} {'ok' if v else 'MISSED'}" for k, v in c["pass"].items())
        lines.append(f"{speed:<7} {p['mean']:6.1f} ± {p['std']:5.1f} ({p['n']:4d})     "
                     f"{s['mean']:6.1f} ± {s['std']:5.1f} ({s['n']:4d})       "
                     f"{100 * e['mean']:+7.1f}% {100 * e['std']:+7.1f}%  {ok}")
    return lines


def table_text(summary: dict[str, Any]) -> str:
    lines: list[str] = []
    if "speeds" in summary:
        lines += _rows("calibrated on medium only:", summary["speeds"])
        lines.append("  " + certificate_line(summary["certificate"]))
    if "leave_one_out" in summary:
        loo = summary["leave_one_out"]
        lines += _rows("each level predicted from a calibration on the other two:", loo)
        lines.append("  " + certificate_line({s: loo[s]["certificate"] for s in SPEEDS}))
    if "bolted_joint" in summary:
        b = summary["bolted_joint"]
        lines.append(f"bolted joint, medium: 25 kN at {b['t_25kN_s']:.3f} s, motor at "
                     f"{b['motor_rpm_tightening']:.0f} rpm while tightening; thread-torque maxima "
                     f"{b['maxima_trend']['first_mean']:.1f} -> {b['maxima_trend']['last_mean']:.1f} N·m: "
                     f"{b['maxima_trend']['verdict']}")
        lines.append("  " + certificate_line({"bolted joint": b["certificate"]}))
    return "\n".join(lines)
