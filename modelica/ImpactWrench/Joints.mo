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
    annotation(Documentation(info="<html>
<p>The ISO 16047 bolted-joint rig (paper Sect. 2.3) as an FMU: bolt head inertia and <code>Components.ThreadedJoint</code>. <code>measured_torque</code> is the socket torque on the bolt head, where the rig's transducer sits; <code>preload</code>, <code>thread_torque</code> (nut side) and <code>head_torque</code> are the rig's other signals. Effects: <code>thread_friction_preload</code>, <code>stribeck_thread</code>, <code>head_misalignment</code>. States 3a&ndash;3c (turning), 4&ndash;6b (sticking).</p>
</html>"));
  end BoltedJoint;

  model HopkinsonBar "Torsional Hopkinson measuring bar (CSS bar, C clamp beyond): wave impedance Z = rho c Ip plus bar-end inertia; measured_torque = torque transmitted into the bar; C&C2 states 3a-3c, 4, 6a"
    extends ImpactWrench.BaseClasses.PartialJoint(J_drive = 5e-5);
    ImpactWrench.Components.BarImpedance bar "CSS measuring bar";
  equation
    connect(drive.flange_b, bar.flange);
    measured_torque = bar.tau;
    annotation(Documentation(info="<html>
<p>The torsional Hopkinson bar (paper Sect. 2.2) as an FMU: bar-end inertia and <code>Components.BarImpedance</code>; <code>measured_torque</code> is the torque transmitted into the bar, the quantity of Table 1. States 3a&ndash;3c, 4, 6a.</p>
</html>"));
  end HopkinsonBar;

  model HardJoint "ISO 5393 hard joint (WSP thread/head lumped): target torque within 30 deg after snug; C&C2 states 3a-6b"
    extends ImpactWrench.BaseClasses.PartialJoint(J_drive = 1e-4);
    ImpactWrench.Components.JointRate joint(theta_target = pi / 6) "Joint rate element";
  equation
    connect(drive.flange_b, joint.flange);
    measured_torque = joint.tau;
    annotation(Documentation(info="<html>
<p>ISO 5393 hard joint: the target torque is reached within 30 deg after snug (<code>Components.JointRate</code>).</p>
</html>"));
  end HardJoint;

  model SoftJoint "ISO 5393 soft joint (WSP thread/head lumped): target torque within 720 deg after snug; C&C2 states 3a-6b"
    extends ImpactWrench.BaseClasses.PartialJoint(J_drive = 1e-4);
    ImpactWrench.Components.JointRate joint(theta_target = 4 * pi) "Joint rate element";
  equation
    connect(drive.flange_b, joint.flange);
    measured_torque = joint.tau;
    annotation(Documentation(info="<html>
<p>ISO 5393 soft joint: the target torque is reached within 720 deg after snug (<code>Components.JointRate</code>).</p>
</html>"));
  end SoftJoint;

  annotation(Documentation(info="<html>
<p>The joint FMUs (C nut/bolt side of the tool), interchangeable behind one interface: input <code>drive_tau</code>, outputs <code>drive_phi</code>, <code>drive_w</code>, <code>measured_torque</code>. The torsional Hopkinson bar is the rig of Table 1; the bolted joint the rig of the paper's tightening experiment; hard and soft joints are the ISO 5393 reference loads.</p>
</html>"));
end Joints;
