"""Measured data: bundles and diagnosis cases (readers with precise errors), and the measurement
chain that makes simulated signals look like measured ones (filter, sampling, noise)."""

from ..lazy import exports

_WHERE = {"Bundle": "bundle", "BundleMeta": "bundle", "FilterSpec": "bundle",
          "read_bundle": "bundle", "Case": "case", "read_case": "case",
          "bessel_group_delay": "chain", "measurement_chain": "chain",
          "MeasurementChain": "chain", "noise_floor": "chain",
          "MeasurementError": "errors", "PeaksBundle": "peaks", "read_peaks": "peaks"}
__all__ = sorted(_WHERE)
__getattr__ = exports(__name__, _WHERE)
