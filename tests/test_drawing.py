"""Figures drawn in the worker processes are the figures plots.py draws in the caller, and a
figure that fails there fails the caller."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from impactsim import plots
from impactsim.drawing import Drawing


def _joint_run() -> tuple[pd.DataFrame, dict[str, str]]:
    t = np.linspace(0.0, 0.6, 30001)
    df = pd.DataFrame({"time": t, "pre": 25e3 * np.clip(t / 0.55, 0, 1) ** 1.5,
                       "thr": 40.0 * np.abs(np.sin(2 * np.pi * 40 * t))})
    return df, {"preload": "pre", "thread_torque": "thr"}


def test_a_figure_drawn_in_a_worker_is_the_figure_drawn_here(tmp_path: Path) -> None:
    df, signals = _joint_run()
    here = plots.plot_joint(tmp_path / "here.png", df, signals, 25e3, 0.55)
    with Drawing(workers=1) as drawing:
        there = drawing.draw("plot_joint", tmp_path / "there.png", df, signals, 25e3, 0.55).result()
    assert there == tmp_path / "there.png"
    assert there.read_bytes() == here.read_bytes()


def test_a_failing_figure_fails_the_caller(tmp_path: Path) -> None:
    df, signals = _joint_run()
    with Drawing(workers=1) as drawing, pytest.raises(KeyError, match="preload"):
        drawing.draw("plot_joint", tmp_path / "x.png", df, {"thread_torque": "thr"}).result()
    assert not (tmp_path / "x.png").exists()
