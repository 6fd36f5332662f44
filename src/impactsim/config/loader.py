"""load_system: system file + presets + C&C² file -> a validated SystemSpec ready for
impactsim.master.run, with the signal roles, key elements and a JSON-able record of it all."""

from __future__ import annotations

import operator
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from impactsim.master.spec import Connection, PowerBond, Settings, SystemSpec

from . import units
from .cc2 import KeyElement, apply_cc2
from .errors import ConfigError
from .parameters import ParameterSet, apply_overrides, instance_info, ref_parts
from .presets import DEFAULT_SYSTEM, JointChoice, joint_choice, resolve_path, speed_level
from .schema import Cc2File, SystemFile, parse_doc
from .validate import (
    FmuInfo,
    check_causality,
    check_joint_interface,
    fmu_info,
    to_fmu_unit,
    value_kind,
    variable,
)
from .yamlio import KeyPath, YamlDoc, read_yaml

try:  # the master adds StopCondition; without it a stop condition cannot be passed on
    from impactsim.master.spec import StopCondition
except ImportError:  # pragma: no cover - depends on the master version
    StopCondition = None  # type: ignore[assignment,misc]


@dataclass
class ConfiguredSystem:
    spec: SystemSpec
    meta: dict[str, Any]
    signals: dict[str, str]
    fmu_paths: dict[str, Path]
    key_elements: list[KeyElement]
    effects: dict[str, bool] = field(default_factory=dict)
    infos: dict[str, FmuInfo] = field(default_factory=dict, repr=False)

    def parameter(self, ref: str) -> float:
        """Value a parameter runs with: configured, else the FMU's start value."""
        inst, name = ref.split(".", 1)
        configured = self.spec.parameters.get(inst, {})
        if name in configured:
            return configured[name]
        v = self.infos[inst].variables[name]
        if v.start is None:
            raise KeyError(f"{ref}: neither configured nor a start value in the FMU")
        return float(v.start == "true") if v.type == "Boolean" else float(v.start)


_ARROW = re.compile(r"^\s*(\S+)\s*->\s*(\S+)\s*$")
_STOP = re.compile(r"^\s*(\S+)\s*(>=|<=|>|<)\s*([-+0-9.eE]+)\s*(.*?)\s*$")
_OPS = {">=": operator.ge, "<=": operator.le, ">": operator.gt, "<": operator.lt}


def _connection(doc: YamlDoc, key: KeyPath, text: str, infos: dict[str, FmuInfo]) -> Connection:
    def fail(msg: str) -> ConfigError:
        return doc.error(key, msg)
    m = _ARROW.match(text)
    if not m:
        raise fail(f"expected 'instance.output -> instance.input', got {text!r}")
    ends = []
    for ref, wanted, use in ((m.group(1), ("output",), "the source of a connection"),
                             (m.group(2), ("input",), "the destination of a connection")):
        inst, name = ref_parts(ref, fail)
        v = variable(instance_info(infos, inst, ref, fail), inst, name, fail)
        check_causality(v, inst, wanted, use, fail)
        ends.append(v)
    src, dst = ends
    if value_kind(src.type) != value_kind(dst.type):
        raise fail(f"{m.group(1)} is {src.type} but {m.group(2)} is {dst.type}")
    if src.unit and dst.unit:
        if not units.equivalent(src.unit, dst.unit):
            raise fail(f"unit mismatch: {m.group(1)} [{src.unit}] -> {m.group(2)} [{dst.unit}] "
                       "(connections do not convert units)")
    return Connection.of(m.group(1), m.group(2))


def _signal(doc: YamlDoc, key: KeyPath, ref: str, infos: dict[str, FmuInfo]) -> str:
    def fail(msg: str) -> ConfigError:
        return doc.error(key, msg)
    inst, name = ref_parts(ref, fail)
    variable(instance_info(infos, inst, ref, fail), inst, name, fail)
    return ref


