# The configuration of the checkpoints beside it, written by a build from before
# the nozzle had its own section (commit 0fff695): the nozzle's keys are in
# `sparge`, under their old names, and the nozzle is kept free (so they shape pack
# and settle too). Read by tests/old_checkpoints.rs; README.md says how they were made.
version: 1
seed: 7
box: {x_m: 0.06, y_m: 0.06, z_m: 0.3}
soil:
  size: {kind: monosize, radius_m: 0.005}
pack:
  amount: {count: 80}
  region: {z_min_m: 0.0, z_max_m: 0.06}
numerics:
  time_step: {mode: auto, safety: 0.2}
settle:
  max_time_s: 0.15
  min_time_s: 0.0
  checkpoint_interval_s: 0.01
sparge:
  nozzle_size_m: [0.02, 0.02, 0.01]
  nozzle_center_xy_m: [0.005, 0.0]
  nozzle_mode: kept_free
  max_time_s: 0.001
output:
  dir: out
  stages: [pack, settle]
