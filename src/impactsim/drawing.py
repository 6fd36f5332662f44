"""The run's figures drawn beside the rest of the run: worker processes import matplotlib
while the co-simulation runs (it keeps one core busy and leaves the other idle), then draw the
figures (plots.py) while the main process writes the tables and certifies the run. Drawing is
Python-bound, so threads would queue on the interpreter lock. The workers are forked where the
platform can (Python 3.11's default on Linux): a spawned worker would run the caller's main
script again unless it guards itself with `if __name__ == "__main__"`; they are forked before
the co-simulation loads any FMU or starts a thread."""

from __future__ import annotations

import multiprocessing
from concurrent.futures import Future, ProcessPoolExecutor
from pathlib import Path
from typing import Any

START = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"


def _import_plots() -> None:
    from . import plots  # noqa: F401 - the import is the work: matplotlib and its fonts


def _ready() -> bool:
    return True


def _draw(figure: str, *args: Any, **kwargs: Any) -> Path:
    from . import plots

    return getattr(plots, figure)(*args, **kwargs)


class Drawing:
    """`workers` processes started now (each importing plots.py); `draw(figure, ...)` draws
    plots.<figure>(...) in one of them and returns the future of the PNG's path."""

    def __init__(self, workers: int = 2) -> None:
        self._pool = ProcessPoolExecutor(max_workers=workers, initializer=_import_plots,
                                         mp_context=multiprocessing.get_context(START))
        for _ in range(workers):  # start every worker now, not at the first figure
            self._pool.submit(_ready)

    def draw(self, figure: str, *args: Any, **kwargs: Any) -> Future:
        return self._pool.submit(_draw, figure, *args, **kwargs)

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)

    def __enter__(self) -> Drawing:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
