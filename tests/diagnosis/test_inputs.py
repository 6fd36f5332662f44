"""Bad input stops a diagnosis before it simulates anything: every problem of the case is
reported at once, the command exits non-zero, and nothing is written but the error record
(`<out's folder>/failed/<out's name>.json`). Leaving bad bundles out is explicit
(--skip-bad-bundles) and named on the report's first line."""

from __future__ import annotations

import json
import shutil
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from impactsim.cli import main
from impactsim.diagnosis import run as run_module
from impactsim.diagnosis.run import diagnose
from impactsim.errors import InputErrors

from .synth import train

BAR_META = """format: impact-measurement/1
rig: hopkinson_bar
speed: medium
motor_speed_rpm: 12000
sample_rate_hz: 50000
filter: {kind: bessel, order: 5, cutoff_hz: 20000}
columns:
  time_s: {unit: s}
  torque_Nm: {unit: N*m}
"""
BOLTED_META = BAR_META.replace("hopkinson_bar", "bolted_joint").replace("50000", "150000") + (
    "  preload_N: {unit: N}\n  thread_torque_Nm: {unit: N*m}\n")
CASE = ("format: impact-diagnosis-case/2\ncalibrate: [hb_medium]\ndiagnose: [bj_medium]\n"
        "holdout: [hb_fast, hb_slow]\n")


def _bundle(path: Path, meta: str, fs: float, bolted: bool) -> None:
    path.mkdir(parents=True)
    t, sig = train(n=12, fs=fs, peaks=200 + 10 * np.sin(np.arange(12)),
                   **({"gain": 2000.0, "thread": np.full(12, 60.0)} if bolted else {}))
    cols = {"time_s": t, **sig}
    rows = np.column_stack(list(cols.values()))
    np.savetxt(path / "signals.csv", rows, delimiter=",", header=",".join(cols), comments="",
               fmt="%.7g")
    (path / "meta.yaml").write_text(meta)


@pytest.fixture(scope="module")
def good_case(tmp_path_factory: pytest.TempPathFactory) -> Path:
    case = tmp_path_factory.mktemp("inputs") / "case"
    _bundle(case / "hb_medium", BAR_META, 50000.0, False)
    _bundle(case / "hb_fast", BAR_META.replace("medium", "fast"), 50000.0, False)
    _bundle(case / "hb_slow", BAR_META.replace("medium", "slow"), 50000.0, False)
    _bundle(case / "bj_medium", BOLTED_META, 150000.0, True)
    (case / "case.yaml").write_text(CASE)
    return case


@pytest.fixture
def no_simulation(monkeypatch: pytest.MonkeyPatch) -> None:
    def refuse(*args: object, **kwargs: object) -> None:
        raise AssertionError("a simulator was made for a case with bad input")
    monkeypatch.setattr(run_module, "default_simulator", refuse)


def _replace_cell(csv: Path, row: int, column: int, value: str) -> None:
    lines = csv.read_text().splitlines()
    cells = lines[row - 1].split(",")
    cells[column] = value
    lines[row - 1] = ",".join(cells)
    csv.write_text("\n".join(lines) + "\n")


def _drop_column(csv: Path, column: int) -> None:
    lines = csv.read_text().splitlines()
    csv.write_text("\n".join(",".join(c for i, c in enumerate(line.split(",")) if i != column)
                             for line in lines) + "\n")


def _edit(path: Path, old: str, new: str) -> None:
    text = path.read_text()
    assert old in text
    path.write_text(text.replace(old, new))


