"""Swapping the joint: a joint FMU built by another tool (pythonfmu, FMI 2 Co-Simulation) goes
into the system by changing one line of configs/system.yaml, and runs with the hammer.

The test joint is a linear torsional joint: drive inertia J, spring k and damper d to ground,
measured_torque = k*phi + d*w, integrated exactly for the held input of each step (zero-order
hold discretisation). With k = 0 and d = Z of the Hopkinson bar it is the bar's equations, so
it must give the pulses of the compiled HopkinsonBar.fmu; with a spring, the work done by the
socket torque must equal the joint's stored plus dissipated energy."""

from __future__ import annotations

import difflib
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid

from impactsim.config import REPO_ROOT, ConfigError, load_system
from impactsim.master import Settings, run
from impactsim.pulses import detect_pulses

SCRIPT = '''
import numpy as np
from scipy.linalg import expm
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class {name}(Fmi2Slave):
    author = "impactsim tests"
    description = "linear torsional joint: inertia + spring-damper to ground"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.J, self.k, self.d = 5.0e-5, 0.0, 2.30
        self.drive_tau = self.drive_phi = self.drive_w = self.measured_torque = 0.0
        for name in ("J", "k", "d"):
            self.register_variable(Real(name, causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.tunable))
        self.register_variable(Real("drive_tau", causality=Fmi2Causality.input))
        outputs = {outputs}
        for name in outputs:
            self.register_variable(Real(name, causality=Fmi2Causality.output))
        self._cache = {{}}

    def _phi(self, h):
        # the master's steps differ in the last bits (t0 + k*h - t): round for the cache
        key = (float(f"{{h:.10g}}"), self.J, self.k, self.d)
        if key not in self._cache:
            a = np.zeros((3, 3))
            a[0, 1] = 1.0
            a[1, :] = [-self.k / self.J, -self.d / self.J, 1.0 / self.J]
            self._cache = {{key: expm(a * h)}}
        return self._cache[key]

    def to_xml(self, model_options=None):
        # outputs are states (no direct feedthrough of drive_tau); pythonfmu declares no
        # dependencies, which FMI reads as "depends on every input"
        root = super().to_xml(model_options or {{}})
        for unknown in root.iter("Unknown"):
            unknown.set("dependencies", "")
        return root

    def do_step(self, current_time, step_size):
        x = self._phi(step_size) @ np.array([self.drive_phi, self.drive_w, self.drive_tau])
        self.drive_phi, self.drive_w = float(x[0]), float(x[1])
        self.measured_torque = self.k * self.drive_phi + self.d * self.drive_w
        return True
'''
FULL = ("drive_phi", "drive_w", "measured_torque")


def _build(out: Path, name: str, outputs: tuple[str, ...]) -> Path:
    src = out / f"{name}.py"
    src.write_text(SCRIPT.format(name=name, outputs=outputs))
    pythonfmu = Path(sys.executable).with_name("pythonfmu")
    subprocess.run([str(pythonfmu), "build", "-f", str(src), "-d", str(out)], check=True,
                   capture_output=True, timeout=120)
    return out / f"{name}.fmu"


