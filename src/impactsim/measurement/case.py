"""Diagnosis cases (`impact-diagnosis-case/2`): a folder of bundles plus `case.yaml` naming which
bundles may be used for base calibration, for locating the gap, and which are held out."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict

from ..config.errors import ConfigError
from ..config.schema import parse_doc
from ..config.yamlio import read_yaml
from ..errors import InputErrors
from .bundle import Bundle, read_bundle
from .errors import MeasurementError
from .peaks import PeaksBundle, is_peaks_bundle, read_peaks

CASE_FORMAT = "impact-diagnosis-case/2"
ROLES = ("calibrate", "diagnose", "holdout")


class CaseFile(BaseModel):
    """case.yaml; every list is required (an empty one may be written as `holdout:`), unknown
    keys are ignored as in meta.yaml."""
    model_config = ConfigDict(extra="ignore")
    format: Literal["impact-diagnosis-case/2"]
    calibrate: list[str] | None
    diagnose: list[str] | None
    holdout: list[str] | None


@dataclass
class Case:
    name: str
    path: Path
    calibrate: list[str]
    diagnose: list[str]
    holdout: list[str]
    bundles: dict[str, Bundle | PeaksBundle] = field(default_factory=dict)
    # bundles left out because they could not be read (read with skip_bad_bundles): name -> why
    errors: dict[str, str] = field(default_factory=dict)

    def role(self, bundle: str) -> str:
        for r in ROLES:
            if bundle in getattr(self, r):
                return r
        raise KeyError(bundle)

    def names(self, *roles: str) -> list[str]:
        return [b for r in (roles or ROLES) for b in getattr(self, r)]


def _case_file(cfile: Path) -> tuple[CaseFile, object]:
    if not cfile.is_file():
        raise InputErrors(f"case {cfile.parent}", [MeasurementError(
            cfile, "file missing (a diagnosis case is a folder with case.yaml)")])
    try:
        doc = read_yaml(cfile)  # kept (not load_yaml_model) for the lines of the list items
        return parse_doc(doc, CaseFile), doc
    except ConfigError as e:
        raise InputErrors(f"case {cfile.parent}", [MeasurementError.from_config(e)]) from None


def _structure(path: Path, lists: dict[str, list[str]], doc: object) -> list[MeasurementError]:
    """Every structural problem of the lists: a bundle in two lists, listed without a folder, or
    a bundle folder in no list."""
    cfile = path / "case.yaml"
    problems: list[MeasurementError] = []
    seen: dict[str, str] = {}
    for role in ROLES:
        for i, name in enumerate(lists[role]):
            line = doc.line((role, i))
            if name in seen:
                problems.append(MeasurementError(
                    cfile, f"bundle {name!r} is listed in both {seen[name]!r} and {role!r}; every "
                    "bundle belongs to exactly one list", key=role, line=line))
                continue
            seen[name] = role
            if not (path / name).is_dir():
                problems.append(MeasurementError(
                    cfile, f"bundle {name!r} is listed but there is no folder {path / name}",
                    key=role, line=line))
    on_disk = sorted(p.name for p in path.iterdir() if p.is_dir() and (p / "meta.yaml").exists())
    unlisted = [n for n in on_disk if n not in seen]
    if unlisted:
        problems.append(MeasurementError(cfile, f"bundle folder(s) {unlisted} are in no list; every "
                                         f"bundle belongs to exactly one of {list(ROLES)}"))
    return problems


def read_case(path: Path | str, *, skip_bad_bundles: bool = False) -> Case:
    """Read `case.yaml` and every bundle it lists (signal bundles, and peak-statistics bundles
    where their meta.yaml says `impact-peaks/1`), and report every problem at once.

    Structural problems of the case (format, lists, bundles in no list or in two lists, listed
    bundles that do not exist) always raise `InputErrors`, all of them together. So does a
    bundle that exists but cannot be read, together with every other unreadable bundle, unless
    `skip_bad_bundles`: then its message goes to `Case.errors` (the bundle is left out, and the
    caller must say so)."""
    path = Path(path)
    spec, doc = _case_file(path / "case.yaml")
    lists = {role: getattr(spec, role) or [] for role in ROLES}
    problems = _structure(path, lists, doc)
    if problems:
        raise InputErrors(f"case {path}", problems)
    case = Case(name=path.resolve().name, path=path, **lists)
    bad: list[MeasurementError] = []
    for name in case.names():
        try:
            folder = path / name
            case.bundles[name] = read_peaks(folder) if is_peaks_bundle(folder) else read_bundle(folder)
        except MeasurementError as e:
            bad.append(e)
            case.errors[name] = str(e)
    if bad and not skip_bad_bundles:
        raise InputErrors(f"case {path}", bad)
    return case
