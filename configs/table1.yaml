# Measured torque peaks on the torsional Hopkinson bar (real measurement data, not a model result).
format: impactsim-reference/1
source:
  title: >-
    Modeling dynamic mechanical system behavior using sequence modeling of embodiment function
    relations: case study on a hammer mechanism
  section: "3.3 Experimental validation of the built-up simulation model"
  table: "Table 1 Means and standard deviations of the measured torque peaks at different speeds"
  file: ../shared/seed/hammer-mechanism-paper.txt
  setup: >-
    HILTI SIW 22-A on a torsional Hopkinson bar, strain gauges + Honigmann Tensiotron TS 621,
    DAQ at 50 kHz (Sect. 2); three experiments per speed (Sect. 3.3). The paper calls the fast
    level "high" in Table 1.
quantity: torque peak
unit: N*m
speeds:
  slow:   {motor_speed_rpm: 10000, n_impacts: 366,  mean: 115.5, std: 10.6}
  medium: {motor_speed_rpm: 12000, n_impacts: 859,  mean: 192.2, std: 20.6}
  fast:   {motor_speed_rpm: 16000, n_impacts: 1016, mean: 209.0, std: 26.1}
pulse_duration:
  # The paper gives no measured pulse-duration number: only "very short (pulse duration less
  # than 0.5 ms)" (Sect. 1.2, description of the hammer mechanism) and, qualitatively, that the
  # simulated impact duration fits the measurement at medium (Fig. 15) and at slow and fast
  # (Fig. 16). So the duration is an upper bound, used as an inequality target, not a value.
  upper_bound_s: 5.0e-4
  quote: "The torque pulses generated in this way are significantly greater than the torque of the motor and very short (pulse duration less than 0.5 ms)."
  section: "1.3 Investigating a dynamic system-working principle of impact wrenches (text before Fig. 4)"
