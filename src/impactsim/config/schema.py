"""Schema of the two configuration files (pydantic, unknown keys forbidden): the system file
(FMUs, connections, master, signals, presets) and the C&C² file (key elements and effects).
Pydantic errors are turned into ConfigErrors with file, key path, line and allowed keys."""

from __future__ import annotations

import types
import typing
from pathlib import Path
from typing import Any, Literal, Union

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from impactsim.master.spec import Algorithm

from .errors import ConfigError, closest
from .yamlio import KeyPath, YamlDoc, dotted, read_yaml

STATES = ("1", "2", "3a", "3b", "3c", "4", "5", "6a", "6b")


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)  # every number finite


# ---- system file ---------------------------------------------------------------------------
class PowerBondCfg(Strict):
    effort: str = Field(description="'a.out -> b.in', one of the connections")
    flow: str = Field(description="'b.out -> a.in', back to the effort's source")


class MasterCfg(Strict):
    algorithm: Algorithm = "jacobi"
    kinds: dict[str, Literal["cs", "me"]] = Field(default_factory=dict)
    settings: dict[str, Any] = Field(default_factory=dict, description="impactsim.master.Settings")
    power_bonds: list[PowerBondCfg] = Field(default_factory=list)


class SpeedPresets(Strict):
    parameter: str = Field(description="'instance.parameter' the level sets")
    unit: str
    levels: dict[str, float]


class JointPreset(Strict):
    fmu: str
    description: str = ""
    rig: str | None = Field(None, description="the measurement rig this joint is (a bundle's "
                            "`rig`: hopkinson_bar, bolted_joint), so bundles of it run this preset")
    duration: float | None = Field(None, gt=0)
    stop_when: str | None = Field(None, description="'instance.var >= value [unit]'")
    signals: dict[str, str] = Field(default_factory=dict)
    outputs: list[str] = Field(default_factory=list)


class Presets(Strict):
    speed: SpeedPresets
    joint: dict[str, JointPreset]
    custom_joint: JointPreset | None = Field(None, description="signals etc. for a joint given "
                                             "as an FMU path (its 'fmu' is ignored)")


class SystemFile(Strict):
    description: str = ""
    fmus: dict[str, str] = Field(description="instance -> FMU path; the joint may be a preset")
    speed: str
    cc2: str | None = None
    connections: list[str]
    master: MasterCfg = Field(default_factory=MasterCfg)
    start_time: float = 0.0
    duration: float = Field(gt=0)
    stop_when: str | None = None
    signals: dict[str, str]
    outputs: list[str] = Field(default_factory=list)
    presets: Presets


# ---- C&C² file -----------------------------------------------------------------------------
class ParamCfg(Strict):
    var: str = Field(description="'instance.parameter' of an FMU")
    value: float | bool
    unit: str | None = None
    source: str = ""
    description: str = ""


def _states(v: Any) -> list[str]:
    if v == "all":
        return list(STATES)
    if not isinstance(v, list):
        raise ValueError("expected a list of C&C²-Sequence states or 'all'")
    out = [str(s) for s in v]
    bad = [s for s in out if s not in STATES]
    if bad:
        raise ValueError(f"unknown state(s) {bad}; states are {', '.join(STATES)}")
    return out


class KeyElementCfg(Strict):
    kind: Literal["WSP", "CSS", "C"]
    name: str
    states: list[str]
    description: str = ""
    component: str = ""
    joints: list[str] | None = Field(None, description="joint presets this element exists in "
                                     "(None: every system)")
    params: dict[str, ParamCfg] = Field(default_factory=dict)

    _v_states = field_validator("states", mode="before")(_states)


class EffectCfg(Strict):
    enabled: bool = False
    switch: str = Field(description="Boolean 'instance.parameter'")
    key_element: str = ""
    description: str = ""
    joints: list[str] | None = None
    params: dict[str, ParamCfg] = Field(default_factory=dict)


class Cc2File(Strict):
    description: str = ""
    key_elements: list[KeyElementCfg]
    effects: dict[str, EffectCfg] = Field(default_factory=dict)


