# error: bad-time-step-mode.yaml:3: numerics.time_step.mode: unknown variant `adaptive`, expected `auto` or `fixed`
numerics:
  time_step: {mode: adaptive}
