# error: not-a-number.yaml:3: box.x_m = NaN: must be > 0 (m)
box:
  x_m: .nan
