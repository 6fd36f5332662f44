"""A diagnosis checkpoint is valid only for the inputs that made it: its signature follows the
case files, the FMUs and the options, not an output folder inside the case; steps come back as
saved, closures included; a foreign signature is refused, and a run without resume starts empty."""

from __future__ import annotations

from pathlib import Path

import pytest

from impactsim.diagnosis.checkpoint import Checkpoint, CheckpointError, signature


def _case(tmp_path: Path) -> tuple[Path, Path]:
    case = tmp_path / "case"
    (case / "hb_medium").mkdir(parents=True)
    (case / "case.yaml").write_text("calibrate: [hb_medium]\n")
    (case / "hb_medium" / "data.csv").write_text("time_s,torque_Nm\n0,1\n")
    fmu = tmp_path / "HammerOnBar.fmu"
    fmu.write_bytes(b"PK fmu")
    return case, fmu


def test_the_signature_follows_every_input(tmp_path: Path) -> None:
    case, fmu = _case(tmp_path)
    opts = {"max_evaluations": 6, "effects": None}
    s0 = signature(case, [fmu], opts, exclude=case / "out")
    assert signature(case, [fmu], dict(opts), exclude=case / "out") == s0
    (case / "out").mkdir()
    (case / "out" / "report.html").write_text("<html>")  # the run's own output, inside the case
    assert signature(case, [fmu], opts, exclude=case / "out") == s0
    assert signature(case, [fmu], {**opts, "max_evaluations": 7}, exclude=case / "out") != s0
    fmu.write_bytes(b"PK fmu rebuilt")
    s1 = signature(case, [fmu], opts, exclude=case / "out")
    assert s1 != s0
    (case / "hb_medium" / "data.csv").write_text("time_s,torque_Nm\n0,2\n")
    assert signature(case, [fmu], opts, exclude=case / "out") not in (s0, s1)


def test_steps_come_back_as_saved(tmp_path: Path) -> None:
    ck = Checkpoint(tmp_path / "ck", "sig", resume=False)
    scale = 3.0
    ck.save("candidate_battery_sag", ("battery_sag", {"f": lambda x: scale * x}))
    ck.save("calibration", ({"motor.d_m": 0.0012}, ["hb_medium"], {}, []))
    again = Checkpoint(tmp_path / "ck", "sig", resume=True)
    name, fns = again.load("candidate_battery_sag")
    assert name == "battery_sag" and fns["f"](2.0) == 6.0  # a closure, with its captured value
    assert again.load("calibration")[0] == {"motor.d_m": 0.0012}
    assert again.load("control") is None
    assert again.done() == ["calibration", "candidate_battery_sag"]
    (tmp_path / "ck" / "control.pkl").write_bytes(b"not a pickle")
    assert again.load("control") is None and not (tmp_path / "ck" / "control.pkl").exists()


def test_a_foreign_checkpoint_is_refused_and_a_fresh_run_starts_empty(tmp_path: Path) -> None:
    Checkpoint(tmp_path / "ck", "sig A", resume=False).save("calibration", 1)
    with pytest.raises(CheckpointError, match="without --resume"):
        Checkpoint(tmp_path / "ck", "sig B", resume=True)
    assert Checkpoint(tmp_path / "ck", "sig A", resume=True).load("calibration") == 1
    fresh = Checkpoint(tmp_path / "ck", "sig B", resume=False)
    assert fresh.done() == [] and fresh.load("calibration") is None
