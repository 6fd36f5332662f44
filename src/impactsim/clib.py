"""Small C helpers of the Python side (the recording loop of cs_recording.c, the coupling loop
of master/cosim_loop.c), compiled with gcc on first use into a cache folder keyed by the
source's hash, so that a changed source is rebuilt and parallel first uses never load a
half-written library. Without gcc the callers fall back to their Python loops."""

from __future__ import annotations

import ctypes
import hashlib
import os
import subprocess
import tempfile
import threading
from pathlib import Path

FLAGS = ["-O2", "-ffp-contract=off", "-shared", "-fPIC", "-std=c99"]
_LIBS: dict[Path, ctypes.CDLL | None] = {}
_LOCK = threading.Lock()


def cache_dir() -> Path:
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "impactsim"


def load(source: Path) -> ctypes.CDLL | None:
    """The shared library of `source` (built once per source version), None without gcc.
    Built with -O2 and -ffp-contract=off: no fused multiply-add, so the C arithmetic is the
    Python loop's operation by operation."""
    with _LOCK:
        if source in _LIBS:
            return _LIBS[source]
        lib = None
        try:
            src = source.read_bytes()
            key = hashlib.sha256(src + " ".join(FLAGS).encode()).hexdigest()[:16]
            path = cache_dir() / f"{source.stem}-{key}.so"
            if not path.is_file():
                path.parent.mkdir(parents=True, exist_ok=True)
                fd, tmp = tempfile.mkstemp(suffix=".so", dir=path.parent)
                os.close(fd)
                subprocess.run(["gcc", *FLAGS, "-o", tmp, str(source), "-lm"], check=True,
                               capture_output=True)
                os.replace(tmp, path)
            lib = ctypes.CDLL(str(path))
        except (OSError, subprocess.CalledProcessError):
            lib = None
        _LIBS[source] = lib
        return lib
