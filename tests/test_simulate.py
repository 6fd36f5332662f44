"""`simulate`: a short hammer + bar run writes a complete run directory that reproduces the
co-simulation; a failing FMU leaves nothing that looks like a result. The tests use the FMUs in
fmus/ as they are (`build_missing=False`): rebuilding shared FMUs from parallel test workers
would race (`make test` builds them first)."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from matplotlib.image import imread

import impactsim.master as master
from impactsim import runs
from impactsim.cli import main
from impactsim.simulate import SimulationFailed, parse_sets, simulate


@pytest.fixture(scope="module")
def bar(tmp_path_factory: pytest.TempPathFactory):
    out = tmp_path_factory.mktemp("results")
    results = []
    real_run = master.run

    def spy(spec, **kw):
        res = real_run(spec, **kw)
        results.append(res)
        return res

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(master, "run", spy)
        summary = simulate("medium", "bar", out_dir=out, csv=True, progress=False,
                           overrides={"duration": 0.15}, quiet=True, build_missing=False)
    return out, summary, results[0]  # the simulation (its local certificate included)


def test_run_dir_reproduces_the_result(bar) -> None:
    out, summary, result = bar
    assert summary.run_dir.parent == out and runs.is_complete(summary.run_dir)
    assert [p.name for p in out.iterdir()] == [summary.run_id]
    ts = runs.read_table(summary.run_dir, "timeseries")
    np.testing.assert_array_equal(ts["time"], result.time)
    for name, values in result.signals.items():
        np.testing.assert_array_equal(ts[name], values, err_msg=name)
    assert result.time[-1] == pytest.approx(0.15)
    assert set(ts["state"]) <= {"1", "2", "3a", "3b", "3c", "4", "5", "6a", "6b"}
    csv = pd.read_csv(summary.run_dir / "timeseries.csv")
    np.testing.assert_allclose(csv["joint.measured_torque"], ts["joint.measured_torque"],
                               rtol=1e-12, atol=1e-300)


def test_metadata_and_summary(bar) -> None:
    _, summary, result = bar
    meta = json.loads((summary.run_dir / runs.METADATA).read_text())
    for inst, path in meta["config"]["fmus"].items():
        assert meta["fmu_sha256"][inst] == hashlib.sha256(Path(path).read_bytes()).hexdigest()
    assert {"python", "impactsim", "fmpy", "numpy"} <= set(meta["versions"])
    assert meta["master"]["algorithm"] == "adaptive" and meta["master"]["settings"]["step"] > 0
    assert meta["master"]["macro_steps"] == result.macro_steps
    assert meta["stop_reason"] == "stop_time"
    # the local certificate covers the reported pulses (hammer phase): one certified impact per
    # pulse, whose window holds the pulse's peak; each impact's coupling error (rtol against
    # rtol/10 from the same kept state) is far below the 0.5 % the summary reports against
    cert = meta["certificate"]
    assert cert["method"].startswith("local")
    pulses = runs.read_table(summary.run_dir, "pulses")
    ts = runs.read_table(summary.run_dir, "timeseries")
    t_hammer = ts["time"][ts["phase"] == "hammer"].iloc[0]
    reported = [p for p in cert["peaks"] if p["start"] >= t_hammer]
    assert cert["n_peaks"] == len(reported) == len(pulses) >= 3
    assert cert["max_abs_error"] == pytest.approx(max(abs(p["error"]) for p in reported))
    for imp, tp, peak in zip(reported, pulses["t_peak"], pulses["peak"], strict=True):
        assert imp["start"] < tp < imp["start"] + 1e-3
        assert imp["run_peak"] == pytest.approx(peak, rel=1e-12)
        assert imp["error"] == pytest.approx(imp["peak"] - imp["reference"], rel=1e-12)
    assert 0 < cert["max_rel_error"] < 1e-3 and cert["holds_0.5%"]
    assert cert["max_rel_replay_difference"] < 1e-3
    # the summary is computed from the written pulses: Table 1 medium is 192.2 +- 20.6 N.m
    assert summary.impacts == len(pulses) >= 3
    assert summary.peak_mean == pytest.approx(pulses["peak"].mean())
    assert 150 < summary.peak_mean < 240
    assert 1e-4 < summary.width_mean < 5e-4  # the paper: pulses shorter than 0.5 ms
    assert 25 < summary.impact_rate < 60  # physics notes: about 35-50 per second
    assert summary.cycles_complete >= 3 and summary.cycles_in_order == summary.cycles_complete
    cycles = runs.read_table(summary.run_dir, "cycles")
    assert cycles["complete"].sum() == summary.cycles_complete
    text = summary.format()
    assert "impacts" in text and "certificate" in text and "±" in text


def test_plots_are_pngs(bar) -> None:
    _, summary, _ = bar
    for name in ("torque_states.png", "hammer.png"):
        path = summary.run_dir / name
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        img = imread(path)
        assert img.shape[0] > 400 and img.shape[1] > 800
        assert img[..., :3].std() > 0.05  # not a blank canvas
    page = (summary.run_dir / "report.html").read_text()
    assert summary.run_id in page and 'src="torque_states.png"' in page
    cycles = runs.read_table(summary.run_dir, "cycles")
    assert page.count("<tr") == len(cycles) + 1  # header + one row per cycle


def test_resume_reuses_the_complete_run(bar, monkeypatch: pytest.MonkeyPatch, capsys) -> None:
    out, summary, _ = bar

    def no_run(*a, **k):
        raise AssertionError("resume must not simulate again")

    monkeypatch.setattr(master, "run", no_run)
    assert main(["simulate", "--joint", "bar", "--set", "duration=0.15", "--out", str(out),
                 "--resume", "--no-progress", "--no-build"]) == 0
    printed = capsys.readouterr().out
    assert summary.run_id in printed and "[reused]" in printed
    assert [p.name for p in out.iterdir()] == [summary.run_id]


def test_failing_fmu_leaves_no_results(tmp_path: Path) -> None:
    # a zero jaw height makes the contact stiffness k/h infinite: the FMU's solver fails at
    # the first impact (t ~ 0.019 s), after the run has produced data
    with pytest.raises(SimulationFailed, match=r"FMU 'hammer'.*t=0\.01") as err:
        simulate("medium", "bar", out_dir=tmp_path, progress=False,
                 overrides={"duration": 0.05, "hammer.jaws.h": 0.0}, quiet=True, build_missing=False)
    assert "no results written" in str(err.value)
    assert [p.name for p in tmp_path.iterdir()] == [runs.FAILED]
    (record,) = (tmp_path / runs.FAILED).iterdir()
    rec = json.loads(record.read_text())
    assert rec["error_type"] == "CoSimulationError" and "hammer" in rec["error"]
    assert rec["context"]["overrides"]["hammer.jaws.h"] == 0.0


def test_master_error_gives_clear_message(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                          capsys) -> None:
    def failing(spec, **kw):
        raise master.CoSimulationError("joint", 0.25, "output is NaN", variable="drive_w")

    monkeypatch.setattr(master, "run", failing)
    code = main(["simulate", "--joint", "bar", "--set", "duration=0.3", "--out", str(tmp_path),
                 "--no-progress", "--no-build"])
    assert code == 2
    err = capsys.readouterr().err
    assert "FMU 'joint', variable 'drive_w', t=0.25 s: output is NaN" in err
    assert [p.name for p in tmp_path.iterdir()] == [runs.FAILED]


def test_bad_settings_are_rejected(tmp_path: Path, capsys) -> None:
    with pytest.raises(ValueError, match="expected key=value"):
        parse_sets(["duration"])
    assert parse_sets(["duration=0.2", "algorithm=adaptive"]) == {"duration": 0.2,
                                                                  "algorithm": "adaptive"}
    for bad, msg in (({"duration": -1.0}, "positive number"), ({"algorithm": "euler"}, "jacobi"),
                     ({"certificate": "none"}, "reference"), ({"hammer.jaws.k": "stiff"}, "numbers")):
        with pytest.raises(ValueError, match=msg):
            simulate("medium", "bar", out_dir=tmp_path, overrides=bad, build_missing=False)
    code = main(["simulate", "--joint", "bar", "--set", "hammer.jaws.kk=1", "--out",
                 str(tmp_path), "--no-progress", "--no-build"])
    assert code == 2
    assert "jaws.kk" in capsys.readouterr().err
    assert not tmp_path.exists() or not any(tmp_path.iterdir())


def test_bolted_joint_plots(tmp_path: Path) -> None:
    s = simulate("medium", "bolted", out_dir=tmp_path, progress=False,
                 overrides={"duration": 0.06}, quiet=True, build_missing=False)
    ts = runs.read_table(s.run_dir, "timeseries")
    preload = ts["joint.preload"].to_numpy()
    assert preload[-1] > 1e3 and s.target == 25e3 and s.time_to_target is None
    img = imread(s.run_dir / "joint.png")
    assert img.shape[0] > 400 and img[..., :3].std() > 0.05
