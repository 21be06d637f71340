# error: safety-zero.yaml:5: numerics.time_step.safety = 0.0: must be in (0, 1]
numerics:
  time_step:
    mode: auto
    safety: 0
