within ImpactWrench;
package Interfaces "Connectors and partial base classes (rotational and translational flanges)"

  connector Flange_a "Rotational flange (filled): C&C2 connection point of a WSP/CSS, all states"
    Real phi(unit = "rad") "Absolute rotation angle of the flange";
    flow Real tau(unit = "N.m") "Cut torque acting on the component through the flange";
    annotation(Documentation(info="<html>
<p>Rotational flange, filled icon: the driving side by convention. <code>phi</code> is the absolute angle, <code>tau</code> the cut torque acting on the component through the flange (flow variable, sums to zero in a connection). Used by every WSP and CSS in all C&amp;C&sup2;-Sequence states.</p>
</html>"));
  end Flange_a;

  connector Flange_b "Rotational flange (open): C&C2 connection point of a WSP/CSS, all states"
    Real phi(unit = "rad") "Absolute rotation angle of the flange";
    flow Real tau(unit = "N.m") "Cut torque acting on the component through the flange";
    annotation(Documentation(info="<html>
<p>Rotational flange, open icon: the driven side by convention; same variables and sign convention as <code>Flange_a</code>.</p>
</html>"));
  end Flange_b;

  connector Support "Rotational support flange (housing side): C&C2 connection to a support structure, all states"
    Real phi(unit = "rad") "Absolute rotation angle of the support";
    Real w(unit = "rad/s") "Angular velocity of the support (set by the housing, so that no der() of the housing angle is needed)";
    flow Real tau(unit = "N.m") "Reaction torque acting on the component through the support";
    annotation(Documentation(info="<html>
<p>Rotational support flange on the housing side (C user/housing). Besides angle and reaction torque it carries the support speed <code>w</code>, set by <code>Components.Housing</code>, so that no component has to differentiate the housing angle (which is switched by the effect <code>hand_reaction</code>).</p>
</html>"));
  end Support;

  connector TFlange_a "Translational flange (filled): axial connection point of a WSP/CSS, all states"
    Real s(unit = "m") "Absolute axial position of the flange";
    flow Real f(unit = "N") "Cut force acting on the component through the flange";
    annotation(Documentation(info="<html>
<p>Translational flange, filled icon: absolute axial position <code>s</code> and cut force <code>f</code> (flow). The axial channel of the hammer: ball cam, spring and jaw contact act on the hammer through it.</p>
</html>"));
  end TFlange_a;

  connector TFlange_b "Translational flange (open): axial connection point of a WSP/CSS, all states"
    Real s(unit = "m") "Absolute axial position of the flange";
    flow Real f(unit = "N") "Cut force acting on the component through the flange";
    annotation(Documentation(info="<html>
<p>Translational flange, open icon; same variables and sign convention as <code>TFlange_a</code>.</p>
</html>"));
  end TFlange_b;

  connector TSupport "Translational support (axially fixed body side), all states"
    Real s(unit = "m") "Absolute axial position of the support";
    flow Real f(unit = "N") "Reaction force acting on the component through the support";
    annotation(Documentation(info="<html>
<p>Translational support: the axially fixed side of an axial WSP (drive shaft groove, anvil), receiving the reaction force.</p>
</html>"));
  end TSupport;

  partial model PartialTwoFlanges "Two rotational flanges (a CSS or WSP between two bodies), all states"
    ImpactWrench.Interfaces.Flange_a flange_a "Flange a (driving side)";
    ImpactWrench.Interfaces.Flange_b flange_b "Flange b (driven side)";
    annotation(Documentation(info="<html>
<p>Base of components between two rotational flanges: <code>flange_a</code> driving side, <code>flange_b</code> driven side. No equations.</p>
</html>"));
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
    annotation(Documentation(info="<html>
<p>Massless compliant element between two rotational flanges (a CSS or WSP with stiffness): relative angle and speed from <code>flange_a</code> to <code>flange_b</code>, one torque through both. Extending classes give <code>tau</code>, <code>E_stored</code> and <code>P_loss</code>, so that energy balances can be checked.</p>
</html>"));
  end PartialCompliant;

  partial model PartialTwoFlangesAndSupport "Two rotational flanges and a support (gear with housing reaction), all states"
    extends ImpactWrench.Interfaces.PartialTwoFlanges;
    ImpactWrench.Interfaces.Support support "Support (housing) flange receiving the reaction torque";
    annotation(Documentation(info="<html>
<p>Two rotational flanges and a support flange for the reaction torque on the housing (the planetary gear's ring gear).</p>
</html>"));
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
    annotation(Documentation(info="<html>
<p>Massless compliant element between two translational flanges (axial CSS or WSP): relative displacement and velocity, one force through both; extending classes give <code>f</code>, <code>E_stored</code> and <code>P_loss</code>.</p>
</html>"));
  end PartialTranslationalCompliant;

  partial model PartialPassageScatter "Scatter of a contact condition from one jaw passage to the next: a deterministic sequence g_pass of the passage index, zero mean and unit standard deviation over random phases"
    parameter Real scatter_f1 "Scatter: frequency of harmonic 1 of the passage sequence, cycles per jaw passage";
    parameter Real scatter_f2 "Scatter: frequency of harmonic 2, cycles per jaw passage";
    parameter Real scatter_f3 "Scatter: frequency of harmonic 3, cycles per jaw passage";
    parameter Real scatter_phase1(unit = "rad") = 0 "Scatter: phase of harmonic 1 (Monte Carlo draw, uniform 0..2 pi)";
    parameter Real scatter_phase2(unit = "rad") = 0 "Scatter: phase of harmonic 2 (Monte Carlo draw)";
    parameter Real scatter_phase3(unit = "rad") = 0 "Scatter: phase of harmonic 3 (Monte Carlo draw)";
    Real passage "Jaw passage index the sequence is evaluated at (bound by the component)";
    Real g_pass "Scatter sequence of the current passage (zero mean, unit std over random phases)";
  equation
    g_pass = sqrt(2 / 3) * (sin(2 * pi * scatter_f1 * passage + scatter_phase1) + sin(2 * pi * scatter_f2 * passage + scatter_phase2) + sin(2 * pi * scatter_f3 * passage + scatter_phase3));
    annotation(Documentation(info="<html>
<p>Scatter of a contact condition from one jaw passage to the next (the measured peaks scatter by 9&ndash;13 %, Table 1, the deterministic model by about 2 %). The sequence <code>g_pass = sqrt(2/3) (sin(2 pi f1 n + p1) + sin(2 pi f2 n + p2) + sin(2 pi f3 n + p3))</code> of the passage index <code>n</code> (<code>passage</code>, bound by the extending component) has zero mean and unit standard deviation over uniformly random phases. The frequencies are incommensurate and differ per component (set by the extending class) so the sequences of different key elements are uncorrelated; the phases are the Monte Carlo draw (<code>impactsim.calibration.scatter</code>). The passage index changes only in the free gap between jaws, where no contact is possible, so the sequence is constant during every contact and introduces no event.</p>
</html>"));
  end PartialPassageScatter;

  annotation(Documentation(info="<html>
<p>Connectors and partial base classes, after <code>Modelica.Mechanics.Rotational.Interfaces</code> and <code>Translational.Interfaces</code>. A connector is the C&amp;C&sup2; connection point through which a working surface pair (WSP) or a channel and support structure (CSS) exchanges energy: angle and cut torque (rotational), position and cut force (axial).</p>
</html>"));
end Interfaces;
