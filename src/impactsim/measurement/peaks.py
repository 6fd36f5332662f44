"""Peak-statistics bundles (`impact-peaks/1`, ../shared/specs/measurement-bundle.md): where only
published statistics exist (the paper's Table 1), a bundle is a folder with `meta.yaml` alone,
holding the mean and standard deviation of the torque maxima and how many impacts they are of.
The reader checks what the spec requires and names file, line and key of the first problem."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from ..config.errors import ConfigError
from ..config.schema import load_yaml_model
from .bundle import BundleBase, BundleHeader
from .errors import MeasurementError

PEAKS_FORMAT = "impact-peaks/1"
# the rate the published maxima were found at when a bundle does not say (the paper's DAQ: 50 kHz
# on the torsional Hopkinson bar, 150 kHz on the bolted-joint rig); the simulated side of the
# bundle is sampled alike before its maxima are taken
DAQ_RATE_HZ = {"hopkinson_bar": 50e3, "bolted_joint": 150e3}


class PeakStats(BaseModel):
    model_config = ConfigDict(extra="ignore", allow_inf_nan=False)
    mean: float = Field(gt=0, description="mean of the torque maxima [N*m]")
    std: float = Field(ge=0, description="their standard deviation [N*m]")
    n_impacts: int = Field(ge=2, description="how many maxima")


class PeaksMeta(BundleHeader):
    format: Literal["impact-peaks/1"]
    peak_torque_Nm: PeakStats
    source: str | None = None
    sample_rate_hz: float | None = Field(None, gt=0, description="DAQ rate of the maxima (default: rig)")

    @model_validator(mode="after")
    def _rate(self) -> PeaksMeta:
        if self.sample_rate_hz is None:
            self.sample_rate_hz = DAQ_RATE_HZ[self.rig]
        return self


@dataclass(frozen=True)
class PeaksBundle(BundleBase):
    meta: PeaksMeta

    @property
    def peaks(self) -> PeakStats:
        return self.meta.peak_torque_Nm


def is_peaks_bundle(path: Path) -> bool:
    """A folder whose meta.yaml says `format: impact-peaks/1` (read as text: a broken file is
    the reader's to report)."""
    meta = Path(path) / "meta.yaml"
    try:
        return any(line.split("#", 1)[0].strip().replace(" ", "") == f"format:{PEAKS_FORMAT}"
                   for line in meta.read_text(encoding="utf-8", errors="replace").splitlines())
    except OSError:
        return False


def read_peaks(path: Path | str) -> PeaksBundle:
    """Read and check one peak-statistics bundle; MeasurementError names file, line and key."""
    path = Path(path)
    if not path.is_dir():
        raise MeasurementError(path, "bundle folder does not exist")
    meta = path / "meta.yaml"
    if not meta.is_file():
        raise MeasurementError(meta, "file missing (a peak-statistics bundle is a folder with meta.yaml)")
    try:
        return PeaksBundle(path.name, path, load_yaml_model(meta, PeaksMeta))
    except ConfigError as e:
        raise MeasurementError.from_config(e) from None