def _stop(doc: YamlDoc, key: KeyPath, text: str, infos: dict[str, FmuInfo]) -> tuple[Any, dict]:
    def fail(msg: str) -> ConfigError:
        return doc.error(key, msg)
    m = _STOP.match(text)
    if not m:
        raise fail(f"expected 'instance.variable >= value [unit]', got {text!r}")
    ref, op, number, unit = m.group(1), m.group(2), float(m.group(3)), m.group(4) or None
    inst, name = ref_parts(ref, fail)
    v = variable(instance_info(infos, inst, ref, fail), inst, name, fail)
    check_causality(v, inst, ("output", "local"), "a stop condition", fail)
    value, rec = to_fmu_unit(v, inst, number, unit, fail)
    if StopCondition is None:
        raise fail("this master has no StopCondition (impactsim.master.spec)")
    return StopCondition(signal=ref, op=op, value=value), {"signal": ref, "op": op, **rec}


def _settings(doc: YamlDoc, cfg: SystemFile, conns: list[Connection]) -> Settings:
    by_text = {f"{c.src} -> {c.dst}": c for c in conns}
    bonds = []
    for i, b in enumerate(cfg.master.power_bonds):
        pair = []
        for part in ("effort", "flow"):
            text = " -> ".join(s.strip() for s in getattr(b, part).split("->"))
            if text not in by_text:
                raise doc.error(("master", "power_bonds", i, part), f"{text!r} is not one of the "
                                f"connections: {', '.join(by_text)}")
            pair.append(by_text[text])
        try:
            bonds.append(PowerBond(effort=pair[0], flow=pair[1]))
        except ValidationError as e:
            raise doc.error(("master", "power_bonds", i), e.errors()[0]["msg"]) from None
    try:
        return Settings(**cfg.master.settings, power_bonds=bonds)
    except ValidationError as e:
        err = e.errors()[0]
        loc = ("master", "settings", *err["loc"])
        if err["type"] == "extra_forbidden":
            allowed = sorted(f for f in Settings.model_fields if f != "power_bonds")
            raise doc.error(loc, f"unknown master setting {err['loc'][0]!r}; allowed: "
                            f"{', '.join(allowed)}") from None
        raise doc.error(loc, f"{err['msg']}, got {err.get('input')!r}") from None
    except TypeError as e:  # power_bonds given twice
        raise doc.error(("master", "settings"), str(e)) from None


def _fmus(doc: YamlDoc, cfg: SystemFile, jc: JointChoice | None) -> dict[str, Path]:
    paths: dict[str, Path] = {}
    for inst, text in cfg.fmus.items():
        if "." in inst:
            raise doc.error(("fmus", inst), "instance names carry no dots")
        if inst == "joint" and jc is not None:
            paths[inst] = jc.fmu
            continue
        p = resolve_path(text, doc.path.parent)
        if not p.is_file():
            raise doc.error(("fmus", inst), f"FMU file {p} does not exist (run `make fmus`)")
        paths[inst] = p
    return paths


def _infos(doc: YamlDoc, paths: dict[str, Path]) -> dict[str, FmuInfo]:
    infos = {}
    for inst, p in paths.items():
        try:
            infos[inst] = fmu_info(p)
        except Exception as e:  # not a zip, no/invalid modelDescription.xml, ...
            raise doc.error(("fmus", inst), f"cannot read the modelDescription of {p}: {e}") from None
    return infos


