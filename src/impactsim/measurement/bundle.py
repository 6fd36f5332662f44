"""Measurement bundles (`impact-measurement/1`, ../shared/specs/measurement-bundle.md).

A bundle is a folder with `meta.yaml` and `signals.csv`. The reader checks everything the spec
requires and reports the first problem as a `MeasurementError` naming file, key or row/column. It
never writes into the bundle. Unknown meta keys and unknown CSV columns are ignored (unknown
columns are not even parsed, so their content cannot make a bundle unreadable). A known column
that `meta.yaml` declares under `columns` must be in `signals.csv`: a bolted-joint record whose
preload column was lost on export is an error, not a bundle without preload features. Numbers in
`meta.yaml` must be finite.
"""

from __future__ import annotations

import csv as _csv
import io
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
import pandas as pd
from pydantic import BaseModel, ConfigDict, Field

from ..config.errors import ConfigError
from ..config.schema import load_yaml_model
from .errors import MeasurementError

FORMAT = "impact-measurement/1"
KNOWN_COLUMNS = ("time_s", "torque_Nm", "preload_N", "thread_torque_Nm", "reaction_torque_Nm")
REQUIRED_COLUMNS = ("time_s", "torque_Nm")
RATE_TOLERANCE = 0.01  # spec: sample rate may disagree with the time column by at most 1 %
# a single step this far from 1/fs is a gap or a duplicate, not jitter
STEP_TOLERANCE = 0.5


class FilterSpec(BaseModel):
    model_config = ConfigDict(extra="ignore", allow_inf_nan=False)
    kind: Literal["bessel"]
    order: int = Field(gt=0, le=12)
    cutoff_hz: float = Field(gt=0)


class ColumnSpec(BaseModel):
    model_config = ConfigDict(extra="ignore", allow_inf_nan=False)
    unit: str | None = None


class JointSpec(BaseModel):
    model_config = ConfigDict(extra="ignore", allow_inf_nan=False)
    thread: str | None = None
    strength_class: str | None = None
    mu_thread: float | None = None
    viscous_thread_Nm_per_rad_s: float | None = None


class BundleHeader(BaseModel):
    """What every bundle's meta.yaml says, signals or peak statistics: the rig, the power level
    and the anti-noise filter the data went through."""
    model_config = ConfigDict(extra="ignore", allow_inf_nan=False)
    rig: Literal["hopkinson_bar", "bolted_joint"]
    speed: Literal["slow", "medium", "fast"]
    motor_speed_rpm: float | None = Field(None, gt=0)
    filter: FilterSpec | None = None
    notes: str | None = None


class BundleMeta(BundleHeader):
    format: Literal["impact-measurement/1"]
    sample_rate_hz: float = Field(gt=0)
    columns: dict[str, ColumnSpec | None] = Field(default_factory=dict)
    joint: JointSpec | None = None
    duration_s: float | None = None
    n_impacts: int | None = None


@dataclass(frozen=True)
class BundleBase:
    """A bundle as read: its folder name and path, and its meta.yaml."""
    name: str
    path: Path
    meta: BundleHeader

    @property
    def rig(self) -> str:
        return self.meta.rig


@dataclass(frozen=True)
class Bundle(BundleBase):
    meta: BundleMeta
    data: pd.DataFrame  # known columns only, float64, time_s first

    def has(self, column: str) -> bool:
        return column in self.data.columns


def _read_meta(path: Path) -> BundleMeta:
    if not path.is_file():
        raise MeasurementError(path, "file missing (every bundle needs meta.yaml and signals.csv)")
    try:
        return load_yaml_model(path, BundleMeta)
    except ConfigError as e:
        raise MeasurementError.from_config(e) from None


def _check_column(path: Path, name: str, raw: pd.Series) -> np.ndarray:
    values = pd.to_numeric(raw, errors="coerce").to_numpy(dtype=float)
    bad = ~np.isfinite(values)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        cell = raw.iloc[i]
        empty = not str(cell).strip()
        what = "empty cell" if empty else repr(cell)
        kind = "NaN" if str(cell).strip().lower() in ("nan", "-nan", "+nan") else (
            "infinite" if np.isinf(values[i]) else "not a number")
        raise MeasurementError(path, f"{kind}: {what}; expected a finite decimal number",
                               row=i + 2, column=name)
    return values


def _check_time(path: Path, t: np.ndarray, fs: float) -> None:
    if t.size < 2:
        raise MeasurementError(path, f"only {t.size} data row(s); need at least 2", column="time_s")
    dt = np.diff(t)
    if (dt <= 0).any():
        i = int(np.flatnonzero(dt <= 0)[0]) + 1
        raise MeasurementError(path, f"time not strictly increasing ({float(t[i - 1])!r} then "
                               f"{float(t[i])!r})",
                               row=i + 2, column="time_s")
    rate = (t.size - 1) / (t[-1] - t[0])
    if abs(rate / fs - 1.0) > RATE_TOLERANCE:
        raise MeasurementError(
            path, f"time column (rows 2-{t.size + 1}) is sampled at {rate:.6g} Hz but meta.yaml "
            f"sample_rate_hz is {fs:.6g} Hz (more than {RATE_TOLERANCE:.0%} apart)", column="time_s")
    off = np.abs(dt * fs - 1.0) > STEP_TOLERANCE
    if off.any():
        i = int(np.flatnonzero(off)[0]) + 1
        raise MeasurementError(
            path, f"time step {dt[i - 1]:.6g} s is not the sample period {1 / fs:.6g} s "
            f"(gap or duplicate sample; jitter up to {STEP_TOLERANCE:.0%} is allowed)",
            row=i + 2, column="time_s")


