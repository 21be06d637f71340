# error: min-above-max-radius.yaml:5: soil.size.min_radius_m = 0.002: must be <= soil.size.max_radius_m = 0.001 (m)
soil:
  size:
    kind: uniform
    min_radius_m: 0.002
    max_radius_m: 0.001
