"""The shape shared by the project's located errors: the message starts with where the problem is
(file, key, row... or FMU, variable, time), so it can be fixed without reading code, and the
pieces stay attributes of the subclass so callers can act on them without parsing text.

Numbers in messages read as numbers: a NumPy scalar's repr (`np.float64(0.08)`) that reaches a
message through an f-string's `!r` is shown as `0.08`."""

from __future__ import annotations

import re
from collections.abc import Iterable

_NUMPY_SCALAR = re.compile(r"np\.(?:float|int|uint|complex)\d*\(([^()]*)\)|np\.(?:True|False)_")


def plain_numbers(text: str) -> str:
    """`text` with every NumPy scalar repr replaced by the plain number (or True/False)."""
    return _NUMPY_SCALAR.sub(lambda m: m.group(1) if m.group(1) is not None
                             else m.group(0)[3:-1], text)


class LocatedError(Exception):
    """Base of errors whose message is `<where>, <where>: <message>`; absent places are skipped
    (with none, the message stands alone). Subclasses also derive from the builtin callers catch
    (ValueError, RuntimeError), so `except ValueError` keeps working."""

    def __init__(self, message: str, *where: str | None) -> None:
        self.detail = plain_numbers(message)
        parts = [w for w in where if w is not None]
        super().__init__(f"{', '.join(parts)}: {self.detail}" if parts else self.detail)


class InputErrors(ValueError):
    """Every problem found in a command's inputs, reported together before anything runs (a
    user fixes them all in one go instead of one per attempt). Each problem is the message of
    a located error, so each names its own file."""

    def __init__(self, what: str, problems: Iterable[str | Exception]) -> None:
        problems = list(problems)
        self.what = what
        self.errors = [p for p in problems if isinstance(p, Exception)]
        self.problems = [plain_numbers(str(p)) for p in problems]
        n = len(self.problems)
        lines = "\n".join(f"  - {p}" for p in self.problems)
        super().__init__(f"{what}: {n} problem{'s' if n != 1 else ''}\n{lines}")
