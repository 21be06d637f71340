# error: surface-above-box.yaml:3: water.surface_z_m = 0.9: must be in (0, box.z_m = 0.8] (m)
water:
  surface_z_m: 0.9
