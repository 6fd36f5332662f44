"""Joint FMUs: interface contract (every joint of the manifest) and quasi-static behaviour
(VDI 2230 torque-preload relation of the bolted joint, ISO 5393 rates of the hard and soft joint)."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from fmpy import read_model_description

from impactsim.build import DEFAULT_MANIFEST, load_manifest

from .fmu_runs import MEProbe

ENTRIES = load_manifest(DEFAULT_MANIFEST)
JOINT_ENTRIES = [e for e in ENTRIES if e.model.startswith("ImpactWrench.Joints.")]
JOINT_IO = {"drive_tau": ("input", "N.m"), "drive_phi": ("output", "rad"), "drive_w": ("output", "rad/s"),
            "measured_torque": ("output", "N.m")}
BOLTED_IO = JOINT_IO | {"preload": ("output", "N"), "thread_torque": ("output", "N.m"),
                        "head_torque": ("output", "N.m")}
EXPECTED_IO = {"BoltedJoint": BOLTED_IO, "HopkinsonBar": JOINT_IO, "HardJoint": JOINT_IO,
               "SoftJoint": JOINT_IO}
HAMMER_IO = {"socket_phi": ("input", "rad"), "socket_w": ("input", "rad/s"), "socket_tau": ("output", "N.m"),
             "motor_speed": ("output", "rad/s"), "hammer_speed": ("output", "rad/s"),
             "anvil_speed": ("output", "rad/s"), "hammer_travel": ("output", "m"),
             "engagement": ("output", "m"),
             "jaw_torque": ("output", "N.m"), "top_force": ("output", "N"), "spring_force": ("output", "N"),
             "reaction_torque": ("output", "N.m")}


def test_manifest_has_every_joint_in_both_fmi_versions() -> None:
    found = {(e.model.rsplit(".", 1)[1], e.fmi) for e in JOINT_ENTRIES}
    assert found == {(j, v) for j in EXPECTED_IO for v in (2, 3)}


def _io(md) -> dict[str, tuple[str, str]]:  # noqa: ANN001
    return {v.name: (v.causality, v.unit or (v.declaredType.unit if v.declaredType else None))
            for v in md.modelVariables if v.causality in ("input", "output")}


@pytest.mark.parametrize("entry", JOINT_ENTRIES, ids=[e.fmu for e in JOINT_ENTRIES])
def test_joint_interface(manifest_fmus: Path, entry) -> None:  # noqa: ANN001
    md = read_model_description(str(manifest_fmus / f"{entry.fmu}.fmu"))
    assert _io(md) == EXPECTED_IO[entry.model.rsplit(".", 1)[1]]
    assert all(v.variability == "continuous" for v in md.modelVariables if v.causality in ("input", "output"))
    states = {d.variable.derivative.name for d in md.derivatives}
    deps = {u.variable.name: [d.name for d in (u.dependencies or [])] for u in md.outputs}
    # drive_phi and drive_w are states of the drive inertia: one state each, no feedthrough of
    # drive_tau, so the tool's socket (direct feedthrough socket_phi/w -> socket_tau) closes no loop
    for name in ("drive_phi", "drive_w"):
        assert len(deps[name]) == 1 and deps[name][0] in states, (name, deps[name])
    assert deps["drive_phi"] != deps["drive_w"]
    assert "drive_tau" not in deps["drive_phi"] + deps["drive_w"]
    # analysis outputs may feed through (the bolted rig's transducer reads the socket torque),
    # but only measured_torque of the bolted joint does
    through = {n for n, d in deps.items() if "drive_tau" in d}
    assert through == ({"measured_torque"} if "BoltedJoint" in entry.model else set()), through
    # the input acts on the drive acceleration
    der_w = next(u for u in md.derivatives if u.variable.derivative.name == deps["drive_w"][0])
    assert "drive_tau" in [d.name for d in der_w.dependencies]


@pytest.mark.parametrize("fmu", ["HammerMechanism", "HammerMechanism_fmi3"])
def test_hammer_interface(manifest_fmus: Path, fmu: str) -> None:
    md = read_model_description(str(manifest_fmus / f"{fmu}.fmu"))
    assert _io(md) == HAMMER_IO
    deps = {u.variable.name: [d.name for d in (u.dependencies or [])] for u in md.outputs}
    assert set(deps["socket_tau"]) >= {"socket_phi", "socket_w"}  # spring-damper: direct feedthrough
    n0 = next(v for v in md.modelVariables if v.name == "motor.n0_rpm")
    assert n0.causality == "parameter" and float(n0.start) == 12000.0  # medium speed by default


def drive_states(probe: MEProbe) -> tuple[str, str]:
    """The states behind drive_phi and drive_w (per ModelStructure)."""
    deps = {u.variable.name: u.dependencies[0].name for u in probe.md.outputs
            if u.variable.name in ("drive_phi", "drive_w")}
    return deps["drive_phi"], deps["drive_w"]


@pytest.fixture(scope="module")
def bolted(manifest_fmus: Path):  # noqa: ANN201
    probe = MEProbe(manifest_fmus / "BoltedJoint.fmu")
    yield probe
    probe.close()


def test_bolted_joint_torque_follows_vdi2230(bolted: MEProbe) -> None:
    """Slow rotation (w = 1 rad/s >> w_reg, so the regularised Coulomb friction is at its sliding
    value): joint torque minus the viscous part equals F (0.16 P + 0.58 d2 mu_G + mu_K D_Km/2)."""
    p = {n: float(v.start) for n, v in ((v.name, v) for v in bolted.md.modelVariables)
         if n.startswith("bolt.") and v.causality == "parameter" and v.type == "Real"}
    w = 1.0
    angle, speed = drive_states(bolted)
    for phi in (0.02, 0.1, 0.3, 0.6, 0.8):  # 0.8 kN ... 32 kN
        y = bolted.eval({angle: phi, speed: w}, ["thread_torque", "head_torque", "preload"])
        F = y["preload"]
        vdi = F * (0.16 * p["bolt.P"] + 0.58 * p["bolt.d2"] * p["bolt.mu_G"]
                   + p["bolt.mu_K"] * p["bolt.D_Km"] / 2)
        quasi_static = y["thread_torque"] + y["head_torque"] - (p["bolt.d_thread"] + p["bolt.d_head"]) * w
        assert abs(quasi_static / vdi - 1) < 0.01, (phi, F, quasi_static, vdi)
        # preload from rotation after snug: P/(2 pi) k_b k_p / (k_b + k_p)
        kF = p["bolt.P"] / (2 * math.pi) * p["bolt.k_b"] * p["bolt.k_p"] / (p["bolt.k_b"] + p["bolt.k_p"])
        assert F == pytest.approx(kF * phi, rel=1e-12)


@pytest.mark.parametrize(("fmu", "target_deg"), [("HardJoint", 30.0), ("SoftJoint", 720.0)])
def test_iso5393_joint_reaches_target(manifest_fmus: Path, fmu: str, target_deg: float) -> None:
    """Turning slowly (1 rad/s) after snug, the quasi-static torque reaches T_target at the
    ISO 5393 angle (hard 30 deg, soft 720 deg) within 5 %."""
    probe = MEProbe(manifest_fmus / f"{fmu}.fmu")
    try:
        T_target = float(next(v.start for v in probe.md.modelVariables if v.name == "joint.T_target"))
        d = float(next(v.start for v in probe.md.modelVariables if v.name == "joint.d"))
        angle, speed = drive_states(probe)
        w = 1.0

        def torque(phi: float) -> float:
            return probe.eval({angle: phi, speed: w}, ["measured_torque"])["measured_torque"] - d * w

        lo, hi = 0.0, 8 * math.pi
        assert torque(lo) < T_target < torque(hi)
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if torque(mid) < T_target else (lo, mid)
        reached = math.degrees(0.5 * (lo + hi))
        assert reached == pytest.approx(target_deg, rel=0.05)
    finally:
        probe.close()