def load_system(system_file: Path | None = None, *, speed: str | None = None,
                joint: str | None = None, cc2_file: Path | None = None,
                overrides: dict[str, float] | None = None) -> ConfiguredSystem:
    """Read and validate the system (default configs/system.yaml), the SPEED and JOINT presets
    (arguments win over the file) and the C&C² file; raises ConfigError before anything runs."""
    sys_path = Path(system_file or DEFAULT_SYSTEM).resolve()
    doc = read_yaml(sys_path)
    cfg = parse_doc(doc, SystemFile)
    speed_name, rpm = speed_level(doc, cfg, speed)
    jc = joint_choice(doc, cfg, joint)
    paths = _fmus(doc, cfg, jc)
    infos = _infos(doc, paths)
    if jc is not None:
        check_joint_interface(infos["joint"], "joint",
                              lambda m: doc.error(("fmus", "joint"), m))
    conns = [_connection(doc, ("connections", i), c, infos) for i, c in enumerate(cfg.connections)]
    for inst, kind in cfg.master.kinds.items():
        info = instance_info(infos, inst, inst, lambda m, i=inst: doc.error(("master", "kinds", i), m))
        if (kind == "cs" and not info.cs) or (kind == "me" and not info.me):
            raise doc.error(("master", "kinds", inst), f"{info.describe()} has no "
                            f"{'Co-Simulation' if kind == 'cs' else 'Model Exchange'} interface")
    settings = _settings(doc, cfg, conns)

    preset = jc.preset if jc is not None else None
    signals: dict[str, str] = {}
    for role, ref in cfg.signals.items():
        signals[role] = _signal(doc, ("signals", role), ref, infos)
    if jc is not None and preset is not None:
        for role, ref in preset.signals.items():
            signals[role] = _signal(doc, (*jc.source_key, "signals", role), ref, infos)
    outputs = list(dict.fromkeys([*signals.values(), *cfg.outputs,
                                  *(preset.outputs if preset else [])]))
    for ref in outputs:
        _signal(doc, ("outputs",), ref, infos)

    stop_text, stop_key = cfg.stop_when, ("stop_when",)
    if preset is not None and preset.stop_when is not None and jc is not None:
        stop_text, stop_key = preset.stop_when, (*jc.source_key, "stop_when")
    stop, stop_meta = (None, None) if stop_text is None else _stop(doc, stop_key, stop_text, infos)
    duration = preset.duration if preset is not None and preset.duration else cfg.duration

    params = ParameterSet(infos)
    cc2_path = Path(cc2_file).resolve() if cc2_file is not None else (
        None if cfg.cc2 is None else resolve_path(cfg.cc2, sys_path.parent))
    key_elements: list[KeyElement] = []
    effects: dict[str, bool] = {}
    if cc2_path is not None and cc2_file is None and not cc2_path.is_file():
        raise doc.error(("cc2",), f"C&C² file {cc2_path} does not exist")
    if cc2_path is not None:
        cdoc = read_yaml(cc2_path)
        key_elements, effects = apply_cc2(cdoc, parse_doc(cdoc, Cc2File),
                                          jc.name if jc else None, params)
    sp = cfg.presets.speed
    params.set(sp.parameter, rpm, sp.unit, f"SPEED {speed_name}",
               lambda m: doc.error(("presets", "speed", "parameter"), m))
    apply_overrides(params, overrides, sys_path)

    kwargs: dict[str, Any] = {}
    if stop is not None:
        kwargs["stop_when"] = stop
    try:
        spec = SystemSpec(fmus=paths, kinds=cfg.master.kinds, parameters=params.values,
                          connections=conns, algorithm=cfg.master.algorithm, settings=settings,
                          start_time=cfg.start_time, stop_time=cfg.start_time + duration,
                          outputs=outputs, **kwargs)
    except ValidationError as e:
        raise ConfigError(sys_path, None, f"inconsistent system: {e.errors()[0]['msg']}") from None

    meta = {
        "system_file": str(sys_path),
        "cc2_file": None if cc2_path is None else str(cc2_path),
        "presets": {"speed": speed_name, "joint": jc.name if jc else None},
        "speed_rpm": rpm,
        "fmus": {k: str(v) for k, v in paths.items()},
        "fmu_models": {k: i.model_name for k, i in infos.items()},
        "duration": duration,
        "stop_when": stop_meta,
        "signals": signals,
        "effects": effects,
        "parameters": params.records,
        "overrides": dict(overrides or {}),
        "key_elements": [ke.model_dump() for ke in key_elements],
        "spec": spec.model_dump(mode="json"),
        "config": cfg.model_dump(mode="json"),
    }
    return ConfiguredSystem(spec=spec, meta=meta, signals=signals, fmu_paths=paths,
                            key_elements=key_elements, effects=effects, infos=infos)
