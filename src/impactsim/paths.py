"""Where the project's own files are, found in one place: the repository root (the package lives
in `src/impactsim/` of a checkout, installed editable), its folders, and the workplace's
read-only shared folder beside it (the paper, the specs and the example cases)."""

from __future__ import annotations

import os
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent
REPO = PACKAGE.parents[1]
CONFIGS = REPO / "configs"
FMUS = REPO / "fmus"
MODELICA = REPO / "modelica"
RESULTS = REPO / "results"


def shared_dir() -> Path | None:
    """The shared folder: $IMPACTSIM_SHARED_DIR, else `../shared` beside the repository, if it
    holds the example cases; None where neither does."""
    env = os.environ.get("IMPACTSIM_SHARED_DIR")
    for cand in ([Path(env)] if env else []) + [REPO.parent / "shared"]:
        if (cand / "data" / "examples").is_dir():
            return cand
    return None
