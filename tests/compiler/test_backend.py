"""Compiler back end: each test compiles a small model and checks the resulting ODE numerically
against equations derived by hand."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq

from impactsim.compiler import ModelError, UnsupportedConstructError, compile_model_path, ode_for
from impactsim.compiler.ode import Ode

MODELS = Path(__file__).parent / "models"
LIB = MODELS / "CompilerTests"


def evaluate(ode: Ode, t: float, x: list[float], u: list[float], modes: list[float] | None = None,
             p: dict[str, float] | None = None) -> dict[str, float]:
    """All variables of the model by name at one point (states, derivatives, outputs, locals)."""
    pv = [q.default for q in ode.dae.tunable]
    for k, q in enumerate(ode.dae.tunable):
        if p and q.name in p:
            pv[k] = p[q.name]
    pc = ode.calc_params(pv) if ode.dae.tunable else []
    m = modes if modes is not None else [0.0] * len(ode.dae.relations.items)
    xdot, y, z, w = (np.array(v.full()).ravel() for v in ode.eval(t, x, u, pv, pc, m))
    out = dict(zip(ode.states, x))
    out.update(zip(ode.der_names, xdot))
    out.update(zip(ode.outputs, y))
    out.update(zip(ode.locals, w))
    out.update({f"z{k}": v for k, v in enumerate(z)})
    return out


def test_package_constants_are_found_in_bindings_nested_packages_and_inherited_equations() -> None:
    ode = ode_for(LIB, "CompilerTests.PackageConstants")
    out = evaluate(ode, 0.01, [], [])
    assert out["out_y"] == pytest.approx(math.sin(2 * math.pi * 3 * 0.01), rel=1e-15)
    assert out["w_out"] == pytest.approx(2 * math.pi * 3, rel=1e-15)
    assert out["weight"] == pytest.approx(19.62, rel=1e-15)
    assert [q.name for q in ode.dae.tunable] == ["f"]  # constants are no parameters


def test_alias_elimination_on_connector_chain_keeps_signs() -> None:
    ode = ode_for(LIB, "CompilerTests.Chain")
    assert sorted(ode.states) == ["inertia.phi", "inertia.w"]
    # every connector angle and cut torque of the chain but the inertia's is an alias
    assert ode.n_aliases >= 12
    v = evaluate(ode, 0.0, [0.3, 1.5], [4.0])
    assert v["der(inertia.w)"] == pytest.approx(4.0 / 2.0, rel=1e-15)
    assert v["w"] == 1.5
    for name in ("src.b.phi", "s1.a.phi", "s2.b.phi", "s3.b.phi", "inertia.a.phi"):
        assert v[name] == 0.3
    # the torque flows in through every shaft: into a flange +4, out of the other -4
    for shaft in ("s1", "s2", "s3"):
        assert v[f"{shaft}.a.tau"] == 4.0 and v[f"{shaft}.b.tau"] == -4.0
    assert v["src.b.tau"] == -4.0 and v["inertia.a.tau"] == 4.0


def test_index_reduction_rigidly_connected_inertias() -> None:
    ode = ode_for(LIB, "CompilerTests.RigidInertias")
    # one rigid body: two states left out of four candidates
    assert len(ode.states) == 2
    phi_state = next(s for s in ode.states if s.endswith(".phi"))
    w_state = next(s for s in ode.states if s.endswith(".w"))
    x = [0.0, 0.0]
    x[ode.states.index(phi_state)] = 0.7
    x[ode.states.index(w_state)] = 2.0
    v = evaluate(ode, 0.0, x, [10.0])
    assert v[f"der({w_state})"] == pytest.approx(10.0 / (2.0 + 3.0), rel=1e-14)
    assert v["i1.phi"] == v["i2.phi"] == 0.7
    assert v["i1.w"] == v["i2.w"] == 2.0
    # the coupling torque accelerates i2 alone: J2 * a
    assert v["i2.a.tau"] == pytest.approx(3.0 * 2.0, rel=1e-14)


def test_index_reduction_contact_law_with_der_of_relative_angle() -> None:
    ode = ode_for(LIB, "CompilerTests.DamperOnRelativeAngle")
    assert sorted(ode.states) == ["i1.phi", "i1.w", "i2.phi", "i2.w"]
    x = {"i1.phi": 0.2, "i1.w": 1.0, "i2.phi": 0.25, "i2.w": -0.5}
    v = evaluate(ode, 0.0, [x[s] for s in ode.states], [2.0])
    rel, rel_dot = 0.25 - 0.2, -0.5 - 1.0
    tau = 100 * rel + 3 * rel_dot
    assert v["sd.tau"] == pytest.approx(tau, rel=1e-14)
    assert v["der(i1.w)"] == pytest.approx((2.0 + tau) / 2.0, rel=1e-14)
    assert v["der(i2.w)"] == pytest.approx(-tau / 0.5, rel=1e-14)


def test_nonlinear_algebraic_loop_is_solved_by_newton() -> None:
    ode = ode_for(LIB, "CompilerTests.NonlinearLoop")
    assert ode.n_nonlinear == 1
    for t in (0.0, 0.4, 2.0):
        v = evaluate(ode, t, [], [])
        ref = brentq(lambda z, t=t: z**3 + z - 2 - math.sin(t), -5, 5, xtol=1e-15)
        assert v["z"] == pytest.approx(ref, abs=1e-12)
        assert v["y"] == pytest.approx(2 * ref, abs=1e-12)


def test_time_dependence() -> None:
    ode = ode_for(LIB, "CompilerTests.TimeDependent")
    for t in (0.0, 0.3, 1.7):
        v = evaluate(ode, t, [0.0], [], p={"a": 5.0})
        assert v["der(x)"] == pytest.approx(5.0 * math.sin(t), rel=1e-15, abs=1e-300)


def test_parameter_bound_to_parameter_follows_changes() -> None:
    ode = ode_for(LIB, "CompilerTests.BoundParameters")
    assert [q.name for q in ode.dae.tunable] == ["a"]
    assert sorted(q.name for q in ode.dae.calculated) == ["b", "c"]
    pc = dict(zip([q.name for q in ode.dae.calculated],
                  np.array(ode.calc_params([5.0]).full()).ravel()))
    assert pc == {"b": 15.0, "c": 20.0}
    assert evaluate(ode, 0.0, [1.0], [], p={"a": 5.0})["y"] == 35.0
    assert float(ode.start(0.0, [5.0], ode.calc_params([5.0]))) == 15.0


def test_relations_become_event_indicators_with_frozen_modes() -> None:
    ode = ode_for(LIB, "CompilerTests.Events")
    rel = ode.dae.relations.items
    assert len(rel) == 1 and rel[0].kind == 0  # x > 0.5; the noEvent relation makes none
    # mode decides the branch, not the current value of x (smooth between events)
    on = evaluate(ode, 0.0, [0.4], [0.0], modes=[1.0])
    off = evaluate(ode, 0.0, [0.6], [0.0], modes=[0.0])
    assert on["f"] == pytest.approx(10 * (0.4 - 0.5)) and off["f"] == 0.0
    assert on["z0"] == pytest.approx(0.4 - 0.5) and off["z0"] == pytest.approx(0.1)
    assert evaluate(ode, 0.0, [-2.0], [0.0], modes=[0.0])["f"] == 1.0


def test_relations_in_a_branch_a_parameter_switches_off_raise_no_event() -> None:
    """A relation that only a parameter-selected branch reads is held at +1 while that branch
    cannot be taken (a switched-off effect locates no roots), and is the plain indicator when
    it can; a relation read in several places is active where any of them is."""
    ode = ode_for(LIB, "CompilerTests.GuardedEvents")
    texts = [str(r.z) for r in ode.dae.relations.items]
    assert texts == ["(x-b)", "(x-(2*b))"]  # `x > b` of f and g is one relation
    for x in (0.05, 0.5):
        off = evaluate(ode, 0.0, [x], [], modes=[1.0, 1.0])
        on = evaluate(ode, 0.0, [x], [], modes=[1.0, 1.0], p={"gap": 1.0})
        # x > b: f reads it with the gap, g always; x > 2 b: h reads it only without the gap
        assert off["z0"] == pytest.approx(x - 0.1) and on["z0"] == pytest.approx(x - 0.1)
        assert off["z1"] == pytest.approx(x - 0.2) and on["z1"] == 1.0
        assert off["f"] == x and on["f"] == pytest.approx(x - 0.1)


def test_derivative_of_parameter_switched_variable_is_finite_both_ways() -> None:
    ode = ode_for(LIB, "CompilerTests.ParameterSwitch")
    assert ode.states == ["phi_h"]  # the pivot of phi depends on use_h: phi stays algebraic
    assert evaluate(ode, 0.0, [0.3], [])["w"] == 0.0
    assert evaluate(ode, 0.0, [0.3], [], p={"use_h": 1.0})["w"] == 2.0


def test_unbalanced_model_names_the_unmatched() -> None:
    with pytest.raises(ModelError) as err:
        ode_for(MODELS / "BadModels", "BadModels.Unbalanced")
    assert "unknown: z" in str(err.value)


def test_overdetermined_model_is_reported_as_singular() -> None:
    with pytest.raises(ModelError, match="singular"):
        ode_for(MODELS / "BadModels", "BadModels.Overdetermined")


def test_when_is_rejected_with_file_and_line() -> None:
    with pytest.raises(UnsupportedConstructError) as err:
        ode_for(MODELS / "WhenModels", "WhenModels.Bounce")
    assert err.value.construct == "when"
    assert err.value.line == 8
    assert err.value.path.endswith("WhenModels/package.mo")


def test_compiled_model_layout_and_dependencies() -> None:
    cm = compile_model_path(LIB, "CompilerTests.DamperOnRelativeAngle", identifier="Damper")
    vrs = [v.vr for v in cm.variables]
    assert vrs == list(range(1, len(vrs) + 1))  # vr 0 is time
    kinds = [v.kind for v in cm.variables]
    order = ["state", "derivative", "input", "output", "parameter", "calculatedParameter", "local"]
    assert kinds == sorted(kinds, key=order.index)
    der_w2 = cm.by_name("der(i2.w)")
    deps = {cm.variables[d - 1].name for d in cm.dependencies[der_w2.vr]}
    assert deps == {"i1.phi", "i1.w", "i2.phi", "i2.w"}  # not the input torque
    der_w1 = cm.by_name("der(i1.w)")
    assert "tau" in {cm.variables[d - 1].name for d in cm.dependencies[der_w1.vr]}
    assert cm.by_name("i2.phi").start == 0.1
    assert "MODEL_INFO" in cm.c_sources["model_glue.c"]


def _md_derivatives(model_name: str) -> list[str]:
    """The states of the modelDescription's ModelStructure/Derivatives, in order."""
    import xml.etree.ElementTree as ET

    from impactsim.fmu.model_description import model_description

    cm = compile_model_path(LIB, model_name)
    root = ET.fromstring(model_description(cm, 2, cm.source_files))
    variables = root.find("ModelVariables")
    assert variables is not None
    names = [sv.get("name") for sv in variables]
    derivs = root.findall("ModelStructure/Derivatives/Unknown")
    return [str(names[int(u.get("index", "0")) - 1]) for u in derivs]


