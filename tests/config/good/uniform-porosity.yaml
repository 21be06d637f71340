# Uniform sizes, a porosity target, a pack region above the box top, fixed dt,
# flow style, and the water surface below the box top.
soil:
  density_kg_m3: 2650
  size: {kind: uniform, min_radius_m: 0.004, max_radius_m: 0.006}
water:
  surface_z_m: 0.7
  viscosity_pa_s: 1.3
pack:
  amount: {porosity: 0.7}
  region: {x_min_m: -0.1, x_max_m: 0.1, z_min_m: 0.0, z_max_m: 1.6}
numerics:
  time_step: {mode: fixed, dt_s: 1.0e-6}
contacts:
  bubble_bubble: {effective_modulus_pa: 1.0e5, friction: 0.0, rolling_friction: 0.0}
output:
  stages: [pack]
