# FMUs built from the ImpactWrench package: Modelica model -> FMU name and FMI version.
# Every model is built as FMI 2 and FMI 3 (suffix _fmi3). Examples.* are single-model references
# (tool and joint connected directly) for checking co-simulation results.
- {model: ImpactWrench.HammerMechanism, fmu: HammerMechanism, fmi: 2}
- {model: ImpactWrench.HammerMechanism, fmu: HammerMechanism_fmi3, fmi: 3}
- {model: ImpactWrench.Joints.BoltedJoint, fmu: BoltedJoint, fmi: 2}
- {model: ImpactWrench.Joints.BoltedJoint, fmu: BoltedJoint_fmi3, fmi: 3}
- {model: ImpactWrench.Joints.HopkinsonBar, fmu: HopkinsonBar, fmi: 2}
- {model: ImpactWrench.Joints.HopkinsonBar, fmu: HopkinsonBar_fmi3, fmi: 3}
- {model: ImpactWrench.Joints.HardJoint, fmu: HardJoint, fmi: 2}
- {model: ImpactWrench.Joints.HardJoint, fmu: HardJoint_fmi3, fmi: 3}
- {model: ImpactWrench.Joints.SoftJoint, fmu: SoftJoint, fmi: 2}
- {model: ImpactWrench.Joints.SoftJoint, fmu: SoftJoint_fmi3, fmi: 3}
- {model: ImpactWrench.Examples.HammerOnBar, fmu: HammerOnBar, fmi: 2}
- {model: ImpactWrench.Examples.HammerOnBar, fmu: HammerOnBar_fmi3, fmi: 3}
- {model: ImpactWrench.Examples.HammerOnBoltedJoint, fmu: HammerOnBoltedJoint, fmi: 2}
- {model: ImpactWrench.Examples.HammerOnBoltedJoint, fmu: HammerOnBoltedJoint_fmi3, fmi: 3}
