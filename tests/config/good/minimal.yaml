# A small scene: only the keys that differ from the defaults.
soil:
  size:
    kind: monosize
    radius_m: 0.005
pack:
  amount:
    count: 100
output:
  dir: out/minimal
