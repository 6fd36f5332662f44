"""Peak-statistics bundles (impact-peaks/1): the paper's Table 1 as shipped in data/paper/, the
reader's errors for missing or bad keys, and their use as calibration targets."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml
from corruption import corrupt_text, floats_in
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from impactsim.calibration.reference import bundle_targets, load_table1, table1_targets
from impactsim.measurement import MeasurementError, PeaksBundle, read_case, read_peaks
from impactsim.paths import CONFIGS, REPO

TABLE1 = REPO / "data" / "paper" / "table1"
META = (TABLE1 / "hb_slow" / "meta.yaml").read_text()


def test_the_shipped_table1_bundles_are_the_papers_rows() -> None:
    table = load_table1(CONFIGS / "table1.yaml")
    case = read_case(TABLE1)
    assert (case.calibrate, case.diagnose, case.holdout) == (["hb_medium"], ["hb_fast"], ["hb_slow"])
    for name, b in case.bundles.items():
        assert isinstance(b, PeaksBundle) and b.rig == "hopkinson_bar"
        row = table.speeds[b.meta.speed]
        assert (b.peaks.mean, b.peaks.std, b.peaks.n_impacts) == (row.mean, row.std, row.n_impacts)
        assert b.meta.motor_speed_rpm == row.motor_speed_rpm and name == f"hb_{b.meta.speed}"


def test_a_peaks_bundle_gives_the_table1_targets() -> None:
    speed, targets = bundle_targets(TABLE1 / "hb_medium")
    assert speed == "medium" and targets == table1_targets("medium", use_width=False)
    assert targets[0].sigma == pytest.approx(20.6 / math.sqrt(859))


def _write(tmp_path: Path, text: str | bytes) -> Path:
    b = tmp_path / "b"
    b.mkdir(exist_ok=True)
    (b / "meta.yaml").write_bytes(text.encode() if isinstance(text, str) else text)
    return b


@pytest.mark.parametrize("key", ["format", "rig", "speed", "peak_torque_Nm"])
def test_a_missing_key_is_named_with_the_file(tmp_path: Path, key: str) -> None:
    meta = "\n".join(line for line in META.splitlines() if not line.startswith(key + ":"))
    with pytest.raises(MeasurementError) as e:
        read_peaks(_write(tmp_path, meta))
    assert e.value.key == key and e.value.file.name == "meta.yaml" and "missing" in str(e.value)


@pytest.mark.parametrize("stats,key", [
    ("{std: 10.6, n_impacts: 366}", "peak_torque_Nm.mean"),
    ("{mean: 115.5, std: 10.6}", "peak_torque_Nm.n_impacts"),
    ("{mean: .nan, std: 10.6, n_impacts: 366}", "peak_torque_Nm.mean"),
    ("{mean: 115.5, std: -1, n_impacts: 366}", "peak_torque_Nm.std"),
    ("{mean: 115.5, std: 10.6, n_impacts: 1}", "peak_torque_Nm.n_impacts"),
])
def test_bad_statistics_are_named_by_key(tmp_path: Path, stats: str, key: str) -> None:
    meta = META.replace("{mean: 115.5, std: 10.6, n_impacts: 366}", stats)
    assert meta != META
    with pytest.raises(MeasurementError) as e:
        read_peaks(_write(tmp_path, meta))
    assert e.value.key == key, str(e.value)


@settings(max_examples=500, deadline=None, database=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(meta=st.one_of(st.just(META.encode()), corrupt_text(META, yaml=True)))
def test_a_corrupted_peaks_bundle_reads_finite_or_fails_naming_the_file(tmp_path: Path, meta: bytes) -> None:
    path = _write(tmp_path, meta)
    try:
        b = read_peaks(path)
    except MeasurementError as e:
        assert e.file == path / "meta.yaml" and str(e).startswith(str(e.file)), str(e)
        return
    assert all(math.isfinite(x) for x in floats_in(b.meta.model_dump()))
    assert b.peaks.mean > 0 and b.peaks.std >= 0 and b.peaks.n_impacts >= 2
    assert yaml.safe_load(meta)["format"] == "impact-peaks/1"
