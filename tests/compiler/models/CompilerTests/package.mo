package CompilerTests "Small models exercising one compiler feature each"
  constant Real two_pi = 6.283185307179586 "A package constant, found by the enclosing-scope lookup";

  package Constants "A nested package with a constant of its own"
    constant Real g = 9.81 "Standard gravity";
  end Constants;

  partial model PartialOscillator "An equation using the package constant, inherited"
    parameter Real f = 2 "frequency";
    Real y "oscillation";
  equation
    y = sin(two_pi * f * time);
  end PartialOscillator;

  model PackageConstants "Package constants in a binding, a nested package and an inherited equation"
    extends PartialOscillator(f = 3);
    parameter Real omega = two_pi * f "angular frequency (a binding of the package constant)";
    output Real out_y = y "the inherited oscillation";
    output Real weight = 2 * Constants.g "a nested package's constant";
    output Real w_out = omega "angular frequency";
  end PackageConstants;
  connector Flange "Rotational flange: angle and cut torque"
    Real phi(unit = "rad") "absolute rotation angle";
    flow Real tau(unit = "N.m") "cut torque, positive into the component";
  end Flange;

  model Inertia "Rotating mass"
    parameter Real J(unit = "kg.m2") = 1 "moment of inertia";
    parameter Real phi0(unit = "rad") = 0 "initial angle";
    Flange a "left flange";
    Flange b "right flange";
    Real phi(start = phi0, fixed = true, unit = "rad", nominal = 1e-3) "angle";
    Real w(start = 0, fixed = true, unit = "rad/s") "angular speed";
  equation
    phi = a.phi;
    phi = b.phi;
    w = der(phi);
    J * der(w) = a.tau + b.tau;
  end Inertia;

  model Shaft "Massless rigid shaft: passes angle and torque"
    Flange a "left flange";
    Flange b "right flange";
  equation
    a.phi = b.phi;
    a.tau + b.tau = 0;
  end Shaft;

  model TorqueSource "Torque from an input signal"
    input Real tau_in(unit = "N.m") "driving torque";
    Flange b "driven flange";
  equation
    b.tau = -tau_in;
  end TorqueSource;

  model SpringDamper "Linear spring and damper on the relative angle"
    parameter Real c(unit = "N.m/rad") = 1e3 "stiffness";
    parameter Real d(unit = "N.m.s/rad") = 1 "damping";
    Flange a "left flange";
    Flange b "right flange";
    Real phi_rel(unit = "rad") "relative angle";
    Real tau(unit = "N.m") "transmitted torque";
  equation
    phi_rel = b.phi - a.phi;
    tau = c * phi_rel + d * der(phi_rel);
    b.tau = tau;
    a.tau = -tau;
  end SpringDamper;

  model Chain "Torque source through a chain of rigid shafts to an inertia"
    input Real tau(unit = "N.m", start = 0) "applied torque";
    output Real w(unit = "rad/s") "speed of the inertia";
    TorqueSource src;
    Shaft s1;
    Shaft s2;
    Shaft s3;
    Inertia inertia(J = 2);
  equation
    src.tau_in = tau;
    connect(src.b, s1.a);
    connect(s1.b, s2.a);
    connect(s2.b, s3.a);
    connect(s3.b, inertia.a);
    w = inertia.w;
  end Chain;

  model RigidInertias "Two inertias connected rigidly: index 2 before reduction"
    input Real tau(unit = "N.m", start = 1) "applied torque";
    TorqueSource src;
    Inertia i1(J = 2);
    Inertia i2(J = 3);
  equation
    src.tau_in = tau;
    connect(src.b, i1.a);
    connect(i1.b, i2.a);
  end RigidInertias;

  model DamperOnRelativeAngle "Spring-damper using der() of a relative angle between two inertias"
    input Real tau(unit = "N.m", start = 1) "applied torque";
    TorqueSource src;
    Inertia i1(J = 2);
    SpringDamper sd(c = 100, d = 3);
    Inertia i2(J = 0.5, phi0 = 0.1);
  equation
    src.tau_in = tau;
    connect(src.b, i1.a);
    connect(i1.b, sd.a);
    connect(sd.b, i2.a);
  end DamperOnRelativeAngle;

  model NonlinearLoop "An algebraic loop no symbolic solution exists for"
    output Real z(start = 1) "root of z^3 + z = 2 + sin(time)";
    output Real y "a variable computed after the loop";
  equation
    z^3 + z = 2 + sin(time);
    y = 2 * z;
  end NonlinearLoop;

  model TimeDependent "An explicitly time-dependent right-hand side"
    parameter Real a = 2 "amplitude";
    Real x(start = 0, fixed = true) "integral of a*sin(time)";
  equation
    der(x) = a * sin(time);
  end TimeDependent;

  model BoundParameters "Parameters bound to expressions of other parameters"
    parameter Real a = 2 "free parameter";
    parameter Real b = 3 * a "bound to a";
    parameter Real c = b + a "bound to b and a";
    output Real y "b + c";
    Real x(start = b, fixed = true) "state started at b";
  equation
    der(x) = -x;
    y = b + c;
  end BoundParameters;

  model Events "If-expression relations become event indicators"
    parameter Real k = 10 "stiffness";
    input Real u(start = 0) "input";
    Real x(start = 1, fixed = true) "state";
    output Real f "one-sided force";
  equation
    der(x) = u - f;
    f = if x > 0.5 then k * (x - 0.5) else if noEvent(x < -1) then 1 else 0;
  end Events;
  model Contact "One-sided contact: Kelvin-Voigt while the flanges overlap, nothing otherwise"
    parameter Real k(unit = "N.m/rad") = 1e5 "contact stiffness";
    parameter Real d(unit = "N.m.s/rad") = 0.5 "contact damping";
    Flange a "hitting flange";
    Flange b "hit flange";
    Real delta(unit = "rad") "penetration of a into b";
    Real tau(unit = "N.m") "contact torque on b";
  equation
    delta = a.phi - b.phi;
    tau = if delta > 0 then k * delta + d * der(delta) else 0;
    b.tau = -tau;
    a.tau = tau;
  end Contact;

  model GroundDamper "Viscous damper to the fixed housing"
    parameter Real d(unit = "N.m.s/rad") = 1 "damping";
    Flange a "flange";
  equation
    a.tau = d * der(a.phi);
  end GroundDamper;

  model RelativeSpringDamper "Spring-damper whose deflection and its speed are the preferred
    states (MSL Rotational.Interfaces.PartialCompliantWithRelativeStates)"
    parameter Real c(unit = "N.m/rad") = 1e3 "stiffness";
    parameter Real d(unit = "N.m.s/rad") = 1 "damping";
    parameter StateSelect stateSelect = StateSelect.prefer "priority of phi_rel and w_rel as states";
    Flange a "left flange";
    Flange b "right flange";
    Real phi_rel(unit = "rad", stateSelect = stateSelect, nominal = 1e-3) "deflection";
    Real w_rel(unit = "rad/s", stateSelect = stateSelect) "deflection speed";
    Real a_rel(unit = "rad/s2") "deflection acceleration";
    Real tau(unit = "N.m") "transmitted torque";
  equation
    phi_rel = b.phi - a.phi;
    w_rel = der(phi_rel);
    a_rel = der(w_rel);
    tau = c * phi_rel + d * w_rel;
    b.tau = tau;
    a.tau = -tau;
  end RelativeSpringDamper;

  model RelativeContact "One-sided Kelvin-Voigt contact with penetration and its speed as the
    preferred states (MSL ElastoBacklash style)"
    parameter Real k(unit = "N.m/rad") = 1e5 "contact stiffness";
    parameter Real d(unit = "N.m.s/rad") = 0.5 "contact damping";
    parameter StateSelect stateSelect = StateSelect.prefer "priority of delta and w_rel as states";
    Flange a "hitting flange";
    Flange b "hit flange";
    Real delta(unit = "rad", stateSelect = stateSelect, nominal = 1e-4)
      "penetration of a into b (negative: gap)";
    Real w_rel(unit = "rad/s", stateSelect = stateSelect) "penetration speed";
    Real a_rel(unit = "rad/s2") "penetration acceleration";
    Real tau(unit = "N.m") "contact torque on b";
  equation
    delta = a.phi - b.phi;
    w_rel = der(delta);
    a_rel = der(w_rel);
    tau = if delta > 0 then k * delta + d * w_rel else 0;
    b.tau = -tau;
    a.tau = tau;
  end RelativeContact;

  model TwoInertiaSpring "Two inertias on a spring whose deflection is the preferred state"
    parameter StateSelect select = StateSelect.prefer "stateSelect of the spring's deflection";
    input Real tau(unit = "N.m", start = 1) "applied torque";
    TorqueSource src;
    Inertia i1(J = 2);
    RelativeSpringDamper spring(c = 100, d = 3, stateSelect = select);
    Inertia i2(J = 0.5, phi0 = 0.1);
  equation
    src.tau_in = tau;
    connect(src.b, i1.a);
    connect(i1.b, spring.a);
    connect(spring.b, i2.a);
  end TwoInertiaSpring;

  model TwoInertiaSpringAlways "TwoInertiaSpring with the deflection required as a state"
    extends TwoInertiaSpring(select = StateSelect.always);
  end TwoInertiaSpringAlways;

  model TwoInertiaSpringAvoid "TwoInertiaSpring with the deflection avoided as a state"
    extends TwoInertiaSpring(select = StateSelect.avoid);
  end TwoInertiaSpringAvoid;

  model AlwaysUnreachable "stateSelect = always on a variable no derivative of which is needed"
    Real y(start = 0, fixed = true) "the only state";
    Real x(stateSelect = StateSelect.always) "asked to be a state";
  equation
    der(y) = 1;
    x = 2 * y;
  end AlwaysUnreachable;

  model OneSidedContact "Motor torque, inertia, spring, inertia hitting a third inertia; the
    spring deflection and the contact penetration (with their speeds) are the states, so the
    solver's relative tolerance applies to them rather than to ~0.3 rad absolute angles"
    parameter Real tau_m(unit = "N.m") = 2 "motor torque";
    parameter StateSelect select = StateSelect.prefer "stateSelect of the relative coordinates";
    output Real contact_tau(unit = "N.m") "contact torque";
    output Real w3(unit = "rad/s") "speed of the hit inertia";
    Inertia i1(J = 1e-3);
    RelativeSpringDamper spring(c = 50, d = 0, stateSelect = select);
    Inertia i2(J = 1e-4);
    RelativeContact contact(k = 1e5, d = 0.5, stateSelect = select);
    Inertia i3(J = 2e-4, phi0 = 0.05);
    GroundDamper ground(d = 0.02);
    TorqueSource motor;
  equation
    motor.tau_in = tau_m;
    connect(motor.b, i1.a);
    connect(i1.b, spring.a);
    connect(spring.b, i2.a);
    connect(i2.b, contact.a);
    connect(contact.b, i3.a);
    connect(i3.b, ground.a);
    contact_tau = contact.tau;
    w3 = i3.w;
  end OneSidedContact;
  model OneSidedContactAbsolute "OneSidedContact integrated in absolute angles and speeds"
    extends OneSidedContact(select = StateSelect.default);
  end OneSidedContactAbsolute;

  model ParameterSwitch "der() of a variable selected by a Boolean parameter"
    parameter Boolean use_h = false "switch the housing angle on";
    Real phi_h(start = 0, fixed = true) "housing angle";
    Real phi "selected angle";
    output Real w "der(phi)";
  equation
    der(phi_h) = 2;
    phi = if use_h then phi_h else 0;
    w = der(phi);
  end ParameterSwitch;
  model GuardedEvents "Relations in branches that a parameter selects, and one outside them"
    parameter Boolean gap = false "switch the clearance on";
    parameter Real b = 0.1 "clearance";
    Real x(start = 1, fixed = true) "twist";
    Real f "torque";
    Real g "the same relation outside the switch";
    Real h "a relation in a condition after a parameter condition";
  equation
    der(x) = -f;
    f = if gap then (if x > b then x - b else 0) else x;
    g = if x > b then 1 else 2;
    h = if gap then 0 elseif x > 2 * b then 1 else 2;
  end GuardedEvents;
end CompilerTests;
