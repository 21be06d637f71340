# error: negative-radius.yaml:5: soil.size.radius_m = -0.001: must be > 0 (m)
soil:
  size:
    kind: monosize
    radius_m: -0.001
