"""Case reader: the split lists, every bundle in exactly one list, clear errors."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from impactsim.errors import InputErrors
from impactsim.measurement import MeasurementError, read_case

from .test_bundle import make

CASE = "format: impact-diagnosis-case/2\ncalibrate: [a]\ndiagnose: [b]\nholdout: [c]\n"


def make_case(tmp_path: Path, text: str = CASE, names: tuple[str, ...] = ("a", "b", "c")) -> Path:
    for n in names:
        src = make(tmp_path / "src")
        shutil.copytree(src, tmp_path / "case" / n, dirs_exist_ok=True)
    (tmp_path / "case" / "case.yaml").write_text(text)
    return tmp_path / "case"


def test_example_case(examples: Path) -> None:
    c = read_case(examples / "ex_stribeck")
    assert c.name == "ex_stribeck" and c.calibrate == ["hb_medium"]
    assert c.diagnose == ["hb_fast", "bj_medium"] and c.holdout == ["hb_slow", "bj_fast"]
    assert set(c.bundles) == {"hb_slow", "hb_medium", "hb_fast", "bj_medium", "bj_fast"}
    assert c.role("bj_fast") == "holdout" and not c.errors


def test_good_case(tmp_path: Path) -> None:
    assert read_case(make_case(tmp_path)).names("calibrate", "holdout") == ["a", "c"]


@pytest.mark.parametrize("text,match", [
    (CASE.replace("/2", "/1"), "key 'format'"),
    (CASE.replace("holdout: [c]\n", ""), "key 'holdout'.*missing"),
    (CASE.replace("diagnose: [b]", "diagnose: b"), "key 'diagnose'.*list"),
    (CASE.replace("holdout: [c]", "holdout: [c, a]"), "'a'.*both.*'calibrate'.*'holdout'"),
    (CASE.replace("holdout: [c]", "holdout: []"), r"\['c'\] are in no list"),
    (CASE.replace("holdout: [c]", "holdout: [c, d]"), "'d' is listed but there is no folder"),
])
def test_structural_errors(tmp_path: Path, text: str, match: str) -> None:
    with pytest.raises(InputErrors, match=match) as e:
        read_case(make_case(tmp_path, text))
    (err,) = e.value.errors
    assert isinstance(err, MeasurementError) and err.file.name == "case.yaml"


@pytest.mark.parametrize("text,key,line,match", [
    (CASE.replace("/2", "/1"), "format", 1, "impact-diagnosis-case/1"),
    (CASE.replace("holdout:", "holdouts:"), "holdout", 4, "missing.*did you mean 'holdouts'"),
    (CASE.replace("diagnose: [b]", "diagnose: [b, 3]"), "diagnose[1]", 3, "string"),
    # the line of the offending list item, not of the list
    (CASE.replace("holdout: [c]", "holdout:\n  - c\n  - a"), "holdout", 6, "'a'.*both"),
    (CASE.replace("holdout: [c]", "holdout:\n  - d\n  - c"), "holdout", 5, "'d' is listed"),
])
def test_errors_name_line_and_key(tmp_path: Path, text: str, key: str, line: int,
                                  match: str) -> None:
    with pytest.raises(InputErrors, match=match) as e:
        read_case(make_case(tmp_path, text))
    (err,) = e.value.errors
    assert (err.key, err.line, err.file.name) == (key, line, "case.yaml")
    assert str(err).startswith(f"{err.file}:{line}, key '{key}': ")


def test_every_structural_problem_is_reported_at_once(tmp_path: Path) -> None:
    text = CASE.replace("holdout: [c]", "holdout: [a, d]").replace("diagnose: [b]", "diagnose: [e]")
    with pytest.raises(InputErrors) as e:
        read_case(make_case(tmp_path, text))
    found = " | ".join(e.value.problems)
    for what in ("'e' is listed but", "'a' is listed in both", "'d' is listed but",
                 "['b', 'c'] are in no list"):
        assert what in found
    assert len(e.value.problems) == 4 and str(e.value).startswith(f"case {tmp_path / 'case'}: 4 problems")


def test_every_bad_bundle_is_reported_or_left_out_on_request(tmp_path: Path) -> None:
    case = make_case(tmp_path)
    (case / "b" / "meta.yaml").write_text("format: impact-measurement/1\nrig: hopkinson_bar\n")
    (case / "c" / "signals.csv").write_text("time_s,torque_Nm\n0,1\n0.001,nan\n")
    with pytest.raises(InputErrors) as e:
        read_case(case)
    b, c = e.value.errors
    assert b.file == case / "b" / "meta.yaml" and b.key == "speed"
    assert c.file == case / "c" / "signals.csv" and (c.row, c.column) == (3, "torque_Nm")
    kept = read_case(case, skip_bad_bundles=True)
    assert set(kept.bundles) == {"a"} and "speed" in kept.errors["b"] and "NaN" in kept.errors["c"]
