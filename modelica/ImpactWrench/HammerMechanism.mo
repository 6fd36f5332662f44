within ImpactWrench;
model HammerMechanism "Impact wrench hammer mechanism FMU: C motor/battery to CSS socket; socket joint side given by inputs (C joint); C&C2 states 1, 2, 3a, 3b, 3c, 4, 5, 6a, 6b"
  extends ImpactWrench.BaseClasses.PartialHammerMechanism;
  input Real socket_phi(unit = "rad") "Joint-side angle of the socket (drive_phi of the joint)";
  input Real socket_w(unit = "rad/s") "Joint-side angular velocity of the socket (drive_w of the joint)";
  output Real socket_tau(unit = "N.m") "Torque the socket applies to the joint";
  ImpactWrench.Components.SocketOnInput socket "CSS socket with WSP socket drive (effect socket_backlash)";
equation
  socket.phi_b = socket_phi;
  socket.w_b = socket_w;
  connect(anvil.flange_b, socket.flange_a);
  socket_tau = socket.tau_s;
  annotation(Documentation(info="<html>
<p>Chain: BrushlessMotor (C motor/battery) - rotor - PlanetaryGear (CSS) - drive shaft (CSS) -
BallCam (WSP ball/V-groove) + HammerSpring (CSS) - Hammer (CSS) - JawContact (WSP jaws, and the
anvil top in 6a) - Anvil (CSS) - SocketOnInput (CSS socket, WSP socket drive) - joint (C).
Set motor.n0_rpm to 10000 / 12000 / 16000 for slow / medium / fast.</p>
</html>"));
end HammerMechanism;
