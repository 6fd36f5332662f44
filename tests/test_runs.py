"""Run directories: complete or absent, never half-written; ids, hashes, failure records."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from impactsim import runs


def _write_run(out: Path, run_id: str, fail_after_table: bool = False) -> None:
    with runs.open_run(out, run_id, context={"speed": "medium"}) as rd:
        df = pd.DataFrame({"time": np.linspace(0, 1, 11), "x": np.arange(11.0)})
        rd.add(*runs.write_table(rd.path, "timeseries", df, csv=True))
        if fail_after_table:
            raise RuntimeError("FMU 'hammer', t=0.0193 s: fmi2DoStep failed")
        runs.finish(rd, {"note": "ok", "nan": float("nan")})


def test_complete_run_is_renamed_into_place(tmp_path: Path) -> None:
    _write_run(tmp_path, "r1")
    run_dir = tmp_path / "r1"
    assert runs.is_complete(run_dir)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r1"]  # no temporary directory left
    meta = json.loads((run_dir / runs.METADATA).read_text())
    assert meta["status"] == "complete" and meta["run_id"] == "r1"
    assert meta["files"] == ["timeseries.parquet", "timeseries.csv"]
    assert meta["nan"] is None  # JSON has no NaN
    back = runs.read_table(run_dir, "timeseries")
    np.testing.assert_array_equal(back["x"], np.arange(11.0))
    np.testing.assert_array_equal(pd.read_csv(run_dir / "timeseries.csv")["time"], back["time"])


def test_failing_run_leaves_only_a_failure_record(tmp_path: Path) -> None:
    with pytest.raises(RuntimeError, match="fmi2DoStep failed"):
        _write_run(tmp_path, "r2", fail_after_table=True)
    assert sorted(p.name for p in tmp_path.iterdir()) == [runs.FAILED]
    rec = json.loads((tmp_path / runs.FAILED / "r2.json").read_text())
    assert rec["status"] == "failed" and rec["error_type"] == "RuntimeError"
    assert "fmi2DoStep failed" in rec["error"] and rec["context"] == {"speed": "medium"}
    assert runs.find_run(tmp_path, "r2") is None


def test_run_without_metadata_is_not_published(tmp_path: Path) -> None:
    with pytest.raises(RuntimeError, match="not finished"):
        with runs.open_run(tmp_path, "r3") as rd:
            rd.add(*runs.write_table(rd.path, "t", pd.DataFrame({"a": [1.0]})))
    assert not (tmp_path / "r3").exists()
    assert not any(p.name.startswith(".tmp") for p in tmp_path.iterdir())


def test_existing_run_is_not_overwritten(tmp_path: Path) -> None:
    _write_run(tmp_path, "r4")
    before = (tmp_path / "r4" / runs.METADATA).read_bytes()
    with pytest.raises(FileExistsError):
        _write_run(tmp_path, "r4")
    assert (tmp_path / "r4" / runs.METADATA).read_bytes() == before


def test_incomplete_directories_are_recognised(tmp_path: Path) -> None:
    _write_run(tmp_path, "20260101T000000Z-medium-bar-abcdef012345")
    d = tmp_path / "20260101T000000Z-medium-bar-abcdef012345"
    assert runs.find_run(tmp_path, "abcdef012345") == d
    (d / "timeseries.csv").write_bytes(b"")  # a listed file emptied: no longer valid
    assert not runs.is_complete(d)
    assert runs.find_run(tmp_path, "abcdef012345") is None
    assert not runs.is_complete(tmp_path / "missing")


def test_ids_and_hashes(tmp_path: Path) -> None:
    f = tmp_path / "a.fmu"
    f.write_bytes(b"x" * 3_000_000)
    assert runs.sha256_file(f) == hashlib.sha256(b"x" * 3_000_000).hexdigest()
    h1 = runs.config_hash({"stop_time": 1.0, "p": Path("/x")}, {"hammer": "aa"})
    assert h1 == runs.config_hash({"p": Path("/x"), "stop_time": 1.0}, {"hammer": "aa"})
    assert h1 != runs.config_hash({"stop_time": 1.0, "p": Path("/x")}, {"hammer": "ab"})
    assert h1 != runs.config_hash({"stop_time": 1.5, "p": Path("/x")}, {"hammer": "aa"})
    assert len(h1) == 12
    rid = runs.make_run_id("medium", "fmus/My Joint.fmu", h1, datetime(2026, 12, 14, 23, 5, 1,
                                                                        tzinfo=UTC))
    assert rid == f"20261214T230501Z-medium-fmus_My_Joint_fmu-{h1}"
    v = runs.versions()
    assert {"python", "impactsim", "fmpy", "numpy"} <= set(v)


def test_leftover_of_a_killed_run_is_removed(tmp_path: Path) -> None:
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True).stdout.strip()
    stale = tmp_path / f".tmp-20260101T000000Z-medium-bar-abc-{dead}"
    stale.mkdir()
    (stale / "timeseries.parquet").write_bytes(b"half")
    mine = tmp_path / f".tmp-other-{os.getpid()}"  # a live writer's: kept
    mine.mkdir()
    _write_run(tmp_path, "r5")
    assert not stale.exists() and mine.exists() and runs.is_complete(tmp_path / "r5")
