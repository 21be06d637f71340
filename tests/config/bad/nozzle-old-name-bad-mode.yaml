# error: nozzle-old-name-bad-mode.yaml:5: nozzle.mode: unknown variant `kept`, expected
# A schema error of a key under its old name, at the line it is written.
sparge:
  max_time_s: 0.1
  nozzle_mode: kept
  local_damping: 0.1
