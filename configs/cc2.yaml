# C&C² model of the impact wrench (Contact and Channel approach, paper ../shared/seed):
# key elements (WSP working surface pair, CSS channel and support structure, C connector),
# the C&C²-Sequence states in which they act (1 spring relaxation, 2 constant speed,
# 3a/3b/3c edge/partial/full impact, 4 recoil, 5 re-acceleration, 6a/6b jump-over with/without
# anvil-top contact), and their parameters mapped to FMU parameters ('instance.parameter').
# Values are given in `unit`; a different but convertible unit than the FMU's is converted.
# Sources: P paper, B physics notes, E estimate, T tuned (modelica/README.md).
description: C&C² key elements of the HILTI SIW 22-A hammer mechanism and its joints

key_elements:
  - kind: C
    name: motor / battery
    component: Sources.BrushlessMotor
    states: all
    description: >-
      brushless motor on a PWM inverter fed by the battery; the power level (presets.speed) is the
      duty (open loop, the default) or a speed set point (hammer.motor.speed_control); load peaks in 4 and 5
    params:
      battery_voltage: {var: hammer.motor.U_bat, value: 21.6, unit: V, source: E}
      nominal_voltage: {var: hammer.motor.U_nom, value: 21.6, unit: V, source: E}
      torque_speed_slope: {var: hammer.motor.d_m, value: 1.2e-3, unit: N.m.s/rad, source: E}
      torque_limit: {var: hammer.motor.tau_max, value: 100, unit: N.m, source: E}
      full_duty_speed: {var: hammer.motor.n_full_rpm, value: 18000, unit: rev/min, source: E}
      speed_gain: {var: hammer.motor.k_speed, value: 0.01, unit: s/rad, source: E}
  - kind: CSS
    name: motor rotor
    component: Components.Inertia
    states: all
    params:
      inertia: {var: hammer.rotor.J, value: 1.2e-5, unit: kg.m2, source: E}
  - kind: CSS
    name: planetary gear (WSP meshes lumped)
    component: Components.PlanetaryGear
    states: all
    params:
      ratio: {var: hammer.gear.ratio, value: 9.5, unit: "1", source: B}
      mesh_stiffness: {var: hammer.gear.k, value: 3000, unit: N.m/rad, source: E}
      mesh_damping: {var: hammer.gear.d, value: 0.3, unit: N.m.s/rad, source: E}
  - kind: CSS
    name: drive shaft and carrier
    component: Components.Inertia
    states: all
    params:
      inertia: {var: hammer.driveShaft.J, value: 4.0e-5, unit: kg.m2, source: E}
  - kind: WSP
    name: ball - V-groove (cam)
    component: Components.BallCam
    states: [1, 4, 5, 6a, 6b]
    description: converts relative hammer rotation into axial travel (lead), compliant contact
    params:
      lead: {var: hammer.cam.lead, value: 4.0, unit: mm/rad, source: E}
      v_bottom_rounding: {var: hammer.cam.eps, value: 0.02, unit: rad, source: E}
      contact_stiffness: {var: hammer.cam.k, value: 5.0e7, unit: N/m, source: E}
      hunt_crossley_damping: {var: hammer.cam.c, value: 0.05, unit: s/m, source: E}
  - kind: CSS
    name: hammer spring (WSP seats)
    component: Components.HammerSpring
    states: [1, 4, 5]
    description: stores energy in 4 and 5, releases it in 1
    params:
      preload: {var: hammer.spring.F0, value: 200, unit: N, source: T}
      rate: {var: hammer.spring.k, value: 40, unit: N/mm, source: T}
      damping: {var: hammer.spring.c, value: 20, unit: N.s/m, source: E}
  - kind: CSS
    name: hammer
    component: Components.Hammer
    states: all
    params:
      inertia: {var: hammer.hammer.J, value: 1.0e-4, unit: kg.m2, source: B}
      mass: {var: hammer.hammer.m, value: 0.3, unit: kg, source: E}
  - kind: WSP
    name: hammer jaws - anvil jaws
    component: Components.JawContact
    states: [3a, 3b, 3c, 4]
    description: impact faces; stiffness scales with the engagement (edge/partial/full impact)
    params:
      jaw_radius: {var: hammer.jaws.r, value: 18, unit: mm, source: E}
      jaw_height: {var: hammer.jaws.h, value: 4.0, unit: mm, source: E}
      jaw_angle: {var: hammer.jaws.beta, value: 1.75, unit: rad, source: E}
      initial_gap: {var: hammer.jaws.phi_gap0, value: 1.2, unit: rad, source: E}
      contact_stiffness: {var: hammer.jaws.k, value: 4.0e10, unit: N/m^1.5, source: T}
      contact_exponent: {var: hammer.jaws.n, value: 1.5, unit: "1", source: B}
      hunt_crossley_damping: {var: hammer.jaws.c, value: 0.3, unit: s/m, source: T}
  - kind: WSP
    name: hammer jaw bottom - anvil top
    component: Components.JawContact
    states: [6a]
    description: friction contact while the hammer jumps over the anvil jaws
    params:
      friction_coefficient: {var: hammer.jaws.mu_top, value: 0.15, unit: "1", source: E}
      friction_regularisation: {var: hammer.jaws.w_reg, value: 0.5, unit: rad/s, source: E}
  - kind: CSS
    name: anvil / output shaft
    component: Components.Anvil
    states: [3a, 3b, 3c, 4, 6a]
    params:
      inertia: {var: hammer.anvil.J, value: 2.0e-5, unit: kg.m2, source: E}
  - kind: CSS
    name: socket (WSP socket drive)
    component: Components.SocketOnInput
    states: [3a, 3b, 3c, 4]
    params:
      stiffness: {var: hammer.socket.k, value: 15000, unit: N.m/rad, source: T}
      damping: {var: hammer.socket.d, value: 1.0, unit: N.m.s/rad, source: T}
  - kind: C
    name: user / housing
    component: Components.Housing
    states: all
    description: reaction torque into the hand (only fed back with the hand_reaction effect)
    params: {}
  - kind: CSS
    name: measuring bar (C clamp beyond)
    component: Components.BarImpedance
    states: [3a, 3b, 3c, 4, 6a]
    joints: [bar]
    description: torsional wave impedance Z = rho c J_p, no reflections
    params:
      diameter: {var: joint.bar.d_bar, value: 33, unit: mm, source: T}
      density: {var: joint.bar.rho, value: 7850, unit: kg/m3, source: steel}
      shear_modulus: {var: joint.bar.G, value: 80, unit: GPa, source: steel}
      bar_end_inertia: {var: joint.J_drive, value: 5.0e-5, unit: kg.m2, source: E}
  - kind: WSP
    name: thread
    component: Components.ThreadedJoint
    states: [3a, 3b, 3c, 4, 5, 6a, 6b]
    joints: [bolted]
    description: turns in 3a-3c, sticks in 4-6b (regularised Coulomb friction, VDI 2230)
    params:
      pitch: {var: joint.bolt.P, value: 1.5, unit: mm, source: B}
      pitch_diameter: {var: joint.bolt.d2, value: 9.026, unit: mm, source: B}
      friction_coefficient: {var: joint.bolt.mu_G, value: 0.0923, unit: "1", source: P}
      viscous_damping: {var: joint.bolt.d_thread, value: 0.6, unit: N.m.s/rad, source: P}
      friction_regularisation: {var: joint.bolt.w_reg, value: 0.1, unit: rad/s, source: E}
  - kind: WSP
    name: bolt head - clamped part
    component: Components.ThreadedJoint
    states: [3a, 3b, 3c, 4, 5, 6a, 6b]
    joints: [bolted]
    params:
      friction_diameter: {var: joint.bolt.D_Km, value: 12.8, unit: mm, source: B}
      friction_coefficient: {var: joint.bolt.mu_K, value: 0.12, unit: "1", source: E}
      viscous_damping: {var: joint.bolt.d_head, value: 0.0, unit: N.m.s/rad, source: E}
  - kind: CSS
    name: bolt and clamped parts
    component: Components.ThreadedJoint
    states: [3a, 3b, 3c, 4, 5, 6a, 6b]
    joints: [bolted]
    params:
      bolt_stiffness: {var: joint.bolt.k_b, value: 2.5e8, unit: N/m, source: E}
      clamped_parts_stiffness: {var: joint.bolt.k_p, value: 5.0e8, unit: N/m, source: T}
      bolt_head_inertia: {var: joint.J_drive, value: 1.0e-4, unit: kg.m2, source: E}
  - kind: CSS
    name: joint rate (ISO 5393, WSP thread/head lumped)
    component: Components.JointRate
    states: [3a, 3b, 3c, 4, 5, 6a, 6b]
    joints: [hard, soft]
    description: hard joint reaches the target torque at 30 deg, soft at 720 deg after snug
    params:
      target_torque: {var: joint.joint.T_target, value: 200, unit: N.m, source: E}
      elastic_share: {var: joint.joint.alpha, value: 0.2, unit: "1", source: E}
      damping: {var: joint.joint.d, value: 0.1, unit: N.m.s/rad, source: E}
      friction_regularisation: {var: joint.joint.w_reg, value: 0.1, unit: rad/s, source: E}
      drive_inertia: {var: joint.J_drive, value: 1.0e-4, unit: kg.m2, source: E}
  - kind: CSS
    name: hard joint angle
    component: Components.JointRate
    states: [3a, 3b, 3c, 4, 5, 6a, 6b]
    joints: [hard]
    params:
      target_angle: {var: joint.joint.theta_target, value: 30, unit: deg, source: B}
  - kind: CSS
    name: soft joint angle
    component: Components.JointRate
    states: [3a, 3b, 3c, 4, 5, 6a, 6b]
    joints: [soft]
    params:
      target_angle: {var: joint.joint.theta_target, value: 720, unit: deg, source: B}

