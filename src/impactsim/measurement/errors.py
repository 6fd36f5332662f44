"""The one error type of measurement input: it always names the file and, where it applies, the
row (1-based line of the CSV file, header = line 1) and the column or key."""

from __future__ import annotations

from pathlib import Path


class MeasurementError(ValueError):
    def __init__(self, file: Path | str, message: str, *, key: str | None = None,
                 row: int | None = None, column: str | None = None) -> None:
        self.file = Path(file)
        self.key = key
        self.row = row
        self.column = column
        where = [str(self.file)]
        if key is not None:
            where.append(f"key '{key}'")
        if row is not None:
            where.append(f"row {row}")
        if column is not None:
            where.append(f"column '{column}'")
        super().__init__(f"{', '.join(where)}: {message}")
