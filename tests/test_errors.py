"""Located errors read as a user expects: NumPy scalars in a message appear as plain numbers,
and several input problems are reported together, one line each, in the order found."""

from __future__ import annotations

import numpy as np

from impactsim.config import ConfigError
from impactsim.errors import InputErrors, LocatedError, plain_numbers
from impactsim.measurement import MeasurementError


def test_numpy_scalars_become_plain_numbers() -> None:
    text = f"{np.float64(0.08)!r}, {np.int64(3)!r}, {np.float32(1.5)!r}, {np.True_!r}, {np.float64('nan')!r}"
    assert plain_numbers(text) == "0.08, 3, 1.5, True, nan"
    assert plain_numbers("np.float64 is a type; f(0.08) stays") == "np.float64 is a type; f(0.08) stays"


def test_every_error_type_prints_plain_numbers() -> None:
    v = np.float64(0.08)
    assert str(LocatedError(f"got {v!r}", "here")) == "here: got 0.08"
    assert str(ConfigError("a.yaml", "k", f"got {v!r}")) == "a.yaml: key 'k': got 0.08"
    assert str(MeasurementError("b.csv", f"got {v!r}", row=3)) == "b.csv, row 3: got 0.08"


def test_input_errors_list_every_problem_in_order() -> None:
    e = InputErrors("case c", [MeasurementError("a.csv", "bad", row=2), "b: worse"])
    assert str(e) == "case c: 2 problems\n  - a.csv, row 2: bad\n  - b: worse"
    assert len(e.errors) == 1 and e.problems[1] == "b: worse"