@pytest.fixture(scope="module")
def linear_fmu(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return _build(tmp_path_factory.mktemp("pythonfmu"), "LinearJoint", FULL)


@pytest.fixture(scope="module")
def no_drive_w_fmu(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return _build(tmp_path_factory.mktemp("pythonfmu"), "NoDriveW", ("drive_phi", "measured_torque"))


def _swapped(tmp_path: Path, fmu: Path) -> Path:
    """configs/system.yaml with the joint line changed, next to a copy of cc2.yaml."""
    original = (REPO_ROOT / "configs" / "system.yaml").read_text().splitlines(keepends=True)
    swapped = [f"  joint: {fmu}\n" if line.startswith("  joint: ") else line for line in original]
    changed = [d for d in difflib.ndiff(original, swapped) if d[:1] in "+-"]
    assert len(changed) == 2, "exactly one line differs"
    (tmp_path / "cc2.yaml").write_text((REPO_ROOT / "configs" / "cc2.yaml").read_text())
    path = tmp_path / "system.yaml"
    path.write_text("".join(swapped))
    return path


def _bar_impedance(cs) -> float:  # noqa: ANN001
    """Z = rho c Ip of the configured bar (c = sqrt(G/rho), Ip = pi d^4 / 32)."""
    d, rho, g = (cs.parameter(f"joint.bar.{n}") for n in ("d_bar", "rho", "G"))
    return rho * math.sqrt(g / rho) * math.pi * d**4 / 32


def _settings(cs, stop: float):  # noqa: ANN001, ANN202
    return cs.spec.model_copy(update={"stop_time": stop, "settings": Settings(step=1e-5)})


def test_pythonfmu_bar_gives_the_pulses_of_the_compiled_bar(linear_fmu, tmp_path) -> None:
    reference_cs = load_system(joint="bar")
    z = _bar_impedance(reference_cs)
    assert z == pytest.approx(2.92, abs=0.005)  # 33 mm steel bar
    cs = load_system(_swapped(tmp_path, linear_fmu),
                     overrides={"joint.k": 0.0, "joint.d": z, "joint.J": 5.0e-5})
    assert cs.spec.fmus["joint"] == linear_fmu and cs.meta["presets"]["joint"] == "custom"
    stop = 0.1
    swapped = run(_settings(cs, stop))
    reference = run(_settings(reference_cs, stop))
    ours = detect_pulses(swapped.time, swapped[cs.signals["torque"]])
    ref = detect_pulses(reference.time, reference[reference_cs.signals["torque"]])
    assert len(ref) >= 3 and len(ours) == len(ref)
    assert ref["peak"].max() > 150.0
    # same equations; only the integrators differ (exact ZOH vs DOPRI5 at rtol 1e-10)
    np.testing.assert_allclose(ours["peak"], ref["peak"], rtol=2e-3)
    np.testing.assert_allclose(ours["t_peak"], ref["t_peak"], atol=2e-5)


def test_energy_through_the_socket_equals_joint_energy(linear_fmu, tmp_path) -> None:
    """Spring joint: at every communication point the socket work sum(tau_k * dphi_k) (input
    held over each step) equals kinetic + elastic energy of the joint plus d * integral(w^2)."""
    J, k, d = 1.0e-4, 1000.0, 0.5
    cs = load_system(_swapped(tmp_path, linear_fmu),
                     overrides={"joint.k": k, "joint.d": d, "joint.J": J})
    spec = cs.spec.model_copy(update={"stop_time": 0.1, "algorithm": "jacobi",
                                      "settings": Settings(step=1e-5, extrapolation=0)})
    res = run(spec)
    t, tau = res.time, res[cs.signals["socket_tau"]]
    phi, w = res["joint.drive_phi"], res["joint.drive_w"]
    work = np.concatenate([[0.0], np.cumsum(tau[:-1] * np.diff(phi))])
    stored = 0.5 * J * w**2 + 0.5 * k * phi**2
    dissipated = d * cumulative_trapezoid(w**2, t, initial=0.0)
    assert work[-1] > 1.0  # J: three impacts
    assert stored.max() > 0.1 * work[-1]  # the spring takes a real share
    # trapezoidal w^2 on the 10 us grid is the only approximation
    assert np.max(np.abs(work - stored - dissipated)) < 5e-3 * work[-1]


def test_joint_fmu_without_drive_w_is_rejected(no_drive_w_fmu, tmp_path) -> None:
    path = _swapped(tmp_path, no_drive_w_fmu)
    with pytest.raises(ConfigError) as e:
        load_system(path)
    msg = str(e.value)
    assert str(path) in msg and e.value.key == "fmus.joint"
    assert "NoDriveW.fmu" in msg and "missing output 'drive_w'" in msg
    assert "drive_tau (input, N.m), drive_phi (output, rad), drive_w (output, rad/s)" in msg
