"""Measured data: bundles and diagnosis cases (readers with precise errors), and the measurement
chain that makes simulated signals look like measured ones (filter, sampling, noise)."""

from .bundle import Bundle, BundleMeta, FilterSpec, read_bundle
from .case import Case, read_case
from .chain import bessel_group_delay, measurement_chain
from .errors import MeasurementError
from .peaks import PeaksBundle, read_peaks

__all__ = ["Bundle", "BundleMeta", "Case", "FilterSpec", "MeasurementError", "PeaksBundle",
           "bessel_group_delay", "measurement_chain", "read_bundle", "read_case", "read_peaks"]
