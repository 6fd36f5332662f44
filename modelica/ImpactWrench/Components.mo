within ImpactWrench;
package Components "Bodies (CSS), working surface pairs (WSP) and supports of the hammer mechanism and the joints"

  model Inertia "Rigid rotational body: CSS with mass moment of inertia (motor rotor, drive shaft, bar end, bolt head); states 1-6b"
    extends ImpactWrench.Interfaces.PartialTwoFlanges;
    parameter Real J(unit = "kg.m2", min = 0) = 1e-4 "Mass moment of inertia";
    parameter Real phi_start(unit = "rad") = 0 "Start angle";
    parameter Real w_start(unit = "rad/s") = 0 "Start angular velocity";
    Real phi(unit = "rad", start = phi_start, fixed = true) "Absolute rotation angle";
    Real w(unit = "rad/s", start = w_start, fixed = true) "Absolute angular velocity";
    Real a(unit = "rad/s2") "Absolute angular acceleration";
    Real E_stored(unit = "J") "Kinetic energy";
  equation
    phi = flange_a.phi;
    phi = flange_b.phi;
    w = der(phi);
    a = der(w);
    J * a = flange_a.tau + flange_b.tau;
    E_stored = 0.5 * J * w ^ 2;
    annotation(Documentation(info="<html>
<p>Rigid rotational body, a CSS with mass moment of inertia <code>J</code>: motor rotor, drive shaft with planet carrier, bar end, bolt head. Both flanges share its angle; <code>J der(w)</code> is the sum of the flange torques. Acts in every state. <code>J</code>: estimate (CAD not available), per instance.</p>
</html>"));
  end Inertia;

  model Fixed "Rotational ground: C housing rigidly fixed (test rig clamp); states 1-6b"
    parameter Real phi0(unit = "rad") = 0 "Fixed angle";
    ImpactWrench.Interfaces.Flange_b flange "Fixed flange";
  equation
    flange.phi = phi0;
    annotation(Documentation(info="<html>
<p>Rotational ground: a C connector rigidly fixed (a test-rig clamp), at angle <code>phi0</code>.</p>
</html>"));
  end Fixed;

  model TFixed "Translational ground: C axial bearing of drive shaft and anvil in the housing; states 1-6b"
    parameter Real s0(unit = "m") = 0 "Fixed position";
    ImpactWrench.Interfaces.TFlange_b flange "Fixed flange";
  equation
    flange.s = s0;
    annotation(Documentation(info="<html>
<p>Translational ground: the axial bearing of drive shaft, spring seat and anvil in the housing (C), at position <code>s0</code>.</p>
</html>"));
  end TFixed;

  model Housing "C user/housing: tool housing held by the hand (effect hand_reaction) or grounded; acts in states 4, 5 (recoil, re-acceleration) and all others"
    parameter Boolean hand_reaction = false "Effect hand_reaction: housing is a rotational inertia held by a hand spring-damper instead of grounded";
    parameter Real J_housing(unit = "kg.m2", min = 0) = 0.02 "Housing plus hand rotational inertia about the tool axis (estimate)";
    parameter Real k_hand(unit = "N.m/rad", min = 0) = 150 "Hand/arm rotational stiffness (estimate)";
    parameter Real d_hand(unit = "N.m.s/rad", min = 0) = 2 "Hand/arm rotational damping (estimate)";
    ImpactWrench.Interfaces.Support flange "Housing flange (motor stator, ring gear)";
    Real phi_h(unit = "rad", start = 0, fixed = true) "Housing angle (driven by the reaction torque; fed back only if hand_reaction)";
    Real w_h(unit = "rad/s", start = 0, fixed = true) "Housing angular velocity";
    Real E_stored(unit = "J") "Kinetic and hand-spring energy (0 when grounded)";
    Real P_loss(unit = "W") "Power dissipated in the hand (0 when grounded)";
    Real tau_holder(unit = "N.m") "Torque the housing exerts on its holder (hand or fixture), positive in the tightening direction: the reaction torque a sensor at the grip measures";
  equation
    der(phi_h) = w_h;
    J_housing * der(w_h) = flange.tau - k_hand * phi_h - d_hand * w_h;
    flange.phi = if hand_reaction then phi_h else 0;
    flange.w = if hand_reaction then w_h else 0;
    E_stored = if hand_reaction then 0.5 * J_housing * w_h ^ 2 + 0.5 * k_hand * phi_h ^ 2 else 0;
    P_loss = if hand_reaction then d_hand * w_h ^ 2 else 0;
    tau_holder = if hand_reaction then k_hand * phi_h + d_hand * w_h else flange.tau;
    annotation(Documentation(info="<html>
<p>C user/housing: the tool housing that carries the motor stator and the ring gear. Grounded in the base model. With the effect <code>hand_reaction</code> it is a rotational inertia <code>J_housing</code> held by a hand spring&ndash;damper (<code>k_hand</code>, <code>d_hand</code>) and turns under the reaction torques, mostly in recoil and re-acceleration (states 4, 5). The housing angle is integrated in both cases and fed back only with the effect on, so switching it changes no equation structure. All three parameters: estimates. The torque the housing exerts on its holder, <code>tau_holder</code> (the spring&ndash;damper torque of the hand, or, grounded, the whole reaction torque of stator and ring gear), is the bundle column <code>reaction_torque_Nm</code>.</p><p>Parameters marked <i>estimate</i> have no source and are calibrated (<code>configs/cc2.yaml</code>, <code>impactsim calibrate</code>); <i>tuned</i> ones were fitted to the paper's medium-speed pulse (Fig. 15, Table 1); <i>paper</i> ones are the paper's measured values.</p>
</html>"));
  end Housing;

  model PlanetaryGear "CSS planetary gear (WSP tooth meshes lumped): ideal ratio with torsional output compliance, reaction on the housing; states 1-6b (load peaks in 4, 5)"
    extends ImpactWrench.Interfaces.PartialTwoFlangesAndSupport;
    parameter Real ratio(min = 1) = 9.5 "Gear ratio motor speed / drive shaft speed (physics.md: about 9-10)";
    parameter Real k(unit = "N.m/rad", min = 0) = 3000 "Torsional stiffness at the output (estimate)";
    parameter Real d(unit = "N.m.s/rad", min = 0) = 0.3 "Torsional damping at the output (estimate)";
    Real phi_c(unit = "rad") "Twist of the output compliance";
    Real w_c(unit = "rad/s") "Twist rate";
    Real tau_c(unit = "N.m") "Output torque driving the drive shaft";
    Real E_stored(unit = "J") "Elastic energy of the compliance";
    Real P_loss(unit = "W") "Dissipated power";
  equation
    phi_c = (flange_a.phi - support.phi) / ratio + support.phi - flange_b.phi;
    w_c = (der(flange_a.phi) - support.w) / ratio + support.w - der(flange_b.phi);
    tau_c = k * phi_c + d * w_c;
    flange_b.tau = -tau_c;
    flange_a.tau = tau_c / ratio;
    support.tau = -(flange_a.tau + flange_b.tau);
    E_stored = 0.5 * k * phi_c ^ 2;
    P_loss = d * w_c ^ 2;
    annotation(Documentation(info="<html>
<p>CSS planetary gear with its tooth meshes (WSP) lumped: an ideal ratio (motor speed / drive-shaft speed, physics brief: about 9&ndash;10) with a torsional compliance <code>k</code>, <code>d</code> at the output, and the reaction on the housing support. Carries the motor torque in every state; its load peaks in recoil and re-acceleration (4, 5). <code>ratio</code>, <code>k</code>, <code>d</code>: estimates.</p><p>Parameters marked <i>estimate</i> have no source and are calibrated (<code>configs/cc2.yaml</code>, <code>impactsim calibrate</code>); <i>tuned</i> ones were fitted to the paper's medium-speed pulse (Fig. 15, Table 1); <i>paper</i> ones are the paper's measured values.</p>
</html>"));
  end PlanetaryGear;

  model Hammer "CSS hammer: rotational inertia and axial mass; carries the ball grooves and the two jaws; states 1-6b"
    extends ImpactWrench.Interfaces.PartialTwoFlanges;
    parameter Real J(unit = "kg.m2", min = 0) = 1.0e-4 "Hammer mass moment of inertia (physics.md: order 1e-4)";
    parameter Real m(unit = "kg", min = 0) = 0.3 "Hammer mass (estimate)";
    parameter Real phi_start(unit = "rad") = 0 "Start angle";
    ImpactWrench.Interfaces.TFlange_a flange_t "Axial flange (hammer axial travel, 0 = fully engaged)";
    Real phi(unit = "rad", start = phi_start, fixed = true) "Hammer angle";
    Real w(unit = "rad/s", start = 0, fixed = true) "Hammer angular velocity";
    Real x(unit = "m", start = 0, fixed = true) "Axial travel away from the anvil";
    Real v(unit = "m/s", start = 0, fixed = true) "Axial velocity";
    Real E_stored(unit = "J") "Kinetic energy (rotation + axial)";
  equation
    phi = flange_a.phi;
    phi = flange_b.phi;
    x = flange_t.s;
    w = der(phi);
    v = der(x);
    J * der(w) = flange_a.tau + flange_b.tau;
    m * der(v) = flange_t.f;
    E_stored = 0.5 * J * w ^ 2 + 0.5 * m * v ^ 2;
    annotation(Documentation(info="<html>
<p>CSS hammer: rotational inertia <code>J</code> (physics brief: order 1e-4 kg m2) and axial mass <code>m</code> on the drive shaft. It carries the ball grooves of the cam and the two jaws; its rotation and axial travel (0 = fully engaged) are the states the C&amp;C&sup2;-Sequence is read from (hammer speed: Fig. 14). Acts in every state. <code>m</code>: estimate.</p><p>Parameters marked <i>estimate</i> have no source and are calibrated (<code>configs/cc2.yaml</code>, <code>impactsim calibrate</code>); <i>tuned</i> ones were fitted to the paper's medium-speed pulse (Fig. 15, Table 1); <i>paper</i> ones are the paper's measured values.</p>
</html>"));
  end Hammer;

  model BallCam "WSP ball - V-groove (drive shaft groove, ball, hammer groove): relative rotation <-> axial hammer travel, compliant unilateral ball contact; states 1, 4, 5, 6a, 6b"
    extends ImpactWrench.Interfaces.PartialPassageScatter(scatter_f1 = 0.1601, scatter_f2 = 0.3077, scatter_f3 = 0.4289);
    parameter Real lead(unit = "m/rad", min = 0) = 4.0e-3 "Axial travel per radian of relative rotation (groove radius x tan(helix angle), estimate)";
    parameter Real eps(unit = "rad", min = 1e-6) = 0.02 "Rounding of the V bottom (ball radius in the groove bottom)";
    parameter Real k(unit = "N/m", min = 0) = 5e7 "Ball contact stiffness (both balls, estimate)";
    parameter Real c(unit = "s/m", min = 0) = 0.05 "Hunt-Crossley damping coefficient of the ball contact (estimate)";
    parameter Real mu_ball(min = 0) = 0 "Ball-groove friction (rolling resistance and sliding of the balls), per unit ball force (0 = frictionless base model; estimate)";
    parameter Real r_groove(unit = "m", min = 0) = 0.012 "Groove radius: lever arm of the ball friction (estimate)";
    parameter Real w_reg(unit = "rad/s", min = 1e-9) = 0.5 "Regularisation speed of the ball friction";
    parameter Real scatter_mu(min = 0) = 0 "Scatter: log-normal sigma of the per-passage ball friction factor exp(scatter_mu*g) (acts only with mu_ball > 0)";
    ImpactWrench.Interfaces.Flange_a flange_a "Drive shaft (rotational)";
    ImpactWrench.Interfaces.Flange_b flange_b "Hammer (rotational)";
    ImpactWrench.Interfaces.TFlange_b flange_t "Hammer (axial)";
    ImpactWrench.Interfaces.TSupport support_t "Drive shaft (axial, fixed in the housing)";
    input Real n_pass "Jaw passage index (bound by the assembly to jaws.N_pass)";
    Real tau_f(unit = "N.m") "Ball friction torque (opposes the relative rotation)";
    Real dphi(unit = "rad") "Rotation of the drive shaft relative to the hammer";
    Real dw(unit = "rad/s") "Relative angular velocity";
    Real x(unit = "m") "Axial hammer travel";
    Real v(unit = "m/s") "Axial hammer velocity";
    Real g(unit = "m") "Groove-defined axial position of the ball seat";
    Real gp(unit = "m/rad") "d g / d dphi (signed lead)";
    Real delta(unit = "m") "Ball contact penetration";
    Real ddelta(unit = "m/s") "Penetration rate";
    Real f_el(unit = "N") "Elastic ball force";
    Real f(unit = "N") "Ball contact force (>= 0, pushes the hammer back)";
    Real E_stored(unit = "J") "Elastic energy";
    Real P_loss(unit = "W") "Dissipated power";
  equation
    dphi = flange_a.phi - flange_b.phi;
    dw = der(dphi);
    x = flange_t.s - support_t.s;
    v = der(x);
    g = lead * (sqrt(dphi ^ 2 + eps ^ 2) - eps);
    gp = lead * dphi / sqrt(dphi ^ 2 + eps ^ 2);
    delta = g - x;
    ddelta = gp * dw - v;
    f_el = k * max(delta, 0);
    f = max(0, f_el * (1 + 1.5 * c * ddelta));
    passage = n_pass;
    tau_f = mu_ball * exp(scatter_mu * g_pass) * f * r_groove * tanh(dw / w_reg);
    flange_a.tau = f * gp + tau_f;
    flange_b.tau = -f * gp - tau_f;
    flange_t.f = -f;
    support_t.f = f;
    E_stored = 0.5 * k * max(delta, 0) ^ 2;
    P_loss = (f - f_el) * ddelta + tau_f * dw;
    annotation(Documentation(info="<html>
<p>WSP ball &ndash; V-groove (drive-shaft groove, ball, hammer groove): converts the rotation of the drive shaft relative to the hammer into axial hammer travel through the groove lead, like <code>IdealGearR2T</code>, with a compliant, unilateral Hunt&ndash;Crossley ball contact (<code>k</code>, <code>c</code>; never pulls). The rounded V bottom (<code>eps</code>) keeps the lead continuous. Optional ball friction <code>mu_ball</code> (0 in the base model) with per-passage scatter. Acts where the hammer lags or leads the shaft: recoil (4), re-acceleration (5), jump-over (6a, 6b) and spring relaxation (1). Lead, <code>k</code>, <code>c</code>: estimates.</p><p>Parameters marked <i>estimate</i> have no source and are calibrated (<code>configs/cc2.yaml</code>, <code>impactsim calibrate</code>); <i>tuned</i> ones were fitted to the paper's medium-speed pulse (Fig. 15, Table 1); <i>paper</i> ones are the paper's measured values.</p>
</html>"));
  end BallCam;

  model HammerSpring "CSS preloaded axial spring between gear carrier and hammer (WSP spring seats, hammer guidance on the drive shaft): pushes the hammer towards the anvil; stores energy in 4, 5, releases it in 1"
    extends ImpactWrench.Interfaces.PartialTranslationalCompliant;
    extends ImpactWrench.Interfaces.PartialPassageScatter(scatter_f1 = 0.1813, scatter_f2 = 0.3229, scatter_f3 = 0.4431);
    parameter Real F0(unit = "N", min = 0) = 200 "Preload at zero hammer travel (tuned)";
    parameter Real k(unit = "N/m", min = 0) = 4e4 "Spring rate (tuned)";
    parameter Real c(unit = "N.s/m", min = 0) = 20 "Spring and guidance damping (estimate)";
    parameter Real mu_guide(min = 0) = 0 "Coulomb friction of the hammer guidance and spring seats, per unit elastic spring force (0 = frictionless base model; estimate)";
    parameter Real v_reg(unit = "m/s", min = 1e-9) = 0.01 "Regularisation speed of the guidance friction";
    parameter Real scatter_mu(min = 0) = 0 "Scatter: log-normal sigma of the per-passage guidance friction factor exp(scatter_mu*g) (acts only with mu_guide > 0)";
    input Real n_pass "Jaw passage index (bound by the assembly to jaws.N_pass)";
    Real f_el(unit = "N") "Elastic spring force";
    Real f_fric(unit = "N") "Guidance friction force";
  equation
    passage = n_pass;
    f_el = F0 + k * s_rel;
    f_fric = mu_guide * exp(scatter_mu * g_pass) * abs(f_el) * tanh(v_rel / v_reg);
    f = F0 + k * s_rel + c * v_rel + f_fric;
    E_stored = F0 * s_rel + 0.5 * k * s_rel ^ 2;
    P_loss = c * v_rel ^ 2 + f_fric * v_rel;
    annotation(Documentation(info="<html>
<p>CSS preloaded axial spring between gear carrier and hammer, with the WSP spring seats and the hammer guidance on the drive shaft: pushes the hammer towards the anvil. It stores energy in recoil and re-acceleration (4, 5) and releases it in spring relaxation (1), where it accelerates the hammer (paper Sect. 3.2.1: this state defines <code>k</code> and <code>c</code>). Optional guidance friction <code>mu_guide</code> (0 in the base model) with per-passage scatter. <code>F0</code>, <code>k</code>: tuned; <code>c</code>: estimate.</p><p>Parameters marked <i>estimate</i> have no source and are calibrated (<code>configs/cc2.yaml</code>, <code>impactsim calibrate</code>); <i>tuned</i> ones were fitted to the paper's medium-speed pulse (Fig. 15, Table 1); <i>paper</i> ones are the paper's measured values.</p>
</html>"));
  end HammerSpring;

  model JawContact "WSP hammer jaws - anvil jaws (two pairs, 180 deg apart): jaw-face impact (3a edge, 3b partial, 3c full, 4 recoil) and jaw-top friction contact in jump-over (6a); no contact in 6b, 1, 2"
    extends ImpactWrench.Interfaces.PartialPassageScatter(scatter_f1 = 0.1459, scatter_f2 = 0.2862, scatter_f3 = 0.4173);
    parameter Real r(unit = "m", min = 0) = 0.018 "Effective contact radius of the jaw faces (estimate)";
    parameter Real h(unit = "m", min = 0) = 4.0e-3 "Jaw height = full engagement depth (estimate)";
    parameter Real beta(unit = "rad", min = 0, max = 3.14159) = 1.75 "Sum of hammer and anvil jaw angular widths (overlap range, estimate)";
    parameter Real phi_gap0(unit = "rad") = 1.2 "Free angle between hammer jaw face and anvil jaw face at zero angles";
    parameter Real k(min = 0) = 4e10 "Hunt-Crossley stiffness at full engagement of the jaw faces, N/m^n (tuned)";
    parameter Real n(min = 1) = 1.5 "Hunt-Crossley exponent (1.5 crowned faces, 1 flat)";
    parameter Real c(unit = "s/m", min = 0) = 0.3 "Hunt-Crossley damping coefficient (tuned)";
    parameter Real mu_top(min = 0) = 0.15 "Friction coefficient on the anvil top in jump-over 6a (estimate)";
    parameter Real w_reg(unit = "rad/s", min = 1e-6) = 0.5 "Regularisation speed of the top friction";
    parameter Boolean jaw_edge_contact = false "Effect jaw_edge_contact: 45 deg edge chamfers on hammer and anvil jaws; partly overlapping jaws meet on the chamfer (soft, inclined contact) or on a face shortened by the chamfer (3a/3b)";
    parameter Real edge_chamfer(unit = "m", min = 0) = 0.8e-3 "jaw_edge_contact: sum of the 45 deg chamfer legs of the hammer and anvil jaw edges (2 x 0.4 mm edge break, estimate)";
    parameter Real scatter_k(min = 0) = 0 "Scatter: log-normal sigma of the per-passage jaw contact stiffness factor exp(scatter_k*g) (0 = base model)";
    parameter Real scatter_c(min = 0) = 0 "Scatter: log-normal sigma of the per-passage Hunt-Crossley damping factor (0 = base model)";
    parameter Real scatter_mu(min = 0) = 0 "Scatter: log-normal sigma of the per-passage anvil-top friction factor (0 = base model)";
    final parameter Real K = k / h "Stiffness per unit engagement (N/m^(n+1))";
    final parameter Real e_w = (beta + pi) / 2 "Wrap point of the nearest-face offset (inside the free gap)";
    ImpactWrench.Interfaces.Flange_a flange_a "Hammer jaws (rotational)";
    ImpactWrench.Interfaces.Flange_b flange_b "Anvil jaws (rotational)";
    ImpactWrench.Interfaces.TFlange_a flange_t "Hammer (axial)";
    ImpactWrench.Interfaces.TSupport support_t "Anvil (axial, fixed in the housing)";
    Real theta(unit = "rad") "Hammer angle relative to the anvil";
    Real w_rel(unit = "rad/s") "Hammer angular velocity relative to the anvil";
    Real N_pass "Jaw passage index (integer; changes only in the free gap, where no contact is possible)";
    Real K_eff "Stiffness per unit engagement of the current passage";
    Real c_eff(unit = "s/m") "Hunt-Crossley damping of the current passage";
    Real mu_eff "Anvil-top friction of the current passage";
    Real e(unit = "rad") "Angle of the hammer jaw face past the nearest anvil jaw face";
    Real x(unit = "m") "Axial hammer travel";
    Real v(unit = "m/s") "Axial hammer velocity";
    Real d_t(unit = "m") "Penetration across the front jaw faces";
    Real d_b(unit = "m") "Penetration across the back jaw faces";
    Real d_z(unit = "m") "Engagement depth = jaw height - axial travel";
    Real S(unit = "m") "Effective engagement = contact length of the flat faces (d_z, or d_z - edge_chamfer with jaw_edge_contact)";
    Real dS "d S / d d_z";
    Real q(unit = "m") "Penetration normal to the 45 deg chamfer of the nearest edge (jaw_edge_contact)";
    Real dq(unit = "m/s") "Chamfer penetration rate";
    Real u(unit = "m") "Position along the chamfer (0 at the top end, edge_chamfer at the face end)";
    Real L_ch(unit = "m") "Contact length of the two chamfers (overlap of the facing chamfer strips, axial extent times sqrt 2)";
    Real f_u(unit = "N") "Force of the chamfer potential along the chamfer (change of the contact length)";
    Real f_ch_el(unit = "N");
    Real f_ch(unit = "N") "Normal force on the chamfer (>= 0; jaw_edge_contact)";
    Real o(unit = "m") "Angular overlap on the anvil top (arc length)";
    Real f_front_el(unit = "N");
    Real f_front(unit = "N") "Front face normal force (>= 0)";
    Real f_back_el(unit = "N");
    Real f_back(unit = "N") "Back face normal force (>= 0)";
    Real f_top_el(unit = "N");
    Real f_top(unit = "N") "Anvil-top contact force (>= 0)";
    Real f_edge(unit = "N") "Tangential force of the top-contact potential at the edge";
    Real tau_fric(unit = "N.m") "Friction torque on the anvil top (on the anvil)";
    Real tau_c(unit = "N.m") "Contact torque acting on the anvil";
    Real f_ax(unit = "N") "Axial contact force on the hammer (+ pushes it back)";
    Real E_stored(unit = "J") "Contact energy";
    Real P_loss(unit = "W") "Dissipated power";
  equation
    theta = flange_a.phi - flange_b.phi;
    w_rel = der(theta);
    N_pass = floor((theta - phi_gap0 - e_w) / pi + 1);
    e = theta - phi_gap0 - pi * N_pass;
    passage = N_pass;
    K_eff = K * exp(scatter_k * g_pass);
    c_eff = c * exp(scatter_c * g_pass);
    mu_eff = mu_top * exp(scatter_mu * g_pass);
    x = flange_t.s - support_t.s;
    v = der(x);
    d_t = r * e;
    d_b = r * (beta - e);
    d_z = h - x;
    S = if jaw_edge_contact then d_z - edge_chamfer else d_z;
    dS = 1;
    o = min(d_t, d_b);
    f_front_el = K_eff * S * max(d_t, 0) ^ n;
    f_front = max(0, f_front_el * (1 + 1.5 * c_eff * r * w_rel));
    f_back_el = K_eff * S * max(d_b, 0) ^ n;
    f_back = max(0, f_back_el * (1 - 1.5 * c_eff * r * w_rel));
    q = (o + d_z - edge_chamfer) / sqrt(2);
    dq = ((if noEvent(d_t < d_b) then r * w_rel else -r * w_rel) - v) / sqrt(2);
    u = (d_z - o + edge_chamfer) / 2;
    L_ch = sqrt(2) * max(min(u, edge_chamfer - u), 0);
    f_u = (if noEvent(2 * u < edge_chamfer) then 1 else -1) * sqrt(2) * K_eff * max(q, 0) ^ (n + 1) / (n + 1);
    f_ch_el = K_eff * L_ch * max(q, 0) ^ n;
    f_ch = max(0, f_ch_el * (1 + 1.5 * c_eff * dq));
    f_top_el = if jaw_edge_contact then K_eff * (o - edge_chamfer) * max(d_z, 0) ^ n else K_eff * max(o, 0) * max(d_z, 0) ^ n;
    f_top = if jaw_edge_contact and noEvent(q < o and q < d_z) then 0 else max(0, f_top_el * (1 - 1.5 * c_eff * v));
    f_edge = K_eff * max(d_z, 0) ^ (n + 1) / (n + 1);
    tau_fric = mu_eff * f_top * r * tanh(w_rel / w_reg);
    // jaw_edge_contact: near the corner the chamfer is the surface of least penetration; its contact
    // length L_ch meets the face length d_z - chamfer and the top length o - chamfer on the switching
    // lines, so the potential is continuous there (noEvent: no event indicator, off stays the base)
    tau_c = if e > 0 and e < beta and d_z > 0 then (if jaw_edge_contact and noEvent(q < o and q < d_z) then (if d_t < d_b then r * (f_ch / sqrt(2) - f_u / 2) else -r * (f_ch / sqrt(2) - f_u / 2)) else (if d_z < d_t and d_z < d_b then (if d_t < d_b then r * f_edge else -r * f_edge) + tau_fric else (if d_t < d_b then r * f_front else -r * f_back))) else 0;
    f_ax = if e > 0 and e < beta and d_z > 0 then (if jaw_edge_contact and noEvent(q < o and q < d_z) then f_ch / sqrt(2) + f_u / 2 else (if d_z < d_t and d_z < d_b then f_top else (if d_t < d_b then K_eff * dS * max(d_t, 0) ^ (n + 1) / (n + 1) else K_eff * dS * max(d_b, 0) ^ (n + 1) / (n + 1)))) else 0;
    E_stored = if e > 0 and e < beta and d_z > 0 then (if jaw_edge_contact and noEvent(q < o and q < d_z) then K_eff * L_ch * max(q, 0) ^ (n + 1) / (n + 1) else (if d_z < d_t and d_z < d_b then (if jaw_edge_contact then K_eff * (o - edge_chamfer) * max(d_z, 0) ^ (n + 1) / (n + 1) else K_eff * max(o, 0) * max(d_z, 0) ^ (n + 1) / (n + 1)) else (if d_t < d_b then K_eff * S * max(d_t, 0) ^ (n + 1) / (n + 1) else K_eff * S * max(d_b, 0) ^ (n + 1) / (n + 1)))) else 0;
    P_loss = if e > 0 and e < beta and d_z > 0 then (if jaw_edge_contact and noEvent(q < o and q < d_z) then (f_ch - f_ch_el) * dq else (if d_z < d_t and d_z < d_b then (-(f_top - f_top_el) * v + tau_fric * w_rel) else (if d_t < d_b then (f_front - f_front_el) * r * w_rel else -(f_back - f_back_el) * r * w_rel))) else 0;
    flange_b.tau = -tau_c;
    flange_a.tau = tau_c;
    flange_t.f = -f_ax;
    support_t.f = f_ax;
    annotation(Documentation(info="<html>
<p>WSP hammer jaws &ndash; anvil jaws, two pairs 180 deg apart, so the sequence repeats twice per relative revolution. Jaw faces: Hunt&ndash;Crossley contact <code>f = K S delta^n (1 + 1.5 c delta_dot)</code> (physics brief; n = 1.5 crowned, 1 flat), never pulling, whose stiffness grows with the engagement <code>S</code> = jaw height minus axial travel: an edge hit (3a) or a partial hit (3b) at little engagement, a full impact (3c) at full engagement, then recoil (4). Anvil top: while the hammer slides over it in jump-over (6a), a normal contact with friction <code>mu_top</code>; none in 6b, 1, 2. The effect <code>jaw_edge_contact</code> adds 45 deg chamfers on both jaw edges, where partly overlapping jaws meet a soft, inclined surface (3a, 3b). Per-passage scatter of stiffness, damping and top friction. <code>k</code>, <code>c</code>: tuned; <code>r</code>, <code>h</code>, <code>beta</code>, <code>mu_top</code>: estimates.</p><p>Parameters marked <i>estimate</i> have no source and are calibrated (<code>configs/cc2.yaml</code>, <code>impactsim calibrate</code>); <i>tuned</i> ones were fitted to the paper's medium-speed pulse (Fig. 15, Table 1); <i>paper</i> ones are the paper's measured values.</p>
</html>"));
  end JawContact;

  model Anvil "CSS anvil / output shaft: jaws to square drive; rigid, or with its torsional mode (effect anvil_torsion_mode); states 3a-3c, 4, 6a (loaded), all"
    parameter Real J(unit = "kg.m2", min = 0) = 2e-5 "Total anvil mass moment of inertia (estimate)";
    parameter Boolean anvil_torsion_mode = false "Effect anvil_torsion_mode: anvil split into jaw and square-drive inertias joined by its torsional stiffness";
    parameter Real jaw_fraction(min = 0, max = 1) = 0.6 "anvil_torsion_mode: fraction of J at the jaw end";
    parameter Real k_t(unit = "N.m/rad", min = 0) = 3e4 "anvil_torsion_mode: torsional stiffness of the anvil shaft (estimate)";
    parameter Real d_t(unit = "N.m.s/rad", min = 0) = 0.05 "anvil_torsion_mode: material damping of the anvil shaft";
    parameter Real phi_start(unit = "rad") = 0 "Start angle";
    final parameter Real J1 = if anvil_torsion_mode then jaw_fraction * J else J "Inertia moving with the jaws";
    final parameter Real J2 = (1 - jaw_fraction) * J "Inertia of the square-drive end (torsion mode)";
    ImpactWrench.Interfaces.Flange_a flange_a "Anvil jaws";
    ImpactWrench.Interfaces.Flange_b flange_b "Anvil square drive (socket side)";
    Real phi(unit = "rad", start = phi_start, fixed = true) "Angle of the jaw end";
    Real w(unit = "rad/s", start = 0, fixed = true) "Angular velocity of the jaw end";
    Real phi2(unit = "rad", start = phi_start, fixed = true) "Angle of the square-drive end (follows phi through k_t; fed back only with anvil_torsion_mode)";
    Real w2(unit = "rad/s", start = 0, fixed = true) "Angular velocity of the square-drive end";
    Real tau_t(unit = "N.m") "Torque in the anvil shaft (torsion mode)";
    Real E_stored(unit = "J") "Kinetic (+ elastic) energy";
    Real P_loss(unit = "W") "Material damping of the anvil shaft (torsion mode; 0 otherwise)";
  equation
    phi = flange_a.phi;
    flange_b.phi = if anvil_torsion_mode then phi2 else phi;
    w = der(phi);
    w2 = der(phi2);
    tau_t = k_t * (phi2 - phi) + d_t * (w2 - w);
    J1 * der(w) = flange_a.tau + (if anvil_torsion_mode then tau_t else flange_b.tau);
    J2 * der(w2) = (if anvil_torsion_mode then flange_b.tau else 0) - tau_t;
    E_stored = if anvil_torsion_mode then 0.5 * J1 * w ^ 2 + 0.5 * J2 * w2 ^ 2 + 0.5 * k_t * (phi2 - phi) ^ 2 else 0.5 * J1 * w ^ 2;
    P_loss = if anvil_torsion_mode then d_t * (w2 - w) ^ 2 else 0;
    annotation(Documentation(info="<html>
<p>CSS anvil / output shaft from the jaws to the square drive. Rigid in the base model. With the effect <code>anvil_torsion_mode</code> it is split into a jaw-end and a square-drive inertia (<code>jaw_fraction</code>) joined by its torsional stiffness <code>k_t</code> and damping <code>d_t</code>: a high-frequency mode that rings during and after the pulse. Loaded in the impact states 3a&ndash;3c, 4 and in 6a. <code>J</code>, <code>k_t</code>: estimates.</p><p>Parameters marked <i>estimate</i> have no source and are calibrated (<code>configs/cc2.yaml</code>, <code>impactsim calibrate</code>); <i>tuned</i> ones were fitted to the paper's medium-speed pulse (Fig. 15, Table 1); <i>paper</i> ones are the paper's measured values.</p>
</html>"));
  end Anvil;

  partial model PartialSocket "CSS socket with WSP socket drive (anvil square / bolt hex): torsional spring-damper, optional angular clearance (effect socket_backlash); states 3a-3c, 4"
    parameter Real k(unit = "N.m/rad", min = 0) = 15000 "Torsional stiffness of socket and drive (tuned)";
    parameter Real d(unit = "N.m.s/rad", min = 0) = 1.0 "Torsional damping of socket and drive (tuned)";
    parameter Boolean socket_backlash = false "Effect socket_backlash: angular clearance in the socket drive";
    parameter Real b(unit = "rad", min = 0) = 0.02 "socket_backlash: total angular clearance";
    parameter Real phi_damp(unit = "rad", min = 1e-9) = 1e-4 "socket_backlash: twist over which the damping fades in after contact";
    parameter Real d_flank(unit = "N.m.s/rad", min = 0) = 1.0 "socket_backlash: damping of the drive flanks in contact, unilateral (pushes, never pulls; none in the gap)";
    final parameter Real b_half = if socket_backlash then b / 2 else 0;
    Real phi_tw(unit = "rad") "Twist anvil minus joint side";
    Real w_tw(unit = "rad/s") "Twist rate";
    Real phi_c(unit = "rad") "Elastic twist (clearance removed)";
    Real cf "Damping engagement factor";
    Real tau_s(unit = "N.m") "Torque the socket applies to the joint";
    Real E_stored(unit = "J") "Elastic energy";
    Real P_loss(unit = "W") "Dissipated power";
  equation
    phi_c = phi_tw - max(min(phi_tw, b_half), -b_half);
    cf = if socket_backlash then min(1, abs(phi_c) / phi_damp) else 1;
    tau_s = if socket_backlash then (if phi_c > 0 then max(0, k * phi_c + d_flank * cf * w_tw) else min(0, k * phi_c + d_flank * cf * w_tw)) else k * phi_c + d * cf * w_tw;
    E_stored = 0.5 * k * phi_c ^ 2;
    P_loss = if socket_backlash then (tau_s - k * phi_c) * w_tw else d * cf * w_tw ^ 2;
    annotation(Documentation(info="<html>
<p>CSS socket with the WSP socket drive (anvil square / bolt hex): a torsional spring&ndash;damper <code>k</code>, <code>d</code> between anvil and joint. With the effect <code>socket_backlash</code> the drive has a total angular clearance <code>b</code>: no torque inside it, unilateral flank damping <code>d_flank</code> in contact (fading in over <code>phi_damp</code>, so the torque is continuous at contact). Carries the pulse in 3a&ndash;3c and 4. <code>k</code>, <code>d</code>: tuned.</p><p>Parameters marked <i>estimate</i> have no source and are calibrated (<code>configs/cc2.yaml</code>, <code>impactsim calibrate</code>); <i>tuned</i> ones were fitted to the paper's medium-speed pulse (Fig. 15, Table 1); <i>paper</i> ones are the paper's measured values.</p>
</html>"));
  end PartialSocket;

  model Socket "CSS socket between anvil flange and joint flange (WSP socket drive); states 3a-3c, 4"
    extends ImpactWrench.Components.PartialSocket;
    extends ImpactWrench.Interfaces.PartialTwoFlanges;
  equation
    phi_tw = flange_a.phi - flange_b.phi;
    w_tw = der(phi_tw);
    flange_a.tau = tau_s;
    flange_b.tau = -tau_s;
    annotation(Documentation(info="<html>
<p>The socket between two flanges (anvil square drive, joint), for single models that hold the tool and the joint (<code>Examples</code>).</p>
</html>"));
  end Socket;

  model SocketOnInput "CSS socket whose joint side is given by signals (FMU boundary to the joint, C nut/bolt side); states 3a-3c, 4"
    extends ImpactWrench.Components.PartialSocket;
    ImpactWrench.Interfaces.Flange_a flange_a "Anvil square drive";
    input Real phi_b(unit = "rad") "Joint-side angle";
    input Real w_b(unit = "rad/s") "Joint-side angular velocity";
  equation
    phi_tw = flange_a.phi - phi_b;
    w_tw = der(flange_a.phi) - w_b;
    flange_a.tau = tau_s;
    annotation(Documentation(info="<html>
<p>The socket at the FMU boundary of the hammer mechanism: its joint side is given by the signals <code>phi_b</code>, <code>w_b</code> (the joint FMU's <code>drive_phi</code>, <code>drive_w</code>), and its torque <code>tau_s</code> is the output to the joint. The socket torque depends directly on these inputs and the joint's outputs are states, so tool and joint form no algebraic loop.</p>
</html>"));
  end SocketOnInput;

  model BarImpedance "CSS torsional Hopkinson measuring bar (C clamp beyond): wave impedance Z = rho c Ip acting like a damper until reflections return; states 3a-3c, 4, 6a"
    parameter Real d_bar(unit = "m", min = 0) = 0.033 "Bar diameter (tuned)";
    parameter Real rho(unit = "kg/m3", min = 0) = 7850 "Density (steel)";
    parameter Real G(unit = "Pa", min = 0) = 80e9 "Shear modulus (steel)";
    final parameter Real Ip(unit = "m4") = pi * d_bar ^ 4 / 32 "Polar area moment";
    final parameter Real Z(unit = "N.m.s/rad") = rho * sqrt(G / rho) * Ip "Torsional wave impedance";
    ImpactWrench.Interfaces.Flange_a flange "Bar end";
    Real w(unit = "rad/s") "Bar end angular velocity";
    Real tau(unit = "N.m") "Torque transmitted into the bar";
    Real P_loss(unit = "W") "Power carried away by the torsional wave";
  equation
    w = der(flange.phi);
    tau = Z * w;
    flange.tau = tau;
    P_loss = tau * w;
    annotation(Documentation(info="<html>
<p>CSS torsional Hopkinson measuring bar (paper Sect. 2.2), with the clamp beyond it (C). Until the reflection from the far end returns, the bar loads its end like a rotational damper with the wave impedance <code>Z = rho c Ip</code>, <code>c = sqrt(G/rho)</code>, <code>Ip = pi d^4/32</code> (physics brief); the transmitted torque <code>Z w</code> is what the bar's strain gauges measure (Table 1). Acts in 3a&ndash;3c, 4, 6a. <code>rho</code>, <code>G</code>: steel; <code>d_bar</code>: tuned.</p><p>Parameters marked <i>estimate</i> have no source and are calibrated (<code>configs/cc2.yaml</code>, <code>impactsim calibrate</code>); <i>tuned</i> ones were fitted to the paper's medium-speed pulse (Fig. 15, Table 1); <i>paper</i> ones are the paper's measured values.</p>
</html>"));
  end BarImpedance;

  model ThreadedJoint "Bolted joint after Japing et al. / ISO 16047: WSP thread (bolt-nut), WSP head (bolt head-washer), CSS bolt shank and clamped parts in series; effects thread_friction_preload, stribeck_thread, head_misalignment; states 3a-3c (rotation), 4-6b (sticking)"
    parameter Real P(unit = "m") = 1.5e-3 "Thread pitch (M10)";
    parameter Real d2(unit = "m") = 9.026e-3 "Pitch diameter (M10)";
    parameter Real D_Km(unit = "m") = 12.8e-3 "Effective head friction diameter (d_w + d_h)/2 (physics.md)";
    parameter Real mu_G(min = 0) = 0.0923 "Thread friction coefficient, static = sliding (paper)";
    parameter Real mu_K(min = 0) = 0.12 "Head friction coefficient (estimate)";
    parameter Real d_thread(unit = "N.m.s/rad", min = 0) = 0.6 "Viscous thread friction (paper)";
    parameter Real d_head(unit = "N.m.s/rad", min = 0) = 0 "Viscous head friction (estimate)";
    parameter Real w_reg(unit = "rad/s", min = 1e-9) = 0.1 "Regularisation speed of the Coulomb friction";
    parameter Real k_b(unit = "N/m", min = 0) = 2.5e8 "Axial bolt stiffness (M10 8.8, estimate)";
    parameter Real k_p(unit = "N/m", min = 0) = 5.0e8 "Axial stiffness of clamped parts and force ring (estimate)";
    parameter Boolean thread_friction_preload = false "Effect thread_friction_preload: the thread friction, both of the paper's components (coefficient mu_G and viscous d_thread), rises with preload to a steady level";
    parameter Real tfp_rise(min = -1) = 0.3 "thread_friction_preload: relative rise of the thread friction at high preload";
    parameter Real tfp_F(unit = "N", min = 1) = 1.0e4 "thread_friction_preload: preload scale of the rise";
    parameter Boolean stribeck_thread = false "Effect stribeck_thread: Stribeck peak of mu_G at low sliding speed";
    parameter Real stribeck_peak(min = 0) = 0.6 "stribeck_thread: breakaway excess of mu_G";
    parameter Real stribeck_w(unit = "rad/s", min = 1e-6) = 3.0 "stribeck_thread: Stribeck speed";
    parameter Boolean head_misalignment = false "Effect head_misalignment: bearing face not perpendicular, joint stiffens progressively";
    parameter Real mis_phi(unit = "rad", min = 0) = 0.1 "head_misalignment: rotation over which the full stiffness builds up (0 = no misalignment, the base law)";
    final parameter Real mis_div(unit = "rad") = max(mis_phi, 1e-300) "mis_phi as a divisor: exp(-phi/mis_div) = 0 for phi > 0 at mis_phi = 0, so the law tends continuously to the base law";
    final parameter Real k_ser(unit = "N/m") = k_b * k_p / (k_b + k_p) "Bolt and clamped parts in series";
    final parameter Real kF(unit = "N/rad") = P / (2 * pi) * k_ser "Preload per rotation after snug";
    ImpactWrench.Interfaces.Flange_a flange "Bolt head (socket side)";
    Real phi(unit = "rad") "Rotation after snug";
    Real w(unit = "rad/s") "Bolt angular velocity";
    Real phi_p(unit = "rad") "Effective preload rotation";
    Real F(unit = "N") "Preload";
    Real tfp_factor "thread_friction_preload: factor on both thread friction components (1 when off)";
    Real mu_G_eff "Effective thread friction coefficient";
    Real tau_pitch(unit = "N.m") "Pitch (preload) part of the thread torque";
    Real thread_torque(unit = "N.m") "Thread torque (measured on the nut side)";
    Real head_torque(unit = "N.m") "Head friction torque";
    Real tau(unit = "N.m") "Total torque at the bolt head";
    Real E_stored(unit = "J") "Elastic energy of bolt and clamped parts";
    Real P_loss(unit = "W") "Friction power";
  equation
    phi = flange.phi;
    w = der(phi);
    phi_p = if head_misalignment then max(phi, 0) - mis_phi * (1 - exp(-max(phi, 0) / mis_div)) else max(phi, 0);
    F = kF * phi_p;
    tfp_factor = if thread_friction_preload then 1 + tfp_rise * (1 - exp(-F / tfp_F)) else 1;
    mu_G_eff = mu_G * tfp_factor * (if stribeck_thread then 1 + stribeck_peak * exp(-(w / stribeck_w) ^ 2) else 1);
    tau_pitch = F * P / (2 * pi);
    thread_torque = tau_pitch + F * 0.58 * d2 * mu_G_eff * tanh(w / w_reg) + tfp_factor * d_thread * w;
    head_torque = F * mu_K * D_Km / 2 * tanh(w / w_reg) + d_head * w;
    tau = thread_torque + head_torque;
    flange.tau = tau;
    E_stored = P / (2 * pi) * kF * (if head_misalignment then max(phi, 0) ^ 2 / 2 - mis_phi * max(phi, 0) + mis_phi ^ 2 * (1 - exp(-max(phi, 0) / mis_div)) else max(phi, 0) ^ 2 / 2);
    P_loss = (tau - tau_pitch) * w;
    annotation(Documentation(info="<html>
<p>Bolted joint after Japing et al. on the ISO 16047 rig (paper Sect. 2.3): M10x1.5, strength class 8.8. CSS bolt shank and clamped parts in series give the preload per rotation after snug <code>dF/dphi = P/(2 pi) k_b k_p/(k_b + k_p)</code>; WSP thread (bolt&ndash;nut) and WSP head (bolt head&ndash;washer) give the VDI 2230 torques <code>F (P/(2 pi) + 0.58 d2 mu_G)</code> and <code>F mu_K D_Km/2</code>, regularised Coulomb plus viscous. The bolt turns during the impacts (3a&ndash;3c) and sticks in between (4&ndash;6b). Effects: <code>thread_friction_preload</code> (thread friction rising with preload to a steady level, paper Fig. 18), <code>stribeck_thread</code> (Stribeck peak at low sliding speed), <code>head_misalignment</code> (bearing face not perpendicular: the joint stiffens progressively). <code>mu_G</code> = 0.0923 and the viscous part 0.6 N m s/rad: paper; <code>P</code>, <code>d2</code>, <code>D_Km</code>: M10 standard values; <code>k_b</code>, <code>k_p</code>, <code>mu_K</code>: estimates.</p><p>Parameters marked <i>estimate</i> have no source and are calibrated (<code>configs/cc2.yaml</code>, <code>impactsim calibrate</code>); <i>tuned</i> ones were fitted to the paper's medium-speed pulse (Fig. 15, Table 1); <i>paper</i> ones are the paper's measured values.</p>
</html>"));
  end ThreadedJoint;

  model JointRate "ISO 5393 test joint (WSP thread/head lumped, CSS joint rate): torque rises linearly after snug to the target torque at theta_target; elastic share alpha, rest friction; states 3a-3c, 4-6b"
    parameter Real T_target(unit = "N.m", min = 0) = 200 "Target torque (estimate)";
    parameter Real theta_target(unit = "rad", min = 1e-6) = pi / 6 "Rotation after snug to reach T_target (hard 30 deg, soft 720 deg)";
    parameter Real alpha(min = 0, max = 1) = 0.2 "Elastic (back-driving) share of the joint torque";
    parameter Real d(unit = "N.m.s/rad", min = 0) = 0.1 "Viscous friction";
    parameter Real w_reg(unit = "rad/s", min = 1e-9) = 0.1 "Regularisation speed of the Coulomb friction";
    final parameter Real k(unit = "N.m/rad") = T_target / theta_target "Joint rate";
    ImpactWrench.Interfaces.Flange_a flange "Joint drive (bolt head)";
    Real phi(unit = "rad") "Rotation after snug";
    Real w(unit = "rad/s") "Angular velocity";
    Real T_j(unit = "N.m") "Quasi-static joint torque k * rotation";
    Real tau(unit = "N.m") "Torque at the joint drive";
    Real E_stored(unit = "J") "Elastic energy";
    Real P_loss(unit = "W") "Friction power";
  equation
    phi = flange.phi;
    w = der(phi);
    T_j = k * max(phi, 0);
    tau = T_j * (alpha + (1 - alpha) * tanh(w / w_reg)) + d * w;
    flange.tau = tau;
    E_stored = 0.5 * alpha * k * max(phi, 0) ^ 2;
    P_loss = (tau - alpha * T_j) * w;
    annotation(Documentation(info="<html>
<p>ISO 5393 test joint: the thread and head WSPs lumped into a joint rate (CSS). The quasi-static torque rises linearly after snug to <code>T_target</code> at <code>theta_target</code> (hard joint 30 deg, soft joint 720 deg; ISO 5393, which itself excludes impact tools: a reference load, not a test of them). A share <code>alpha</code> is elastic (drives the bolt back), the rest friction that holds while the joint sticks. Acts in 3a&ndash;3c and 4&ndash;6b. <code>T_target</code>, <code>alpha</code>, <code>d</code>: estimates.</p><p>Parameters marked <i>estimate</i> have no source and are calibrated (<code>configs/cc2.yaml</code>, <code>impactsim calibrate</code>); <i>tuned</i> ones were fitted to the paper's medium-speed pulse (Fig. 15, Table 1); <i>paper</i> ones are the paper's measured values.</p>
</html>"));
  end JointRate;

  annotation(Documentation(info="<html>
<p>The bodies (CSS), working surface pairs (WSP) and supports of the hammer mechanism and of the joints. Each class names its key element and the C&amp;C&sup2;-Sequence states in which it acts (paper Sect. 3.2.1, Fig. 11): 1 spring relaxation, 2 constant hammer speed, 3a edge / 3b partial / 3c full impact, 4 recoil, 5 re-acceleration, 6a jump-over in friction contact, 6b free jump-over. Every compliant or dissipative element reports <code>E_stored</code> and <code>P_loss</code>. The unmodelled effects of the diagnosis vocabulary are Boolean parameters of the component they belong to, <code>false</code> by default.</p>
</html>"));
end Components;
