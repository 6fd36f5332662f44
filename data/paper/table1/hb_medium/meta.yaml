format: impact-peaks/1
rig: hopkinson_bar
speed: medium
motor_speed_rpm: 12000
filter: {kind: bessel, order: 5, cutoff_hz: 20000}
peak_torque_Nm: {mean: 192.2, std: 20.6, n_impacts: 859}   # mean and standard deviation of the maxima
source: "paper, Table 1 (../shared/seed/hammer-mechanism-paper.txt, Sect. 3.3): HILTI SIW 22-A on the torsional Hopkinson bar, DAQ at 50 kHz, three experiments per speed"
