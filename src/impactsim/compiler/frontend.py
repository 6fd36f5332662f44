"""Front end: parse a Modelica package with pymoca and flatten one model of it.

pymoca does the language work (class lookup, extends, modifiers, connect with flow sums). This
module adds what pymoca lets through silently: constructs the back end cannot compile are found
in the source text, so the error names the file and line, which pymoca's flat tree has lost.
"""

from __future__ import annotations

import dataclasses
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pymoca import ast, parser, tree

from .errors import CompilerError, UnsupportedConstructError

# construct -> (regex on comment/string-free source, hint)
_UNSUPPORTED: dict[str, tuple[str, str]] = {
    "when": (r"\bwhen\b", "use an if-expression; events come from its relations"),
    "algorithm": (r"\balgorithm\b", "write equations instead"),
    "for": (r"\bfor\b", "arrays and for-loops are not supported; write scalar equations"),
    "initial equation": (r"\binitial\s+equation\b", "give states start values with fixed=true"),
    "pre()": (r"\bpre\s*\(", "discrete variables are not supported"),
    "reinit()": (r"\breinit\s*\(", "discrete state changes are not supported"),
    "array": (r"\b(Real|Integer|Boolean|parameter|constant|input|output)\b[^;=]*\w\s*\[",
              "declare scalars only"),
    "if-equation": (r"(^|;|\bequation\b)\s*if\b", "use an if-expression: x = if c then a else b"),
}


def _blank_comments_and_strings(text: str) -> str:
    """Replace comments and string literals by spaces, keeping line structure."""

    def blank(m: re.Match[str]) -> str:
        return re.sub(r"[^\n]", " ", m.group(0))

    return re.sub(r'//[^\n]*|/\*.*?\*/|"(?:\\.|[^"\\])*"', blank, text, flags=re.S)


def check_supported(path: Path) -> None:
    """Raise UnsupportedConstructError for the first unsupported construct in a .mo file."""
    clean = _blank_comments_and_strings(path.read_text(encoding="utf-8"))
    hits: list[tuple[int, str, str]] = []
    for construct, (pattern, hint) in _UNSUPPORTED.items():
        for m in re.finditer(pattern, clean, flags=re.M):
            if construct == "when" and re.match(r"\s*\(", clean[m.end():]):
                continue
            start = m.start() if construct != "if-equation" else clean.index("if", m.start())
            if construct == "if-equation" and _is_expression_if(clean, start):
                continue
            hits.append((clean.count("\n", 0, start) + 1, construct, hint))
    if hits:
        line, construct, hint = min(hits)
        raise UnsupportedConstructError(str(path), line, construct, hint)


def _is_expression_if(clean: str, pos: int) -> bool:
    """An `if` right after `=`, `(`, `,` or an operator is an if-expression."""
    before = clean[:pos].rstrip()
    return bool(before) and before[-1] in "=(,+-*/^" or before.endswith(("then", "else"))


@dataclass
class FlatVariable:
    """One scalar of the flattened model, attributes still as pymoca AST nodes."""

    name: str
    type: str  # Real, Integer, Boolean
    prefixes: list[str]
    value: Any = None
    start: Any = None
    fixed: bool | None = None
    min: Any = None
    max: Any = None
    nominal: Any = None
    unit: str | None = None
    description: str = ""
    state_select: str = "default"  # never, avoid, default, prefer, always

    @property
    def variability(self) -> str:
        for p in ("constant", "parameter", "discrete"):
            if p in self.prefixes:
                return p
        return "continuous"

    @property
    def causality(self) -> str:
        for p in ("input", "output"):
            if p in self.prefixes:
                return p
        return "local"


@dataclass
class FlatModel:
    """The flattened model: scalar variables and equations (pymoca AST expressions)."""

    name: str
    description: str
    variables: dict[str, FlatVariable]
    equations: list[tuple[Any, Any]]
    source_files: list[Path] = field(default_factory=list)


def _primary(node: Any) -> Any:
    """Value of an attribute node: None when unset, else the node itself (maybe an expression)."""
    if isinstance(node, ast.Primary):
        return node.value
    return node


def load_library(root: Path) -> ast.Tree:
    """Parse the package directory `root` (MSL style: package.mo + one file per class)."""
    files = sorted(root.rglob("*.mo"))
    if not files:
        raise CompilerError(f"{root}: no .mo files found")
    for f in files:
        check_supported(f)
    try:
        return parser.dir_to_tree(root)
    except Exception as e:  # pymoca's syntax errors already carry file positions
        raise CompilerError(f"{root}: Modelica parse error: {e}") from e


