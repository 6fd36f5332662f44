within ImpactWrench;
package BaseClasses "Partial assemblies shared by the FMU models and the combined examples"

  partial model PartialHammerMechanism "Impact wrench from C motor/battery to CSS anvil: motor, planetary gear, drive shaft, WSP ball/V-groove cam, spring, CSS hammer, WSP jaws, CSS anvil; C&C2 states 1-6b"
    ImpactWrench.Components.Housing housing "C user/housing (effect hand_reaction)";
    ImpactWrench.Sources.BrushlessMotor motor "C motor/battery (effect battery_sag)";
    ImpactWrench.Components.Inertia rotor(J = 1.2e-5) "CSS motor rotor";
    ImpactWrench.Components.PlanetaryGear gear "CSS planetary gear";
    ImpactWrench.Components.Inertia driveShaft(J = 4e-5) "CSS drive shaft with planet carrier";
    ImpactWrench.Components.BallCam cam "WSP ball - V-groove";
    ImpactWrench.Components.HammerSpring spring "CSS hammer spring";
    ImpactWrench.Components.Hammer hammer "CSS hammer";
    ImpactWrench.Components.JawContact jaws "WSP hammer jaws - anvil jaws";
    ImpactWrench.Components.Anvil anvil "CSS anvil (effect anvil_torsion_mode)";
    ImpactWrench.Components.TFixed axialSupport "Axial bearing of drive shaft, spring seat and anvil";
    output Real motor_speed(unit = "rad/s") "Motor (rotor) angular velocity";
    output Real hammer_speed(unit = "rad/s") "Hammer angular velocity";
    output Real anvil_speed(unit = "rad/s") "Anvil angular velocity (jaw end)";
    output Real hammer_travel(unit = "m") "Hammer axial travel (0 = fully engaged)";
    output Real engagement(unit = "m") "Jaw engagement depth = jaw height - axial travel (< 0: jumped over)";
    output Real jaw_torque(unit = "N.m") "Jaw contact torque on the anvil";
    output Real top_force(unit = "N") "Anvil-top contact force (jump-over 6a)";
    output Real spring_force(unit = "N") "Hammer spring force";
    output Real reaction_torque(unit = "N.m") "Torque the housing exerts on its holder, positive in the tightening direction (bundle column reaction_torque_Nm)";
  equation
    connect(motor.support, housing.flange);
    connect(gear.support, housing.flange);
    connect(motor.flange, rotor.flange_a);
    connect(rotor.flange_b, gear.flange_a);
    connect(gear.flange_b, driveShaft.flange_a);
    connect(driveShaft.flange_b, cam.flange_a);
    connect(cam.flange_b, hammer.flange_a);
    connect(cam.flange_t, hammer.flange_t);
    connect(cam.support_t, axialSupport.flange);
    connect(spring.flange_a, axialSupport.flange);
    connect(spring.flange_b, hammer.flange_t);
    connect(hammer.flange_b, jaws.flange_a);
    connect(jaws.flange_t, hammer.flange_t);
    connect(jaws.support_t, axialSupport.flange);
    connect(jaws.flange_b, anvil.flange_a);
    motor_speed = rotor.w;
    hammer_speed = hammer.w;
    anvil_speed = anvil.w;
    hammer_travel = hammer.x;
    engagement = jaws.d_z;
    jaw_torque = jaws.tau_c;
    top_force = if jaws.e > 0 and jaws.e < jaws.beta and jaws.d_z > 0 and jaws.d_z < jaws.d_t and jaws.d_z < jaws.d_b then jaws.f_top else 0;
    spring_force = spring.f;
    reaction_torque = housing.tau_holder;
    spring.n_pass = jaws.N_pass;
    cam.n_pass = jaws.N_pass;
    annotation(Documentation(info="<html>
<p>The impact wrench from the C motor/battery to the CSS anvil: housing (C user/housing) - BrushlessMotor - rotor - PlanetaryGear (CSS) - drive shaft (CSS) - BallCam (WSP ball/V-groove) and HammerSpring (CSS) - Hammer (CSS) - JawContact (WSP jaws, anvil top in 6a) - Anvil (CSS). The jaw passage index of the jaw contact drives the per-passage scatter of cam and spring. Outputs for the C&amp;C&sup2;-Sequence classifier: motor, hammer and anvil speed, hammer travel, engagement, jaw torque, anvil-top force, spring force; and the reaction torque on the holder (hand or fixture). Acts in all states 1&ndash;6b. The power level is <code>motor.n0_rpm</code>.</p>
</html>"));
  end PartialHammerMechanism;

  partial model PartialJoint "Joint seen from the socket: C nut/bolt side with a drive inertia; input drive_tau, outputs drive_phi, drive_w, measured_torque; C&C2 states 3a-6b"
    parameter Real J_drive(unit = "kg.m2", min = 0) = 1e-4 "Inertia at the joint drive (socket side of the joint, estimate)";
    input Real drive_tau(unit = "N.m") "Torque the socket applies to the joint";
    output Real drive_phi(unit = "rad") "Drive angle";
    output Real drive_w(unit = "rad/s") "Drive angular velocity";
    output Real measured_torque(unit = "N.m") "Torque measured by the rig";
    ImpactWrench.Sources.TorqueInput torqueIn "Socket torque from the tool";
    ImpactWrench.Components.Inertia drive(J = J_drive) "CSS drive inertia";
  equation
    torqueIn.tau = drive_tau;
    connect(torqueIn.flange, drive.flange_a);
    drive_phi = drive.phi;
    drive_w = drive.w;
    annotation(Documentation(info="<html>
<p>A joint seen from the socket (C nut/bolt side): the socket torque <code>drive_tau</code> (input) drives an inertia <code>J_drive</code> (bar end or bolt head), whose angle and speed are the outputs <code>drive_phi</code>, <code>drive_w</code>; an extending joint adds what it resists with and sets <code>measured_torque</code>, the rig's measured torque. This interface is what a swapped joint FMU must offer. <code>J_drive</code>: estimate, per joint.</p>
</html>"));
  end PartialJoint;

  annotation(Documentation(info="<html>
<p>Partial assemblies shared by the FMU models and the single-model references: the whole hammer mechanism up to the anvil, and a joint seen from the socket.</p>
</html>"));
end BaseClasses;
