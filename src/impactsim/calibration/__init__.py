"""State-focused calibration against the paper's Table 1 or measurement bundles, with
sensitivities, identifiability, scatter Monte Carlo on Dask, checkpointing and validation.

    from impactsim.calibration import load_config, Runner, calibrate, table1_targets
"""

from .config import CalibrationConfig, ConfigError, load_config
from .engine import Engine, EngineError, FmuEngine
from .execution import Evaluation, Runner, Task
from .features import MeasurementChain
from .reference import Target, bundle_targets, load_table1, table1_targets
from .steps import CalibrationResult, calibrate, signature

__all__ = ["CalibrationConfig", "CalibrationResult", "ConfigError", "Engine", "EngineError", "Evaluation",
           "FmuEngine", "MeasurementChain", "Runner", "Target", "Task", "bundle_targets", "calibrate",
           "load_config", "load_table1", "signature", "table1_targets"]
