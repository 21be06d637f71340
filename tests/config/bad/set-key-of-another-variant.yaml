# set: bubble.size.radius_m=0.002
# error: --set bubble.size.radius_m=0.002: bubble.size
# `radius_m` belongs to the monosize variant; the file chose `uniform`.
seed: 1
bubble:
  size:
    kind: uniform
    min_radius_m: 0.001
    max_radius_m: 0.002
