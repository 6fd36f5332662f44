# impactsim system: the hammer mechanism of the impact wrench drives a joint through the socket.
# Paths are relative to this file's directory, else to the repository root.
description: impact wrench (HILTI SIW 22-A hammer mechanism) on a joint, coupled at the socket

fmus:
  hammer: fmus/HammerMechanism.fmu
  # JOINT preset (bolted | bar | hard | soft, see presets.joint) or the path of any joint FMU
  # offering drive_tau (input), drive_phi, drive_w, measured_torque (outputs): swap it here.
  joint: bolted

speed: medium                     # SPEED preset (slow | medium | fast, see presets.speed)
cc2: cc2.yaml                     # C&C² key elements -> FMU parameters, effects

# 'source -> destination': an output of one instance into an input of another
connections:
  - hammer.socket_tau -> joint.drive_tau
  - joint.drive_phi -> hammer.socket_phi
  - joint.drive_w -> hammer.socket_w

master:
  algorithm: adaptive             # jacobi | gauss_seidel | adaptive | strong
  kinds: {hammer: cs, joint: cs}  # cs: the FMU's own solver; me: the master's local solver
  settings:                       # impactsim.master.Settings
    step: 5.0e-6                  # communication step [s] (fixed step; first step for adaptive)
    extrapolation: 1              # linear input extrapolation (the joint sees a torque ramp)
    exchange: consistent
    error_estimate: prediction    # adaptive: extrapolated vs exchanged inputs, no extra step
    rtol: 1.0e-4                  # adaptive: 0.25 % worst peak error vs strong coupling
    h_max: 5.0e-4                 # adaptive: long steps between impacts, refined inside them
  # The socket is a power bond (torque one way, speed back); declaring it records its energy
  # residual, the co-simulation's energy error (ECCO), and lets error_estimate: energy | both use
  # it. Off by default: it moves the run from the flat ctypes loop to the generic one (~3x slower).
  power_bonds: []
  #  - effort: hammer.socket_tau -> joint.drive_tau
  #    flow: joint.drive_w -> hammer.socket_w

start_time: 0.0
duration: 1.0                     # [s], unless the joint preset says otherwise

# role -> instance.variable; joint presets add their own (torque, preload, ...)
signals:
  socket_tau: hammer.socket_tau
  motor_w: hammer.motor_speed
  hammer_w: hammer.hammer_speed
  anvil_w: hammer.anvil_speed
  travel: hammer.hammer_travel
  engagement: hammer.engagement
  jaw_torque: hammer.jaw_torque
  top_force: hammer.top_force
  spring_force: hammer.spring_force
  drive_phi: joint.drive_phi
  drive_w: joint.drive_w
outputs: []                       # further recorded variables ('instance.var')

presets:
  speed:                          # power level of the tool (paper: three levels)
    parameter: hammer.motor.n0_rpm
    unit: rpm
    levels: {slow: 10000, medium: 12000, fast: 16000}
  joint:
    bolted:
      fmu: fmus/BoltedJoint.fmu
      description: M10 bolted joint (VDI 2230), tightened until 25 kN preload
      rig: bolted_joint           # bundles of this rig (impact-measurement/1 `rig`) run here
      duration: 1.5
      stop_when: joint.preload >= 25 kN
      signals:
        torque: joint.measured_torque
        preload: joint.preload
        thread_torque: joint.thread_torque
        head_torque: joint.head_torque
    bar:
      fmu: fmus/HopkinsonBar.fmu
      description: Hopkinson measuring bar, the Table 1 test (1 s)
      rig: hopkinson_bar
      duration: 1.0
      signals:
        torque: joint.measured_torque
    hard:
      fmu: fmus/HardJoint.fmu
      description: ISO 5393 hard joint (200 N.m at 30 deg after snug)
      duration: 0.5
      signals:
        torque: joint.measured_torque
    soft:
      fmu: fmus/SoftJoint.fmu
      description: ISO 5393 soft joint (200 N.m at 720 deg after snug)
      duration: 1.0
      signals:
        torque: joint.measured_torque
  custom_joint:                   # a joint given as an FMU path
    fmu: ""
    signals:
      torque: joint.measured_torque