# ---- errors --------------------------------------------------------------------------------
def _model_of(tp: Any) -> type[BaseModel] | None:
    """The pydantic model inside an annotation such as `X | None`, `list[X]`, `dict[str, X]`."""
    if isinstance(tp, type) and issubclass(tp, BaseModel):
        return tp
    if typing.get_origin(tp) in (Union, types.UnionType, list, dict):
        for arg in typing.get_args(tp):
            m = _model_of(arg)
            if m is not None:
                return m
    return None


def _allowed_keys(root: type[BaseModel], loc: KeyPath) -> list[str]:
    model: type[BaseModel] | None = root
    for part in loc:
        if model is None:
            return []
        if isinstance(part, str) and part in model.model_fields:
            model = _model_of(model.model_fields[part].annotation)
    return sorted(model.model_fields) if model is not None else []


def _clean_loc(root: type[BaseModel], loc: tuple[Any, ...]) -> KeyPath:
    """Pydantic puts union/validator tags into locations ('float', 'bool'): drop those that are
    no key of the document."""
    out: list[str | int] = []
    model: type[BaseModel] | None = root
    expect_key = False
    for part in loc:
        if isinstance(part, int):
            out.append(part)
            continue
        if expect_key:
            out.append(part)
            expect_key = False
            continue
        if model is not None and part in model.model_fields:
            out.append(part)
            ann = model.model_fields[part].annotation
            expect_key = typing.get_origin(ann) is dict or any(
                typing.get_origin(a) is dict for a in typing.get_args(ann))
            model = _model_of(ann)
        elif model is None or part in ("float", "bool", "str", "int"):
            continue
        else:
            out.append(part)
    return tuple(out)


M = typing.TypeVar("M", bound=BaseModel)


def _missing(doc: YamlDoc, model: type[BaseModel], loc: KeyPath) -> ConfigError:
    """A missing key; where the model ignores unknown keys (measurement files), a misspelling
    of it is not reported as unknown, so name the closest unknown sibling and its line."""
    node: Any = doc.data
    for part in loc[:-1]:
        try:
            node = node[part]
        except (KeyError, IndexError, TypeError):
            node = None
            break
    if isinstance(node, dict):
        allowed = set(_allowed_keys(model, loc[:-1]))
        hint = closest(str(loc[-1]), [str(k) for k in node if k not in allowed], n=1)
        if hint:
            near = (*loc[:-1], hint[0])
            return ConfigError(doc.path, dotted(loc), f"required key is missing (did you mean "
                               f"{hint[0]!r}, on this line?)", doc.line(near))
    return doc.error(loc, "required key is missing")


def parse_doc(doc: YamlDoc, model: type[M]) -> M:
    try:
        return model.model_validate(doc.data)
    except ValidationError as e:
        # a misspelt key also makes the intended one "missing": report the misspelling
        errors = sorted(e.errors(), key=lambda x: x["type"] != "extra_forbidden")
        err = errors[0]
        loc = _clean_loc(model, tuple(err["loc"]))
        if err["type"] == "extra_forbidden":
            allowed = _allowed_keys(model, loc[:-1])
            hint = closest(str(loc[-1]), allowed, n=1)
            mean = f" (did you mean {hint[0]!r}?)" if hint else ""
            raise doc.error(loc, f"unknown key {loc[-1]!r}{mean}; allowed keys here: "
                            f"{', '.join(allowed)}") from None
        if err["type"] == "missing":
            raise _missing(doc, model, loc) from None
        got = err.get("input")
        more = f" (and {len(e.errors()) - 1} more problem(s))" if len(e.errors()) > 1 else ""
        raise doc.error(loc, f"{err['msg']}, got {got!r}{more}") from None


def load_yaml_model(path: Path, model: type[M]) -> M:
    """Read a YAML file into `model`; errors name file, line and key (for every YAML file of the
    project, not only the system configuration)."""
    return parse_doc(read_yaml(Path(path)), model)


__all__ = ["STATES", "Cc2File", "ConfigError", "EffectCfg", "JointPreset", "KeyElementCfg",
           "MasterCfg", "ParamCfg", "SystemFile", "load_yaml_model", "parse_doc"]
