# set: seed.value=3
# error: --set seed.value=3: `seed` is a value, not a section
seed: 1