# Unmodelled effects: Boolean switches of the FMUs, all off by default (off = base model exactly).
effects:
  battery_sag:
    enabled: false
    switch: hammer.motor.battery_sag
    key_element: motor / battery
    description: battery voltage drops with the drawn energy
    params:
      sag: {var: hammer.motor.sag_V_per_kJ, value: 20, unit: V/kJ}
  socket_backlash:
    enabled: false
    switch: hammer.socket.socket_backlash
    key_element: socket (WSP socket drive)
    description: dead zone of the square drive in the socket
    params:
      backlash: {var: hammer.socket.b, value: 0.02, unit: rad}
      damping_fade_in: {var: hammer.socket.phi_damp, value: 1.0e-4, unit: rad}
      flank_damping: {var: hammer.socket.d_flank, value: 1.0, unit: N.m.s/rad}
  jaw_edge_contact:
    enabled: false
    switch: hammer.jaws.jaw_edge_contact
    key_element: hammer jaws - anvil jaws
    description: chamfered jaw edges, soft edge impacts
    params:
      chamfer: {var: hammer.jaws.edge_chamfer, value: 0.8, unit: mm}
  anvil_torsion_mode:
    enabled: false
    switch: hammer.anvil.anvil_torsion_mode
    key_element: anvil / output shaft
    description: torsional mode between the anvil jaws and the square drive
    params:
      jaw_fraction: {var: hammer.anvil.jaw_fraction, value: 0.6, unit: "1"}
      stiffness: {var: hammer.anvil.k_t, value: 3.0e4, unit: N.m/rad}
      damping: {var: hammer.anvil.d_t, value: 0.05, unit: N.m.s/rad}
  hand_reaction:
    enabled: false
    switch: hammer.housing.hand_reaction
    key_element: user / housing
    description: the housing turns against the hand
    params:
      housing_inertia: {var: hammer.housing.J_housing, value: 0.02, unit: kg.m2}
      hand_stiffness: {var: hammer.housing.k_hand, value: 150, unit: N.m/rad}
      hand_damping: {var: hammer.housing.d_hand, value: 2, unit: N.m.s/rad}
  thread_friction_preload:
    enabled: false
    switch: joint.bolt.thread_friction_preload
    key_element: thread
    joints: [bolted]
    description: thread friction rises with the preload
    params:
      rise: {var: joint.bolt.tfp_rise, value: 0.3, unit: "1"}
      force_scale: {var: joint.bolt.tfp_F, value: 10, unit: kN}
  stribeck_thread:
    enabled: false
    switch: joint.bolt.stribeck_thread
    key_element: thread
    joints: [bolted]
    description: Stribeck peak of the thread friction at low sliding speed
    params:
      peak: {var: joint.bolt.stribeck_peak, value: 0.6, unit: "1"}
      speed: {var: joint.bolt.stribeck_w, value: 3, unit: rad/s}
  head_misalignment:
    enabled: false
    switch: joint.bolt.head_misalignment
    key_element: bolt head - clamped part
    joints: [bolted]
    description: misaligned head contact, preload builds up only after a rotation
    params:
      angle: {var: joint.bolt.mis_phi, value: 0.1, unit: rad}
