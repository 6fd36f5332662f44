within ImpactWrench;
package Sensors "Ideal sensors (no effect on the dynamics)"

  model AngleSensor "Absolute angle of a flange (any CSS); all states"
    ImpactWrench.Interfaces.Flange_a flange "Measured flange";
    output Real phi(unit = "rad") "Angle";
  equation
    phi = flange.phi;
    flange.tau = 0;
    annotation(Documentation(info="<html>
<p>Absolute angle of a rotational flange; no torque.</p>
</html>"));
  end AngleSensor;

  model SpeedSensor "Absolute angular velocity of a flange (any CSS); all states"
    ImpactWrench.Interfaces.Flange_a flange "Measured flange";
    output Real w(unit = "rad/s") "Angular velocity";
  equation
    w = der(flange.phi);
    flange.tau = 0;
    annotation(Documentation(info="<html>
<p>Absolute angular velocity of a rotational flange; no torque.</p>
</html>"));
  end SpeedSensor;

  model PositionSensor "Absolute axial position of a translational flange (hammer travel); all states"
    ImpactWrench.Interfaces.TFlange_a flange "Measured flange";
    output Real s(unit = "m") "Position";
  equation
    s = flange.s;
    flange.f = 0;
    annotation(Documentation(info="<html>
<p>Absolute axial position of a translational flange (the hammer travel); no force.</p>
</html>"));
  end PositionSensor;

  annotation(Documentation(info="<html>
<p>Ideal sensors: they read a flange and exert nothing on it.</p>
</html>"));
end Sensors;
