within ImpactWrench;
package Sensors "Ideal sensors (no effect on the dynamics)"

  model AngleSensor "Absolute angle of a flange (any CSS); all states"
    ImpactWrench.Interfaces.Flange_a flange "Measured flange";
    output Real phi(unit = "rad") "Angle";
  equation
    phi = flange.phi;
    flange.tau = 0;
  end AngleSensor;

  model SpeedSensor "Absolute angular velocity of a flange (any CSS); all states"
    ImpactWrench.Interfaces.Flange_a flange "Measured flange";
    output Real w(unit = "rad/s") "Angular velocity";
  equation
    w = der(flange.phi);
    flange.tau = 0;
  end SpeedSensor;

  model PositionSensor "Absolute axial position of a translational flange (hammer travel); all states"
    ImpactWrench.Interfaces.TFlange_a flange "Measured flange";
    output Real s(unit = "m") "Position";
  equation
    s = flange.s;
    flange.f = 0;
  end PositionSensor;

end Sensors;
