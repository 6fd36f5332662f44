package MasterTests "Split models for co-simulation master tests"
  model MassA "Mass 1 on a spring to ground, with the coupling spring-damper to mass 2"
    parameter Real J = 1 "inertia of mass 1";
    parameter Real k = 100 "stiffness of the spring to ground";
    parameter Real c = 400 "coupling stiffness";
    parameter Real d = 2 "coupling damping";
    parameter Real phi0 = 0.1 "initial angle";
    input Real port_phi(start = 0) "angle of mass 2";
    input Real port_w(start = 0) "speed of mass 2";
    output Real port_tau "coupling torque acting on mass 2";
    output Real phi "angle of mass 1";
    output Real w "speed of mass 1";
    Real x(start = phi0, fixed = true);
    Real v(start = 0, fixed = true);
  equation
    der(x) = v;
    port_tau = c * (x - port_phi) + d * (v - port_w);
    J * der(v) = -k * x - port_tau;
    phi = x;
    w = v;
  end MassA;

  model MassB "Mass 2 on a spring to ground, driven by the coupling torque"
    parameter Real J = 0.5 "inertia of mass 2";
    parameter Real k = 50 "stiffness of the spring to ground";
    parameter Real phi0 = 0 "initial angle";
    input Real tau(start = 0) "coupling torque";
    output Real phi "angle";
    output Real w "speed";
    Real x(start = phi0, fixed = true);
    Real v(start = 0, fixed = true);
  equation
    der(x) = v;
    J * der(v) = tau - k * x;
    phi = x;
    w = v;
  end MassB;

  model MassBFailing "MassB whose output becomes NaN (sqrt of a negative number) after t_fail"
    parameter Real J = 0.5 "inertia of mass 2";
    parameter Real k = 50 "stiffness of the spring to ground";
    parameter Real t_fail = 0.3 "time from which the output is NaN";
    input Real tau(start = 0) "coupling torque";
    output Real phi "angle";
    output Real w "speed";
    Real x(start = 0, fixed = true);
    Real v(start = 0, fixed = true);
  equation
    der(x) = v;
    J * der(v) = tau - k * x;
    phi = x + 1e-12 * sqrt(t_fail - time);
    w = v;
  end MassBFailing;

  model Hammer "Hammer on a soft spring, forced near resonance, hitting the socket through a stiff contact"
    parameter Real J = 2e-4 "hammer inertia";
    parameter Real k = 8 "spring to ground";
    parameter Real T0 = 1.5 "forcing amplitude";
    parameter Real f = 40 "forcing frequency";
    parameter Real kc = 5e4 "contact stiffness";
    parameter Real dc = 1 "contact damping";
    parameter Real gap = 0.02 "free angle before contact";
    input Real socket_phi(start = 0) "socket angle";
    input Real socket_w(start = 0) "socket speed";
    output Real socket_tau "contact torque acting on the socket";
    output Real hammer_w "hammer speed";
    Real phi(start = 0, fixed = true);
    Real w(start = 0, fixed = true);
    Real delta "contact penetration";
  equation
    der(phi) = w;
    delta = phi - socket_phi - gap;
    socket_tau = if delta > 0 then kc * delta + dc * (w - socket_w) else 0;
    J * der(w) = T0 * sin(6.283185307179586 * f * time) - k * phi - socket_tau;
    hammer_w = w;
  end Hammer;

  model Socket "Socket and bolted joint: inertia on a stiff damped spring"
    parameter Real J = 5e-4 "socket inertia";
    parameter Real k = 2e3 "joint stiffness";
    parameter Real d = 0.3 "joint damping";
    input Real drive_tau(start = 0) "torque from the hammer";
    output Real drive_phi "angle";
    output Real drive_w "speed";
    output Real measured_torque "torque in the joint spring";
    Real phi(start = 0, fixed = true);
    Real w(start = 0, fixed = true);
  equation
    der(phi) = w;
    J * der(w) = drive_tau - k * phi - d * w;
    drive_phi = phi;
    drive_w = w;
    measured_torque = k * phi;
  end Socket;
end MasterTests;
