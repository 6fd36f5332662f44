within ImpactWrench;
package Interfaces "Connectors and partial base classes (rotational and translational flanges)"

  connector Flange_a "Rotational flange (filled): C&C2 connection point of a WSP/CSS, all states"
    Real phi(unit = "rad") "Absolute rotation angle of the flange";
    flow Real tau(unit = "N.m") "Cut torque acting on the component through the flange";
  end Flange_a;

  connector Flange_b "Rotational flange (open): C&C2 connection point of a WSP/CSS, all states"
    Real phi(unit = "rad") "Absolute rotation angle of the flange";
    flow Real tau(unit = "N.m") "Cut torque acting on the component through the flange";
  end Flange_b;

  connector Support "Rotational support flange (housing side): C&C2 connection to a support structure, all states"
    Real phi(unit = "rad") "Absolute rotation angle of the support";
    Real w(unit = "rad/s") "Angular velocity of the support (set by the housing, so that no der() of the housing angle is needed)";
    flow Real tau(unit = "N.m") "Reaction torque acting on the component through the support";
  end Support;

  connector TFlange_a "Translational flange (filled): axial connection point of a WSP/CSS, all states"
    Real s(unit = "m") "Absolute axial position of the flange";
    flow Real f(unit = "N") "Cut force acting on the component through the flange";
  end TFlange_a;

  connector TFlange_b "Translational flange (open): axial connection point of a WSP/CSS, all states"
    Real s(unit = "m") "Absolute axial position of the flange";
    flow Real f(unit = "N") "Cut force acting on the component through the flange";
  end TFlange_b;

  connector TSupport "Translational support (axially fixed body side), all states"
    Real s(unit = "m") "Absolute axial position of the support";
    flow Real f(unit = "N") "Reaction force acting on the component through the support";
  end TSupport;

  partial model PartialTwoFlanges "Two rotational flanges (a CSS or WSP between two bodies), all states"
    ImpactWrench.Interfaces.Flange_a flange_a "Flange a (driving side)";
    ImpactWrench.Interfaces.Flange_b flange_b "Flange b (driven side)";
  end PartialTwoFlanges;

  partial model PartialCompliant "Compliant massless element between two rotational flanges (CSS/WSP with stiffness), all states"
    extends ImpactWrench.Interfaces.PartialTwoFlanges;
    Real phi_rel(unit = "rad") "Relative rotation angle (flange_b.phi - flange_a.phi)";
    Real w_rel(unit = "rad/s") "Relative angular velocity (der(phi_rel))";
    Real tau(unit = "N.m") "Torque between the flanges (= flange_b.tau)";
    Real E_stored(unit = "J") "Stored elastic energy";
    Real P_loss(unit = "W") "Dissipated power (>= 0)";
  equation
    phi_rel = flange_b.phi - flange_a.phi;
    w_rel = der(phi_rel);
    flange_b.tau = tau;
    flange_a.tau = -tau;
  end PartialCompliant;

  partial model PartialTwoFlangesAndSupport "Two rotational flanges and a support (gear with housing reaction), all states"
    extends ImpactWrench.Interfaces.PartialTwoFlanges;
    ImpactWrench.Interfaces.Support support "Support (housing) flange receiving the reaction torque";
  end PartialTwoFlangesAndSupport;

  partial model PartialTranslationalCompliant "Compliant massless element between two translational flanges (axial CSS/WSP), all states"
    ImpactWrench.Interfaces.TFlange_a flange_a "Flange a (support side)";
    ImpactWrench.Interfaces.TFlange_b flange_b "Flange b (moving body side)";
    Real s_rel(unit = "m") "Relative displacement (flange_b.s - flange_a.s)";
    Real v_rel(unit = "m/s") "Relative velocity (der(s_rel))";
    Real f(unit = "N") "Force between the flanges (= flange_b.f)";
    Real E_stored(unit = "J") "Stored energy";
    Real P_loss(unit = "W") "Dissipated power (>= 0)";
  equation
    s_rel = flange_b.s - flange_a.s;
    v_rel = der(s_rel);
    flange_b.f = f;
    flange_a.f = -f;
  end PartialTranslationalCompliant;

end Interfaces;