def _text(csv: Path) -> str:
    """signals.csv as text: UTF-8 (ASCII in practice), else an error at the row of the bad byte."""
    data = csv.read_bytes()
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise MeasurementError(csv, f"not UTF-8 text: byte {data[e.start]:#04x} at offset {e.start}",
                               row=data[:e.start].count(b"\n") + 1) from None


def _header(csv: Path, text: str) -> list[str]:
    first = text.split("\n", 1)[0].rstrip("\r")
    if not first.strip():
        raise MeasurementError(csv, "no header row (the first line is empty)", row=1)
    header = [c.strip() for c in next(_csv.reader([first]))]
    for col in REQUIRED_COLUMNS:
        if col not in header:
            raise MeasurementError(csv, f"required column missing (header has {header})", row=1,
                                   column=col)
    twice = sorted({c for c in header if c in KNOWN_COLUMNS and header.count(c) > 1})
    if twice:
        raise MeasurementError(csv, f"column(s) {twice} appear more than once in the header", row=1,
                               column=twice[0])
    if header[0] != "time_s":
        raise MeasurementError(csv, f"first column must be time_s, got {header[0]!r}", row=1,
                               column=header[0])
    return header


def _check_fields(csv: Path, text: str, n: int) -> None:
    """Every line has the header's number of fields (pandas pads a short row with empty cells,
    which cannot be told from written empty ones); empty lines at the end are no rows."""
    lines = text.rstrip("\r\n").split("\n")
    counts = ([line.count(",") + 1 for line in lines] if '"' not in text
              else [len(r) for r in _csv.reader(lines)])
    bad = next((i for i, k in enumerate(counts) if k != n), None)
    if bad is not None:
        what = "an empty line" if not lines[bad].strip() else f"{counts[bad]} field(s)"
        raise MeasurementError(csv, f"{what} where the header has {n} fields", row=bad + 1)


def _table(csv: Path, text: str, header: list[str]) -> pd.DataFrame:
    """The known columns as float64; a bad cell is reported with its row and column. Every
    column is tokenised (not only the known ones), so a row with more or fewer fields than the
    header is an error instead of being cut or padded to fit."""
    _check_fields(csv, text, len(header))
    use = [c for c in KNOWN_COLUMNS if c in header]
    index = [header.index(c) for c in use]
    opts = dict(header=0, names=list(range(len(header))), keep_default_na=False,
                skipinitialspace=True, skip_blank_lines=False)
    try:
        # fast path: every known cell a plain number (NaN/inf still parse and are caught below)
        fast = pd.read_csv(io.StringIO(text), **opts,
                           dtype={i: float if i in index else str for i in range(len(header))})
        if all(np.isfinite(fast[i].to_numpy()).all() for i in index):
            return pd.DataFrame({c: fast[i].to_numpy() for c, i in zip(use, index)})
    except (ValueError, TypeError):
        pass  # a cell that is not a number, or a malformed row: found and named below
    try:
        # dtype=str: parse cell by cell so the bad cell is reported with its row and column
        raw = pd.read_csv(io.StringIO(text), dtype=str, **opts)
    except (ValueError, pd.errors.ParserError) as e:
        line = re.search(r"line (\d+)", str(e))
        raise MeasurementError(csv, f"malformed CSV: {e}",
                               row=int(line.group(1)) if line else None) from None
    return pd.DataFrame({c: _check_column(csv, c, raw[i]) for c, i in zip(use, index)})


def read_bundle(path: Path | str) -> Bundle:
    """Read and check one bundle folder; raises `MeasurementError` on the first problem."""
    path = Path(path)
    if not path.is_dir():
        raise MeasurementError(path, "bundle folder does not exist")
    meta = _read_meta(path / "meta.yaml")
    csv = path / "signals.csv"
    if not csv.is_file():
        raise MeasurementError(csv, "file missing (every bundle needs meta.yaml and signals.csv)")
    text = _text(csv)
    header = _header(csv, text)
    declared = [c for c in meta.columns if c in KNOWN_COLUMNS and c not in header]
    if declared:
        raise MeasurementError(path / "meta.yaml", f"declares column(s) {declared} that signals.csv "
                               f"does not have (its header: {header}); add the column or remove "
                               "the declaration", key="columns")
    data = _table(csv, text, header)
    _check_time(csv, data["time_s"].to_numpy(), meta.sample_rate_hz)
    return Bundle(name=path.name, path=path, meta=meta, data=data)
