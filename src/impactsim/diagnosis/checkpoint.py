"""A diagnosis's finished steps kept on disk, so that an interrupted run resumes where it
stopped: the base calibration, the control and every candidate fit are each saved (atomically)
as soon as they are done, in `OUT/checkpoint/`, and removed once the report is written.

A checkpoint is only valid for the inputs that made it: its signature covers the case's files,
the FMUs the simulator runs, the diagnosis options and the code of this package. A resumed run
with a different signature is refused (the caller starts afresh instead), so a checkpoint never
mixes results of two setups. The steps are pickled with cloudpickle (features carry their
bootstrap functions, some of them closures); a checkpoint is read only from the output folder
its own run wrote."""

from __future__ import annotations

import hashlib
import json
import shutil
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import cloudpickle

from ..atomic import write_bytes, write_text

FORMAT = "impact-diagnosis-checkpoint/1"
PACKAGE = Path(__file__).resolve().parents[1]


class CheckpointError(ValueError):
    """A checkpoint that cannot be used; the message says why and what to do."""


def _digest_files(h: Any, paths: list[Path], root: Path) -> None:
    for p in sorted(paths):
        h.update(str(p.relative_to(root)).encode() + b"\0" + p.read_bytes() + b"\0")


def code_digest() -> str:
    """Every source file of the package: any change of the code may change a result."""
    h = hashlib.sha256()
    _digest_files(h, [p for p in PACKAGE.rglob("*") if p.suffix in (".py", ".c", ".h") and p.is_file()],
                  PACKAGE)
    return h.hexdigest()


def signature(case_dir: Path, fmus: list[Path], options: Mapping[str, Any], *,
              exclude: Path | None = None) -> str:
    """The inputs a diagnosis's results depend on: the case folder's files (but those under
    `exclude`, an output folder inside the case), the FMU files, the options (JSON-able, or
    named by their repr) and the code."""
    h = hashlib.sha256(FORMAT.encode())
    case_dir = Path(case_dir)
    files = [p for p in case_dir.rglob("*") if p.is_file()]
    if exclude is not None:
        files = [p for p in files if not p.is_relative_to(exclude)]
    _digest_files(h, files, case_dir)
    for f in sorted(set(fmus)):
        h.update(f.name.encode() + b"\0" + (f.read_bytes() if f.is_file() else b"missing") + b"\0")
    h.update(json.dumps(dict(options), sort_keys=True, default=repr).encode())
    h.update(code_digest().encode())
    return h.hexdigest()


class Checkpoint:
    """Steps of one diagnosis by name. `resume`: use an existing checkpoint of the same
    signature (a different one is an error); otherwise an existing one is discarded."""

    def __init__(self, folder: Path, sig: str, *, resume: bool):
        self.folder = Path(folder)
        self.sig = sig
        head = self.folder / "signature.json"
        if self.folder.exists() and not resume:
            shutil.rmtree(self.folder)
        elif head.exists():
            try:
                old = json.loads(head.read_text())
            except (OSError, json.JSONDecodeError) as e:
                raise CheckpointError(f"{head}: unreadable ({e}); remove {self.folder} to start "
                                      "over") from e
            if old.get("format") != FORMAT or old.get("signature") != sig:
                raise CheckpointError(
                    f"{self.folder}: made by a different case, FMU, option or code version than this "
                    "run; run without --resume to start over")
        write_text(head, json.dumps({"format": FORMAT, "signature": sig}))

    def _path(self, step: str) -> Path:
        return self.folder / (step.replace("/", "_") + ".pkl")

    def done(self) -> list[str]:
        return sorted(p.stem for p in self.folder.glob("*.pkl"))

    def load(self, step: str) -> Any | None:
        """The saved result of `step`, None if it was not finished."""
        p = self._path(step)
        if not p.is_file():
            return None
        try:
            return cloudpickle.loads(p.read_bytes())
        except Exception:  # noqa: BLE001 - written atomically, so only a foreign file: redo the step
            p.unlink(missing_ok=True)
            return None

    def save(self, step: str, value: Any) -> None:
        write_bytes(self._path(step), cloudpickle.dumps(value))

    def remove(self) -> None:
        shutil.rmtree(self.folder, ignore_errors=True)
