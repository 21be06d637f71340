# set: bubble.size.radius_m=0.002
# error: --set bubble.size.radius_m=0.002: bubble.size: missing field `kind`
# `bubble.size` is not in the file: a new section needs its tag.
seed: 1
