"""What a diagnosis shows while its fits run: the control's and each candidate's fit is one item
of a progress bar, minutes long, so the bar also counts the bundle runs done so far and names
the candidates in flight (a user sees that it moves, and what it is working on)."""

from __future__ import annotations

import threading
from collections.abc import Callable, Mapping
from typing import Any

Simulate = Callable[..., Mapping[str, Any]]


class FitProgress:
    """Counts the bundle runs of the simulator it wraps (`counting`) and shows them, with the
    candidates in flight (`started`, `finished`), on the bar in `bar` (a tqdm or None)."""

    def __init__(self) -> None:
        self.runs = 0
        self.active: list[str] = []
        self.bar: Any = None
        self._lock = threading.Lock()

    def __getstate__(self) -> dict:
        """A worker's copy counts its own runs and shows no bar (a lock and a bar do not cross
        processes)."""
        return {"runs": self.runs, "active": list(self.active)}

    def __setstate__(self, state: dict) -> None:
        self.__init__()
        self.runs, self.active = state["runs"], state["active"]

    def counting(self, simulate: Simulate) -> Simulate:
        """`simulate`, counting the runs of every call: one per bundle, or one per replicate for
        a bundle simulated several times (its result is then a list)."""
        def run(params: Mapping[str, float], bundles: Any = None) -> Mapping[str, Any]:
            out = simulate(params, bundles)
            with self._lock:
                self.runs += sum(len(v) if isinstance(v, list) else 1 for v in out.values())
            self.show()
            return out
        return run

    def started(self, name: str) -> None:
        with self._lock:
            self.active.append(name)
        self.show()

    def finished(self, name: str) -> None:
        with self._lock:
            if name in self.active:
                self.active.remove(name)
        self.show()

    def text(self) -> str:
        with self._lock:
            running = f"fitting {', '.join(self.active)}; " if self.active else ""
            return f"{running}{self.runs} bundle runs"

    def show(self) -> None:
        if self.bar is not None:
            self.bar.set_postfix_str(self.text(), refresh=True)
