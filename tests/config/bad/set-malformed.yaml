# set: soil.size.radius_m
# error: --set soil.size.radius_m: expected KEY.PATH=VALUE
seed: 1
