"""Independent reference implementation of ImpactWrench.Examples.HammerOnBar.

Hand-written equations, scipy.

Same equations and default parameters as modelica/ImpactWrench (Components.* and
BaseClasses.PartialHammerMechanism with Components.Socket, Inertia bar end and BarImpedance),
written without Modelica, for checking the compiled FMUs. The contact-regime relations are evaluated
instantaneously (no frozen event modes), so compare with a tolerance of a few per cent on pulse
statistics, not sample by sample.

Usage: python tests/reference/hammer_on_bar.py [slow|medium|fast] [T]
"""

import numpy as np
from scipy.integrate import solve_ivp

pi = np.pi


def default_params(speed="medium"):
    n0 = {"slow": 10000.0, "medium": 12000.0, "fast": 16000.0}[speed]
    return dict(
        n0_rpm=n0,
        U_bat=21.6,
        U_nom=21.6,
        d_m=1.2e-3,
        tau_max=100.0,
        J_m=1.2e-5,
        i_g=9.5,
        k_g=3000.0,
        d_g=0.3,
        J_d=4e-5,
        J_h=1.0e-4,
        m_h=0.3,
        lead=4.0e-3,
        eps_v=0.02,
        k_b=5e7,
        c_b=0.05,
        F0=200.0,
        k_sp=4e4,
        c_sp=20.0,
        r_j=0.018,
        h_j=4.0e-3,
        beta=1.75,
        k_j=4e10,
        n_c=1.5,
        c_c=0.3,
        mu_top=0.15,
        w_reg=0.5,
        J_a=2e-5,
        k_so=15000.0,
        d_so=1.0,
        # bar
        d_bar=0.033,
        rho=7850.0,
        G=80e9,
        J_b=5e-5,
        phi_gap0=1.2,
    )


def make_rhs(p, joint="bar"):
    w0 = p["n0_rpm"] * 2 * pi / 60 * p["U_bat"] / p["U_nom"]
    Ip = pi * p["d_bar"] ** 4 / 32
    Z = np.sqrt(p["G"] * p["rho"]) * Ip
    K = p["k_j"] / p["h_j"]
    n = p["n_c"]
    r = p["r_j"]
    beta = p["beta"]
    h = p["h_j"]
    ew = (beta + pi) / 2

    def forces(t, y):
        phm, wm, phd, wd, phh, wh, x, v, pha, wa, phb, wb = y[:12]
        # motor
        tau_m = min(p["d_m"] * (w0 - wm), p["tau_max"])
        # gear compliance
        tau_g = p["k_g"] * (phm / p["i_g"] - phd) + p["d_g"] * (wm / p["i_g"] - wd)
        # ball cam
        dphi = phd - phh
        dw = wd - wh
        g = np.sqrt(dphi**2 + p["eps_v"] ** 2) - p["eps_v"]
        gp = dphi / np.sqrt(dphi**2 + p["eps_v"] ** 2)
        db = p["lead"] * g - x
        ddb = p["lead"] * gp * dw - v
        fb = max(0.0, p["k_b"] * max(db, 0.0) * (1 + 1.5 * p["c_b"] * ddb))
        # spring
        fs = p["F0"] + p["k_sp"] * x + p["c_sp"] * v
        # jaw contact
        th = phh - pha - p["phi_gap0"]
        e = th - pi * np.floor((th - ew) / pi + 1)
        dt_ = r * e
        db_ = r * (beta - e)
        dz = h - x
        ft = 0.0
        fbk = 0.0
        fz = 0.0
        ffr = 0.0
        kind = 0
        if e > 0 and e < beta and dz > 0:
            if dz < dt_ and dz < db_:  # anvil top (axial) contact
                a = min(dt_, db_)
                kind = 3
                el = K * a * dz**n
                fz = max(0.0, el * (1 - 1.5 * p["c_c"] * v))
                # tangential generalized force from d(a)/de
                fa = K * dz ** (n + 1) / (n + 1)
                if dt_ < db_:
                    ft = fa
                else:
                    fbk = fa
                ffr = p["mu_top"] * fz * r * np.tanh((wh - wa) / p["w_reg"])
            elif dt_ < db_:  # front face
                kind = 1
                el = K * dz * dt_**n
                ft = max(0.0, el * (1 + 1.5 * p["c_c"] * r * (wh - wa)))
                fz = K * dt_ ** (n + 1) / (n + 1)
            else:
                kind = 2
                el = K * dz * db_**n
                fbk = max(0.0, el * (1 - 1.5 * p["c_c"] * r * (wh - wa)))
                fz = K * db_ ** (n + 1) / (n + 1)
        tau_j = r * (ft - fbk) + ffr  # torque on anvil (+), on hammer (-)
        tau_so = p["k_so"] * (pha - phb) + p["d_so"] * (wa - wb)
        return dict(
            tau_m=tau_m,
            tau_g=tau_g,
            fb=fb,
            gp=gp,
            fs=fs,
            fz=fz,
            tau_j=tau_j,
            tau_so=tau_so,
            e=e,
            dz=dz,
            kind=kind,
            Z=Z,
            ffr=ffr,
        )

    def rhs(t, y):
        phm, wm, phd, wd, phh, wh, x, v, pha, wa, phb, wb = y[:12]
        f = forces(t, y)
        dy = np.empty(12)
        dy[0] = wm
        dy[1] = (f["tau_m"] - f["tau_g"] / p["i_g"]) / p["J_m"]
        dy[2] = wd
        dy[3] = (f["tau_g"] - f["fb"] * p["lead"] * f["gp"]) / p["J_d"]
        dy[4] = wh
        dy[5] = (f["fb"] * p["lead"] * f["gp"] - f["tau_j"]) / p["J_h"]
        dy[6] = v
        dy[7] = (f["fb"] - f["fs"] + f["fz"]) / p["m_h"]
        dy[8] = wa
        dy[9] = (f["tau_j"] - f["tau_so"]) / p["J_a"]
        dy[10] = wb
        dy[11] = (f["tau_so"] - f["Z"] * wb) / p["J_b"]
        return dy

    return rhs, forces


