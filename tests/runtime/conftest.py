import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "fmu"))

from fmu_fixtures import fmpy_logger_proxy_alive, fmu2, fmu3, fmu_any  # noqa: E402, F401
