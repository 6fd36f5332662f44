"""SPEED and JOINT presets of the system file, and where relative paths point."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from ..paths import CONFIGS, REPO
from . import units
from .schema import JointPreset, SystemFile, parse_doc
from .yamlio import YamlDoc, read_yaml

REPO_ROOT = REPO
DEFAULT_SYSTEM = CONFIGS / "system.yaml"
CUSTOM = "custom"


def resolve_path(text: str, base: Path) -> Path:
    """A path as written in a config: absolute, else relative to the config file's directory,
    else to the repository root (so copies of a config elsewhere still find fmus/)."""
    p = Path(text).expanduser()
    if p.is_absolute():
        return p.resolve()
    for root in (base, REPO_ROOT):
        if (root / p).exists():
            return (root / p).resolve()
    return (base / p).resolve()


@dataclass(frozen=True)
class JointChoice:
    name: str  # preset name, or CUSTOM for an FMU path
    fmu: Path
    preset: JointPreset
    source_key: tuple[str, ...]  # where the choice was written (for errors)


def speed_level(doc: YamlDoc, cfg: SystemFile, speed: str | None) -> tuple[str, float]:
    name = speed if speed is not None else cfg.speed
    levels = cfg.presets.speed.levels
    if name not in levels:
        key = ("speed",) if speed is None else ("presets", "speed", "levels")
        via = "" if speed is None else f" (SPEED={name!r} given as argument)"
        raise doc.error(key, f"unknown SPEED preset {name!r}{via}; choose from "
                        f"{', '.join(levels)}")
    return name, float(levels[name])


@lru_cache(maxsize=8)
def speed_levels(system_file: Path = DEFAULT_SYSTEM) -> dict[str, float]:
    """The power levels of the system file (`presets.speed.levels`) in rev/min, the unit of the
    hammer's `motor.n0_rpm`: the one definition of slow / medium / fast, for the monolithic
    reference FMUs too."""
    doc = read_yaml(Path(system_file))
    sp = parse_doc(doc, SystemFile).presets.speed
    if units.equivalent(sp.unit, "rev/min"):
        return {k: float(v) for k, v in sp.levels.items()}
    return {k: float(units.convert(v, sp.unit, "rev/min")) for k, v in sp.levels.items()}


def rig_joints(system_file: Path = DEFAULT_SYSTEM) -> dict[str, str]:
    """Measurement rig (a bundle's `rig`) -> the joint preset of the system file that is that
    rig (`presets.joint.<name>.rig`): the one definition of which joint a bundle runs on."""
    doc = read_yaml(Path(system_file))
    out: dict[str, str] = {}
    for name, p in parse_doc(doc, SystemFile).presets.joint.items():
        if p.rig is None:
            continue
        if p.rig in out:
            raise doc.error(("presets", "joint", name, "rig"), f"rig {p.rig!r} is already the "
                            f"joint preset {out[p.rig]!r}: one preset per rig")
        out[p.rig] = name
    return out


def joint_choice(doc: YamlDoc, cfg: SystemFile, joint: str | None) -> JointChoice | None:
    """The joint instance's FMU: a JOINT preset name or an FMU path (argument wins over file)."""
    written = cfg.fmus.get("joint")
    text = joint if joint is not None else written
    if text is None:
        return None
    key = ("fmus", "joint")
    presets = cfg.presets.joint
    if text in presets:
        p = presets[text]
        fmu = resolve_path(p.fmu, doc.path.parent)
        if not fmu.is_file():
            raise doc.error(("presets", "joint", text, "fmu"), f"JOINT preset {text!r}: FMU file "
                            f"{fmu} does not exist (run `make fmus`)")
        return JointChoice(text, fmu, p, ("presets", "joint", text))
    # a path given as argument is relative to where the user is, one in the file to the file
    fmu = resolve_path(text, Path.cwd() if joint is not None else doc.path.parent)
    looks_like_path = text.endswith(".fmu") or "/" in text
    if not looks_like_path or not fmu.is_file():
        via = "" if joint is None else f" (JOINT={text!r} given as argument)"
        what = "no such FMU file" if looks_like_path else "not an FMU path"
        raise doc.error(key, f"JOINT {text!r}{via} is neither a preset ({', '.join(presets)}) nor "
                        f"an existing FMU file ({what}: {fmu})")
    custom = cfg.presets.custom_joint or JointPreset(fmu="")
    return JointChoice(CUSTOM, fmu, custom, ("presets", "custom_joint"))
