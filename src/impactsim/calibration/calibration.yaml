# Default state-focused calibration (impactsim calibrate / validate). Every tuned quantity is a
# named FMU parameter of the hammer or joint FMU (set before initialisation) or a Monte-Carlo draw
# magnitude `draw:<FMU parameter>` (per-run log-normal draw, see scatter.py); add or remove
# entries here, nothing is hard-wired in code.
format: impactsim-calibration/1
engine:
  kind: master                       # the configured system through the co-simulation master
  system: null                       # its file (null: configs/system.yaml), as `impactsim simulate`
  joint: bar                         # the Table 1 rig: a joint preset or any joint FMU's path
  fmu: fmus/HammerOnBar.fmu          # kind: fmu runs this combined FMU instead (the reference)
  t_settle: 0.15                     # run-up to the hammer regime, excluded from the statistics
  output_interval: 2.0e-5            # 50 kHz, the paper's DAQ rate on the bar
  rtol: 1.0e-8
  fixed: {}                          # FMU start values held fixed (not calibrated)
runs:
  duration: 0.45                     # simulated seconds per run (about 11 impacts at medium)
  monte_carlo_runs: 6                # runs (draws) per point in Monte-Carlo steps
  seed0: 1000
# Phases of the per-passage quasi-random scatter sequence (modelica/README.md), drawn per run.
scatter_draws:
  spring.scatter_phase1: {low: 0.0, high: 6.283185307179586}
  spring.scatter_phase2: {low: 0.0, high: 6.283185307179586}
  spring.scatter_phase3: {low: 0.0, high: 6.283185307179586}
parameters:
  jaws.c:      {start: 0.3,    min: 0.05,  max: 1.5,    scale: log, step: 0.1,
                element: "WSP hammer jaws - anvil jaws (Hunt-Crossley damping)"}
  socket.k:    {start: 15000., min: 6000., max: 40000., scale: log, step: 0.1,
                element: "CSS socket + WSP socket drive (stiffness)"}
  spring.F0:   {start: 200.,   min: 80.,   max: 400.,   scale: log, step: 0.1,
                element: "CSS hammer spring (preload)"}
  spring.k:    {start: 4.0e4,  min: 1.5e4, max: 1.0e5,  scale: log, step: 0.1,
                element: "CSS hammer spring (rate)"}
  spring.mu_guide: {start: 0.1, min: 0.0, max: 0.4,  scale: linear, step: 0.08,
                element: "CSS hammer guidance / spring seats: Coulomb friction per unit spring force (estimate; 0 in the base model, needed for the per-passage friction scatter to act)"}
  spring.scatter_mu: {start: 1.2, min: 0.0, max: 2.5,  scale: linear, step: 0.08, scatter: true,
                element: "scatter: per-passage log-normal sigma of the guidance / ball-track friction"}
steps:
  - name: impact contact
    states: [3a, 3b, 3c]
    parameters: [jaws.c, socket.k]
    targets: [peak_mean, width_mean]
    monte_carlo: true
  - name: spring relaxation and re-acceleration
    states: ["1", "5"]
    parameters: [spring.F0, spring.k, spring.mu_guide]
    targets: [interval_mean, impact_rate]   # cycle timing: in measurement bundles, not in Table 1
  - name: scatter
    states: [3a, 3b, 3c, "6a"]
    parameters: [spring.scatter_mu]
    targets: [peak_std]
    monte_carlo: true
  - name: joint refinement
    parameters: fitted                 # everything an earlier step determined, refined together
    targets: all
    monte_carlo: true
max_nfev: 8
