"""FMUs for the model tests, built from the current `modelica/ImpactWrench` sources.

- `manifest_fmus`: the FMUs of `modelica/fmus.yaml` in `fmus/` (built when stale).
- `test_fmus`: the test models of `models/ImpactWrenchTests` (components with energy integrators
  and simple sources) and "base" builds of the examples from a copy of the package in which every
  effect switch is `constant Boolean ... = false` and every scatter amplitude `constant Real ... = 0`,
  so the compiler folds the effect and scatter branches away (a build without that code). They are
  built through `impactsim.build.build_all` into `build/model_tests/` (git-ignored), so a rerun with
  unchanged sources builds nothing.
Both fixtures hold a file lock while building: pytest-xdist workers share the outputs.
"""

from __future__ import annotations

import fcntl
import re
import shutil
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest
import yaml

from impactsim.build import DEFAULT_LIBRARY, DEFAULT_MANIFEST, DEFAULT_OUT, build_all
from impactsim.paths import REPO as REPO_ROOT

TEST_PACKAGE = Path(__file__).parent / "models" / "ImpactWrenchTests"
WORK = REPO_ROOT / "build" / "model_tests"

EFFECTS = ("battery_sag", "socket_backlash", "jaw_edge_contact", "anvil_torsion_mode", "hand_reaction",
           "thread_friction_preload", "stribeck_thread", "head_misalignment")
SCATTER = ("ripple", "scatter_k", "scatter_c", "scatter_mu")
# FMU name -> (library folder under WORK, model)
TEST_MODELS = {
    "EnergyHammerOnBar": ("lib", "ImpactWrenchTests.EnergyHammerOnBar"),
    "EnergyJoints": ("lib", "ImpactWrenchTests.EnergyJoints"),
    "MotorLine": ("lib", "ImpactWrenchTests.MotorLine"),
    "HammerOnBar_base": ("base", "ImpactWrench.Examples.HammerOnBar"),
    "HammerOnBoltedJoint_base": ("base", "ImpactWrench.Examples.HammerOnBoltedJoint"),
}

_EFFECT_DECL = re.compile(r"parameter Boolean (" + "|".join(EFFECTS) + r") = false")
_SCATTER_DECL = re.compile(r"parameter Real (" + "|".join(SCATTER) + r")\([^)]*\) = 0 ")


@contextmanager
def _locked(folder: Path) -> Iterator[None]:
    """Exclusive lock on `folder/.build/tests.lock` (`.build/` holds the build stamps, git-ignored)."""
    (folder / ".build").mkdir(parents=True, exist_ok=True)
    with open(folder / ".build" / "tests.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        yield


def strip_effects(src: Path, dst: Path) -> int:
    """Copy the package with effect switches and scatter amplitudes made constants; returns how
    many declarations were replaced (so a renamed switch cannot silently escape the base build)."""
    shutil.copytree(src, dst)
    n = 0
    for f in dst.glob("*.mo"):
        text = f.read_text(encoding="utf-8")
        text, k1 = _EFFECT_DECL.subn(r"constant Boolean \1 = false", text)
        text, k2 = _SCATTER_DECL.subn(r"constant Real \1 = 0 ", text)
        n += k1 + k2
        f.write_text(text, encoding="utf-8")
    return n


@pytest.fixture(scope="session")
def manifest_fmus() -> Path:
    with _locked(DEFAULT_OUT):
        build_all(DEFAULT_MANIFEST, DEFAULT_OUT)  # no-op when `make fmus` ran already
    return DEFAULT_OUT


@pytest.fixture(scope="session")
def test_fmus() -> dict[str, Path]:
    with _locked(WORK):
        for sub in ("lib", "base"):
            shutil.rmtree(WORK / sub, ignore_errors=True)
        shutil.copytree(DEFAULT_LIBRARY, WORK / "lib" / "ImpactWrench")
        shutil.copytree(TEST_PACKAGE, WORK / "lib" / "ImpactWrenchTests")
        n = strip_effects(DEFAULT_LIBRARY, WORK / "base" / "ImpactWrench")
        # 8 effect switches + motor ripple, jaw k/c/mu, spring guidance and ball friction scatter
        assert n == len(EFFECTS) + 6, f"expected 14 effect/scatter declarations, replaced {n}"
        manifest = WORK / "fmus.yaml"
        entries = [{"library": lib, "model": model, "fmu": name, "fmi": 2}
                   for name, (lib, model) in TEST_MODELS.items()]
        manifest.write_text(yaml.safe_dump(entries), encoding="utf-8")
        build_all(manifest, WORK / "fmus")
    return {name: WORK / "fmus" / f"{name}.fmu" for name in TEST_MODELS}
