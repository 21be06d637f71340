# error: nozzle-old-and-new-key.yaml:4: sparge.nozzle_size_m: the old name of nozzle.size_m, which is given too (line 6): give it once, as nozzle.size_m
sparge:
  max_time_s: 0.1
  nozzle_size_m: [0.02, 0.02, 0.01]
nozzle:
  size_m: [0.02, 0.02, 0.01]
