"""Build FMUs from the manifest (`modelica/fmus.yaml`), rebuilding only what changed.

An FMU is rebuilt when the hash of its inputs changes: every .mo file of the package, the
compiler, the C runtime and the packaging code, and its manifest entry. The hash is kept beside
the FMUs in `.build/`, so a fresh clone builds everything and a second `make fmus` builds nothing.
"""

from __future__ import annotations

import hashlib
import json
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path

import yaml

from .paths import FMUS, MODELICA, PACKAGE

DEFAULT_LIBRARY = MODELICA / "ImpactWrench"
DEFAULT_MANIFEST = MODELICA / "fmus.yaml"
DEFAULT_OUT = FMUS


class ManifestError(ValueError):
    pass


@dataclass(frozen=True)
class Entry:
    model: str  # full Modelica path
    fmu: str  # FMU file stem and model identifier
    fmi: int  # 2 or 3
    library: str  # package directory, relative to the manifest's folder


def load_manifest(path: Path = DEFAULT_MANIFEST) -> list[Entry]:
    try:
        raw = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError) as e:
        raise ManifestError(f"{path}: cannot read manifest: {e}") from e
    items = raw.get("fmus") if isinstance(raw, dict) else raw
    if not isinstance(items, list):
        raise ManifestError(f"{path}: expected a list of {{model, fmu, fmi}} entries "
                            "(or a mapping with key 'fmus')")
    default_lib = raw.get("library", "ImpactWrench") if isinstance(raw, dict) else "ImpactWrench"
    entries, names = [], set()
    for k, item in enumerate(items):
        where = f"{path}: entry {k + 1}"
        if not isinstance(item, dict):
            raise ManifestError(f"{where}: expected a mapping, got {item!r}")
        missing = [key for key in ("model", "fmu", "fmi") if key not in item]
        if missing:
            raise ManifestError(f"{where}: missing key(s) {missing}")
        if item["fmi"] not in (2, 3):
            raise ManifestError(f"{where}: 'fmi' must be 2 or 3, got {item['fmi']!r}")
        if item["fmu"] in names:
            raise ManifestError(f"{where}: FMU name {item['fmu']!r} used twice")
        names.add(item["fmu"])
        entries.append(Entry(str(item["model"]), str(item["fmu"]), int(item["fmi"]),
                             str(item.get("library", default_lib))))
    return entries


def _tree_hash(h: hashlib._Hash, root: Path, patterns: tuple[str, ...]) -> None:
    for pattern in patterns:
        for f in sorted(root.rglob(pattern)):
            if "__pycache__" in f.parts:
                continue
            h.update(str(f.relative_to(root)).encode())
            h.update(f.read_bytes())


def input_hash(entry: Entry, library: Path) -> str:
    h = hashlib.sha256(json.dumps(asdict(entry), sort_keys=True).encode())
    _tree_hash(h, library, ("*.mo",))
    for sub in ("compiler", "runtime", "fmu"):
        _tree_hash(h, PACKAGE / sub, ("*.py", "*.c", "*.h"))
    return h.hexdigest()


def build_one(library: Path, model: str, fmu_name: str, fmi: int, out_dir: Path) -> Path:
    """Compile one model and package it as `out_dir/<fmu_name>.fmu` (written atomically)."""
    from .compiler import compile_model_path  # casadi and pymoca: only where a build runs
    from .fmu.packaging import build_fmu

    cm = compile_model_path(library, model, identifier=fmu_name)
    out_dir.mkdir(parents=True, exist_ok=True)
    return build_fmu(cm, fmi, out_dir / f"{fmu_name}.fmu")


def _build_entry(args: tuple[Entry, Path, Path, str]) -> tuple[str, float]:
    entry, library, out_dir, digest = args
    t0 = time.perf_counter()
    build_one(library, entry.model, entry.fmu, entry.fmi, out_dir)
    stamp = out_dir / ".build" / f"{entry.fmu}.sha256"
    stamp.parent.mkdir(parents=True, exist_ok=True)
    tmp = stamp.with_suffix(".tmp")
    tmp.write_text(digest)
    tmp.replace(stamp)
    return entry.fmu, time.perf_counter() - t0


def build_all(manifest: Path = DEFAULT_MANIFEST, out_dir: Path = DEFAULT_OUT, force: bool = False,
              jobs: int = 2) -> dict[str, float | None]:
    """Build every manifest entry that changed. Returns FMU name -> build seconds (None = cached)."""
    entries = load_manifest(manifest)
    todo, result = [], {}
    for e in entries:
        library = (manifest.parent / e.library).resolve()
        digest = input_hash(e, library)
        stamp = out_dir / ".build" / f"{e.fmu}.sha256"
        fresh = (out_dir / f"{e.fmu}.fmu").exists() and stamp.exists() \
            and stamp.read_text() == digest
        if fresh and not force:
            result[e.fmu] = None
        else:
            todo.append((e, library, out_dir, digest))
    if todo:
        from tqdm import tqdm

        with ProcessPoolExecutor(max_workers=max(1, min(jobs, len(todo)))) as pool:
            for name, seconds in tqdm(pool.map(_build_entry, todo), total=len(todo),
                                      desc="building FMUs", unit="fmu"):
                result[name] = seconds
    return result
