"""FMU state: save, continue, restore, continue again gives bit-identical results."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from fmu_driver import get_real, open_fmu, vrs

OUT = ["phi1", "w2", "phi3", "w3", "contact.tau", "contact.d", "Jeff"]


def _run_cs(fmu, refs: list[int], t: float, t_end: float, h: float) -> tuple[float, np.ndarray]:
    rows = []
    n = round((t_end - t) / h)
    for i in range(n):
        fmu.doStep(t + i * h, h)
        rows.append(get_real(fmu, refs))
    return t + n * h, np.array(rows)


def _get_state(fmu, version: int):
    return fmu.getFMUstate() if version == 2 else fmu.getFMUState()


def _set_state(fmu, version: int, state) -> None:
    (fmu.setFMUstate if version == 2 else fmu.setFMUState)(state)


@pytest.mark.parametrize("serialize", [False, True], ids=["memory", "serialized"])
def test_cs_restore_is_bit_exact(fmu_any: tuple[int, Path], serialize: bool) -> None:
    version, path = fmu_any
    refs = [vrs(path)[n] for n in OUT]
    fmu = open_fmu(path, version, cs=True)
    h = 1e-5
    t1, _ = _run_cs(fmu, refs, 0.0, 0.004, h)  # just before the first impact
    state = _get_state(fmu, version)
    if serialize:
        blob = fmu.serializeFMUstate(state) if version == 2 else fmu.serializeFMUState(state)
        assert isinstance(blob, bytes) and len(blob) > 0
        (fmu.freeFMUstate if version == 2 else fmu.freeFMUState)(state)
        state = (fmu.deSerializeFMUstate(blob) if version == 2
                 else fmu.deserializeFMUState(blob))
    _, first = _run_cs(fmu, refs, t1, 0.008, h)
    _set_state(fmu, version, state)
    _, second = _run_cs(fmu, refs, t1, 0.008, h)
    assert np.count_nonzero(first[:, OUT.index("contact.tau")]) > 0
    assert first.tobytes() == second.tobytes()
    fmu.terminate()
    fmu.freeInstance()


def test_restore_into_second_instance(fmu2: Path) -> None:
    refs = [vrs(fmu2)[n] for n in OUT]
    a = open_fmu(fmu2, 2, cs=True)
    t1, _ = _run_cs(a, refs, 0.0, 0.003, 1e-5)
    blob = a.serializeFMUstate(a.getFMUstate())
    b = open_fmu(fmu2, 2, cs=True, start={"kc": 3e5})  # different parameters get overwritten
    b.setFMUstate(b.deSerializeFMUstate(blob))
    _, ra = _run_cs(a, refs, t1, 0.006, 1e-5)
    _, rb = _run_cs(b, refs, t1, 0.006, 1e-5)
    assert ra.tobytes() == rb.tobytes()


def test_parameters_in_state_and_calculated_parameter(fmu2: Path) -> None:
    names = vrs(fmu2)
    fmu = open_fmu(fmu2, 2, cs=True)
    state = fmu.getFMUstate()
    fmu.setReal([names["kc"]], [4e5])
    jeff, dc = get_real(fmu, [names["Jeff"], names["dc"]])
    assert dc == pytest.approx(2 * 0.2 * np.sqrt(4e5 * jeff), rel=1e-15)
    fmu.setFMUstate(state)
    assert get_real(fmu, [names["kc"]]) == [1e5]
    assert get_real(fmu, [names["dc"]])[0] == pytest.approx(2 * 0.2 * np.sqrt(1e5 * jeff))


def test_deserialize_rejects_foreign_bytes(fmu2: Path) -> None:
    fmu = open_fmu(fmu2, 2, cs=True)
    blob = fmu.serializeFMUstate(fmu.getFMUstate())
    with pytest.raises(Exception):  # noqa: B017 - fmpy raises a generic FMICallException
        fmu.deSerializeFMUstate(b"\0" * len(blob))
    with pytest.raises(Exception):  # noqa: B017
        fmu.deSerializeFMUstate(blob[:-8])