def test_state_select_prefer_makes_the_spring_deflection_a_state() -> None:
    ode = ode_for(LIB, "CompilerTests.TwoInertiaSpring")
    # the deflection and its speed replace one inertia's angle and speed (4 states either way)
    assert {"spring.phi_rel", "spring.w_rel"} <= set(ode.states) and len(ode.states) == 4
    absolute = sorted(s for s in ode.states if s.startswith("i"))
    assert absolute in (["i1.phi", "i1.w"], ["i2.phi", "i2.w"])
    assert _md_derivatives("CompilerTests.TwoInertiaSpring") == \
        [f"der({s})" for s in ode.states]
    # initial deflection solved from the inertias' fixed starts: phi2(0) - phi1(0) = 0.1 - 0
    pv = [q.default for q in ode.dae.tunable]
    x0 = dict(zip(ode.states, np.array(ode.start(0.0, pv, ode.calc_params(pv))).ravel()))
    assert x0["spring.phi_rel"] == pytest.approx(0.1, abs=1e-15) and x0["spring.w_rel"] == 0.0
    # ... and follows the parameter it came from
    pv[[q.name for q in ode.dae.tunable].index("i2.phi0")] = 0.3
    x0 = dict(zip(ode.states, np.array(ode.start(0.0, pv, ode.calc_params(pv))).ravel()))
    assert x0["spring.phi_rel"] == pytest.approx(0.3, abs=1e-15)
    # the dynamics in relative coordinates equal the hand-derived ones
    phi1, w1, phi2, w2 = 0.2, 1.0, 0.25, -0.5
    full = {"i1.phi": phi1, "i1.w": w1, "i2.phi": phi2, "i2.w": w2,
            "spring.phi_rel": phi2 - phi1, "spring.w_rel": w2 - w1}
    v = evaluate(ode, 0.0, [full[s] for s in ode.states], [2.0])
    tau = 100 * (phi2 - phi1) + 3 * (w2 - w1)
    a1, a2 = (2.0 + tau) / 2.0, -tau / 0.5
    assert v["spring.tau"] == pytest.approx(tau, rel=1e-14)
    assert v["der(spring.w_rel)"] == pytest.approx(a2 - a1, rel=1e-14)
    assert v["i1.phi"] == pytest.approx(phi1, rel=1e-15) and v["i2.w"] == pytest.approx(w2, rel=1e-15)


