within ImpactWrench;
package Joints "Joint FMUs (C nut/bolt side of the tool): input drive_tau, outputs drive_phi, drive_w, measured_torque"

  model BoltedJoint "ISO 16047 bolted-joint rig after Japing et al.: M10x1.5 8.8, WSP thread and WSP head friction, CSS bolt/clamped parts; effects thread_friction_preload, stribeck_thread, head_misalignment; C&C2 states 3a-3c (turning), 4-6b (sticking)"
    extends ImpactWrench.BaseClasses.PartialJoint(J_drive = 1e-4);
    ImpactWrench.Components.ThreadedJoint bolt "WSP thread + WSP head + CSS bolt/clamped parts";
    output Real preload(unit = "N") "Bolt preload (clamp force)";
    output Real thread_torque(unit = "N.m") "Thread torque (nut side)";
    output Real head_torque(unit = "N.m") "Head friction torque";
  equation
    connect(drive.flange_b, bolt.flange);
    // the rig's torque transducer sits between socket and bolt head (bundle column torque_Nm)
    measured_torque = drive_tau;
    preload = bolt.F;
    thread_torque = bolt.thread_torque;
    head_torque = bolt.head_torque;
  end BoltedJoint;

  model HopkinsonBar "Torsional Hopkinson measuring bar (CSS bar, C clamp beyond): wave impedance Z = rho c Ip plus bar-end inertia; measured_torque = torque transmitted into the bar; C&C2 states 3a-3c, 4, 6a"
    extends ImpactWrench.BaseClasses.PartialJoint(J_drive = 5e-5);
    ImpactWrench.Components.BarImpedance bar "CSS measuring bar";
  equation
    connect(drive.flange_b, bar.flange);
    measured_torque = bar.tau;
  end HopkinsonBar;

  model HardJoint "ISO 5393 hard joint (WSP thread/head lumped): target torque within 30 deg after snug; C&C2 states 3a-6b"
    constant Real pi = 3.141592653589793;
    extends ImpactWrench.BaseClasses.PartialJoint(J_drive = 1e-4);
    ImpactWrench.Components.JointRate joint(theta_target = pi / 6) "Joint rate element";
  equation
    connect(drive.flange_b, joint.flange);
    measured_torque = joint.tau;
  end HardJoint;

  model SoftJoint "ISO 5393 soft joint (WSP thread/head lumped): target torque within 720 deg after snug; C&C2 states 3a-6b"
    constant Real pi = 3.141592653589793;
    extends ImpactWrench.BaseClasses.PartialJoint(J_drive = 1e-4);
    ImpactWrench.Components.JointRate joint(theta_target = 4 * pi) "Joint rate element";
  equation
    connect(drive.flange_b, joint.flange);
    measured_torque = joint.tau;
  end SoftJoint;

end Joints;
