# error: nozzle-old-name-outside-box.yaml:4: nozzle.center_xy_m = [0.3, 0.0]: the nozzle must lie inside the box
# The key's old name (earlier builds) is read; its errors point at its line.
sparge:
  nozzle_center_xy_m: [0.3, 0.0]