def flatten(library_root: Path, model_name: str) -> FlatModel:
    """Flatten `model_name` (full Modelica path) of the package at `library_root`."""
    lib = load_library(library_root)
    try:
        flat_tree = tree.flatten(lib, ast.ComponentRef.from_string(model_name))
    except Exception as e:
        raise CompilerError(f"cannot flatten {model_name}: {type(e).__name__}: {e}") from e
    if len(flat_tree.classes) != 1:
        raise CompilerError(f"flattening {model_name} gave {len(flat_tree.classes)} classes")
    cls = next(iter(flat_tree.classes.values()))
    variables: dict[str, FlatVariable] = {}
    state_select = _state_selects(lib, model_name, library_root)
    for sym in cls.symbols.values():
        type_name = sym.type.name if isinstance(sym.type, ast.ComponentRef) else str(sym.type)
        if type_name == "StateSelect" and "parameter" in sym.prefixes:
            continue  # structural: resolved into the state_select of the variables using it
        if type_name not in ("Real", "Integer", "Boolean"):
            raise CompilerError(f"{model_name}: variable {sym.name} has unsupported type {type_name}")
        dims = sym.dimensions
        if any(_primary(d) not in (None, 1) for row in dims for d in row):
            raise CompilerError(f"{model_name}: variable {sym.name} is an array (unsupported)")
        fixed = _primary(sym.fixed)
        variables[sym.name] = FlatVariable(
            name=sym.name,
            type=type_name,
            prefixes=[p for p in sym.prefixes if p != "state"],
            value=_primary(sym.value),
            start=_primary(sym.start),
            fixed=bool(fixed) if isinstance(fixed, bool) else None,
            min=_primary(sym.min),
            max=_primary(sym.max),
            nominal=_primary(sym.nominal),
            unit=_primary(sym.unit),
            description=(sym.comment or "").strip(),
            state_select=state_select.get(sym.name, "default"),
        )
    for name, v in _package_constants(lib).items():
        variables.setdefault(name, v)

    equations: list[tuple[Any, Any]] = []
    for eq in cls.equations:
        if not isinstance(eq, ast.Equation):
            raise CompilerError(f"{model_name}: unsupported equation kind {type(eq).__name__}")
        left = eq.left
        if isinstance(left, ast.Symbol):  # pymoca writes 'unconnected flow = 0' this way
            left = ast.ComponentRef(name=left.name)
        equations.append((left, eq.right))
    if cls.initial_equations:
        raise CompilerError(f"{model_name}: initial equations are not supported")
    return FlatModel(
        name=model_name,
        description=_class_description(lib, model_name),
        variables=variables,
        equations=equations,
        source_files=sorted(library_root.rglob("*.mo")),
    )


def _binding(sym: Any) -> Any:
    """The bound value of a symbol of an unflattened class: pymoca keeps `= value` of a class it
    has not flattened as the modification `value` of the declaration."""
    value = _primary(sym.value)
    if value is not None:
        return value
    for arg in getattr(sym.class_modification, "arguments", []):
        mod = arg.value
        if getattr(getattr(mod, "component", None), "name", None) == "value" and mod.modifications:
            return _primary(mod.modifications[0])
    return None


def _package_constants(lib: ast.Tree) -> dict[str, FlatVariable]:
    """Constants declared in packages (`ImpactWrench.pi`), by their full name and, where no other
    package declares one of that name, by their short name too: pymoca's flat model refers to
    such a constant by its full name in a binding, and leaves it as written (`pi`) in an
    equation inherited from a class of the package, without declaring it either way. Modelica
    finds it by looking up the enclosing packages."""
    out: dict[str, FlatVariable] = {}

    def walk(node: Any, path: str) -> None:
        for cname, c in getattr(node, "classes", {}).items():
            if getattr(c, "type", None) != "package":
                continue
            full = f"{path}.{cname}" if path else cname
            for sym in c.symbols.values():
                if "constant" in sym.prefixes:
                    out[f"{full}.{sym.name}"] = FlatVariable(
                        name=f"{full}.{sym.name}", type=str(getattr(sym.type, "name", sym.type)),
                        prefixes=["constant"], value=_binding(sym),
                        description=(sym.comment or "").strip())
            walk(c, full)

    walk(lib, "")
    short: dict[str, list[str]] = {}
    for full in out:
        short.setdefault(full.rsplit(".", 1)[1], []).append(full)
    for name, fulls in short.items():
        if len(fulls) == 1:
            out[name] = dataclasses.replace(out[fulls[0]], name=name)
    return out


_STATE_SELECT = ("never", "avoid", "default", "prefer", "always")


def _state_selects(lib: ast.Tree, model_name: str, library_root: Path) -> dict[str, str]:
    """stateSelect of every variable that sets one, as a literal name.

    pymoca's flat ast.Tree drops the attribute (Symbol.ATTRIBUTES lacks it), its flat instance
    tree keeps it: either the enumeration literal or a reference to a StateSelect parameter
    (`Real phi(stateSelect = stateSelect)`), followed here to the literal it is bound to. Only
    libraries that mention stateSelect pay for the second flattening.
    """
    if not any("stateSelect" in f.read_text(encoding="utf-8") for f in library_root.rglob("*.mo")):
        return {}
    try:
        flat = tree.flatten_class(lib, model_name, expand_connect=False)
    except Exception as e:
        raise CompilerError(f"cannot flatten {model_name}: {type(e).__name__}: {e}") from e
    out: dict[str, str] = {}
    for name, sym in flat.symbols.items():
        ref = getattr(sym, "stateSelect", None)
        if ref is None:
            continue
        for _ in range(len(flat.symbols) + 1):
            text = str(getattr(ref, "name", ref))
            literal = text.rsplit(".", 1)[-1]
            if text.startswith("StateSelect.") and literal in _STATE_SELECT:
                out[name] = literal
                break
            bound = flat.symbols.get(text)
            if bound is None or getattr(bound, "value", None) is None:
                raise CompilerError(f"{model_name}: stateSelect of {name} is '{text}', expected "
                                    f"StateSelect.{{{', '.join(_STATE_SELECT)}}} or a StateSelect "
                                    "parameter bound to one")
            ref = bound.value
        else:
            raise CompilerError(f"{model_name}: stateSelect of {name} is bound in a cycle")
    return out


def _class_description(lib: ast.Tree, model_name: str) -> str:
    node: Any = lib
    for part in model_name.split("."):
        classes = getattr(node, "classes", {})
        if part not in classes:
            return ""
        node = classes[part]
    return (getattr(node, "comment", "") or "").strip()
