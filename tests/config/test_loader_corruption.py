"""Property: a corrupted system or C&C² file either loads into a system whose every number is
finite and within the FMUs' declared bounds, or fails with ConfigError naming the file. Never
another exception, never a silently accepted NaN or inf."""

from __future__ import annotations

import math
import shutil
import tempfile
from pathlib import Path

from corruption import corrupt_text, floats_in
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from impactsim.config import REPO_ROOT, ConfigError, load_system

SETTINGS = settings(max_examples=500, deadline=None, database=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow])
CONFIGS = REPO_ROOT / "configs"
SYSTEM = (CONFIGS / "system.yaml").read_text()
CC2 = (CONFIGS / "cc2.yaml").read_text()


@SETTINGS
@given(which=st.sampled_from(["system.yaml", "cc2.yaml"]), data=st.data())
def test_corrupted_config_loads_finite_or_fails_naming_the_file(which: str, data: st.DataObject) -> None:
    text = SYSTEM if which == "system.yaml" else CC2
    corrupted = data.draw(corrupt_text(text, yaml=True))
    d = Path(tempfile.mkdtemp(prefix="corrupt-config-"))
    try:
        (d / "system.yaml").write_text(SYSTEM)
        (d / "cc2.yaml").write_text(CC2)
        (d / which).write_bytes(corrupted)
        try:
            cs = load_system(d / "system.yaml")
        except ConfigError as e:
            assert e.file is not None and Path(e.file).name in ("system.yaml", "cc2.yaml"), e
            assert str(e).startswith(e.file), str(e)
            assert "np.float" not in str(e), str(e)
            event("rejected")
            return
        event("read cleanly")
        spec = cs.spec.model_dump(mode="python")
        assert all(math.isfinite(x) for x in floats_in(spec)), spec
        for inst, values in cs.spec.parameters.items():
            for name, value in values.items():
                v = cs.infos[inst].variables[name]
                assert v.min is None or value >= v.min, (inst, name, value)
                assert v.max is None or value <= v.max, (inst, name, value)
    finally:
        shutil.rmtree(d, ignore_errors=True)
