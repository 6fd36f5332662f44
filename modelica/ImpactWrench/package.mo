within ;
package ImpactWrench "Impact wrench hammer mechanism and joints, organised by the C&C2 key elements (WSP, CSS, C)"
  constant Real pi = 3.141592653589793 "Ratio of a circle's circumference to its diameter, for every class of the package";
  annotation(Documentation(info="<html>
<p>Lumped-parameter models of a rotary impact wrench (ball/V-groove hammer mechanism, after the
HILTI SIW 22-A case study of the C&amp;C&sup2; paper) and of the joints it drives (torsional
Hopkinson bar, ISO 16047 bolted-joint rig after Japing et al., ISO 5393 hard and soft joints).</p>
<p>Every class names the C&amp;C&sup2; key element it represents: WSP (working surface pair),
CSS (channel and support structure) or C (connector), and the C&amp;C&sup2;-Sequence states
(1, 2, 3a, 3b, 3c, 4, 5, 6a, 6b) in which it acts. Sign conventions follow
Modelica.Mechanics.Rotational: flange.tau is the torque acting on a component through its flange,
flange.f the force; compliant elements define relative quantities from flange_a to flange_b.</p>
<p>The eight unmodelled effects of the diagnosis vocabulary are Boolean parameters (default false)
of the component they belong to; switched off, the model equals the base model.</p>
</html>"));
end ImpactWrench;
