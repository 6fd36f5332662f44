"""State-focused calibration against the paper's Table 1 or measurement bundles, with
sensitivities, identifiability, scatter Monte Carlo on Dask, checkpointing and validation.

    from impactsim.calibration import load_config, Runner, calibrate, table1_targets
"""

from ..lazy import exports

_WHERE = {"CalibrationConfig": "config", "ConfigError": "config", "load_config": "config",
          "Engine": "engine", "EngineError": "engine", "FmuEngine": "engine",
          "Evaluation": "execution", "Runner": "execution", "Task": "execution",
          "Target": "reference", "bundle_targets": "reference",
          "load_table1": "reference", "table1_targets": "reference",
          "CalibrationResult": "steps", "calibrate": "steps", "signature": "steps"}
__all__ = sorted(_WHERE)
__getattr__ = exports(__name__, _WHERE)
