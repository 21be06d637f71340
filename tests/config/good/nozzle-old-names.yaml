# set: sparge.nozzle_mode=kept_free
# The nozzle's keys under their old names, in the sparge section (earlier builds
# and the configurations their checkpoints store), and a --set by the old name.
sparge:
  nozzle_size_m: [0.02, 0.02, 0.01]
  nozzle_center_xy_m: [0.01, 0.0]
  max_time_s: 0.1
