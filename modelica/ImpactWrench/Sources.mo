within ImpactWrench;
package Sources "Drives: C motor/battery and signal-driven torque sources"

  model BrushlessMotor "C motor/battery: brushless motor on a PWM inverter; the power level is the duty (open loop) or a speed set point (closed loop), battery and motor constants shared by all levels; effect battery_sag; acts in all states, load peaks in 4, 5"
    parameter Real n0_rpm(unit = "rev/min", min = 0) = 12000 "Selected power level: motor speed at no load, slow 10000, medium 12000, fast 16000 (paper)";
    parameter Real n_full_rpm(unit = "rev/min", min = 1) = 18000 "No-load speed at full duty and U_nom, shared by all levels (estimate; at least the fast level)";
    parameter Real U_bat(unit = "V", min = 0) = 21.6 "Battery voltage (estimate: 22 V class pack)";
    parameter Real U_nom(unit = "V", min = 1e-6) = 21.6 "Voltage at which n0_rpm and n_full_rpm hold";
    parameter Real d_m(unit = "N.m.s/rad", min = 1e-9) = 1.2e-3 "Slope of the torque-speed line, k_t k_e / R, shared by all levels (estimate)";
    parameter Real tau_max(unit = "N.m", min = 0) = 100 "Current limit as motor torque, k_t I_max, shared by all levels (default: inactive)";
    parameter Boolean speed_control = false "Level law: false = PWM duty n0_rpm / n_full_rpm (open loop); true = speed control to n0_rpm, duty up to 1 under load";
    parameter Real k_speed(unit = "s/rad", min = 0) = 0.01 "Speed control: duty added per rad/s below the set speed (proportional gain, shared)";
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
    Real duty "PWM duty of the inverter, 0..1";
    Real w0(unit = "rad/s") "No-load speed at the duty and U";
    Real w0_eff(unit = "rad/s") "No-load speed of the applied voltage: w0, or lower where the current limit cuts the duty";
    Real tau_el(unit = "N.m") "Motor torque of the current (line, capped by the current limit), before ripple";
    Real w_rel(unit = "rad/s") "Rotor speed relative to the stator";
    Real phi_rel(unit = "rad") "Rotor angle relative to the stator";
    Real g_ripple "Ripple shape (zero mean, unit std over random phases)";
    Real tau_m(unit = "N.m") "Motor torque";
    Real P_el(unit = "W") "Electrical power";
    Real P_loss(unit = "W") "Motor loss (copper), P_el - mechanical power";
  equation
    w_rel = der(flange.phi) - support.w;
    U = U_bat - (if battery_sag then sag_V_per_kJ * E_drawn / 1000 else 0);
    duty = if speed_control then min(1, max(0, n0_rpm / n_full_rpm + k_speed * (n0_rpm * 2 * pi / 60 - w_rel))) else n0_rpm / n_full_rpm;
    w0 = (n0_rpm * 2 * pi / 60 + (if speed_control then (duty - n0_rpm / n_full_rpm) * n_full_rpm * 2 * pi / 60 else 0)) * U / U_nom;
    phi_rel = flange.phi - support.phi;
    g_ripple = sqrt(2 / 3) * (sin(ripple_order1 * phi_rel + ripple_phase1) + sin(ripple_order2 * phi_rel + ripple_phase2) + sin(ripple_order3 * phi_rel + ripple_phase3));
    tau_el = min(d_m * (w0 - w_rel), tau_max);
    w0_eff = if d_m * (w0 - w_rel) > tau_max then w_rel + tau_max / d_m else w0;
    tau_m = tau_el * (1 + ripple * g_ripple);
    P_el = tau_m * w0_eff;
    der(E_drawn) = P_el;
    P_loss = tau_m * (w0_eff - w_rel);
    flange.tau = -tau_m;
    support.tau = tau_m;
    annotation(Documentation(info="<html>
<p>C motor/battery: brushless motor on a PWM inverter fed by the battery. At duty <code>d</code> the motor sees the mean voltage <code>d U</code>, so its torque&ndash;speed line is <code>tau = d_m (w0 - w)</code> with the no-load speed <code>w0 = d w_full U/U_nom</code> (<code>w_full</code> = <code>n_full_rpm</code>): the duty shifts the whole line, its slope <code>d_m = k_t k_e / R</code> stays. The current limit <code>tau_max = k_t I_max</code> caps the torque; the inverter then lowers the applied voltage, so the battery power is <code>tau w0_eff</code> with <code>w0_eff = w + tau_max/d_m</code>, and <code>tau (w0_eff - w)</code> is the copper loss. Battery voltage, <code>n_full_rpm</code>, <code>d_m</code>, <code>tau_max</code> and <code>k_speed</code> are the same at every level.</p>
<p>The power level (paper: slow 10000, medium 12000, fast 16000 rpm, &ldquo;corresponding with the rotational speed of the motor&rdquo;) is what the user selects, <code>n0_rpm</code>, and the level law says what the electronics make of it. <code>speed_control = false</code>: open-loop PWM, duty <code>n0_rpm/n_full_rpm</code>, so <code>n0_rpm</code> is the no-load speed. <code>speed_control = true</code>: proportional speed control to the set speed <code>n0_rpm</code> with that duty as feed-forward; under load the duty rises by <code>k_speed</code> per rad/s of speed error up to 1, so the torque ceiling is the full-duty line and the current limit. With the effect <code>battery_sag</code> the voltage falls by <code>sag_V_per_kJ</code> per kJ drawn, so torque and no-load speed fall over the run. Optional torque ripple (scatter; 0 in the base model) of orders 1, 2 and 6 per rotor revolution. It drives every state; its load peaks in 4, 5. All constants: estimates.</p><p>Parameters marked <i>estimate</i> have no source and are calibrated (<code>configs/cc2.yaml</code>, <code>impactsim calibrate</code>); <i>tuned</i> ones were fitted to the paper's medium-speed pulse (Fig. 15, Table 1); <i>paper</i> ones are the paper's measured values.</p>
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
