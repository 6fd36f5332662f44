"""Property: a corrupted bundle or case is either read cleanly, with every number finite, or
rejected with the project's own error naming the file. Never another exception, never a
silently accepted NaN or inf (../shared/specs/measurement-bundle.md, "Rules for readers")."""

from __future__ import annotations

import csv as _csv
import math
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
from corruption import corrupt_text, floats_in
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from impactsim.errors import InputErrors
from impactsim.measurement import MeasurementError, read_bundle, read_case
from impactsim.measurement.bundle import Bundle, BundleMeta

EXAMPLES = 500
SETTINGS = settings(max_examples=EXAMPLES, deadline=None, database=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow])

META = """format: impact-measurement/1
rig: bolted_joint
speed: medium
motor_speed_rpm: 12000
sample_rate_hz: 1000
filter: {kind: bessel, order: 5, cutoff_hz: 200}
columns:
  time_s: {unit: s}
  torque_Nm: {unit: N*m}
  preload_N: {unit: N}
  thread_torque_Nm: {unit: N*m}
joint:
  thread: M10x1.5
  strength_class: "8.8"
  mu_thread: 0.0923
  viscous_thread_Nm_per_rad_s: 0.6
duration_s: 0.039
n_impacts: 2
notes: a valid bundle before corruption
"""
ROWS = 40
CSV = "time_s,torque_Nm,preload_N,thread_torque_Nm,extra\n" + "".join(
    f"{i / 1000:.4f},{100 * np.sin(i / 3):.3f},{250.0 * i:.1f},{-0.02 * i:.3f},x{i}\n"
    for i in range(ROWS))
CASE = "format: impact-diagnosis-case/2\ncalibrate: [a]\ndiagnose: [b]\nholdout: [c]\n"


@contextmanager
def folder() -> Iterator[Path]:
    d = tempfile.mkdtemp(prefix="corrupt-")
    try:
        yield Path(d)
    finally:
        shutil.rmtree(d, ignore_errors=True)


def write_bundle(path: Path, meta: bytes | str = META, csv: bytes | str = CSV) -> Path:
    path.mkdir(parents=True)
    for name, content in (("meta.yaml", meta), ("signals.csv", csv)):
        (path / name).write_bytes(content.encode() if isinstance(content, str) else content)
    return path


def oracle(csv: bytes) -> list[list[str]] | None:
    """signals.csv as Python's csv module reads it: the data rows (trailing empty lines
    dropped), or None where a row's field count differs from the header's."""
    lines = csv.decode("utf-8").splitlines()
    while lines and not lines[-1].strip():
        lines.pop()
    rows = list(_csv.reader(lines))
    if not rows or any(len(r) != len(rows[0]) for r in rows):
        return None
    return rows


def assert_clean(b: Bundle, csv: bytes | None = None) -> None:
    """What a clean read promises: finite numbers, strictly increasing time at the stated rate,
    and (given the file) every known cell as an independent reader sees it: no row cut to fit
    or shifted."""
    if csv is not None:
        rows = oracle(csv)
        assert rows is not None, "a row with a field count other than the header's was accepted"
        header = [h.strip() for h in rows[0]]
        assert len(rows) - 1 == len(b.data)
        for col in b.data.columns:
            expected = [float(r[header.index(col)]) for r in rows[1:]]
            np.testing.assert_array_equal(b.data[col].to_numpy(), expected)
    assert all(math.isfinite(x) for x in floats_in(b.meta.model_dump())), b.meta
    values = b.data.to_numpy(dtype=float)
    assert np.isfinite(values).all()
    t = b.data.time_s.to_numpy()
    assert t.size >= 2 and (np.diff(t) > 0).all()
    assert abs((t.size - 1) / (t[-1] - t[0]) / b.meta.sample_rate_hz - 1) <= 0.01
    assert list(b.data.columns)[:2] == ["time_s", "torque_Nm"]


def test_the_uncorrupted_bundle_reads(tmp_path: Path) -> None:
    b = read_bundle(write_bundle(tmp_path / "b"))
    assert_clean(b)
    assert list(b.data.columns) == ["time_s", "torque_Nm", "preload_N", "thread_torque_Nm"]
    assert isinstance(b.meta, BundleMeta) and b.meta.joint.mu_thread == 0.0923


@SETTINGS
@given(meta=st.one_of(st.just(META.encode()), corrupt_text(META, yaml=True)),
       csv=st.one_of(st.just(CSV.encode()), corrupt_text(CSV, yaml=False)))
def test_corrupted_bundle_reads_clean_or_fails_naming_the_file(meta: bytes, csv: bytes) -> None:
    with folder() as d:
        path = write_bundle(d / "b", meta, csv)
        try:
            b = read_bundle(path)
        except MeasurementError as e:
            assert e.file.parent == path or e.file == path, e.file
            assert str(e).startswith(str(e.file)), str(e)
            assert "np.float" not in str(e) and "np.int" not in str(e), str(e)
            event("rejected")
            return
        event("read cleanly")
        assert_clean(b, csv)


def write_case(path: Path, case: bytes | str = CASE, bundle: tuple[str, bytes, bytes] | None = None,
               remove: str | None = None) -> Path:
    for name in ("a", "b", "c"):
        meta, csv = (bundle[1], bundle[2]) if bundle and bundle[0] == name else (META, CSV)
        write_bundle(path / name, meta, csv)
    if remove:
        shutil.rmtree(path / remove)
    (path / "case.yaml").write_bytes(case.encode() if isinstance(case, str) else case)
    return path


@SETTINGS
@given(case=st.one_of(st.just(CASE.encode()), corrupt_text(CASE, yaml=True)),
       bundle=st.one_of(st.none(), st.tuples(st.sampled_from("abc"), corrupt_text(META, yaml=True),
                                             st.just(CSV.encode())),
                        st.tuples(st.sampled_from("abc"), st.just(META.encode()),
                                  corrupt_text(CSV, yaml=False))),
       remove=st.one_of(st.none(), st.sampled_from("abc")))
def test_corrupted_case_reads_clean_or_fails_naming_every_file(
        case: bytes, bundle: tuple[str, bytes, bytes] | None, remove: str | None) -> None:
    with folder() as d:
        path = write_case(d / "case", case, bundle, remove)
        try:
            c = read_case(path)
        except InputErrors as e:
            assert e.errors and len(e.errors) == len(e.problems)
            for err in e.errors:
                assert isinstance(err, MeasurementError)
                assert path in (err.file, *err.file.parents), err.file
                assert str(err).startswith(str(err.file))
            event("rejected")
            return
        event("read cleanly")
        assert set(c.bundles) == set(c.names()) and not c.errors
        for b in c.bundles.values():
            assert_clean(b)
