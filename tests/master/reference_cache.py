"""Strong-coupling reference runs, computed once and shared by the pytest-xdist workers and by
later runs: the hammer + bar reference takes ~20 s (one ODE of 17 states integrated by scipy
with event location), far more than the runs checked against it.

The cache key is the SHA-256 of the FMU files, of every source file of impactsim.master and of
the run's settings, so any change of the models or of the strong-coupling code recomputes it.
An flock serializes workers that need the same entry."""

from __future__ import annotations

import fcntl
import hashlib
import pickle
from collections.abc import Callable
from pathlib import Path

import impactsim.master as master
from impactsim.master import Result, SystemSpec


def _key(spec: SystemSpec) -> str:
    h = hashlib.sha256(spec.model_dump_json().encode())
    for p in sorted(spec.fmus.values()):
        h.update(Path(p).read_bytes())
    for src in sorted(Path(master.__file__).parent.glob("*.py")):
        h.update(src.read_bytes())
    return h.hexdigest()[:24]


def cached_run(spec: SystemSpec, cache_dir: Path, run: Callable[[SystemSpec], Result]) -> Result:
    cache_dir.mkdir(parents=True, exist_ok=True)
    path = cache_dir / f"reference-{_key(spec)}.pkl"
    with open(cache_dir / "reference.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            if path.is_file():
                with open(path, "rb") as f:
                    return pickle.load(f)
            res = run(spec)
            tmp = path.with_suffix(".tmp")
            with open(tmp, "wb") as f:
                pickle.dump(res, f)
            tmp.replace(path)
            return res
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)
