"""Evaluation batches on Dask with retry, failure records and a resumable checkpoint.

Every evaluation is identified by a key (hash of parameters, speed, duration, seed). The
checkpoint holds all finished evaluations and is written atomically after each batch. The
calibration algorithms are deterministic functions of the evaluation results, so a resumed run
replays the batches already done from the checkpoint (no simulation) and then continues: it ends
exactly where an uninterrupted run ends.
"""

from __future__ import annotations

import hashlib
import json
import math
import time
import traceback
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from ..atomic import write_text
from ..cluster import Cluster
from .engine import Engine
from .features import main_impacts

CHECKPOINT_FORMAT = "impactsim-calibration-checkpoint/1"


@dataclass(frozen=True)
class Task:
    params: dict[str, float]
    speed: str
    duration: float
    seed: int | None = None

    @property
    def key(self) -> str:
        blob = json.dumps({"p": {k: float(v) for k, v in sorted(self.params.items())}, "s": self.speed,
                           "d": float(self.duration), "seed": self.seed}, sort_keys=True)
        return hashlib.sha1(blob.encode()).hexdigest()


@dataclass
class Evaluation:
    ok: bool
    features: dict[str, float] = field(default_factory=dict)
    peaks: list[float] = field(default_factory=list)
    widths: list[float] = field(default_factory=list)
    intervals: list[float] = field(default_factory=list)
    error: str | None = None
    attempts: int = 1
    wall: float = 0.0

    @classmethod
    def from_json(cls, d: dict[str, Any]) -> Evaluation:
        return cls(**d)


def evaluate_task(engine: Engine, task: Task, retries: int = 1) -> Evaluation:
    """Run one task, retrying `retries` times; never raises (a failure is a record)."""
    err = ""
    for attempt in range(1, retries + 2):
        t0 = time.perf_counter()
        try:
            pulses, feats = engine.evaluate(dict(task.params), task.speed, task.duration, task.seed)
            pulses = main_impacts(pulses)
            return Evaluation(ok=True, features={k: float(v) for k, v in feats.items()},
                              peaks=[float(x) for x in pulses["peak"]],
                              widths=[float(x) for x in pulses["width"]],
                              intervals=[float(x) for x in pulses["interval"].dropna()],
                              attempts=attempt, wall=time.perf_counter() - t0)
        except Exception as e:  # any crash of the FMU or the feature code is recorded
            err = f"{type(e).__name__}: {e}\n{traceback.format_exc(limit=3)}"
    return Evaluation(ok=False, error=err, attempts=retries + 1)


def _json_safe(x: Any) -> Any:
    if isinstance(x, float) and not math.isfinite(x):
        return None if math.isnan(x) else ("inf" if x > 0 else "-inf")
    if isinstance(x, dict):
        return {k: _json_safe(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_json_safe(v) for v in x]
    if isinstance(x, np.generic):
        return _json_safe(x.item())
    return x


def _json_float(x: Any) -> float:
    if x is None:
        return float("nan")
    if isinstance(x, str):
        return float(x)
    return float(x)


class CheckpointError(ValueError):
    pass


class Runner:
    """Runs batches of Tasks. `scheduler`: "sync" (in process), "local" (Dask LocalCluster with
    `workers` processes), "threads" (LocalCluster, processes=False) or a scheduler address.
    `on_batch(k, runner)` is called after batch k has been checkpointed (tests interrupt there)."""

    def __init__(self, engine: Engine, *, checkpoint: Path | None = None, scheduler: str = "local",
                 workers: int = 2, retries: int = 1, progress: bool = True, signature: str = "",
                 resume: bool = False, on_batch: Callable[[int, Runner], None] | None = None):
        self.engine = engine
        self.checkpoint = Path(checkpoint) if checkpoint else None
        self.scheduler = scheduler
        self.workers = workers
        self.retries = retries
        self.progress = progress
        self.signature = signature
        self.on_batch = on_batch
        self.cache: dict[str, Evaluation] = {}
        self.batches = 0
        self.simulated = 0
        self._cluster = Cluster(scheduler, workers)
        if self.checkpoint and self.checkpoint.exists():
            if not resume:
                raise CheckpointError(f"{self.checkpoint} exists: pass --resume to continue it or "
                                      "--fresh (or remove it) to start over")
            self._load()

    def _load(self) -> None:
        assert self.checkpoint is not None
        try:
            data = json.loads(self.checkpoint.read_text())
        except (OSError, json.JSONDecodeError) as e:
            raise CheckpointError(f"{self.checkpoint}: unreadable checkpoint: {e}") from e
        if data.get("format") != CHECKPOINT_FORMAT:
            raise CheckpointError(f"{self.checkpoint}: key 'format' is {data.get('format')!r}, "
                                  f"expected {CHECKPOINT_FORMAT!r}")
        if data.get("signature") != self.signature:
            raise CheckpointError(f"{self.checkpoint}: made by a different calibration setup "
                                  "(configuration, targets or FMU changed); pass --fresh (or remove "
                                  "it) to start over")
        for k, v in data["evaluations"].items():
            v["features"] = {f: _json_float(x) for f, x in v["features"].items()}
            self.cache[k] = Evaluation.from_json(v)

    def save(self) -> None:
        if self.checkpoint is None:
            return
        data = {"format": CHECKPOINT_FORMAT, "signature": self.signature, "batches": self.batches,
                "evaluations": {k: _json_safe(asdict(v)) for k, v in self.cache.items()}}
        write_text(self.checkpoint, json.dumps(data))

    def close(self) -> None:
        self._cluster.close()

    def __enter__(self) -> Runner:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def run(self, tasks: list[Task], desc: str = "evaluations") -> list[Evaluation]:
        """Evaluate a batch (cached ones are not simulated again), checkpoint, call on_batch."""
        todo: dict[str, Task] = {}
        for t in tasks:
            if t.key not in self.cache:
                todo.setdefault(t.key, t)
        if todo:
            bar = tqdm(total=len(todo), desc=desc, disable=not self.progress, leave=False)
            client = self._cluster.client
            if client is None:
                for k, t in todo.items():
                    self.cache[k] = evaluate_task(self.engine, t, self.retries)
                    bar.update()
            else:
                from distributed import as_completed

                futs = {client.submit(evaluate_task, self.engine, t, self.retries, key=f"eval-{k}",
                                      pure=False): k for k, t in todo.items()}
                for fut in as_completed(futs):
                    k = futs[fut]
                    try:
                        self.cache[k] = fut.result()
                    except Exception as e:  # worker died (segfault in the FMU) twice
                        self.cache[k] = Evaluation(ok=False, error=f"{type(e).__name__}: {e}",
                                                   attempts=self.retries + 1)
                    bar.update()
            bar.close()
            self.simulated += len(todo)
        self.batches += 1
        self.save()
        if self.on_batch is not None:
            self.on_batch(self.batches, self)
        return [self.cache[t.key] for t in tasks]

    def failures(self) -> list[dict[str, Any]]:
        return [{"key": k, "error": v.error} for k, v in self.cache.items() if not v.ok]