def y0(p):
    return np.zeros(12)


def run(p, T=1.0, max_step=2e-5, method="LSODA"):
    rhs, forces = make_rhs(p)
    sol = solve_ivp(
        rhs,
        (0, T),
        y0(p),
        method=method,
        max_step=max_step,
        rtol=1e-6,
        atol=1e-9,
        dense_output=False,
    )
    return sol, forces


def analyse(t, Tq, dz=None, h=None, t0=0.2, thr=20.0):
    """peaks: separate pulses where torque exceeds thr; peak, width above 10% of peak."""
    m = t >= t0
    t = t[m]
    Tq = Tq[m]
    above = Tq > thr
    starts = np.where(np.diff(above.astype(int)) == 1)[0]
    ends = np.where(np.diff(above.astype(int)) == -1)[0]
    pulses = []
    for s in starts:
        en = ends[ends > s]
        if len(en) == 0:
            break
        en = en[0]
        # merge pulses closer than 2 ms into one impact
        if pulses and t[s] - pulses[-1]["t_end"] < 2e-3:
            pk = pulses[-1]
        else:
            pk = {"i0": s}
            pulses.append(pk)
        i0 = pk["i0"]
        ipk = i0 + np.argmax(Tq[i0 : en + 1])
        pk.update(peak=Tq[ipk], t_peak=t[ipk], t_end=t[en], i_end=en)
    for pk in pulses:
        i0 = pk["i0"]
        pkv = pk["peak"]
        lo = i0
        while lo > 0 and Tq[lo] > 0.1 * pkv:
            lo -= 1
        hi = pk["i_end"]
        while hi < len(Tq) - 1 and Tq[hi] > 0.1 * pkv:
            hi += 1
        # width of main lobe above 10 %
        ip = np.searchsorted(t, pk["t_peak"])
        a = ip
        b = ip
        while a > 0 and Tq[a] > 0.1 * pkv:
            a -= 1
        while b < len(Tq) - 1 and Tq[b] > 0.1 * pkv:
            b += 1
        pk["width"] = t[b] - t[a]
    return pulses


if __name__ == "__main__":
    import sys

    speed = sys.argv[1] if len(sys.argv) > 1 else "medium"
    T = float(sys.argv[2]) if len(sys.argv) > 2 else 0.6
    p = default_params(speed)
    sol, forces = run(p, T=T)
    Tbar = forces(0, sol.y[:, 0])["Z"] * sol.y[11]
    pul = analyse(sol.t, Tbar, t0=0.15)
    pk = np.array([q["peak"] for q in pul])
    w = np.array([q["width"] for q in pul])
    print(
        f"{speed}: pulses={len(pul)} rate={len(pul)/(T-0.15):.1f}/s "
        f"peak={pk.mean():.1f}+-{pk.std():.1f} N m "
        f"width={w.mean()*1e3:.3f} ms (pulses above 20 N m after 0.15 s)"
    )
