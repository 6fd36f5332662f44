"""The Modelica package is documented like the Modelica Standard Library: every class, package
or connector carries a Documentation annotation of its own (not one inherited from an enclosing
package), and shared constants are declared once."""

from __future__ import annotations

import re

from impactsim.paths import MODELICA

LIBRARY = MODELICA / "ImpactWrench"
HEADER = re.compile(r"^\s*(?:partial\s+)?(?:model|connector|package|block|record|function|type)\s+(\w+)\b")
END = re.compile(r"^\s*end\s+(\w+)\s*;")
INFO = re.compile(r'Documentation\(info\s*=\s*"<html>(.*?)</html>"', re.S)


def classes(text: str) -> dict[str, str]:
    """Every class of a file by name, with the text of its own body (nested classes cut out)."""
    own: dict[str, list[str]] = {}
    stack: list[str] = []
    for line in text.splitlines():
        head, end = HEADER.match(line), END.match(line)
        if head and not end:
            stack.append(head.group(1))
            own[head.group(1)] = []
            continue
        if end and stack and stack[-1] == end.group(1):
            stack.pop()
            continue
        if stack:
            own[stack[-1]].append(line)
    assert not stack, f"unclosed classes {stack}"
    return {name: "\n".join(body) for name, body in own.items()}


def test_every_class_has_its_own_documentation() -> None:
    found, undocumented = 0, []
    for f in sorted(LIBRARY.glob("*.mo")):
        for name, body in classes(f.read_text()).items():
            found += 1
            info = INFO.search(body)
            text = re.sub(r"<[^>]+>", "", info.group(1)).strip() if info else ""
            if len(text) < 40:
                undocumented.append(f"{f.name}: {name}")
    assert found >= 47 and not undocumented, undocumented


def test_the_walk_sees_nested_classes_apart() -> None:
    body = classes('package P "p"\n  model M "m"\n    annotation(Documentation(info="<html>x</html>"));\n'
                   '  end M;\nend P;\n')
    assert set(body) == {"P", "M"} and "Documentation" in body["M"] and "Documentation" not in body["P"]


def test_pi_is_declared_once_for_the_package() -> None:
    decls = [(f.name, line.strip()) for f in LIBRARY.glob("*.mo") for line in f.read_text().splitlines()
             if re.search(r"\bconstant\s+Real\s+pi\b", line)]
    assert len(decls) == 1 and decls[0][0] == "package.mo", decls
