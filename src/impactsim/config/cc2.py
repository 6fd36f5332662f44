"""The C&C² file: key elements (kind, name, states) whose parameters map to FMU parameters,
and the switchable effects. Elements tied to other joints than the configured one are kept
out (a bolt thread has no meaning on the measuring bar)."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict

from .errors import did_you_mean
from .parameters import ParameterSet
from .schema import Cc2File, ParamCfg
from .yamlio import YamlDoc


class Parameter(BaseModel):
    """One key-element parameter: the FMU parameter it sets, in the FMU's unit, and as written."""

    model_config = ConfigDict(frozen=True)
    ref: str
    value: float
    unit: str | None
    given_value: float | bool
    given_unit: str | None
    source: str = ""
    description: str = ""


class KeyElement(BaseModel):
    """A C&C² key element: WSP (working surface pair), CSS (channel and support structure) or
    C (connector), the C&C²-Sequence states where it is active, and its parameters."""

    model_config = ConfigDict(frozen=True)
    kind: str
    name: str
    states: list[str]
    description: str = ""
    component: str = ""
    params: dict[str, Parameter] = {}


def _applies(joints: list[str] | None, joint: str | None) -> bool:
    return joints is None or (joint is not None and joint in joints)


def _param(doc: YamlDoc, key: tuple[str | int, ...], name: str, p: ParamCfg, params: ParameterSet,
           origin: str) -> Parameter:
    value, rec = params.set(p.var, p.value, p.unit, origin,
                            lambda msg: doc.error((*key, "var"), msg))
    return Parameter(ref=p.var, value=value, unit=rec["fmu_unit"], given_value=p.value,
                     given_unit=p.unit, source=p.source, description=p.description)


def apply_cc2(doc: YamlDoc, cc2: Cc2File, joint: str | None,
              params: ParameterSet) -> tuple[list[KeyElement], dict[str, bool]]:
    """Key elements active with `joint` (a preset name or 'custom'); their parameters and the
    effects' switches and parameters go into `params`. Returns the elements and the effects."""
    elements: list[KeyElement] = []
    owner: dict[str, tuple[str | int, ...]] = {}
    for i, ke in enumerate(cc2.key_elements):
        if not _applies(ke.joints, joint):
            continue
        out = {}
        for pname, p in ke.params.items():
            key = ("key_elements", i, "params", pname)
            if p.var in owner:
                raise doc.error(key, f"{p.var!r} is already set by "
                                f"{'.'.join(str(k) for k in owner[p.var])}; one value per parameter")
            owner[p.var] = key
            out[pname] = _param(doc, key, pname, p, params, f"cc2 {ke.name}.{pname}")
        elements.append(KeyElement(kind=ke.kind, name=ke.name, states=ke.states,
                                   description=ke.description, component=ke.component, params=out))
    names = {ke.name for ke in cc2.key_elements}
    effects: dict[str, bool] = {}
    for ename, eff in cc2.effects.items():
        key: tuple[str | int, ...] = ("effects", ename)
        if eff.key_element and eff.key_element not in names:
            raise doc.error((*key, "key_element"), f"no key element named {eff.key_element!r}; "
                            f"{did_you_mean(eff.key_element, names)}")
        if not _applies(eff.joints, joint):
            if eff.enabled:
                raise doc.error((*key, "enabled"), f"effect {ename!r} exists only with joint(s) "
                                f"{', '.join(eff.joints or [])}, the system's joint is {joint!r}")
            continue
        params.set(eff.switch, eff.enabled, None, f"effect {ename}",
                   lambda msg, key=key: doc.error((*key, "switch"), msg))
        for pname, p in eff.params.items():
            _param(doc, (*key, "params", pname), pname, p, params, f"effect {ename}.{pname}")
        effects[ename] = eff.enabled
    return elements, effects
