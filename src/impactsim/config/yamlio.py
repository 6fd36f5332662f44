"""YAML reading that keeps line numbers: syntax errors come back as file:line, and every key
path of the document maps to the line it was written on (for errors found later, in the schema
or against an FMU's modelDescription)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from .errors import ConfigError

KeyPath = tuple[str | int, ...]
_Loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


@dataclass
class YamlDoc:
    path: Path
    data: Any
    lines: dict[KeyPath, int] = field(default_factory=dict)

    def line(self, key: KeyPath) -> int | None:
        """Line of `key`, or of its nearest written ancestor (a default has no line)."""
        while key:
            if key in self.lines:
                return self.lines[key]
            key = key[:-1]
        return None

    def error(self, key: KeyPath, message: str) -> ConfigError:
        return ConfigError(self.path, dotted(key), message, self.line(key))


def dotted(key: KeyPath) -> str:
    out = ""
    for part in key:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def _walk(node: yaml.Node, key: KeyPath, lines: dict[KeyPath, int], path: Path) -> None:
    if isinstance(node, yaml.MappingNode):
        seen: set[str] = set()
        for k, v in node.value:
            name = str(k.value)
            if name in seen:
                raise ConfigError(path, dotted((*key, name)), "duplicate key (YAML would keep only "
                                  "the last one)", k.start_mark.line + 1)
            seen.add(name)
            lines[(*key, name)] = k.start_mark.line + 1
            _walk(v, (*key, name), lines, path)
    elif isinstance(node, yaml.SequenceNode):
        for i, v in enumerate(node.value):
            lines[(*key, i)] = v.start_mark.line + 1
            _walk(v, (*key, i), lines, path)


def read_yaml(path: Path) -> YamlDoc:
    try:
        data = path.read_bytes()
    except OSError as e:
        raise ConfigError(path, None, f"cannot read file: {e.strerror or e}") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ConfigError(path, None, f"not UTF-8 text: byte {data[e.start]:#04x} at offset "
                          f"{e.start}", data[:e.start].count(b"\n") + 1) from None
    try:
        # one parse for both the data and the key lines (libyaml when available)
        loader = _Loader(text)
        try:
            node = loader.get_single_node()
            data = None if node is None else loader.construct_document(node)
        finally:
            loader.dispose()
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark or e.context_mark
        line = None if mark is None else mark.line + 1
        what = " ".join(str(s) for s in (e.context, e.problem) if s)
        raise ConfigError(path, None, f"YAML syntax error: {what}", line) from None
    except yaml.YAMLError as e:
        raise ConfigError(path, None, f"YAML error: {e}") from None
    lines: dict[KeyPath, int] = {}
    if node is not None:
        _walk(node, (), lines, path)
    if not isinstance(data, dict):
        raise ConfigError(path, None, "expected a mapping (key: value) at the top level, got "
                          f"{type(data).__name__}", 1)
    return YamlDoc(path, data, lines)
