# The paper's Table 1 as a diagnosis case: the only real measurement the project has.
# The model is parameterised on medium (as the paper did), the gap located at fast, and slow held out.
format: impact-diagnosis-case/2
calibrate: [hb_medium]
diagnose: [hb_fast]
holdout: [hb_slow]
