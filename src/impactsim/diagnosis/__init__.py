"""Sim-to-real gap diagnosis: segmentation of measured (and measurement-chained simulated)
signals into impact cycles and C&C²-Sequence states, features with their measured scatter, the
localisation of the gap, the ranking of candidate effects, and the report."""