def test_state_select_avoid_and_always() -> None:
    avoid = ode_for(LIB, "CompilerTests.TwoInertiaSpringAvoid")
    assert sorted(avoid.states) == ["i1.phi", "i1.w", "i2.phi", "i2.w"]
    assert _md_derivatives("CompilerTests.TwoInertiaSpringAvoid") == \
        [f"der({s})" for s in avoid.states]
    always = ode_for(LIB, "CompilerTests.TwoInertiaSpringAlways")
    assert {"spring.phi_rel", "spring.w_rel"} <= set(always.states)


def test_state_select_always_that_cannot_hold_is_an_error() -> None:
    with pytest.raises(ModelError, match=r"x has stateSelect = StateSelect.always.*der\(x\)"):
        ode_for(LIB, "CompilerTests.AlwaysUnreachable")


@pytest.mark.parametrize("model", ["CompilerTests.OneSidedContact", "CompilerTests.NonlinearLoop",
                                   "CompilerTests.Events"])
def test_deriv_is_eval_without_outputs_bit_for_bit(model: str) -> None:
    """The solver's stages use `deriv`; its xdot and z must be eval's to the last bit, or the FMU's
    trajectories would depend on where outputs happen to be read."""
    ode = ode_for(LIB, model)
    rng = np.random.default_rng(7)
    pv = [q.default for q in ode.dae.tunable]
    pc = ode.calc_params(pv) if ode.dae.tunable else []
    for _ in range(20):
        t = float(rng.uniform(0.0, 2.0))
        x = rng.normal(size=len(ode.states)).tolist()
        u = rng.normal(size=len(ode.dae.inputs)).tolist()
        m = rng.integers(0, 2, size=len(ode.dae.relations.items)).astype(float).tolist()
        xdot, _, z, _ = (np.array(v.full()).ravel() for v in ode.eval(t, x, u, pv, pc, m))
        xdot_d, z_d = (np.array(v.full()).ravel() for v in ode.deriv(t, x, u, pv, pc, m))
        assert np.array_equal(xdot, xdot_d) and np.array_equal(z, z_d)
