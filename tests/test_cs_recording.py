"""The lean Co-Simulation recorder gives fmpy.simulate_fmu's samples bit for bit, including the
clipped last step and the stop-at-a-level rule of the bolted rig."""

from __future__ import annotations

from pathlib import Path

import fmpy
import numpy as np
import pytest

from impactsim.cs_recording import RecordingError, StopAt, c_loop, record_cs

FMUS = Path(__file__).resolve().parents[1] / "fmus"
BOLT = ["socket_tau", "preload", "thread_torque"]


@pytest.fixture(scope="module")
def bolted() -> tuple[str, object]:
    path = FMUS / "HammerOnBoltedJoint.fmu"
    return fmpy.extract(str(path)), fmpy.read_model_description(str(path))


def test_samples_equal_fmpy_bit_for_bit(bolted) -> None:
    unpacked, md = bolted
    # a stop time off the output grid: fmpy clips the last step, so must the recorder
    kw = dict(stop_time=0.0301, output_interval=4e-6)
    start = {"motor.n0_rpm": 16000.0, "solver.rtol": 1e-8}
    ref = fmpy.simulate_fmu(unpacked, model_description=md, fmi_type="CoSimulation",
                            start_values=dict(start), output=BOLT, **kw)
    assert c_loop() is not None  # gcc is part of the toolchain: the C loop must be in use
    for use_c in (True, False):
        got = record_cs(unpacked, md, outputs=BOLT, start_values=dict(start), use_c=use_c, **kw)
        assert got["time"][-1] == pytest.approx(0.0301, abs=1e-15) and len(got["time"]) == len(ref)
        for name in ["time", *BOLT]:
            assert np.array_equal(got[name], ref[name]), (name, use_c)
    assert np.max(np.abs(got["socket_tau"])) > 50.0  # an impact happened in the window


def test_stop_at_a_level_matches_fmpy_step_finished(bolted) -> None:
    unpacked, md = bolted
    level, margin = 2000.0, 1e-3
    reached: list[float] = []

    def step_finished(time: float, recorder) -> bool:  # noqa: ANN001
        if not reached and recorder.rows[-1][2] >= level:  # columns: time, socket_tau, preload, ...
            reached.append(time)
        return not reached or time < reached[0] + margin

    kw = dict(stop_time=0.2, output_interval=4e-6, start_values={"motor.n0_rpm": 16000.0})
    ref = fmpy.simulate_fmu(unpacked, model_description=md, fmi_type="CoSimulation", output=BOLT,
                            step_finished=step_finished, **kw)
    assert reached and ref["time"][-1] < 0.2
    for use_c in (True, False):
        got = record_cs(unpacked, md, outputs=BOLT, stop_at=StopAt("preload", level, margin), use_c=use_c,
                        **kw)
        for name in ["time", *BOLT]:
            assert np.array_equal(got[name], ref[name]), (name, use_c)
    first = np.argmax(got["preload"] >= level)
    assert got["time"][-1] >= got["time"][first] + margin > got["time"][-2]


def test_bad_requests_name_the_model_and_variable(bolted) -> None:
    unpacked, md = bolted
    with pytest.raises(RecordingError, match="no variable.*'preloda'"):
        record_cs(unpacked, md, stop_time=1e-3, output_interval=1e-4, outputs=["preloda"])
    with pytest.raises(RecordingError, match="stop_at.name 'preload' must be among the outputs"):
        record_cs(unpacked, md, stop_time=1e-3, output_interval=1e-4, outputs=["socket_tau"],
                  stop_at=StopAt("preload", 1.0))
    with pytest.raises(RecordingError, match=r"start values for \['bolt.mu_GG'\] could not be set"):
        record_cs(unpacked, md, stop_time=1e-3, output_interval=1e-4, outputs=["socket_tau"],
                  start_values={"bolt.mu_GG": 0.1})


def test_runs_in_threads_overlap(bolted, monkeypatch: pytest.MonkeyPatch) -> None:
    """One foreign call per run releases the GIL for the whole run (a loop of ctypes calls per
    step serialised two threads on it and ran slower than one): both threads are inside the C
    loop at the same time. Timing-free."""
    import threading

    unpacked, md = bolted
    inside, peak, lock = [0], [0], threading.Lock()
    fn = c_loop()

    def traced(*args):  # noqa: ANN002, ANN202
        with lock:
            inside[0] += 1
            peak[0] = max(peak[0], inside[0])
        try:
            return fn(*args)
        finally:
            with lock:
                inside[0] -= 1

    import impactsim.cs_recording as cr

    monkeypatch.setattr(cr, "c_loop", lambda: traced)
    ts = [threading.Thread(target=record_cs, args=(unpacked, md),
                           kwargs=dict(stop_time=0.2, output_interval=4e-6, outputs=BOLT))
          for _ in range(2)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    assert peak[0] == 2


def test_a_load_that_moves_the_working_directory_is_undone(bolted, tmp_path: Path, monkeypatch) -> None:
    """fmpy loads a library by chdir into its folder and back; two threads loading at once can
    leave the process in the FMU's binaries folder (a diagnosis then wrote its report there).
    record_cs serialises loads and restores the working directory whatever the loader did."""
    import os

    import fmpy as fmpy_module

    unpacked, md = bolted
    real = fmpy_module.instantiate_fmu

    def racy(*args, **kwargs):  # noqa: ANN002, ANN003, ANN202 - the loser of the race
        fmu = real(*args, **kwargs)
        os.chdir(tmp_path)
        return fmu

    monkeypatch.setattr(fmpy_module, "instantiate_fmu", racy)
    cwd = os.getcwd()
    record_cs(unpacked, md, stop_time=1e-4, output_interval=1e-5, outputs=BOLT)
    assert os.getcwd() == cwd
