# set: soil..radius_m=1
# error: --set soil..radius_m=1: bad key `soil..radius_m`
seed: 1
