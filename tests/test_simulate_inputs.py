"""`impactsim simulate` decides by the system file and refuses bad input before it runs: the
`joint:` line is what runs unless --joint is given, the metadata names the FMU that ran with its
SHA-256, and a missing or fake joint FMU, a non-finite or out-of-bounds parameter or duration
exits non-zero within seconds, writing nothing under the results folder."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from impactsim import runs
from impactsim.cli import main
from impactsim.config import REPO_ROOT


def _system(tmp_path: Path, joint: str) -> Path:
    text = (REPO_ROOT / "configs" / "system.yaml").read_text()
    assert text.count("  joint: bolted\n") == 1
    (tmp_path / "cc2.yaml").write_text((REPO_ROOT / "configs" / "cc2.yaml").read_text())
    path = tmp_path / "system.yaml"
    path.write_text(text.replace("  joint: bolted\n", f"  joint: {joint}\n"))
    return path


def _run(tmp_path: Path, *args: str) -> tuple[int, Path]:
    out = tmp_path / "results"
    code = main(["simulate", *args, "--out", str(out), "--no-progress", "--no-build"])
    return code, out


@pytest.mark.parametrize("given,expected", [(None, "bar"), ("hard", "hard")])
def test_the_system_file_decides_the_joint_unless_given(tmp_path: Path, given: str | None,
                                                        expected: str) -> None:
    system = _system(tmp_path, "bar")
    code, out = _run(tmp_path, "--system", str(system), "--set", "duration=0.03",
                     *(["--joint", given] if given else []))
    assert code == 0
    (run_dir,) = [p for p in out.iterdir() if p.name != runs.FAILED]
    meta = json.loads((run_dir / runs.METADATA).read_text())
    fmu = REPO_ROOT / "fmus" / {"bar": "HopkinsonBar.fmu", "hard": "HardJoint.fmu"}[expected]
    assert meta["summary"]["joint"] == expected and meta["config"]["presets"]["joint"] == expected
    assert Path(meta["config"]["fmus"]["joint"]) == fmu.resolve()
    assert meta["fmu_sha256"]["joint"] == runs.sha256_file(fmu)


def test_a_joint_fmu_path_runs_and_is_named_by_its_file(tmp_path: Path) -> None:
    fmu = (REPO_ROOT / "fmus" / "HopkinsonBar.fmu").resolve()
    code, out = _run(tmp_path, "--system", str(_system(tmp_path, str(fmu))), "--set", "duration=0.02")
    assert code == 0
    (run_dir,) = list(out.iterdir())
    meta = json.loads((run_dir / runs.METADATA).read_text())
    assert meta["summary"]["joint"] == "HopkinsonBar" and meta["config"]["presets"]["joint"] == "custom"
    assert meta["fmu_sha256"]["joint"] == runs.sha256_file(fmu)


def _fake_fmu(tmp_path: Path) -> str:
    fake = tmp_path / "Fake.fmu"
    fake.write_text("not a zip archive")
    return str(fake)


@pytest.mark.parametrize("case,args,message", [
    ("joint line: missing FMU", lambda d: ["--system", str(_system(d, "fmus/Missing.fmu"))],
     "key 'fmus.joint': JOINT 'fmus/Missing.fmu' is neither a preset"),
    ("joint line: fake FMU", lambda d: ["--system", str(_system(d, _fake_fmu(d)))],
     "key 'fmus.joint': cannot read the modelDescription"),
    ("--joint: fake FMU", lambda d: ["--joint", _fake_fmu(d)], "cannot read the modelDescription"),
    ("NaN parameter", lambda d: ["--set", "hammer.jaws.k=nan"], "--set hammer.jaws.k=nan: expected a finite"),
    ("infinite duration", lambda d: ["--joint", "bar", "--set", "duration=inf"],
     "--set duration=inf: expected a finite positive number"),
    ("below the FMU's minimum", lambda d: ["--set", "hammer.jaws.k=-1"],
     "'hammer.jaws.k' = -1 is below its minimum 0"),
])
def test_bad_input_exits_non_zero_and_writes_nothing(tmp_path: Path, capsys: pytest.CaptureFixture,
                                                     case: str, args, message: str) -> None:  # noqa: ANN001
    code, out = _run(tmp_path, *args(tmp_path))
    err = capsys.readouterr().err
    assert code == 2 and message in err, err
    assert not out.exists()
