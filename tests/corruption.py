"""Hypothesis strategies that corrupt valid input files the way files get corrupted in practice:
a cell or a YAML value replaced by something else (text, NaN, inf, an out-of-range or huge
number, a list), a line deleted, duplicated or swapped, the file cut short, random bytes put in,
a header name changed, a CSV row given a field more or fewer. The reader property tests apply
them to valid bundles, cases and configuration files."""

from __future__ import annotations

import re
from collections.abc import Iterator

from hypothesis import strategies as st

# cell or value texts that a reader must either accept as a finite number or reject by name
NASTY = st.sampled_from([
    "", " ", "nan", "NaN", "-nan", "inf", "-inf", "+inf", "Infinity", ".inf", "-.inf", ".nan",
    "1e400", "-1e400", "1e-400", "0x10", "1_000", "1,5", "1.2.3", "--1", "abc", '"', "'", "#",
    "null", "~", "true", "[1, 2]", "{a: 1}", "0", "-0", "-1", "1e308", "2.5e-12", "\t", "é", "\x00",
])
VALUES = st.one_of(NASTY, st.text(max_size=12),
                   st.floats(allow_nan=True, allow_infinity=True).map(repr),
                   st.integers(-10**20, 10**20).map(str))


def _lines(text: str) -> list[str]:
    return text.split("\n")


@st.composite
def replace_cell(draw: st.DrawFn, text: str) -> str:
    """One CSV cell (or a whole line's cell of the header) replaced."""
    lines = _lines(text)
    i = draw(st.integers(0, max(0, len(lines) - 2)))
    cells = lines[i].split(",")
    j = draw(st.integers(0, len(cells) - 1))
    cells[j] = draw(VALUES)
    lines[i] = ",".join(cells)
    return "\n".join(lines)


@st.composite
def replace_yaml_value(draw: st.DrawFn, text: str) -> str:
    """The value of one `key: value` line replaced (nested keys included)."""
    lines = _lines(text)
    keyed = [i for i, line in enumerate(lines) if re.match(r"^\s*[\w.-]+:\s*\S", line)]
    if not keyed:
        return text
    i = draw(st.sampled_from(keyed))
    key = lines[i].split(":", 1)[0]
    lines[i] = f"{key}: {draw(VALUES)}"
    return "\n".join(lines)


@st.composite
def edit_lines(draw: st.DrawFn, text: str) -> str:
    """A line deleted, duplicated, or two lines swapped."""
    lines = _lines(text)
    if len(lines) < 2:
        return text
    i, j = draw(st.integers(0, len(lines) - 1)), draw(st.integers(0, len(lines) - 1))
    how = draw(st.sampled_from(["delete", "duplicate", "swap"]))
    if how == "delete":
        del lines[i]
    elif how == "duplicate":
        lines.insert(j, lines[i])
    else:
        lines[i], lines[j] = lines[j], lines[i]
    return "\n".join(lines)


@st.composite
def edit_fields(draw: st.DrawFn, text: str) -> str:
    """A CSV line given one field more (a stray comma, a value appended) or one fewer."""
    lines = _lines(text)
    i = draw(st.integers(0, max(0, len(lines) - 2)))
    cells = lines[i].split(",")
    if draw(st.booleans()) or len(cells) < 2:
        cells.insert(draw(st.integers(0, len(cells))), draw(NASTY))
    else:
        del cells[draw(st.integers(0, len(cells) - 1))]
    lines[i] = ",".join(cells)
    return "\n".join(lines)


@st.composite
def edit_bytes(draw: st.DrawFn, data: bytes) -> bytes:
    """Random bytes put in, the file cut short, or a byte range deleted."""
    n = len(data)
    i = draw(st.integers(0, n))
    how = draw(st.sampled_from(["insert", "truncate", "delete", "empty"]))
    if how == "insert":
        return data[:i] + draw(st.binary(min_size=1, max_size=8)) + data[i:]
    if how == "truncate":
        return data[:i]
    if how == "delete":
        return data[:i] + data[i + draw(st.integers(1, 16)):]
    return b""


@st.composite
def corrupt_text(draw: st.DrawFn, text: str, yaml: bool) -> bytes:
    """One to three corruptions of `text`, the last possibly at the byte level."""
    for _ in range(draw(st.integers(1, 3))):
        edit = draw(st.sampled_from(["value", "lines"] if yaml else ["value", "lines", "fields"]))
        text = draw(replace_yaml_value(text) if yaml and edit == "value" else
                    replace_cell(text) if edit == "value" else
                    edit_fields(text) if edit == "fields" else edit_lines(text))
    data = text.encode("utf-8", errors="surrogatepass")
    if draw(st.booleans()):
        data = draw(edit_bytes(data))
    return data


def floats_in(obj: object) -> Iterator[float]:
    """Every float in a nested structure of dicts, lists and tuples (a model_dump)."""
    if isinstance(obj, float):
        yield obj
    elif isinstance(obj, dict):
        for v in obj.values():
            yield from floats_in(v)
    elif isinstance(obj, list | tuple):
        for v in obj:
            yield from floats_in(v)
