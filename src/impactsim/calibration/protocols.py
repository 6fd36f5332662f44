"""How Table 1 validates a model: calibrated on medium only (the paper's protocol), and each
level predicted from a calibration on the other two (leave one out)."""

PROTOCOLS = ("medium", "leave-one-out")
