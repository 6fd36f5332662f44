"""YAML configuration of a co-simulated system: FMUs, connections, master settings, signals,
SPEED/JOINT presets and the C&C² key elements mapped to FMU parameters, validated against the
FMUs' modelDescription on load.

    from impactsim.config import load_system
    cs = load_system(speed="medium", joint="bar")      # configs/system.yaml + configs/cc2.yaml
    result = impactsim.master.run(cs.spec)
    torque = result[cs.signals["torque"]]
"""

from .cc2 import KeyElement, Parameter
from .errors import ConfigError
from .loader import ConfiguredSystem, load_system
from .presets import DEFAULT_SYSTEM, REPO_ROOT, speed_levels
from .validate import JOINT_INTERFACE

__all__ = ["DEFAULT_SYSTEM", "JOINT_INTERFACE", "REPO_ROOT", "ConfigError", "ConfiguredSystem",
           "KeyElement", "Parameter", "load_system", "speed_levels"]
