# error: negative-viscosity.yaml:3: water.viscosity_pa_s = -0.0013: must be >= 0 (Pa s)
water:
  viscosity_pa_s: -1.3e-3
