"""End to end: a one-sided contact model compiled from Modelica to FMUs (FMI 2 and 3) agrees with
equations written by hand and integrated by scipy with the contact switches located as events."""

from __future__ import annotations

from pathlib import Path

import fmpy
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from impactsim.build import build_one

LIB = Path(__file__).parent / "models" / "CompilerTests"
STOP = 0.02
# parameters of CompilerTests.OneSidedContact
TAU_M, J1, C, J2, K, D, J3, PHI3_0, DG = 2.0, 1e-3, 50.0, 1e-4, 1e5, 0.5, 2e-4, 0.05, 0.02


def rhs(t: float, x: np.ndarray, contact: bool) -> np.ndarray:
    phi1, w1, phi2, w2, phi3, w3 = x
    tau_s = C * (phi2 - phi1)
    tau_c = K * (phi2 - phi3) + D * (w2 - w3) if contact else 0.0
    return np.array([w1, (TAU_M + tau_s) / J1, w2, (-tau_s - tau_c) / J2, w3,
                     (tau_c - DG * w3) / J3])


def reference() -> tuple[list, list[float]]:
    """Piecewise DOP853 solutions between contact switches; returns segments and switch times."""
    segments, switches = [], []
    t, x, contact = 0.0, np.array([0, 0, 0, 0, PHI3_0, 0.0]), False
    while t < STOP:
        def closing(t: float, x: np.ndarray, c: bool = contact) -> float:
            return x[2] - x[4]
        closing.terminal = True  # type: ignore[attr-defined]
        closing.direction = -1.0 if contact else 1.0  # type: ignore[attr-defined]
        # max_step: a short excursion must not fit inside one step and cross twice unseen
        sol = solve_ivp(rhs, (t, STOP), x, method="DOP853", rtol=1e-12, atol=1e-14, max_step=2e-5,
                        events=closing, args=(contact,), dense_output=True)
        segments.append((t, sol.t[-1], contact, sol.sol))
        if sol.status == 1:
            switches.append(sol.t[-1])
            t, x, contact = sol.t[-1], sol.y[:, -1], not contact
        else:
            break
    return segments, switches


def ref_at(segments: list, times: np.ndarray) -> dict[str, np.ndarray]:
    x = np.empty((len(times), 6))
    contact = np.zeros(len(times), dtype=bool)
    for k, t in enumerate(times):
        for t0, t1, c, sol in segments:
            if t0 <= t <= t1:
                x[k], contact[k] = sol(t), c
                break
    tau_c = np.where(contact, K * (x[:, 2] - x[:, 4]) + D * (x[:, 3] - x[:, 5]), 0.0)
    names = ["i1.phi", "i1.w", "i2.phi", "i2.w", "i3.phi", "i3.w"]
    out = {n: x[:, k] for k, n in enumerate(names)}
    out["contact_tau"] = tau_c
    out["w3"] = x[:, 5]
    return out


@pytest.fixture(scope="module")
def ref() -> tuple[list, list[float]]:
    return reference()


