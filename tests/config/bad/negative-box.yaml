# error: negative-box.yaml:4: box.z_m = 0.0: must be > 0 (m)
box:
  x_m: 0.2
  z_m: 0
