"""impactsim: co-simulation of impact-wrench FMUs."""
