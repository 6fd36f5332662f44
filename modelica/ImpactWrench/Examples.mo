within ImpactWrench;
package Examples "Combined single-model references (tool and joint in one model, connected directly)"

  model HammerOnBar "Hammer mechanism on the torsional Hopkinson bar in one model (reference for co-simulation); C&C2 states 1-6b"
    extends ImpactWrench.BaseClasses.PartialHammerMechanism;
    ImpactWrench.Components.Socket socket "CSS socket with WSP socket drive";
    ImpactWrench.Components.Inertia barEnd(J = 5e-5) "CSS bar-end inertia (same as Joints.HopkinsonBar)";
    ImpactWrench.Components.BarImpedance bar "CSS measuring bar";
    output Real socket_tau(unit = "N.m") "Socket torque on the bar end";
    output Real measured_torque(unit = "N.m") "Torque transmitted into the bar";
  equation
    connect(anvil.flange_b, socket.flange_a);
    connect(socket.flange_b, barEnd.flange_a);
    connect(barEnd.flange_b, bar.flange);
    socket_tau = socket.tau_s;
    measured_torque = bar.tau;
    annotation(Documentation(info="<html>
<p>Hammer mechanism, socket, bar-end inertia and Hopkinson bar in one model: the reference of the Table 1 test. Same components and parameters as HammerMechanism + Joints.HopkinsonBar.</p>
</html>"));
  end HammerOnBar;

  model HammerOnBoltedJoint "Hammer mechanism on the ISO 16047 bolted-joint rig in one model (reference for co-simulation); C&C2 states 1-6b"
    extends ImpactWrench.BaseClasses.PartialHammerMechanism;
    ImpactWrench.Components.Socket socket "CSS socket with WSP socket drive";
    ImpactWrench.Components.Inertia boltHead(J = 1e-4) "CSS drive inertia (same as Joints.BoltedJoint)";
    ImpactWrench.Components.ThreadedJoint bolt "WSP thread + WSP head + CSS bolt/clamped parts";
    output Real socket_tau(unit = "N.m") "Socket torque on the bolt head";
    output Real measured_torque(unit = "N.m") "Torque the socket applies to the bolt head (the rig's transducer)";
    output Real preload(unit = "N") "Bolt preload";
    output Real thread_torque(unit = "N.m") "Thread torque";
  equation
    connect(anvil.flange_b, socket.flange_a);
    connect(socket.flange_b, boltHead.flange_a);
    connect(boltHead.flange_b, bolt.flange);
    socket_tau = socket.tau_s;
    measured_torque = socket.tau_s;
    preload = bolt.F;
    thread_torque = bolt.thread_torque;
    annotation(Documentation(info="<html>
<p>Hammer mechanism, socket, bolt-head inertia and threaded joint in one model: the reference of the tightening test. Same components and parameters as HammerMechanism + Joints.BoltedJoint.</p>
</html>"));
  end HammerOnBoltedJoint;

  annotation(Documentation(info="<html>
<p>Single models that connect the tool and a joint directly, with the same components and parameters as the FMUs (<code>Components.Socket</code> instead of <code>SocketOnInput</code>): references for the co-simulation master (strong coupling, the certificate) and for tests.</p>
</html>"));
end Examples;
