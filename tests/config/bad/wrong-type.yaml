# error: wrong-type.yaml:3: box.x_m: expected a number
box:
  x_m: wide
