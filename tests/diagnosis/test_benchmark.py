"""The reduced diagnosis benchmark ("a few effects + the control, short bundles"): cases
generated with the project's own FMUs, one with the anvil torsion mode withheld and the control,
each diagnosed blind (calibrated base, three candidates, small budgets) on the bar bundles. The
full benchmark (all eight effects, full-length bundles) is benchmarks/bench_diagnosis.py."""

from __future__ import annotations

import json
from collections.abc import Callable
from functools import partial
from pathlib import Path

import pytest

from impactsim.diagnosis.base_calibration import BaseCalibrator
from impactsim.diagnosis.generator import generate_case
from impactsim.diagnosis.run import default_simulator, diagnose

BUNDLES = ["hb_medium", "hb_fast", "hb_slow"]  # calibrate, diagnose, holdout of the standard split
CANDIDATES = ["anvil_torsion_mode", "battery_sag", "socket_backlash"]
SEEDS = {"anvil_torsion_mode": 11, "none": 12}


@pytest.fixture(scope="session")
def bench_case(tmp_path_factory: pytest.TempPathFactory) -> Callable[[str], Path]:
    made: dict[str, Path] = {}

    def make(truth: str) -> Path:
        if truth not in made:
            root = tmp_path_factory.mktemp("bench_cases")
            made[truth] = generate_case(root / f"case_{truth}", None if truth == "none" else truth,
                                        seed=SEEDS[truth], duration_scale=0.4, bundles=BUNDLES)
        return made[truth]
    return make


def _diagnose(case: Path, out: Path) -> dict:
    o = diagnose(case, out, calibrator=BaseCalibrator(workers=2), effects=CANDIDATES, max_evaluations=4,
                 n_boot=100, progress=False, workers=2)
    return json.loads(o.json_path.read_text())


def test_withheld_anvil_torsion_mode_is_found(bench_case: Callable[[str], Path], tmp_path: Path) -> None:
    d = _diagnose(bench_case("anvil_torsion_mode"), tmp_path / "out")
    assert d["verdict"] == "anvil_torsion_mode", d["ranking"]
    top = d["ranking"][0]
    assert top["reduction"] >= 0.5
    assert d["baseline"]["calibrated_on"] == ["hb_medium"] and d["baseline"]["parameters"]
    # a verdict far above the rule's threshold holds when its holdout is drawn again
    stab = d["stability"]
    assert stab["effect"] == "anvil_torsion_mode" and stab["significant_in"] == stab["of"] == 5
    assert stab["points"][0]["delta_chi2_lower"] == pytest.approx(top["delta_chi2_lower"], rel=1e-12)


def test_control_gets_verdict_none(bench_case: Callable[[str], Path], tmp_path: Path) -> None:
    d = _diagnose(bench_case("none"), tmp_path / "out")
    assert d["verdict"] == "none", d["ranking"]
    assert len(d["ranking"]) == len(CANDIDATES)


def test_diagnosis_through_a_swapped_joint_fmu(tmp_path: Path) -> None:
    """`impactsim diagnose --engine master --system FILE`: the system file's bar preset is the
    Hopkinson bar re-exported as FMI 3 (not a preset FMU); the calibrated base, the
    localisation and a candidate fit run through it and the co-simulation master, and
    diagnosis.json names that FMU with its SHA-256."""
    import hashlib

    from impactsim.paths import CONFIGS, FMUS

    joint = FMUS / "HopkinsonBar_fmi3.fmu"
    text = (CONFIGS / "system.yaml").read_text()
    assert "fmu: fmus/HopkinsonBar.fmu" in text
    (tmp_path / "cc2.yaml").write_text((CONFIGS / "cc2.yaml").read_text())
    (tmp_path / "system.yaml").write_text(text.replace("fmu: fmus/HopkinsonBar.fmu", f"fmu: {joint}"))
    case = generate_case(tmp_path / "case", "anvil_torsion_mode", seed=SEEDS["anvil_torsion_mode"],
                         duration_scale=0.4, bundles=BUNDLES)
    sim = partial(default_simulator, engine="master", system=tmp_path / "system.yaml")
    o = diagnose(case, tmp_path / "out", simulator_factory=sim,
                 calibrator=BaseCalibrator(workers=2, engine="master", system=tmp_path / "system.yaml"),
                 effects=["anvil_torsion_mode"], max_evaluations=4, n_boot=100, progress=False,
                 workers=2, stability=False)
    d = json.loads(o.json_path.read_text())
    assert d["engine"]["kind"] == "master"
    assert d["engine"]["files"][str(joint)] == hashlib.sha256(joint.read_bytes()).hexdigest()
    assert d["verdict"] == "anvil_torsion_mode", d["ranking"]
    # the holdout runs of the base and of the verdict are certified impact by impact
    cert = d["engine"]["certificate"]
    assert set(cert) == {"base", "anvil_torsion_mode"}
    for runs in cert.values():
        assert runs and all(c["n_peaks"] >= 3 and c["max_rel_error"] <= 5e-3 for c in runs.values())
