within ;
package ImpactWrenchTests "Test models for tests/models: the ImpactWrench components with energy integrators and simple sources"

  model EnergyHammerOnBar "HammerOnBar with, per component, the integrated port power E_in and dissipated energy E_loss (balance: E_stored - E_stored(0) + E_loss = E_in)"
    extends ImpactWrench.Examples.HammerOnBar;
    Real w_sq(unit = "rad/s") "Speed of the anvil square drive (jaw end unless anvil_torsion_mode)";
    Real E_in_motor(start = 0, fixed = true) "Electrical plus flange energy into the motor";
    Real E_loss_motor(start = 0, fixed = true);
    Real E_in_rotor(start = 0, fixed = true);
    Real E_in_gear(start = 0, fixed = true);
    Real E_loss_gear(start = 0, fixed = true);
    Real E_in_driveShaft(start = 0, fixed = true);
    Real E_in_cam(start = 0, fixed = true);
    Real E_loss_cam(start = 0, fixed = true);
    Real E_in_spring(start = 0, fixed = true);
    Real E_loss_spring(start = 0, fixed = true);
    Real E_in_hammer(start = 0, fixed = true);
    Real E_in_jaws(start = 0, fixed = true);
    Real E_loss_jaws(start = 0, fixed = true);
    Real E_in_anvil(start = 0, fixed = true);
    Real E_loss_anvil(start = 0, fixed = true);
    Real E_in_socket(start = 0, fixed = true);
    Real E_loss_socket(start = 0, fixed = true);
    Real E_in_barEnd(start = 0, fixed = true);
    Real E_in_bar(start = 0, fixed = true);
    Real E_loss_bar(start = 0, fixed = true);
    Real E_in_housing(start = 0, fixed = true);
    Real E_loss_housing(start = 0, fixed = true);
  equation
    w_sq = if anvil.anvil_torsion_mode then anvil.w2 else anvil.w;
    der(E_in_motor) = motor.P_el + motor.flange.tau * rotor.w + motor.support.tau * housing.flange.w;
    der(E_loss_motor) = motor.P_loss;
    der(E_in_rotor) = (rotor.flange_a.tau + rotor.flange_b.tau) * rotor.w;
    der(E_in_gear) = gear.flange_a.tau * rotor.w + gear.flange_b.tau * driveShaft.w + gear.support.tau * housing.flange.w;
    der(E_loss_gear) = gear.P_loss;
    der(E_in_driveShaft) = (driveShaft.flange_a.tau + driveShaft.flange_b.tau) * driveShaft.w;
    der(E_in_cam) = cam.flange_a.tau * driveShaft.w + cam.flange_b.tau * hammer.w + cam.flange_t.f * hammer.v;
    der(E_loss_cam) = cam.P_loss;
    der(E_in_spring) = spring.flange_b.f * hammer.v;
    der(E_loss_spring) = spring.P_loss;
    der(E_in_hammer) = (hammer.flange_a.tau + hammer.flange_b.tau) * hammer.w + hammer.flange_t.f * hammer.v;
    der(E_in_jaws) = jaws.flange_a.tau * hammer.w + jaws.flange_b.tau * anvil.w + jaws.flange_t.f * hammer.v;
    der(E_loss_jaws) = jaws.P_loss;
    der(E_in_anvil) = anvil.flange_a.tau * anvil.w + anvil.flange_b.tau * w_sq;
    der(E_loss_anvil) = anvil.P_loss;
    der(E_in_socket) = socket.flange_a.tau * w_sq + socket.flange_b.tau * barEnd.w;
    der(E_loss_socket) = socket.P_loss;
    der(E_in_barEnd) = (barEnd.flange_a.tau + barEnd.flange_b.tau) * barEnd.w;
    der(E_in_bar) = bar.flange.tau * barEnd.w;
    der(E_loss_bar) = bar.P_loss;
    der(E_in_housing) = housing.flange.tau * housing.flange.w;
    der(E_loss_housing) = housing.P_loss;
  end EnergyHammerOnBar;

  model SpeedRamp "Flange turned at a prescribed speed a t (a position source with its angle and speed as states)"
    parameter Real a(unit = "rad/s2") = 1 "Angular acceleration";
    ImpactWrench.Interfaces.Flange_a flange "Driven flange";
    Real phi(unit = "rad", start = 0, fixed = true) "Angle";
    Real w(unit = "rad/s", start = 0, fixed = true) "Speed";
  equation
    der(phi) = w;
    der(w) = a;
    flange.phi = phi;
  end SpeedRamp;

  model MotorLine "The motor with its stator grounded and its rotor driven at a prescribed speed ramp w = w_end t / t_end: the torque-speed line of a level law, point by point"
    parameter Real w_end(unit = "rad/s") = 2200 "Rotor speed at t_end (above every no-load speed)";
    parameter Real t_end(unit = "s") = 1 "Duration of the ramp";
    ImpactWrench.Sources.BrushlessMotor motor "Motor under test";
    SpeedRamp ramp(a = w_end / t_end) "Rotor drive";
    ImpactWrench.Components.Housing housing "Stator, grounded";
    Real w(unit = "rad/s") "Prescribed rotor speed";
    Real tau(unit = "N.m") "Motor torque on the rotor";
  equation
    connect(motor.support, housing.flange);
    connect(motor.flange, ramp.flange);
    w = ramp.w;
    tau = motor.tau_m;
  end MotorLine;

  model PulseTrain "Smooth torque pulses like an impact wrench's: peak * max(0, sin(2 pi f t))^p (p = 400 at 40 Hz: about 0.8 ms above 10 % of the peak)"
    constant Real pi = 3.141592653589793;
    parameter Real peak(unit = "N.m") = 400 "Pulse peak";
    parameter Real f(unit = "Hz") = 40 "Pulse rate";
    parameter Real p = 400 "Sharpness exponent";
    Real tau(unit = "N.m") "Pulse torque";
  equation
    tau = peak * max(0, sin(2 * pi * f * time)) ^ p;
  end PulseTrain;

  model EnergyJoints "The four joints, all driven by the same torque pulse train, with energy integrators of each drive inertia and joint element (one FMU for all joint balances)"
    ImpactWrench.Joints.BoltedJoint bolted "Bolted joint (effects switchable)";
    ImpactWrench.Joints.HardJoint hard "ISO 5393 hard joint";
    ImpactWrench.Joints.SoftJoint soft "ISO 5393 soft joint";
    ImpactWrench.Joints.HopkinsonBar bar "Torsional Hopkinson bar";
    PulseTrain src(peak = 300, f = 40);
    Real E_in_bolted_drive(start = 0, fixed = true);
    Real E_in_bolted_bolt(start = 0, fixed = true);
    Real E_loss_bolted_bolt(start = 0, fixed = true);
    Real E_in_hard_drive(start = 0, fixed = true);
    Real E_in_hard_joint(start = 0, fixed = true);
    Real E_loss_hard_joint(start = 0, fixed = true);
    Real E_in_soft_drive(start = 0, fixed = true);
    Real E_in_soft_joint(start = 0, fixed = true);
    Real E_loss_soft_joint(start = 0, fixed = true);
    Real E_in_bar_drive(start = 0, fixed = true);
    Real E_in_bar_bar(start = 0, fixed = true);
    Real E_loss_bar_bar(start = 0, fixed = true);
  equation
    bolted.drive_tau = src.tau;
    hard.drive_tau = src.tau;
    soft.drive_tau = src.tau;
    bar.drive_tau = src.tau;
    der(E_in_bolted_drive) = (bolted.drive.flange_a.tau + bolted.drive.flange_b.tau) * bolted.drive.w;
    der(E_in_bolted_bolt) = bolted.bolt.flange.tau * bolted.drive.w;
    der(E_loss_bolted_bolt) = bolted.bolt.P_loss;
    der(E_in_hard_drive) = (hard.drive.flange_a.tau + hard.drive.flange_b.tau) * hard.drive.w;
    der(E_in_hard_joint) = hard.joint.flange.tau * hard.drive.w;
    der(E_loss_hard_joint) = hard.joint.P_loss;
    der(E_in_soft_drive) = (soft.drive.flange_a.tau + soft.drive.flange_b.tau) * soft.drive.w;
    der(E_in_soft_joint) = soft.joint.flange.tau * soft.drive.w;
    der(E_loss_soft_joint) = soft.joint.P_loss;
    der(E_in_bar_drive) = (bar.drive.flange_a.tau + bar.drive.flange_b.tau) * bar.drive.w;
    der(E_in_bar_bar) = bar.bar.flange.tau * bar.drive.w;
    der(E_loss_bar_bar) = bar.bar.P_loss;
  end EnergyJoints;

end ImpactWrenchTests;