Break = Callable[[Path], None]
# each bad-input class: how to break a good case, and what the message must say
CLASSES: dict[str, tuple[Break, str]] = {
    "non-number": (lambda c: _replace_cell(c / "hb_fast" / "signals.csv", 50, 1, "abc"),
                   "hb_fast/signals.csv, row 50, column 'torque_Nm': not a number: 'abc'"),
    "NaN": (lambda c: _replace_cell(c / "bj_medium" / "signals.csv", 7, 2, "nan"),
            "bj_medium/signals.csv, row 7, column 'preload_N': NaN"),
    "inf": (lambda c: _replace_cell(c / "hb_medium" / "signals.csv", 9, 1, "inf"),
            "hb_medium/signals.csv, row 9, column 'torque_Nm': infinite"),
    "time backwards": (lambda c: _replace_cell(c / "hb_fast" / "signals.csv", 30, 0, "0.0001"),
                       "hb_fast/signals.csv, row 30, column 'time_s': time not strictly increasing"),
    "missing required column": (lambda c: _drop_column(c / "hb_fast" / "signals.csv", 1),
                                "hb_fast/signals.csv, row 1, column 'torque_Nm': required column missing"),
    "declared column missing": (lambda c: _drop_column(c / "bj_medium" / "signals.csv", 3),
                                "bj_medium/meta.yaml, key 'columns': declares column(s) "
                                "['thread_torque_Nm']"),
    "missing meta.yaml": (lambda c: (c / "hb_fast" / "meta.yaml").unlink(),
                          "hb_fast/meta.yaml: file missing"),
    "missing signals.csv": (lambda c: (c / "hb_fast" / "signals.csv").unlink(),
                            "hb_fast/signals.csv: file missing"),
    "wrong format": (lambda c: _edit(c / "hb_fast" / "meta.yaml", "impact-measurement/1",
                                     "impact-measurement/2"),
                     "hb_fast/meta.yaml:1, key 'format'"),
    "sample rate off by 5 %": (lambda c: _edit(c / "hb_fast" / "meta.yaml", "50000", "52500"),
                               "sampled at 50000 Hz but meta.yaml sample_rate_hz is 52500 Hz"),
    "non-finite meta value": (lambda c: _edit(c / "hb_fast" / "meta.yaml", "cutoff_hz: 20000",
                                              "cutoff_hz: .nan"),
                              "hb_fast/meta.yaml:6, key 'filter.cutoff_hz'"),
    "missing case.yaml": (lambda c: (c / "case.yaml").unlink(), "case.yaml: file missing"),
    "broken case.yaml": (lambda c: (c / "case.yaml").write_text("format: [impact-diagnosis-case/2\n"),
                         "case.yaml:2: YAML syntax error"),
    "listed bundle missing": (lambda c: shutil.rmtree(c / "hb_fast"),
                              "'hb_fast' is listed but there is no folder"),
}


def _files(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


@pytest.mark.parametrize("kind", list(CLASSES))
def test_bad_input_stops_before_simulating_and_writes_only_the_error_record(
        kind: str, good_case: Path, tmp_path: Path, no_simulation: None,
        capsys: pytest.CaptureFixture) -> None:
    case = tmp_path / "case"
    shutil.copytree(good_case, case)
    breaker, message = CLASSES[kind]
    breaker(case)
    before = _files(case)
    results = tmp_path / "results"
    code = main(["diagnose", str(case), "--out", str(results / "case"), "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2 and message in err, err
    assert "verdict" not in capsys.readouterr().out
    assert _files(case) == before  # nothing written into the case
    record = results / "failed" / "case.json"
    assert [p for p in results.rglob("*") if p.is_file()] == [record]
    rec = json.loads(record.read_text())
    assert rec["status"] == "failed" and message in rec["error"]


def test_every_bad_bundle_is_named_in_one_run(good_case: Path, tmp_path: Path, no_simulation: None,
                                              capsys: pytest.CaptureFixture) -> None:
    case = tmp_path / "case"
    shutil.copytree(good_case, case)
    for kind in ("non-number", "NaN", "inf"):
        CLASSES[kind][0](case)
    assert main(["diagnose", str(case), "--out", str(tmp_path / "out"), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "3 problems" in err and all(CLASSES[k][1] in err for k in ("non-number", "NaN", "inf"))


def test_skipping_bad_bundles_is_explicit_and_named_first(good_case: Path, tmp_path: Path) -> None:
    case = tmp_path / "case"
    shutil.copytree(good_case, case)
    CLASSES["non-number"][0](case)
    o = diagnose(case, tmp_path / "out", simulator_factory=None, progress=False, skip_bad_bundles=True)
    assert list(o.doc["left_out"]) == ["hb_fast"] and "not a number" in o.doc["left_out"]["hb_fast"]
    assert o.doc["status"] == "partial"
    html = o.html_path.read_text()
    first = html.index("</h1>") + len("</h1>")
    head = "<div class=warn><b>Bundles left out (--skip-bad-bundles):</b> hb_fast"
    assert html[first:].lstrip().startswith(head)


def test_skipping_cannot_leave_a_list_empty(good_case: Path, tmp_path: Path) -> None:
    case = tmp_path / "case"
    shutil.copytree(good_case, case)
    CLASSES["inf"][0](case)  # hb_medium, the only calibrate bundle
    with pytest.raises(InputErrors, match="no bundle of the 'calibrate' list"):
        diagnose(case, tmp_path / "out", simulator_factory=None, progress=False, skip_bad_bundles=True)
    assert not (tmp_path / "out").exists()