@pytest.fixture(scope="module", params=[2, 3])
def fmu(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> str:
    out = tmp_path_factory.mktemp(f"contact{request.param}")
    return str(build_one(LIB, "CompilerTests.OneSidedContact", "OneSidedContact", request.param,
                         out))


SIGNALS = ["i1.phi", "i1.w", "i2.phi", "i2.w", "i3.phi", "i3.w", "contact_tau", "w3"]


def _compare(result: np.ndarray, segments: list, switches: list[float]) -> dict[str, float]:
    t = result["time"]
    # samples within 1 ns of a switch may sit on either side of a torque jump
    keep = np.all(np.abs(t[:, None] - np.array(switches)[None, :]) > 1e-9, axis=1) \
        if switches else np.ones(len(t), bool)
    keep &= np.r_[True, np.diff(t) > 0]
    r = ref_at(segments, t[keep])
    return {s: float(np.max(np.abs(result[s][keep] - r[s])) / np.max(np.abs(r[s])))
            for s in SIGNALS}


def test_reference_has_several_impacts(ref: tuple[list, list[float]]) -> None:
    _, switches = ref
    assert len(switches) >= 4  # at least two closing and two opening events


def _me_error(fmu: str, ref: tuple[list, list[float]], rtol: float) -> dict[str, float]:
    res = fmpy.simulate_fmu(fmu, stop_time=STOP, fmi_type="ModelExchange", solver="CVode",
                            relative_tolerance=rtol, output_interval=1e-5, output=SIGNALS)
    return _compare(res, *ref)


# CVode's tolerance for the 1e-6 floor. The model integrates the spring deflection, the contact
# penetration and their speeds as states (stateSelect = prefer, as MSL's compliant elements do),
# so the tolerance applies to the ~4e-4 rad penetration itself rather than to two ~0.3 rad
# absolute angles whose difference it is. That cut the contact-torque error at rtol 1e-8 from
# 2.7e-4 (absolute-angle states) to 3.8e-5, still not 1e-6: what is left is BDF's own global
# error on ~12 stiff contact oscillations, growing impact by impact (scipy's BDF on the
# hand-written relative-coordinate equations gives 5.2e-5, see
# test_model_exchange_deviation_at_1e8_is_bdfs_own). Measured on contact_tau, FMI 2 and 3 alike:
# rtol 1e-8 3.8e-5, 1e-10 1.0e-6, 1e-11 1.9e-7, 1e-12 5.3e-8.
ME_RTOL = 1e-11
RELATIVE_STATES = ["spring.phi_rel", "spring.w_rel", "contact.delta", "contact.w_rel", "i3.phi",
                   "i3.w"]


def rhs_relative(t: float, y: np.ndarray, contact: bool) -> np.ndarray:
    """The hand-written equations in the FMU's coordinates (RELATIVE_STATES)."""
    phi_s, w_s, delta, w_c, _, w3 = y
    tau_s = C * phi_s
    tau_c = K * delta + D * w_c if contact else 0.0
    a1, a2, a3 = (TAU_M + tau_s) / J1, (-tau_s - tau_c) / J2, (tau_c - DG * w3) / J3
    return np.array([w_s, a2 - a1, w_c, a2 - a3, w3, a3])


def test_model_exchange_cvode_matches_reference(fmu: str, ref: tuple[list, list[float]]) -> None:
    err = _me_error(fmu, ref, ME_RTOL)
    assert max(err.values()) <= 1e-6, err


def test_model_exchange_error_is_the_solver_tolerance(
        fmu: str, ref: tuple[list, list[float]]) -> None:
    """The ME deviation shrinks with CVode's tolerance: it is integration error, not a model or
    event-handling difference (those would not go away with a tighter tolerance)."""
    loose, tight = _me_error(fmu, ref, 1e-8), _me_error(fmu, ref, 1e-10)
    assert max(loose.values()) < 1e-3
    for s in SIGNALS:
        assert tight[s] < loose[s] / 10, (s, loose[s], tight[s])


def _scipy_bdf_error(ref: tuple[list, list[float]], rtol: float, atol: np.ndarray,
                     times: np.ndarray) -> dict[str, float]:
    """The hand-written equations, in the FMU's relative coordinates, through scipy's BDF (same
    method family as CVode), contact switches located as events, at the given tolerances."""
    segments, t, contact = [], 0.0, False
    y = np.array([0.0, 0.0, -PHI3_0, 0.0, PHI3_0, 0.0])
    while t < STOP:
        def closing(t: float, y: np.ndarray, c: bool) -> float:
            return y[2]
        closing.terminal = True  # type: ignore[attr-defined]
        closing.direction = -1.0 if contact else 1.0  # type: ignore[attr-defined]
        sol = solve_ivp(rhs_relative, (t, STOP), y, method="BDF", rtol=rtol, atol=atol,
                        events=closing, args=(contact,), dense_output=True)
        segments.append((t, sol.t[-1], contact, sol.sol))
        if sol.status != 1:
            break
        t, y, contact = sol.t[-1], sol.y[:, -1], not contact
    _, switches = ref
    keep = np.all(np.abs(times[:, None] - np.array(switches)[None, :]) > 1e-9, axis=1)
    tk = times[keep]
    yk, ck = np.empty((len(tk), 6)), np.zeros(len(tk), dtype=bool)
    for k, ti in enumerate(tk):
        for t0, t1, c, s in segments:
            if t0 <= ti <= t1:
                yk[k], ck[k] = s(ti), c
                break
    phi_s, w_s, delta, w_c, phi3, w3 = yk.T
    got = {"i3.phi": phi3, "i3.w": w3, "i2.phi": phi3 + delta, "i2.w": w3 + w_c,
           "contact_tau": np.where(ck, K * delta + D * w_c, 0.0), "w3": w3}
    got["i1.phi"], got["i1.w"] = got["i2.phi"] - phi_s, got["i2.w"] - w_s
    want = ref_at(ref[0], tk)
    return {s: float(np.max(np.abs(got[s] - want[s])) / np.max(np.abs(want[s]))) for s in SIGNALS}


def test_model_exchange_deviation_at_1e8_is_bdfs_own(
        fmu: str, ref: tuple[list, list[float]]) -> None:
    """At CVode rtol 1e-8 the FMU is as far from the reference as the hand-written equations in
    the same (relative) coordinates integrated by scipy's BDF at the same tolerances: the ME
    interface (nominals, event indicators, event iteration) adds nothing measurable; the floor
    needs the tighter ME_RTOL."""
    md = fmpy.read_model_description(fmu)
    states = [d.variable.derivative.name for d in md.derivatives]
    assert states == RELATIVE_STATES  # stateSelect = prefer picked the relative coordinates
    nominal = [float(d.variable.derivative.nominal or 1.0) for d in md.derivatives]
    atol = 1e-8 * np.array(nominal)  # fmpy: atol = rtol * nominal
    fmu_err = _me_error(fmu, ref, 1e-8)
    bdf_err = _scipy_bdf_error(ref, 1e-8, atol, np.arange(0.0, STOP, 1e-5))
    assert bdf_err["contact_tau"] > 1e-5  # the 1e-6 floor is out of BDF's reach at rtol 1e-8
    for s in SIGNALS:
        assert bdf_err[s] / 3 < fmu_err[s] < 3 * bdf_err[s], (s, fmu_err[s], bdf_err[s])


def test_co_simulation_default_settings_matches_reference(
        fmu: str, ref: tuple[list, list[float]]) -> None:
    res = fmpy.simulate_fmu(fmu, stop_time=STOP, fmi_type="CoSimulation", output_interval=1e-5,
                            output=SIGNALS)
    err = _compare(res, *ref)
    assert max(err.values()) <= 1e-6, err


def test_relative_states_cut_the_model_exchange_error(
        tmp_path_factory: pytest.TempPathFactory, ref: tuple[list, list[float]]) -> None:
    """stateSelect = prefer on the deflection and penetration is what makes the torque accurate:
    the same model integrated in absolute angles (stateSelect = default) is several times further
    from the reference at CVode rtol 1e-8. Measured on contact_tau: 2.7e-4 absolute, 3.8e-5
    relative (FMI 2)."""
    absolute = str(build_one(LIB, "CompilerTests.OneSidedContactAbsolute", "OneSidedContactAbs", 2,
                             tmp_path_factory.mktemp("contact_abs")))
    md = fmpy.read_model_description(absolute)
    assert [d.variable.derivative.name for d in md.derivatives] == SIGNALS[:6]
    relative = str(build_one(LIB, "CompilerTests.OneSidedContact", "OneSidedContact", 2,
                             tmp_path_factory.mktemp("contact_rel")))
    err_abs, err_rel = _me_error(absolute, ref, 1e-8), _me_error(relative, ref, 1e-8)
    assert err_abs["contact_tau"] > 4 * err_rel["contact_tau"], (err_abs, err_rel)
    assert max(err_rel.values()) == err_rel["contact_tau"]  # the torque stays the hardest signal
