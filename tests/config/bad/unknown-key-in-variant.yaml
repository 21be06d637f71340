# error: unknown-key-in-variant.yaml:5: soil.size.radius: unknown field `radius`, expected `radius_m`
soil:
  size:
    kind: monosize
    radius: 0.005
