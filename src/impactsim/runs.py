"""Run directories `results/<run id>/`: naming, atomic completion, tables and metadata.

A run is written into a hidden temporary directory `<out>/.tmp-<run id>-<pid>/` and renamed to
`<out>/<run id>/` only after every file (metadata last) is written, so a directory named like a
run is always complete. A run that fails leaves no such directory: the temporary one is removed
and `<out>/failed/<run id>.json` records the error (message, type, traceback, configuration);
a temporary directory of a killed process is removed by the next run.

Run id: `<UTC timestamp>-<speed>-<joint>-<config hash>`, the hash (12 hex digits) over the
resolved configuration and the FMU contents, so `find_run(out, config_hash)` finds an earlier
complete run of the same configuration (`impactsim simulate --resume` reuses it).
"""

from __future__ import annotations

import hashlib
import json
import os
import platform
import shutil
import traceback
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from datetime import UTC, datetime
from importlib import metadata as importlib_metadata
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .atomic import write_text

METADATA = "metadata.json"
FAILED = "failed"
STATUS_COMPLETE = "complete"


def sha256_file(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _jsonable(x: Any) -> Any:
    if isinstance(x, Mapping):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_jsonable(v) for v in x]
    if isinstance(x, Path):
        return str(x)
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, float) and not np.isfinite(x):
        return None  # JSON has no NaN/Inf
    return x


def config_hash(config: Mapping[str, Any], fmu_hashes: Mapping[str, str]) -> str:
    """12 hex digits identifying what was simulated: configuration and FMU contents."""
    blob = json.dumps({"config": _jsonable(config), "fmus": dict(sorted(fmu_hashes.items()))},
                      sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:12]


def make_run_id(speed: str, joint: str, chash: str, now: datetime | None = None) -> str:
    stamp = (now or datetime.now(UTC)).strftime("%Y%m%dT%H%M%SZ")
    safe = "".join(c if c.isalnum() or c in "-_" else "_" for c in f"{speed}-{joint}")
    return f"{stamp}-{safe}-{chash}"


def versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for dist in ("impactsim", "fmpy", "numpy", "scipy", "pandas", "pyarrow", "casadi", "pymoca"):
        try:
            out[dist] = importlib_metadata.version(dist)
        except importlib_metadata.PackageNotFoundError:
            out[dist] = "not installed"
    return out


def write_json(path: Path, obj: Any) -> None:
    """JSON written to a temporary file and renamed over `path` (never half-written)."""
    write_text(path, json.dumps(_jsonable(obj), indent=2, sort_keys=False, allow_nan=False) + "\n")


def write_table(directory: Path, name: str, df: pd.DataFrame, csv: bool = False) -> list[str]:
    """`name`.parquet (pyarrow) and optionally `name`.csv; returns the file names."""
    files = [f"{name}.parquet"]
    df.to_parquet(directory / files[0], engine="pyarrow", index=False)
    if csv:
        files.append(f"{name}.csv")
        df.to_csv(directory / files[1], index=False)
    return files


def read_table(run_dir: Path, name: str) -> pd.DataFrame:
    return pd.read_parquet(Path(run_dir) / f"{name}.parquet", engine="pyarrow")


def is_complete(run_dir: Path) -> bool:
    """A run directory is valid if its metadata says complete and lists files that exist."""
    meta_path = Path(run_dir) / METADATA
    try:
        meta = json.loads(meta_path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    files = meta.get("files", [])
    return meta.get("status") == STATUS_COMPLETE and bool(files) and all(
        (Path(run_dir) / f).is_file() and (Path(run_dir) / f).stat().st_size > 0 for f in files)


def find_run(out_dir: Path, chash: str) -> Path | None:
    """The newest complete run of configuration hash `chash` in `out_dir`, if any."""
    if not Path(out_dir).is_dir():
        return None
    hits = sorted(p for p in Path(out_dir).iterdir()
                  if p.is_dir() and not p.name.startswith(".") and p.name.endswith(f"-{chash}")
                  and is_complete(p))
    return hits[-1] if hits else None


@dataclass
class RunDir:
    """The run being written: `path` is the temporary directory, `final` where it will be."""

    run_id: str
    path: Path
    final: Path
    files: list[str]

    def add(self, *names: str) -> None:
        self.files.extend(n for n in names if n not in self.files)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def remove_stale(out_dir: Path) -> list[Path]:
    """Temporary run directories left by killed processes (SIGKILL, power loss): removed."""
    gone = []
    for p in Path(out_dir).glob(".tmp-*"):
        pid = p.name.rsplit("-", 1)[-1]
        if p.is_dir() and pid.isdigit() and not _alive(int(pid)):
            shutil.rmtree(p, ignore_errors=True)
            gone.append(p)
    return gone


@contextmanager
def open_run(out_dir: Path, run_id: str, context: Mapping[str, Any] | None = None
             ) -> Iterator[RunDir]:
    """Write a run atomically. The body fills `run.path` (and `run.add`s its files) and must write
    the metadata with `finish`; on an exception the temporary directory is removed, the error is
    recorded in `<out>/failed/<run id>.json` (with `context`, e.g. the configuration) and the
    exception propagates."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    remove_stale(out_dir)
    final = out_dir / run_id
    if final.exists():
        raise FileExistsError(f"{final}: run directory exists already")
    tmp = out_dir / f".tmp-{run_id}-{os.getpid()}"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir()
    run = RunDir(run_id, tmp, final, [])
    try:
        yield run
        if not is_complete(tmp):
            raise RuntimeError(f"{run_id}: run not finished (metadata missing or files empty)")
        os.replace(tmp, final)
    except BaseException as e:
        shutil.rmtree(tmp, ignore_errors=True)
        record_failure(out_dir, run_id, e, context)
        raise


def finish(run: RunDir, meta: Mapping[str, Any]) -> None:
    """Write metadata.json last, listing the run's files and marking it complete."""
    write_json(run.path / METADATA, {**meta, "run_id": run.run_id, "status": STATUS_COMPLETE,
                                     "files": list(run.files)})


def record_failure(out_dir: Path, run_id: str, error: BaseException,
                   context: Mapping[str, Any] | None = None) -> Path:
    failed = Path(out_dir) / FAILED
    failed.mkdir(parents=True, exist_ok=True)
    path = failed / f"{run_id}.json"
    write_json(path, {
        "run_id": run_id, "status": "failed", "error_type": type(error).__name__,
        "error": str(error), "time": datetime.now(UTC).isoformat(),
        "traceback": traceback.format_exception(type(error), error, error.__traceback__),
        "context": _jsonable(dict(context or {}))})
    return path
