within ImpactWrench;
package Sources "Drives: C motor/battery and signal-driven torque sources"

  model BrushlessMotor "C motor/battery: brushless motor with a linear torque-speed line; no-load speed = power level, scaled by the battery voltage (effect battery_sag); acts in all states, load peaks in 4, 5"
    parameter Real n0_rpm(unit = "rev/min", min = 0) = 12000 "No-load speed = power level: slow 10000, medium 12000, fast 16000 (paper)";
    parameter Real U_bat(unit = "V", min = 0) = 21.6 "Battery voltage (estimate: 22 V class pack)";
    parameter Real U_nom(unit = "V", min = 1e-6) = 21.6 "Voltage at which n0_rpm holds";
    parameter Real d_m(unit = "N.m.s/rad", min = 0) = 1.2e-3 "Slope of the torque-speed line (stall torque / no-load speed, estimate)";
    parameter Real tau_max(unit = "N.m", min = 0) = 100 "Current-limit torque (default: inactive)";
    parameter Boolean battery_sag = false "Effect battery_sag: voltage falls with the energy drawn from the battery";
    parameter Real sag_V_per_kJ(unit = "V/kJ", min = 0) = 20 "battery_sag: voltage drop per kJ drawn";
    parameter Real ripple(min = 0, max = 0.4) = 0 "Scatter: torque ripple, relative std of the motor torque (0 = base model)";
    parameter Real ripple_order1 = 1 "Scatter: order of ripple harmonic 1 per rotor revolution (eccentricity)";
    parameter Real ripple_order2 = 2 "Scatter: order of ripple harmonic 2 per rotor revolution";
    parameter Real ripple_order3 = 6 "Scatter: order of ripple harmonic 3 per rotor revolution (commutation, 6 steps per electrical revolution)";
    parameter Real ripple_phase1(unit = "rad") = 0 "Scatter: phase of ripple harmonic 1 (Monte Carlo draw, uniform 0..2 pi)";
    parameter Real ripple_phase2(unit = "rad") = 0 "Scatter: phase of ripple harmonic 2 (Monte Carlo draw)";
    parameter Real ripple_phase3(unit = "rad") = 0 "Scatter: phase of ripple harmonic 3 (Monte Carlo draw)";
    ImpactWrench.Interfaces.Flange_b flange "Rotor";
    ImpactWrench.Interfaces.Support support "Stator (housing)";
    Real E_drawn(unit = "J", start = 0, fixed = true) "Electrical energy drawn from the battery";
    Real U(unit = "V") "Effective supply voltage";
    Real w0(unit = "rad/s") "No-load speed at U";
    Real w_rel(unit = "rad/s") "Rotor speed relative to the stator";
    Real phi_rel(unit = "rad") "Rotor angle relative to the stator";
    Real g_ripple "Ripple shape (zero mean, unit std over random phases)";
    Real tau_m(unit = "N.m") "Motor torque";
    Real P_el(unit = "W") "Electrical power";
    Real P_loss(unit = "W") "Motor loss (copper), P_el - mechanical power";
  equation
    w_rel = der(flange.phi) - support.w;
    U = U_bat - (if battery_sag then sag_V_per_kJ * E_drawn / 1000 else 0);
    w0 = n0_rpm * 2 * pi / 60 * U / U_nom;
    phi_rel = flange.phi - support.phi;
    g_ripple = sqrt(2 / 3) * (sin(ripple_order1 * phi_rel + ripple_phase1) + sin(ripple_order2 * phi_rel + ripple_phase2) + sin(ripple_order3 * phi_rel + ripple_phase3));
    tau_m = min(d_m * (w0 - w_rel), tau_max) * (1 + ripple * g_ripple);
    P_el = tau_m * w0;
    der(E_drawn) = P_el;
    P_loss = tau_m * (w0 - w_rel);
    flange.tau = -tau_m;
    support.tau = tau_m;
    annotation(Documentation(info="<html>
<p>C motor/battery: brushless motor with a linear torque&ndash;speed line <code>tau = d_m (w0 - w)</code>, limited to <code>tau_max</code>, between rotor and stator (housing). The power level is the no-load speed <code>n0_rpm</code>: slow 10000, medium 12000, fast 16000 rpm (paper), scaled by the supply voltage. With the effect <code>battery_sag</code> the voltage falls by <code>sag_V_per_kJ</code> per kJ drawn, so torque and no-load speed fall over the run. Optional torque ripple (scatter; 0 in the base model) of orders 1, 2 and 6 per rotor revolution. It drives every state; its load peaks in 4, 5. <code>U_bat</code>, <code>d_m</code>: estimates.</p><p>Parameters marked <i>estimate</i> have no source and are calibrated (<code>configs/cc2.yaml</code>, <code>impactsim calibrate</code>); <i>tuned</i> ones were fitted to the paper's medium-speed pulse (Fig. 15, Table 1); <i>paper</i> ones are the paper's measured values.</p>
</html>"));
  end BrushlessMotor;

  model TorqueInput "C joint boundary: torque given by a signal (e.g. the socket torque from the tool FMU) drives the flange; all states"
    input Real tau(unit = "N.m") "Driving torque";
    ImpactWrench.Interfaces.Flange_b flange "Driven flange";
  equation
    flange.tau = -tau;
    annotation(Documentation(info="<html>
<p>C joint boundary: a torque given by a signal drives the flange, e.g. the hammer FMU's socket torque on a joint FMU's drive inertia.</p>
</html>"));
  end TorqueInput;

  annotation(Documentation(info="<html>
<p>Drives: the C motor/battery connector of the tool and the signal-driven torque source at the joint FMUs' boundary.</p>
</html>"));
end Sources;
