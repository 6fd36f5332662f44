"""C&C2 state statistics of the reference model for slow/medium/fast: impact rate, peaks,
widths and counts of impact kinds 3a/3b/3c (engagement fraction at contact onset
< 0.3 / < 0.8 / >= 0.8) and
jump-overs 6a/6b (anvil-top force > 20 N after the travel exceeded the jaw height, or not).

Usage: python tests/reference/classify_states.py [name=value ...]
(parameter overrides, T=duration)
"""

import sys

import numpy as np

sys.path.insert(0, __import__("os").path.dirname(__file__))
from hammer_on_bar import analyse, default_params, pi, run  # noqa: E402


def summary(p, T=0.6, t0=0.15, verbose=False):
    sol, forces = run(p, T=T)
    t = sol.t
    Y = sol.y
    F = [forces(tt, Y[:, i]) for i, tt in enumerate(t)]
    Tbar = F[0]["Z"] * Y[11]
    dz = np.array([f["dz"] for f in F])
    kind = np.array([f["kind"] for f in F])
    fz = np.array([f["fz"] for f in F])
    tj = np.array([f["tau_j"] for f in F])
    pul = analyse(t, Tbar, t0=t0)
    m = t >= t0
    # impact onsets: jaw (front) contact torque rising above 5 N m
    front = (kind == 1) & (tj > 5.0)
    ons = np.where(np.diff(front.astype(int)) == 1)[0] + 1
    ons = ons[t[ons] >= t0]
    # group onsets closer than 1 ms
    imp = []
    for i in ons:
        if imp and t[i] - t[imp[-1][0]] < 1e-3:
            continue
        # engagement fraction at onset, peak jaw torque in next 1 ms
        j = np.searchsorted(t, t[i] + 1e-3)
        imp.append((i, dz[i] / p["h_j"], tj[i:j].max()))
    kinds = {"3a": 0, "3b": 0, "3c": 0, "6a": 0, "6b": 0}
    for _i, fr, _pk in imp:
        kinds["3a" if fr < 0.3 else "3b" if fr < 0.8 else "3c"] += 1
    # jump-overs: per interval between impact onsets, did dz go below 0;
    # 6a if there was top contact after that
    bounds = list(ons) + [len(t) - 1]
    for a_, b_ in zip(bounds[:-1], bounds[1:], strict=False):
        neg = np.where(dz[a_:b_] < 0)[0]
        if len(neg) == 0:
            continue
        i = a_ + neg[0]
        top = ((kind[i:b_] == 3) & (fz[i:b_] > 20.0)).any()
        kinds["6a" if top else "6b"] += 1
    # main peak per cycle: cycles delimited by jump-overs
    # (x rising above h, re-armed when x < 0.5 h)
    cyc = []
    armed = True
    for i in range(len(t)):
        if armed and dz[i] < 0:
            cyc.append(i)
            armed = False
        elif not armed and dz[i] > 0.5 * p["h_j"]:
            armed = True
    cyc = [i for i in cyc if t[i] >= t0]
    cp = [Tbar[a_:b_].max() for a_, b_ in zip(cyc[:-1], cyc[1:], strict=False)]
    whs = [Y[5][max(0, i - 5)] for i, _, _ in imp]
    pk = np.array([q["peak"] for q in pul])
    w = np.array([q["width"] for q in pul])
    res = dict(
        n=len(pul),
        rate=len(pul) / (T - t0),
        peak=pk.mean() if len(pk) else 0,
        std=pk.std() if len(pk) else 0,
        width_ms=w.mean() * 1e3 if len(w) else 0,
        motor_rpm=Y[1][m].mean() * 60 / 2 / pi,
        kinds=kinds,
        nfev=sol.nfev,
        eng=[round(float(fr), 2) for _, fr, _ in imp],
        wh=np.mean(whs) if whs else 0,
        wd=Y[3][m].mean(),
        cyc_rate=len(cp) / (t[cyc[-1]] - t[cyc[0]]) if len(cp) else 0,
        cyc_peak=np.mean(cp) if cp else 0,
        cyc_std=np.std(cp) if cp else 0,
    )
    return res


if __name__ == "__main__":
    speeds = ["slow", "medium", "fast"]
    over = {}
    for kv in sys.argv[1:]:
        k, v = kv.split("=")
        over[k] = float(v)
    for s in speeds:
        p = default_params(s)
        p.update(over)
        r = summary(p, T=over.get("T", 0.6))
        print(
            f"{s:6s} CYC rate={r['cyc_rate']:.1f} peak={r['cyc_peak']:.0f}+-{r['cyc_std']:.0f}"
            f" | all rate={r['rate']:.1f}/s peak={r['peak']:.1f}+-{r['std']:.1f}"
            f" width={r['width_ms']:.3f}ms motor={r['motor_rpm']:.0f}rpm"
            f" wh={r['wh']:.0f} wd={r['wd']:.0f} kinds={r['kinds']} eng={r['eng'][:12]}",
            flush=True,
        )
