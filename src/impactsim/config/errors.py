"""The one error type of the configuration layer: every message names the file, the key (as a
dotted path, with the line where known) and what was expected, so a bad config is fixed without
reading code."""

from __future__ import annotations

import difflib
from collections.abc import Iterable
from pathlib import Path

from ..errors import plain_numbers


class ConfigError(ValueError):
    """Invalid configuration, raised on load before anything runs."""

    def __init__(self, file: Path | str | None, key: str | None, message: str,
                 line: int | None = None) -> None:
        self.file = None if file is None else str(file)
        self.key = key
        self.line = line
        self.detail = message = plain_numbers(message)
        where = self.file or "<config>"
        if line is not None:
            where += f":{line}"
        if key:
            where += f": key '{key}'"
        super().__init__(f"{where}: {message}")


def closest(name: str, candidates: Iterable[str], n: int = 5) -> list[str]:
    """The most similar names, for 'did you mean' hints (also on the last dotted part, so
    'jaw.k' finds 'jaws.k' and 'stifness' finds 'jaws.k' only if nothing closer exists)."""
    cands = list(candidates)
    hits = difflib.get_close_matches(name, cands, n=n, cutoff=0.5)
    if len(hits) < n:
        tail = name.rsplit(".", 1)[-1]
        tails = {c: c.rsplit(".", 1)[-1] for c in cands}
        for c in cands:
            if c not in hits and tails[c] == tail:
                hits.append(c)
    return hits[:n]


def did_you_mean(name: str, candidates: Iterable[str]) -> str:
    hits = closest(name, candidates)
    return f"closest: {', '.join(hits)}" if hits else "no similar name"
