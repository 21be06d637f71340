# set: box.x_m=wide
# error: --set box.x_m=wide: box.x_m: expected a number
seed: 1
