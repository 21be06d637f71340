# set: soil.size.radius_m=0.01
# set: pack.amount.count=5000
# set: numerics.time_step.mode=fixed
# set: numerics.time_step.dt_s=1.0e-5
# set: output.dir=out/swept
# set: bubble.size={kind: uniform, min_radius_m: 5.0e-4, max_radius_m: 1.5e-3}
# The sweep overrides of the issue, including a variant switch by its tag key.
soil:
  size:
    kind: monosize
    radius_m: 0.005
pack:
  amount:
    count: 2500
numerics:
  time_step:
    mode: auto
    safety: 0.2
