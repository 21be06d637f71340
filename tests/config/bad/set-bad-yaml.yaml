# set: output.stages=[pack
# error: --set output.stages=[pack: value `[pack` is not a YAML value
seed: 1
