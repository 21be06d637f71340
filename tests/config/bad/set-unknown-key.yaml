# set: soil.size.radius_mm=0.01
# error: --set soil.size.radius_mm=0.01: soil.size.radius_mm: unknown field `radius_mm`, expected `radius_m`
soil:
  size:
    kind: monosize
    radius_m: 0.005
