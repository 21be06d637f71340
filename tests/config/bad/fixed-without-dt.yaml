# error: fixed-without-dt.yaml:3: numerics.time_step: missing field `dt_s`
numerics:
  time_step:
    mode: fixed
